"""Under camera disturbances, `obs.image` is the disturbed frame the features come from."""

import numpy as np

import floatsim


def first_image(**disturbances):
    sim = floatsim.Simulation(duration=0.05, images=False, seed=3, **disturbances)
    obs = sim.reset()
    assert obs.image is not None, "no frame at the first tick"
    return obs.image.astype(np.float64)


def test_the_frame_carries_the_noise_asked_for():
    clean = first_image()
    noisy = first_image(camera_noise_sigma=10.0)
    assert noisy.shape == clean.shape == (480, 640, 3)
    # N(0, 10²) per channel, clamped to 0..255: mean |offset| 10·√(2/π) ≈ 8 where nothing clamps.
    mean_abs = np.abs(noisy - clean).mean()
    assert 5.0 < mean_abs < 9.0, mean_abs
