"""n simulations of a rig as the Gymnasium environments run them: a backend (one MjData or
a ``mujoco.batch.Batch``), ``RigPhysics`` over its arrays, each simulation's plant model
and the ``TrackingTask``, reset by rows and stepped together. ``FourPostEnv`` is a core
with one simulation and ``RigVectorEnv`` one with n, which is what makes the two
bit-identical.

A core pickles (and deep-copies) without its MjData: the copy builds the models and the
backend anew from the config and each simulation's plant factors, so that the plugin's
objects are its own, then loads the saved state (``mjSTATE_INTEGRATION``, plugin state
included) and the task (episodes, counters, generators). The copy then steps bit for bit
as the original.
"""

from __future__ import annotations

import numpy as np

from roadsim.envs.config import RigEnvConfig
from roadsim.envs.physics import RigPhysics
from roadsim.envs.task import TrackingTask


class RigCore:
    """``n`` simulations of ``config`` on ``backend_factory(model)``."""

    def __init__(self, config: RigEnvConfig, backend_factory, n: int):
        self.config, self.n, self.backend_factory = config, n, backend_factory
        self.substeps = config.substeps  # physics steps per agent step
        self.base_model = config.build({})
        self.backend = backend_factory(self.base_model)
        self.models = [self.base_model] * n
        self.factors: list[dict] = [{}] * n  # each simulation's plant factors
        self.keyframe = config.keyframe(self.base_model)
        self.physics = RigPhysics(config.layout(self.base_model), self.backend.arrays)
        self.task = TrackingTask(config, n)

    def reset_rows(self, rows, rngs, options: dict | None = None) -> None:
        """New episodes (and plants) for ``rows`` from their generators ``rngs``, at rest
        (``options``: ``episode.parse_options``'s)."""
        rows = np.asarray(rows, dtype=int)
        rebuilt = False
        for r, factors in zip(rows, self.task.draw_episodes(rows, rngs, options)):
            self.factors[r] = factors
            model = self.config.plant_model(factors, self.base_model)
            rebuilt |= model is not self.models[r]
            self.models[r] = model
        if rebuilt:
            self.backend.set_models(self.models)
        self.backend.reset(rows, self.keyframe)
        self.task.start_episodes(self.physics, rows)
        self.backend.forward(rows)

    def observe(self, rows=None) -> np.ndarray:
        """Observations of ``rows`` (None: every simulation)."""
        return self.task.observation(self.physics, rows)

    def step(self, actions):
        """One agent step of every simulation with (n, n_posts) ``actions``; returns
        (observations, reward terms, terminated, truncated)."""
        self.task.before_step(actions, self.physics)
        self.backend.step(self.substeps)
        readings = self.task.after_step(self.physics)
        return (self.task.observation(self.physics, readings=readings), self.task.reward_terms(),
                self.task.terminated(), self.task.truncated())

    def __getstate__(self) -> dict:
        return {"config": self.config, "backend_factory": self.backend_factory, "n": self.n,
                "factors": self.factors, "task": self.task, "state": self.backend.get_state()}

    def __setstate__(self, saved: dict) -> None:
        self.__init__(saved["config"], saved["backend_factory"], saved["n"])
        self.factors = list(saved["factors"])
        self.models = [self.config.plant_model(f, self.base_model) for f in self.factors]
        if any(m is not self.base_model for m in self.models):
            self.backend.set_models(self.models)
        self.task = saved["task"]
        self.backend.set_state(saved["state"])
        self.backend.forward(np.arange(self.n))
