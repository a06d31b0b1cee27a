"""scripts/plot_study.py, the study's figures: the payload window taken from the traces,
the payload comparison of e_x, model_error.png, and figures without cut labels or legends
over data."""

import importlib.util
import json
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from conftest import SOURCE_DIR  # noqa: E402

SCRIPT = SOURCE_DIR / "scripts" / "plot_study.py"


@pytest.fixture()
def plot_study():
    spec = importlib.util.spec_from_file_location("plot_study", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def synthetic_trace(duration, reference, payload, ts=0.01, lag=0.0):
    """A trace whose x follows x_ref with a first-order lag and dips after each payload
    change (the shape, not the physics, of a study trace)."""
    t = np.round(np.arange(0.0, duration + ts / 2, ts), 10)

    def held(points):
        v = np.zeros_like(t)
        for tp, value in points:
            v[t >= tp] = value
        return v

    x_ref = held(reference)
    p = held(payload)
    x = np.zeros_like(t)
    for i in range(1, t.size):
        x[i] = x[i - 1] + ts / (1.0 + lag) * (x_ref[i - 1] - x[i - 1])
    for tp, _ in payload[1:]:
        after = t >= tp
        x[after] += 0.05 * np.exp(-(t[after] - tp)) * np.sin(t[after] - tp)
    theta = 0.01 * np.gradient(x, ts)
    return {"t": t, "x": x, "theta0": theta, "x_dot": np.gradient(x, ts),
            "theta_cog": theta, "payload": p, "u": -theta, "x_ref": x_ref,
            "theta_ref": 0.9 * theta}


def write_study(folder, traces, model_error=None):
    (folder / "traces").mkdir(parents=True)
    (folder / "metrics.json").write_text(json.dumps({"controllers": {n: {} for n in traces}}))
    for name, tr in traces.items():
        cols = list(tr)
        data = np.column_stack([tr[c] for c in cols])
        np.savetxt(folder / "traces" / f"{name}.csv", data, delimiter=",",
                   header=",".join(cols), comments="", fmt="%.10g")
    if model_error is not None:
        (folder / "model_error.csv").write_text(model_error)


MODEL_ERROR = """model,rho_kg,unstable_pole_rad_s,input_gain
plant,0,5.23,-1.9
plant,0.1,5.19,-1.85
plant,0.2,5.15,-1.8
ampc_design,0,6.79,-2.4
ampc_design,0.1,6.61,-2.34
ampc_design,0.2,6.44,-2.28
mpc_design,0,6.79,-2.4
"""


def test_payload_window_ends_before_the_next_reference_step(plot_study):
    tr = synthetic_trace(60, [(0, 0), (10, 1), (30, 0)], [(0, 0), (25, 0.2)])
    (w,) = plot_study.payload_windows(tr)
    assert (w.t_change, w.old, w.new) == (25.0, 0.0, 0.2)
    assert w.start == pytest.approx(25.0 - plot_study.PAYLOAD_WINDOW_LEAD_S)
    assert w.next_event == 30.0
    assert w.end < 30.0 and w.end == pytest.approx(29.99)
    shown = tr["t"][plot_study.in_window(tr["t"], (w.start, w.end))]
    assert np.all(np.diff(tr["x_ref"][np.isin(tr["t"], shown)]) == 0)


def test_payload_window_is_capped_and_starts_after_the_event_before(plot_study):
    tr = synthetic_trace(80, [(0, 0), (10, 1), (70, 0)], [(0, 0), (10.5, 0.2), (40, 0)])
    first, second = plot_study.payload_windows(tr)
    assert first.start == 10.0  # not before the reference step at 10 s
    assert first.next_event is None  # the next event (40 s) is beyond the cap
    assert first.end == pytest.approx(10.5 + plot_study.PAYLOAD_WINDOW_CAP_S)
    assert second.t_change == 40.0 and second.new == 0.0
    assert second.end == pytest.approx(60.0)
    assert plot_study.payload_windows(synthetic_trace(5, [(0, 0)], [(0, 0)])) == []


def test_layout_check_sees_cut_labels_and_legends_over_data(plot_study):
    fig, ax = plt.subplots(figsize=(4, 3), layout="constrained")
    ax.plot([0, 1], [0, 1], label="a line")
    ax.legend(loc="center")
    assert "legend over the plotting area" in plot_study.layout_problems(fig)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(4, 3))
    fig.text(-0.1, 0.5, "cut off")
    assert any("cut off" in p for p in plot_study.layout_problems(fig))
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(4, 3), layout="constrained")
    ax.plot([0, 1], [0, 1], label="a line")
    plot_study.legend_outside(ax)
    ax.set_ylabel("a long label (unit)")
    assert plot_study.layout_problems(fig) == []
    plt.close(fig)


def test_every_figure_readable_and_the_payload_comparison_shows_e_x(
        plot_study, tmp_path, monkeypatch):
    reference, payload = [(0, 0), (5, 1), (40, 0)], [(0, 0), (20, 0.2)]
    traces = {"pid_pid": synthetic_trace(50, reference, payload, lag=2.0),
              "ampc_lqg": synthetic_trace(50, reference, payload),
              "mpc_lqg": synthetic_trace(50, reference, payload, lag=0.01)}
    traces["ampc_lqg"]["mpc_cost"] = np.full(traces["ampc_lqg"]["t"].size, 2.0)
    write_study(tmp_path, traces, MODEL_ERROR)
    figures = {}
    save = plot_study.save

    def checked_save(fig, out_dir, name, written):
        problems = plot_study.layout_problems(fig)
        assert problems == [], f"{name}: {problems}"
        for ax in fig.axes:
            assert ax.get_ylabel().endswith(")"), f"{name}: y axis without a unit"
        figures[name] = [(ax.get_ylabel(), [(line.get_label(), line.get_xdata(),
                                             line.get_ydata(), line.get_color(),
                                             line.get_linestyle(), line.get_marker())
                                            for line in ax.get_lines()])
                         for ax in fig.axes]
        save(fig, out_dir, name, written)

    monkeypatch.setattr(plot_study, "save", checked_save)
    monkeypatch.setattr(plot_study.os, "cpu_count", lambda: 1)  # figures in this process
    assert plot_study.main(["plot_study.py", str(tmp_path), "ampc_lqg=AMPC/LQG",
                            "mpc_lqg=MPC/LQG", "pid_pid=PID/PID"]) == 0
    assert "model_error.png" in figures and "ampc_lqg_cost.png" in figures
    panels = figures["compare_payload_step.png"]
    assert panels[0][0].startswith("e_x = x_ref − x (cm)")
    lines = {label: (x, y, look) for label, x, y, *look in panels[0][1]
             if label in ("PID/PID", "AMPC/LQG", "MPC/LQG")}
    assert len(lines) == 3
    t = traces["mpc_lqg"]["t"]
    x, y, _ = lines["MPC/LQG"]
    assert x[0] == pytest.approx(19.0) and x[-1] == pytest.approx(39.99)
    expected = 100 * (traces["mpc_lqg"]["x_ref"] - traces["mpc_lqg"]["x"])
    np.testing.assert_allclose(y, expected[(t >= x[0]) & (t <= x[-1])], atol=1e-6)
    looks = [look for _, _, look in lines.values()]
    assert all(looks[i][k] != looks[j][k] for i in range(3) for j in range(i) for k in range(3))
    diff_label, diff_lines = panels[1]
    assert "e_x(AMPC/LQG)" in diff_label
    (mpc_diff,) = [ln for ln in diff_lines if ln[0] == "MPC/LQG"]
    np.testing.assert_allclose(mpc_diff[2], y - lines["AMPC/LQG"][1], atol=1e-9)
    # Each tracking figure draws the payload (kg) under the response, with the change marked.
    tracking = figures["ampc_lqg_tracking_payload.png"]
    assert tracking[-1][0] == "payload (kg)"
    assert any(np.allclose(ln[1], 20.0) for _, lns in tracking for ln in lns)


def test_model_error_figure_only_with_its_table(tmp_path):
    reference, payload = [(0, 0), (2, 0.5)], [(0, 0), (5, 0.2)]
    for folder, table in ((tmp_path / "with", MODEL_ERROR), (tmp_path / "without", None)):
        write_study(folder, {"ampc_lqg": synthetic_trace(12, reference, payload)}, table)
        out = subprocess.run([sys.executable, str(SCRIPT), str(folder)], check=True,
                             capture_output=True, text=True).stdout.split()
        assert (str(folder / "figures" / "model_error.png") in out) == (table is not None)
        assert all((folder / "figures").joinpath(p.rsplit("/", 1)[-1]).exists() for p in out)


def test_payload_comparison_scaled_to_the_runs_that_do_not_run_away(plot_study, tmp_path):
    reference, payload = [(0, 0), (5, 1), (40, 0)], [(0, 0), (20, 0.2)]
    traces = {name: synthetic_trace(50, reference, payload, lag=lag)
              for name, lag in (("pid_pid", 0.5), ("ampc_lqg", 0.0), ("mpc_lqg", 0.01))}
    away = traces["pid_pid"]
    away["x"] = away["x"] - 5.0 * np.clip(away["t"] - 20.0, 0.0, None)  # 5 m/s after 20 s
    fell = synthetic_trace(25, reference, payload)  # stops inside the window
    traces["lqg_lqg"] = fell
    plot_study.TRACES.clear()
    plot_study.STYLE_INDEX.update({n: i for i, n in enumerate(traces)})
    drawn = {}

    def keep(fig, out_dir, name, written):
        drawn[name] = [(ax.get_ylim(), [ln.get_label() for ln in ax.get_lines()])
                       for ax in fig.axes]
        plt.close(fig)

    plot_study.save = keep
    plot_study.compare_payload_figure(traces, str(tmp_path), [])
    (lo, hi), labels = drawn["compare_payload_step.png"][0]
    assert hi < 100.0 and lo > -100.0  # cm: the runaway's 1.5e3 cm are not the scale
    assert "pid_pid: leaves the axis, peak 99.9 m" in labels  # 5 m/s × 19.99 s
    assert "lqg_lqg (run ends at 25 s)" in labels
