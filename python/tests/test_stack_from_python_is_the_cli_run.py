"""A run stepped from Python with floatsim.Stack as the controller is the CLI's run, byte for byte."""

import floatsim

STACK = "(VS / P) << (CMC + JOINTS)"


def test_stack_stepped_from_python_gives_the_clis_files(tmp_path, cli):
    sim = floatsim.Simulation(stack=STACK, duration=1.0, images=False, camera_noise_sigma=1.0, seed=3)
    stack = floatsim.Stack(STACK)
    obs = sim.reset()
    ticks = 0
    while not sim.done:
        obs = sim.step(stack.command(obs))
        ticks += 1
    assert ticks == 1000  # 1 s at the 1 kHz control rate
    r = sim.finish(out=tmp_path / "py")
    cli("run", "--duration", "1", "--no-images", "--camera-noise-sigma", "1", "--seed", "3", "--out", tmp_path / "cli")
    for f in ["summary.json", "timeseries.csv", "config.toml"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert r.summary["stack"] == STACK
    assert (tmp_path / "py" / "report.html").is_file()


def test_run_as_a_function_writes_the_clis_run_directory(tmp_path, cli):
    r = floatsim.run({"duration": 0.3}, images=False, out=tmp_path / "fn")
    cli("run", "--duration", "0.3", "--no-images", "--out", tmp_path / "cli")
    for f in ["summary.json", "timeseries.csv", "config.toml"]:
        assert (tmp_path / "fn" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert r.config["duration"] == 0.3
    assert len(r.timeseries["time_s"]) == 4  # rows at 0, 0.1, 0.2, 0.3 s (the camera rate)
