"""The vectorized rig environment ``RigVectorEnv`` (its docstring is the manual) and the
vector entry points of ``roadsim/FourPost-v0`` and ``roadsim/SingleActuator-v0``."""

from __future__ import annotations

from functools import partial

import gymnasium as gym
import numpy as np
from gymnasium.error import ClosedEnvironmentError
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv

from roadsim.envs.backends import BatchBackend
from roadsim.envs.config import RigEnvConfig
from roadsim.envs.rig_core import RigCore
from roadsim.envs.episode import parse_options
from roadsim.envs.task import checked_actions, total_reward


class RigVectorEnv(VectorEnv):
    """``num_envs`` rigs stepped together in one ``mujoco.batch.Batch``.

    ## Description

    ``FourPostEnv`` (``rig="four_post"``) or ``SingleActuatorEnv`` (``"single_actuator"``)
    ``num_envs`` times: the simulations run on ``nthread`` threads of one
    ``mujoco.batch.Batch``, the inner loops natively in each (they live in the plugin), the
    task's step over all of them at once (its bookkeeping natively, ``envs/task_step.py``).
    Sub-environment i, reset with seed s, runs exactly as the single env reset with seed
    s + i: the trajectories are bit-identical (tests/test_envs.py).
    ``gymnasium.make_vec("roadsim/FourPost-v0", num_envs=16, vector_kwargs={"nthread": 2})``
    builds it; ``envs/sb3.py`` wraps it for stable-baselines3.

    ## Action Space

    ``Box(-1, 1, (num_envs, n), float32)``: row i is sub-environment i's action, as the
    single env's (n = 4 posts FL, FR, RR, RL, or 1).

    ## Observation Space

    ``Box(low, high, (num_envs, size), float32)``: row i as the single env's table and bounds.

    ## Rewards

    Row i as the single env's: ``reward_tracking + reward_effort``; both terms are in
    ``info`` as (num_envs,) arrays.

    ## Starting State

    As the single env's, per sub-environment (its own road, speed and plant).

    ## Episode End

    As the single env's. Autoreset follows Gymnasium's default NEXT_STEP mode: the step
    after a sub-environment's episode ended resets it and returns its first observation
    (reward 0, neither terminated nor truncated). ``reset_done`` resets in the same step
    instead (the SB3 adapter). ``info`` has the single env's keys in Gymnasium's vector
    form, each with its mask ``_key``: (num_envs,) arrays ``time``, ``road``,
    ``speed_mph``, ``valve_current_a`` (num_envs, n), ``euclidean_position_error_mm`` a
    dict by post of (num_envs,) arrays (with ``_FL``, ...), after a step the reward terms,
    and ``termination_reason`` (masked to the sub-environments that ended).

    ## Arguments

    ``num_envs`` (>= 1), ``rig``, ``nthread`` (1: the batch's threads), then the single
    env's arguments (no rendering: ``render_mode`` is dropped).

    ## Version History

    - v0: first version; ``info`` also carries the reward terms.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, rig: str = "four_post", *, nthread: int = 1, **kwargs):
        if not (isinstance(num_envs, int) and num_envs >= 1):
            raise ValueError(f"num_envs = {num_envs!r}; allowed: an integer >= 1")
        kwargs.pop("render_mode", None)
        self.config = RigEnvConfig(rig=rig, **kwargs)
        self.num_envs = num_envs
        self.core = RigCore(self.config, partial(BatchBackend, nsim=num_envs, nthread=nthread), num_envs)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (self.config.n_posts,), dtype=np.float32)
        self.single_observation_space = gym.spaces.Box(*self.core.task.observation_bounds(), dtype=np.float32)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self._rngs = [None] * num_envs
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._every = None  # the mask of a key every row has, read-only, made by _infos
        self._episodes_info = None  # the episodes' roads and speeds for the infos, until a reset

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_every": None, "_episodes_info": None}  # read-only arrays, made again

    def reset(self, *, seed=None, options=None):
        """Resets every sub-environment (``options``: the single env's, for all of them)."""
        self._require_open("reset")
        options = parse_options(options)
        seeds = [None] * self.num_envs if seed is None else (
            [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed))
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed: give one int or {self.num_envs} seeds")
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        rows = np.arange(self.num_envs)
        self._reset_rows(rows, options)
        self._autoreset[:] = False
        return self.core.observe(rows), self._infos(np.zeros(self.num_envs, dtype=bool))

    def step(self, actions):
        self._require_open("step")
        obs, terms, terminated, truncated = self.core.step(checked_actions(actions, self.action_space.shape))
        reward = total_reward(terms)
        rows = self._autoreset.nonzero()[0]
        if rows.size:
            # NEXT_STEP: these ended at the last call; they start over, their step discarded
            self._reset_rows(rows)
            obs[rows] = self.core.observe(rows)
            reward[rows], terminated[rows], truncated[rows] = 0.0, False, False
            for values in terms.values():
                values[rows] = 0.0
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, self._infos(terminated, terms)

    def _require_open(self, call: str) -> None:
        if self.closed:
            raise ClosedEnvironmentError(f"{call}() after close(); make a new env")

    def reset_done(self, done) -> np.ndarray:
        """Resets the sub-environments flagged in ``done`` now; returns their observations
        (all rows, the others unchanged) and clears the pending autoreset."""
        rows = np.flatnonzero(done)
        self._reset_rows(rows)
        self._autoreset[rows] = False
        return self.core.observe()

    def _reset_rows(self, rows, options=None) -> None:
        """New episodes for ``rows`` from their generators."""
        self.core.reset_rows(rows, [self._rngs[r] for r in rows], options)
        self._episodes_info = None

    def _infos(self, terminated, terms=None) -> dict:
        """The single env's info keys in Gymnasium's vector form: a (num_envs,) array per
        key (the per-post errors a dict of them by post), each with its ``_key`` mask;
        ``termination_reason`` where ``terminated`` (the task's reasons of the last step).
        The masks, roads and speeds are read-only arrays, shared by the infos of the steps
        between two resets."""
        task = self.core.task
        metrics = task.running_metrics(self.core.physics)
        if self._every is None:
            self._every = _read_only(np.ones(self.num_envs, dtype=bool))
        every = self._every
        errors = {}
        for i, post in enumerate(task.post_names):
            errors[post], errors["_" + post] = metrics["euclidean_position_error_mm"][:, i], every
        if self._episodes_info is None:
            self._episodes_info = {"road": _read_only(task.road_names), "speed_mph": _read_only(task.speeds_mph)}
        info = {"time": metrics["time"], "euclidean_position_error_mm": errors,
                "valve_current_a": metrics["valve_current_a"], **self._episodes_info}
        info.update(terms or {})
        info.update({"_" + key: every for key in list(info)})
        if np.count_nonzero(terminated):
            info["termination_reason"] = np.array([task.reasons[r] if terminated[r] else "" for r in range(self.num_envs)],
                                                  dtype=object)
            info["_termination_reason"] = terminated.copy()
        return info


def _read_only(values: np.ndarray) -> np.ndarray:
    """A read-only copy of ``values``."""
    out = values.copy()
    out.flags.writeable = False
    return out


def four_post(num_envs: int, **kwargs) -> RigVectorEnv:
    """Vector entry point of ``roadsim/FourPost-v0``."""
    return RigVectorEnv(num_envs, "four_post", **kwargs)


def single_actuator(num_envs: int, **kwargs) -> RigVectorEnv:
    """Vector entry point of ``roadsim/SingleActuator-v0``."""
    kwargs.setdefault("vehicle_accelerations", False)
    return RigVectorEnv(num_envs, "single_actuator", **kwargs)
