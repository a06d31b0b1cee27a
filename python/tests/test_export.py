"""ampc.export: the C export from Python, and its refusals (docs/export.md)."""

import os

import pytest

import ampc


def test_export_writes_the_sources_and_the_exported_controller_runs_them(tmp_path):
    config = ampc.StudyConfig()
    config.scenario.plant = "rigid"
    config.scenario.duration = 20.0
    out = tmp_path / "c"
    files = ampc.export(config, "lqg_lqg", str(out), precision="double")
    assert "ampc_controller.h" in files and "ampc_data.c" in files
    assert sorted(os.listdir(out)) == sorted(files)
    exported = ampc.ControllerSettings("exported")
    exported["controller"] = "lqg_lqg"
    exported["source"] = str(out)
    config.set_settings(exported)
    mine = ampc.run_controller(config.settings("lqg_lqg"), config.scenario, config.plant)
    theirs = ampc.run_controller(exported, config.scenario, config.plant)
    assert list(theirs["trace"]["u"]) == list(mine["trace"]["u"])
    assert theirs["metrics"]["iae_x"] == mine["metrics"]["iae_x"]


def test_export_of_the_ampc_runs_as_the_toolkits(tmp_path):
    config = ampc.StudyConfig()
    config.scenario.plant = "rigid"
    config.scenario.duration = 20.0
    out = tmp_path / "c"
    files = ampc.export(config, "ampc_lqg", str(out), precision="double")
    assert "ampc_mpc.c" in files and "ampc_qp_dense.c" in files
    exported = ampc.ControllerSettings("exported")
    exported["controller"] = "ampc_lqg"
    exported["source"] = str(out)
    config.set_settings(exported)
    mine = ampc.run_controller(config.settings("ampc_lqg"), config.scenario, config.plant)
    theirs = ampc.run_controller(exported, config.scenario, config.plant)
    diff = max(abs(a - b) for a, b in zip(theirs["trace"]["u"], mine["trace"]["u"]))
    assert diff <= 1e-9


def test_export_refuses_a_controller_it_cannot_export(tmp_path):
    with pytest.raises(ValueError, match="payload estimator"):
        ampc.export(ampc.StudyConfig(), "ampc_est_lqg", str(tmp_path / "c"))
    with pytest.raises(ValueError, match="double or float"):
        ampc.export(ampc.StudyConfig(), "lqg_lqg", str(tmp_path / "c"), precision="half")
    assert not (tmp_path / "c").exists()


class _Passive:
    def __init__(self, plant_name, settings):
        self.nu = len(ampc.plant_info(plant_name)["input_names"])

    def reset(self):
        pass

    def step(self, t, y, r, scheduling):
        return [0.0] * self.nu


def test_export_refuses_a_python_controller(tmp_path):
    ampc.register_controller("py_export_probe", _Passive, label="probe")
    with pytest.raises(ValueError, match="Python-registered"):
        ampc.export(ampc.StudyConfig(), "py_export_probe", str(tmp_path / "c"))
    assert not (tmp_path / "c").exists()
