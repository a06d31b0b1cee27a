"""The study engine from Python: controllers and their parameter spaces, one run, a
study with the same metrics as `ampc study paper`, autotuning and sweeps, the GIL."""

import csv
import json
import threading

import numpy as np
import pytest

import ampc

SHORT = """
scenario:
  duration: 20
  plant: full
  reference: [[0, 0], [2, 0.5]]
  payload: [[0, 0], [10, 0.2]]
controllers: [pid_pid, lqg_lqg, fbl_lqg, ampc_lqg, mpc_lqg]
"""


def without_timing(path):
    rows = list(csv.reader(path.open()))
    keep = [i for i, c in enumerate(rows[0]) if c != "qp_time_us"]
    return [[r[i] for i in keep] for r in rows]


def test_controller_table_and_parameter_spaces():
    names = ampc.controllers()
    for name in ["pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"]:
        assert name in names
    info = ampc.controller_info("ampc_lqg")
    assert info["label"] and info["settings"]
    space = ampc.parameter_space("pid_pid")
    assert space and all(p["lower"] <= p["default"] <= p["upper"] for p in space)
    assert ampc.parameter_space("ampc_lqg") == info["parameter_space"]
    s = ampc.ControllerSettings("pid_pid")
    values = s.parameters()
    assert values.shape == (len(space),)
    np.testing.assert_array_equal(values, [p["default"] for p in space])
    first = space[0]["name"]
    s.set_parameters([first], np.array([space[0]["upper"]]))
    assert s.parameters([first])[0] == pytest.approx(space[0]["upper"])
    with pytest.raises(ValueError, match="unknown controller"):
        ampc.ControllerSettings("no_such_controller")
    with pytest.raises(ValueError, match="no_such_key"):
        s["no_such_key"] = 1.0


def test_settings_fields_round_trip():
    s = ampc.ControllerSettings("ampc_lqg")
    for key in s.keys():
        s[key] = s[key]  # every kind reads and writes back
    assert "prediction_horizon" in s.keys()
    s["prediction_horizon"] = 12
    assert s["prediction_horizon"] == 12
    with pytest.raises(ValueError):
        s["prediction_horizon"] = -3


def test_run_controller_in_memory():
    scenario = ampc.Scenario.paper()
    scenario.duration = 5.0
    scenario.plant = "rigid"
    scenario.initial_deg = [-5.0, 10.0, 10.0, 10.0]
    plant = ampc.PlantParameters()
    run = ampc.run_controller("lqg_lqg", scenario, plant)
    m = run["metrics"]
    assert not m["fell"] and m["iae_x"] >= 0 and m["isci"] > 0
    trace = run["trace"]
    assert trace["t"].shape == (scenario.samples + 1,) or trace["t"].shape == (scenario.samples,)
    for column in ["x", "theta0", "theta_cog", "u", "x_ref", "theta_meas"]:
        assert trace[column].shape == trace["t"].shape
    # The engine's metrics come from the same rows as the trace.
    assert np.max(np.abs(trace["u"])) == pytest.approx(m["peak_u"], rel=1e-12)


def test_run_controller_charged_for_its_computation():
    scenario = ampc.Scenario.paper()
    scenario.duration = 1.0
    scenario.plant = "rigid"
    integration = ampc.PlantIntegration()
    assert integration.compute == "none"
    integration.compute = "model"
    integration.compute_time = {"default": 2.5e-3}
    m = ampc.run_controller("lqg_lqg", scenario, integration=integration)["metrics"]
    assert m["deadline_misses"] == 0 and m["delay_max_us"] == pytest.approx(3000.0)
    integration.compute_time = {"default": 0.02}
    late = ampc.run_controller("lqg_lqg", scenario, integration=integration)["metrics"]
    assert late["deadline_misses"] == late["samples"]
    with pytest.raises(ValueError):
        integration.compute = "bogus"


def test_study_equals_ampc_study_paper(ampc_cli, tmp_path):
    config_file = tmp_path / "short.yaml"
    config_file.write_text(SHORT)
    out = tmp_path / "cli"
    ampc_cli("study", "paper", "--config", config_file, "--no-figures", "--quiet",
             "--out", out)
    cli_metrics = json.loads((out / "metrics.json").read_text())
    config = ampc.StudyConfig.load(str(config_file))
    study = ampc.run_study(config, threads=2)
    assert study["metrics"] == cli_metrics
    assert list(study["traces"]) == config.controllers
    # The same again from a configuration built in Python.
    built = ampc.StudyConfig()
    built.scenario = config.scenario
    built.controllers = list(config.controllers)
    assert ampc.run_study(built, traces=False)["metrics"] == cli_metrics
    # Written by the same output step as the command: the same bytes.
    ampc.write_study(config, str(tmp_path / "py"), threads=2)
    assert (tmp_path / "py" / "metrics.json").read_bytes() == (out / "metrics.json").read_bytes()
    for name in config.controllers:  # every column but the QP's wall time, as text
        mine = without_timing(tmp_path / "py" / "traces" / f"{name}.csv")
        assert mine == without_timing(out / "traces" / f"{name}.csv"), name
        assert len(mine) == len(study["traces"][name]["t"]) + 1


def test_bad_configuration_is_a_value_error():
    with pytest.raises(ValueError, match="scenario"):
        ampc.StudyConfig.parse("scenario: {duration: -1}\n", "bad.yaml")
    with pytest.raises(ValueError, match="bad.yaml"):
        ampc.StudyConfig.parse("no_such_section: 1\n", "bad.yaml")


def test_gil_is_released_during_a_run():
    scenario = ampc.Scenario.paper()
    scenario.duration = 20.0
    scenario.plant = "rigid"
    scenario.initial_deg = [-5.0, 10.0, 10.0, 10.0]
    started = threading.Event()

    def work():
        started.set()
        ampc.run_controller("ampc_lqg", scenario, trace=False)

    worker = threading.Thread(target=work)
    worker.start()
    started.wait()
    ticks = 0
    while worker.is_alive():  # runs only while the worker has let go of the GIL
        ticks += 1
    worker.join()
    assert ticks > 10000


def test_threads_give_the_same_metrics():
    scenario = ampc.Scenario.paper()
    scenario.duration = 10.0
    scenario.plant = "rigid"
    scenario.initial_deg = [-5.0, 10.0, 10.0, 10.0]
    names = ["pid_pid", "lqg_lqg", "ampc_lqg"]
    serial = {n: ampc.run_controller(n, scenario, trace=False)["metrics"] for n in names}
    parallel = {}

    def work(name):
        parallel[name] = ampc.run_controller(name, scenario, trace=False)["metrics"]

    threads = [threading.Thread(target=work, args=(n,)) for n in names]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert parallel == serial


def test_tuning_cost_and_autotune(tmp_path):
    config = ampc.StudyConfig.parse("""
scenario: {duration: 5, plant: rigid, initial_deg: [-5, 10, 10, 10], reference: [[0, 0], [1, 0.2]],
           payload: [[0, 0]]}
controllers: [pid_pid]
tuning: {budget: 28, plant: rigid}
""", "tune.yaml")
    hand = config.settings("pid_pid")
    cost = ampc.tuning_cost(config, hand)
    assert np.isfinite(cost) and cost > 0
    result = ampc.autotune(config, "pid_pid", str(tmp_path / "log.csv"))
    assert result["evaluations"] <= 28
    assert result["hand_cost"] == pytest.approx(cost, rel=1e-12)
    assert result["tuned_cost"] <= result["hand_cost"]
    assert (tmp_path / "log.csv").exists()
    tuned = ampc.StudyConfig.parse(result["yaml"], "tuned.yaml")
    assert tuned.settings("pid_pid").parameters().tolist() == result["tuned"].parameters().tolist()


def test_sweep_in_memory_matches_the_command(ampc_cli, tmp_path):
    sweep = """
base:
  scenario: {duration: 3, plant: rigid, initial_deg: [-5, 10, 10, 10], reference: [[0, 0]],
             payload: [[0, 0]]}
controllers: [pid_pid, lqg_lqg]
grid:
  scenario.initial_deg.0: [-5, -10]
"""
    (tmp_path / "sweep.yaml").write_text(sweep)
    result = ampc.sweep_table(ampc.run_sweep(sweep, str(tmp_path), threads=2))
    assert len(result) == 4
    assert {r["controller"] for r in result} == {"pid_pid", "lqg_lqg"}
    ampc_cli("sweep", "--config", tmp_path / "sweep.yaml", "--no-figures", "--out",
             tmp_path / "out")
    lines = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert ampc.run_sweep(sweep, str(tmp_path))["rows"] == lines[1:]


def test_thread_counts_outside_their_range_are_refused():
    # A million threads used to kill the interpreter; 0 and negatives were accepted.
    config = ampc.StudyConfig()
    for threads in (0, -5, 257, 200000):
        with pytest.raises(ValueError, match="threads"):
            ampc.run_study(config, threads=threads)
