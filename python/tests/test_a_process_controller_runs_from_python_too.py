"""`controller_exec` is a key of floatsim.run as of a config file: the lockstep client runs in the
stack's place and its run directory is the CLI's, byte for byte; a Simulation, stepped by the
Python controller itself, refuses it."""

import pathlib
import sys

import pytest

import floatsim

CLIENT = f"{sys.executable} '{pathlib.Path(__file__).parents[2] / 'examples/lockstep/posture.py'}'"


def test_run_with_a_process_controller_is_the_cli_run(tmp_path, cli):
    keys = dict(controller_exec=CLIENT, duration=0.2, images=False, log_rate=100.0)
    r = floatsim.run(out=tmp_path / "py", **keys)
    cli("run", "--no-images", "--duration", "0.2", "--log-rate", "100",
        "--controller-exec", CLIENT, "--out", tmp_path / "cli")
    assert r.summary["stack"] == f"external controller `{CLIENT}`"
    assert r.config["controller_exec"] == CLIENT
    for f in ["summary.json", "timeseries.csv", "config.toml"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f


def test_a_client_that_cannot_start_raises_and_leaves_nothing(tmp_path):
    with pytest.raises(floatsim.RunError) as e:
        floatsim.run(controller_exec="exit 3", duration=0.2, images=False, out=tmp_path / "r")
    assert "the controller `exit 3`" in str(e.value)
    assert not (tmp_path / "r").exists()


def test_a_simulation_refuses_a_process_controller():
    with pytest.raises(floatsim.ConfigError) as e:
        floatsim.Simulation(controller_exec=CLIENT, duration=0.2)
    assert "a Simulation is stepped by your Python controller" in str(e.value)
