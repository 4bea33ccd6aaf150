"""The Gymnasium env passes check_env, and two resets with one seed give identical episodes."""

import gymnasium
import numpy as np
from gymnasium.utils.env_checker import check_env

import floatsim.gym

CONFIG = dict(duration=0.3, control_rate=100.0, camera_noise_sigma=4.0)


def test_the_env_is_registered_and_passes_check_env():
    env = gymnasium.make(floatsim.gym.ENV_ID, **CONFIG)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    assert obs["image"].shape == (480, 640, 3) and obs["image"].dtype == np.uint8
    assert env.action_space.high[0] == 1.0  # the joint speed limit, max_joint_velocity [rad/s]


def episode(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards, ends = [], []
    for a in actions:
        obs, r, terminated, truncated, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        ends.append((terminated, truncated))
        if terminated or truncated:
            break
    return out, rewards, ends


def test_two_resets_with_one_seed_give_identical_episodes():
    env = floatsim.gym.FloatingEnv(**CONFIG)
    rng = np.random.default_rng(0)
    actions = [env.action_space.low * 0.2 * rng.uniform(-1, 1, env.action_space.shape) for _ in range(40)]
    a = episode(env, 7, actions)
    b = episode(env, 7, actions)
    c = episode(env, 8, actions)
    assert a[1] == b[1] and a[2] == b[2]
    for x, y in zip(a[0], b[0]):
        for k in x:
            assert np.array_equal(x[k], y[k]), k
    # The episode ran out: truncated at the run's duration (0.3 s = 30 ticks at 100 Hz).
    assert a[2][-1] == (False, True) and len(a[1]) == 30
    # Another seed draws other camera noise: other features, other rewards.
    assert a[1] != c[1]
    assert all(r < 0 for r in a[1])
