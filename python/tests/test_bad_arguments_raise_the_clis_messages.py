"""Bad arguments raise floatsim.Error subclasses with the CLI's messages, never a panic."""

import numpy as np
import pytest

import floatsim


def cli_error(cli, *args):
    p = cli(*args, check=False)
    assert p.returncode != 0
    return p.stderr


def test_an_unknown_key_is_refused_by_name_as_in_a_config_file(tmp_path, cli):
    with pytest.raises(floatsim.ConfigError) as e:
        floatsim.Simulation(duration=1, yaw_targt=0.5)
    (tmp_path / "c.toml").write_text("yaw_targt = 0.5\n")
    cli_says = cli_error(cli, "run", "--config", tmp_path / "c.toml", "--out", tmp_path / "x")
    tail = "unknown field `yaw_targt`, expected one of `stack`"
    assert tail in str(e.value) and tail in cli_says


def test_a_value_out_of_range_has_the_clis_words(tmp_path, cli):
    with pytest.raises(floatsim.ConfigError) as e:
        floatsim.run(duration=1, vs_gain=-1.0, out=tmp_path / "r")
    cli_says = cli_error(cli, "run", "--vs-gain", "-1", "--out", tmp_path / "c")
    message = str(e.value)
    assert message.startswith("invalid value for 'vs_gain'")
    assert message in cli_says
    assert not (tmp_path / "r").exists()  # bad input leaves no run directory


def test_a_bad_stack_points_at_the_position_as_the_cli_does(tmp_path, cli):
    with pytest.raises(floatsim.ConfigError) as e:
        floatsim.Stack("(VS / P) << (CMC + JOINTZ)")
    cli_says = cli_error(cli, "run", "--stack", "(VS / P) << (CMC + JOINTZ)", "--out", tmp_path / "c")
    assert "JOINTZ" in str(e.value) and "^" in str(e.value)
    assert str(e.value) in cli_says


def test_commands_of_the_wrong_shape_or_with_nan_are_refused_and_the_run_goes_on():
    sim = floatsim.Simulation(duration=0.1, images=False)
    obs = sim.reset()
    n, nv = len(obs.q), sim.model.nv
    with pytest.raises(floatsim.CommandError) as e:
        sim.step(np.zeros(5))
    assert str(e.value) == f"the velocity command has 5 entries; it takes {n} joint velocities or {nv} (with the base twist first)"
    with pytest.raises(floatsim.CommandError) as e:
        sim.step(np.zeros((n, 2)))
    assert f"shape [{n}, 2]" in str(e.value)
    bad = np.zeros(n)
    bad[3] = np.nan
    with pytest.raises(floatsim.CommandError) as e:
        sim.step(bad)
    assert str(e.value) == "the velocity command's entry 3 is NaN (every entry must be a finite number)"
    with pytest.raises(floatsim.CommandError) as e:
        sim.step(position=np.zeros(n - 1))
    assert str(e.value) == f"the position command has {n - 1} entries; it takes {n} joint positions"
    assert sim.step(np.zeros(n)).t == pytest.approx(0.001)


def test_model_queries_name_what_is_wrong():
    sim = floatsim.Simulation(duration=0.1, images=False)
    obs = sim.reset()
    with pytest.raises(floatsim.ModelError) as e:
        sim.model.jacobian("Nose", obs.commanded_qpos)
    assert "'Nose'" in str(e.value)
    with pytest.raises(floatsim.ModelError) as e:
        sim.model.cmm(obs.commanded_qpos[:10])
    assert "nq = 36" in str(e.value)
    J = sim.model.jacobian(sim.model.bodies[1], obs.commanded_qpos)
    assert J.shape == (6, sim.model.nv)
    d = sim.model.self_distances(obs.commanded_qpos)
    assert d and all(np.isfinite(v) for v in d.values())


def test_a_finished_or_ended_run_says_so():
    sim = floatsim.Simulation(duration=0.002, images=False)
    obs = sim.reset()
    zero = np.zeros(len(obs.q))
    sim.step(zero)
    sim.step(zero)
    assert sim.done
    with pytest.raises(floatsim.RunError) as e:
        sim.step(zero)
    assert "the run is over (its duration ran out" in str(e.value)


def test_the_exceptions_are_one_family():
    for cls in [floatsim.ConfigError, floatsim.CommandError, floatsim.RunError, floatsim.ModelError,
                floatsim.InternalError, floatsim.ThreadError]:
        assert issubclass(cls, floatsim.Error) and issubclass(cls, Exception)
