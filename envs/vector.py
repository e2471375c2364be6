"""The vectorized rig environment: n simulations in one ``mujoco.batch.Batch``, the inner
loops running natively in each (they live in the plugin, so they are vectorized with the
simulations), the task code of ``RigCore`` over all rows at once.

``gymnasium.make_vec("roadsim/FourPost-v0", num_envs=16)`` builds it (``vector_kwargs``:
``nthread``). Sub-environment i, reset with seed s, runs exactly as a single
``FourPostEnv`` reset with seed s + i: the trajectories are bit-identical
(tests/test_envs.py). Autoreset follows Gymnasium's default NEXT_STEP mode: the step after
an episode ends resets that sub-environment and returns its first observation.
``RigVectorEnv.reset_done`` resets in the same step instead (the SB3 adapter,
``envs/sb3.py``).
"""

from __future__ import annotations

from functools import partial

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv

from roadsim.envs.rig_core import BatchBackend, RigCore, RigEnvConfig


class RigVectorEnv(VectorEnv):
    """``num_envs`` rigs in a ``mujoco.batch.Batch``; arguments as ``RigEnv`` (no rendering)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, rig: str = "four_post", *, nthread: int = 1, **kwargs):
        if not (isinstance(num_envs, int) and num_envs >= 1):
            raise ValueError(f"num_envs = {num_envs!r}; allowed: an integer >= 1")
        kwargs.pop("render_mode", None)
        self.config = RigEnvConfig(rig=rig, **kwargs)
        self.num_envs = num_envs
        self.core = RigCore(self.config, partial(BatchBackend, nsim=num_envs, nthread=nthread), num_envs)
        n, size = self.config.n_posts, self.config.observation_size
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (n,), dtype=np.float64)
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (size,), dtype=np.float64)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self._rngs = [None] * num_envs
        self._autoreset = np.zeros(num_envs, dtype=bool)

    def reset(self, *, seed=None, options=None):
        seeds = [None] * self.num_envs if seed is None else (
            [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed))
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed: give one int or {self.num_envs} seeds")
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        rows = np.arange(self.num_envs)
        self.core.reset_rows(rows, self._rngs)
        self._autoreset[:] = False
        return self.core.observe(rows), self._infos(rows, [None] * self.num_envs)

    def step(self, actions):
        self.core.apply(actions)
        obs, reward, terminated, truncated, reasons = self.core.advance()
        rows = np.flatnonzero(self._autoreset)
        if rows.size:
            # NEXT_STEP: these ended at the last call; they start over, their step discarded
            self.core.reset_rows(rows, [self._rngs[r] for r in rows])
            obs[rows] = self.core.observe(rows)
            reward[rows], terminated[rows], truncated[rows] = 0.0, False, False
            for r in rows:
                reasons[r] = None
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, self._infos(np.arange(self.num_envs), reasons)

    def reset_done(self, done) -> np.ndarray:
        """Resets the sub-environments flagged in ``done`` now; returns their observations
        (all rows, the others unchanged) and clears the pending autoreset."""
        rows = np.flatnonzero(done)
        self.core.reset_rows(rows, [self._rngs[r] for r in rows])
        self._autoreset[rows] = False
        return self.core.observe(np.arange(self.num_envs))

    def _infos(self, rows, reasons) -> dict:
        info = {k: v[rows] for k, v in self.core.running_metrics().items()}
        ended = np.array([r is not None for r in reasons])
        if ended.any():
            info["termination_reason"] = np.array([r or "" for r in reasons], dtype=object)
            info["_termination_reason"] = ended
        return info


def four_post(num_envs: int, **kwargs) -> RigVectorEnv:
    """Vector entry point of ``roadsim/FourPost-v0``."""
    return RigVectorEnv(num_envs, "four_post", **kwargs)


def single_actuator(num_envs: int, **kwargs) -> RigVectorEnv:
    """Vector entry point of ``roadsim/SingleActuator-v0``."""
    kwargs.setdefault("vehicle_accelerations", False)
    return RigVectorEnv(num_envs, "single_actuator", **kwargs)
