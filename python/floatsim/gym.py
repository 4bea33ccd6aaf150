"""Gymnasium: `floatsim/Floating-v0`, the floating robot's visual servo as an Env.

Observation: a Dict of the camera `image` (H × W × 3 uint8), the `features` that reached the
controller (4 × 2 [px]; zeros while lost, with `features_seen` 0), the joint encoders `q` [rad]
and `qdot` [rad/s]. Action: joint velocities [rad/s] within ± the joint speed limit
(`max_joint_velocity`), integrated by floatsim into servo references with the base twist that
keeps the momentum, exactly as for its own stack. Reward: minus the mean visual error [px]
(minus the image diagonal while the features are lost). `terminated`: converged below 2 px;
`truncated`: the run's duration ran out. `reset(seed=...)` seeds the camera disturbances, so
one seed gives one episode, bit for bit.

    import gymnasium, floatsim.gym
    env = gymnasium.make("floatsim/Floating-v0", duration=5.0, camera_noise_sigma=2.0)
"""

import numpy as np

import gymnasium
from gymnasium import spaces

from . import Simulation

CONVERGED_PX = 2.0


class FloatingEnv(gymnasium.Env):
    """The run-config keys (as `floatsim.Simulation` takes them) configure the episode."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode=None, **config):
        config.setdefault("images", False)
        self._config = dict(config)
        self._sim = Simulation(**self._config)
        self.render_mode = render_mode
        m = self._sim.model
        cam = m.camera
        n = len(m.joints)
        limit = float(self._sim.config["max_joint_velocity"])
        h, w = int(cam["height"]), int(cam["width"])
        self._diagonal = float(np.hypot(w, h))
        big = np.float64(1e6)
        self.observation_space = spaces.Dict(
            {
                "image": spaces.Box(0, 255, (h, w, 3), np.uint8),
                "features": spaces.Box(-big, big, (4, 2), np.float64),
                "features_seen": spaces.Discrete(2),
                "q": spaces.Box(-big, big, (n,), np.float64),
                "qdot": spaces.Box(-big, big, (n,), np.float64),
            }
        )
        self.action_space = spaces.Box(-limit, limit, (n,), np.float64)
        self._shape = (h, w, 3)
        self._obs = None

    def _observation(self, obs):
        f = obs.features
        image = obs.image
        return {
            # A copy: an Env returns new data every call (the Simulation shares one frame).
            "image": np.zeros(self._shape, np.uint8) if image is None else np.array(image),
            "features": np.zeros((4, 2)) if f is None else np.asarray(f, np.float64),
            "features_seen": int(f is not None),
            "q": np.asarray(obs.q, np.float64),
            "qdot": np.asarray(obs.qdot, np.float64),
        }

    def _info(self, obs):
        return {"t": obs.t, "visual_error_px": obs.visual_error, "desired_features": obs.desired_features}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is None:
            # Gymnasium's generator, seeded once: an unseeded reset after a seeded one goes on
            # from it, as Gymnasium's own envs do.
            seed = int(self.np_random.integers(0, 2**63 - 1))
        self._obs = self._sim.reset(seed=int(seed))
        return self._observation(self._obs), self._info(self._obs)

    def step(self, action):
        action = np.clip(np.asarray(action, np.float64), self.action_space.low, self.action_space.high)
        self._obs = obs = self._sim.step(action)
        e = obs.visual_error
        reward = -self._diagonal if np.isnan(e) else -float(e)
        terminated = bool(not np.isnan(e) and e < CONVERGED_PX)
        truncated = bool(self._sim.done and not terminated)
        return self._observation(obs), reward, terminated, truncated, self._info(obs)

    def render(self):
        if self.render_mode == "rgb_array" and self._obs is not None and self._obs.image is not None:
            return np.array(self._obs.image)
        return None

    @property
    def simulation(self):
        """The floatsim.Simulation underneath (its model, ground truth, finish())."""
        return self._sim


ENV_ID = "floatsim/Floating-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="floatsim.gym:FloatingEnv")
