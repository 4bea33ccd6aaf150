"""A second Python thread makes progress while `step` runs: the GIL is released during physics
and rendering. Python's switch interval is set far beyond the test, so the other thread can run
only when `step` lets go of the GIL."""

import sys
import threading
import time

import numpy as np

import floatsim


def test_a_second_thread_runs_while_step_runs():
    sim = floatsim.Simulation(duration=2.0, control_rate=10.0, images=False)
    obs = sim.reset()
    zero = np.zeros(len(obs.q))
    counter = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter[0] += 1
            time.sleep(0)  # gives the GIL back, so the main thread gets it between steps

    old = sys.getswitchinterval()
    t = threading.Thread(target=count)
    t.start()
    try:
        sys.setswitchinterval(1000.0)
        before = counter[0]
        for _ in range(10):  # each step: 100 physics steps and a camera frame
            obs = sim.step(zero)
        during = counter[0] - before
    finally:
        sys.setswitchinterval(old)
        stop.set()
        t.join()
    assert during > 100, during


def test_another_thread_gets_a_clear_error_not_a_crash():
    sim = floatsim.Simulation(duration=0.1, images=False)
    obs = sim.reset()
    errors = []

    def use():
        try:
            sim.step(np.zeros(len(obs.q)))
        except floatsim.Error as e:
            errors.append(e)

    t = threading.Thread(target=use)
    t.start()
    t.join()
    assert len(errors) == 1 and isinstance(errors[0], floatsim.ThreadError)
    assert "thread that made it" in str(errors[0])
    sim.step(np.zeros(len(obs.q)))  # still fine on its own thread
