"""`python -m floatsim.bench [--json] [--duration S]`: what Python in the loop costs, measured in
one process (absolute times vary between machines; the ratios are what to compare):

- `python_round_trip_over_physics_step`: the per-tick overhead of a Python controller — a
  `sim.step(qdot)` from Python against the same ticks looped in Rust, without the user's own
  work — over one physics step (medians; at most 0.10 is the aim);
- `python_stack_run_over_cli_run`: a run stepped from Python with `floatsim.Stack` as the
  controller (its files written) over the same run by `floatsim.run` (the CLI's workflow), wall
  times (at most 1.1 is the aim).

`floatsim bench` runs this when `import floatsim` works.
"""

import argparse
import json
import statistics
import tempfile
import time

import numpy as np

import floatsim

STACK = "(VS / P) << (CMC + JOINTS)"


def round_trip(chunks=41, ticks=100):
    """Median per-tick overhead [µs] of stepping from Python, over `chunks` alternations of
    `ticks` ticks each (one camera frame in each, so both sides do the same work)."""
    sim = floatsim.Simulation(duration=chunks * 2 * ticks / 1000.0 + 1.0, images=False)
    obs = sim.reset()
    zero = np.zeros(len(obs.q))
    sim._step_native(list(zero), 50)  # warm-up
    for _ in range(50):
        sim.step(zero)
    gaps = []
    for _ in range(chunks):
        t0 = time.perf_counter()
        for _ in range(ticks):
            sim.step(zero)
        t1 = time.perf_counter()
        sim._step_native(list(zero), ticks)
        t2 = time.perf_counter()
        gaps.append(((t1 - t0) - (t2 - t1)) / ticks * 1e6)
    return statistics.median(gaps)


def stack_against_cli(duration):
    """Wall times [s] of a Python-stepped Stack run and of floatsim.run, same config."""
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        floatsim.run(stack=STACK, duration=duration, images=False, out=f"{d}/cli")
        cli = time.perf_counter() - t0
        t0 = time.perf_counter()
        sim = floatsim.Simulation(stack=STACK, duration=duration, images=False)
        stack = floatsim.Stack(STACK)
        obs = sim.reset()
        while not sim.done:
            obs = sim.step(stack.command(obs))
        sim.finish(out=f"{d}/py")
        py = time.perf_counter() - t0
        same = all(
            open(f"{d}/py/{f}", "rb").read() == open(f"{d}/cli/{f}", "rb").read()
            for f in ["summary.json", "timeseries.csv"]
        )
    return py, cli, same


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m floatsim.bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--duration", type=float, default=5.0, help="simulated seconds of the two runs compared")
    a = p.parse_args(argv)
    physics = floatsim._floatsim._bench_physics_step(2000)
    trip = round_trip()
    py, cli, same = stack_against_cli(a.duration)
    out = {
        "physics_step_median_us": physics,
        "python_round_trip_us": trip,
        "python_round_trip_over_physics_step": trip / physics,
        "python_stack_run_s": py,
        "cli_run_s": cli,
        "python_stack_run_over_cli_run": py / cli,
        "python_stack_run_files_identical": same,
        "duration_s": a.duration,
    }
    if a.json:
        print(json.dumps(out, indent=2))
        return
    print(f"python controller: a tick's round trip is {100 * trip / physics:.1f} % of a physics step (medians)")
    print(
        f"python-stepped Stack run: {py / cli:.2f}× the CLI run's wall time ({a.duration:g} s simulated,"
        f" files {'identical' if same else 'DIFFERENT'})"
    )


if __name__ == "__main__":
    main()
