"""The rig tasks for dm_env users (Acme, ``dm_control.viewer``): dm_control's
``control.Environment`` over a dm_control ``Physics`` of the rig, running the same
``TrackingTask`` as the Gymnasium environments, so the two APIs give the same observations
and rewards step for step, bit for bit.

``load(domain, task, task_kwargs=None, environment_kwargs=None)``, as
``dm_control.suite.load``: domains ``four_post`` (``FourPostEnv``'s manual) and
``single_actuator`` (``SingleActuatorEnv``'s), task ``track_road`` (the env's defaults), and
on ``four_post`` the benchmark's tasks (``envs/tasks.py``: ``track``, ``track-mismatch``,
..., each the arguments of its Gymnasium id). ``task_kwargs`` are
the Gymnasium env's arguments (no rendering; over a benchmark task's) plus ``random``, the seed (an int, None or a
``numpy.random.Generator``): the dm env with ``random=s`` runs as the Gymnasium env reset
with ``seed=s`` and then reset without seed. ``environment_kwargs`` go to
``control.Environment`` (``flat_observation``).

A timestep's observation is an OrderedDict of named arrays (``post_fl``, ``post_fr``,
``post_rr``, ``post_rl``, ``vehicle_accelerations``; or ``piston``) whose concatenation is
the Gymnasium observation (float32, as there); the reward is the same float; the discount is 0 on termination
and 1 on truncation. A MuJoCo warning during a step (bad qacc, ...) raises dm_control's
``PhysicsError``, as in every dm_control environment.
"""

from __future__ import annotations

import ctypes.util
import os
from collections import OrderedDict


def _choose_headless_gl() -> None:
    """dm_control picks an OpenGL backend on import; with ``MUJOCO_GL`` unset and no display
    it tries GLFW first, which prints warnings. Headless, choose EGL (no rendering without
    libEGL); a set ``MUJOCO_GL`` or a display is left alone."""
    if os.environ.get("MUJOCO_GL") is None and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ["MUJOCO_GL"] = "egl" if ctypes.util.find_library("EGL") else "disable"


_choose_headless_gl()

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from dm_control import mujoco as dm_mujoco  # noqa: E402
from dm_control.mujoco import wrapper  # noqa: E402
from dm_control.rl import control  # noqa: E402
from dm_env import specs  # noqa: E402
from gymnasium.utils import seeding  # noqa: E402

from roadsim.envs.backends import reset_data, step_data  # noqa: E402
from roadsim.envs.config import RigEnvConfig  # noqa: E402
from roadsim.envs.physics import RigLayout, RigPhysics, mjdata_array  # noqa: E402
from roadsim.envs import tasks  # noqa: E402
from roadsim.envs.task import TrackingTask  # noqa: E402
from roadsim.hydraulics.plugin import load_plugin  # noqa: E402

DOMAINS = ("four_post", "single_actuator")
TASKS = ("track_road", *tasks.TASKS)
"""The tasks: ``track_road`` on either domain, the benchmark's (``tasks.TASKS``) on ``four_post``."""


class Physics(dm_mujoco.Physics, RigPhysics):
    """A dm_control ``Physics`` of the rig with ``RigPhysics``'s named accessors (one
    simulation: arrays (1, ...)), e.g. ``physics.plate_positions()`` [m]. Its forward passes
    (after a reset too) run with actuation, and a step is the Gymnasium backend's
    (``backends.step_data``: the physics steps, then a forward pass for the sensors)."""

    @classmethod
    def from_rig(cls, model: mujoco.MjModel, layout: RigLayout) -> "Physics":
        physics = cls.from_model(wrapper.MjModel(model))
        physics.layout = layout
        return physics

    def arrays(self, name: str) -> np.ndarray:
        """The live view, made once per MjData (a reload or a copy has another)."""
        data = self.data.ptr
        if getattr(self, "_views_of", None) is not data:
            self._views, self._views_of = {}, data
        if name not in self._views:
            self._views[name] = mjdata_array(data, name)
        return self._views[name]

    def reload(self, model: mujoco.MjModel) -> None:
        """Switches to ``model`` (the same rig with another plant), with a fresh MjData."""
        self._reload_from_model(wrapper.MjModel(model))

    def reset_to(self, keyframe: int) -> None:
        """``backends.reset_data``: to ``keyframe``, or the model's defaults (-1)."""
        reset_data(self.model.ptr, self.data.ptr, keyframe)

    def after_reset(self) -> None:
        self.forward()

    def step(self, nstep: int = 1) -> None:
        with self.check_invalid_state():
            step_data(self.model.ptr, self.data.ptr, nstep)


class TrackRoad(control.Task):
    """``TrackingTask`` as a dm_control task over one simulation: the episode's plant is
    built (and the physics reloaded) when it differs from the last one."""

    def __init__(self, config: RigEnvConfig, base_model: mujoco.MjModel, random=None):
        super().__init__()
        self._rng = random if isinstance(random, np.random.Generator) else seeding.np_random(random)[0]
        self.config, self.base_model = config, base_model
        self.tracking = TrackingTask(config, 1)
        self._keyframe = config.keyframe(base_model)
        self._model = base_model
        self._readings = None  # what the last after_step read, until get_observation takes it

    def initialize_episode(self, physics: Physics) -> None:
        (factors,) = self.tracking.draw_episodes([0], [self._rng])
        model = self.config.plant_model(factors, self.base_model)
        if model is not self._model:
            physics.reload(model)
            self._model = model
        physics.reset_to(self._keyframe)
        self.tracking.start_episodes(physics, [0])
        self._readings = None

    def before_step(self, action, physics: Physics) -> None:
        self.tracking.before_step(np.asarray(action)[None], physics)

    def after_step(self, physics: Physics) -> None:
        self._readings = self.tracking.after_step(physics)

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        return specs.BoundedArray((self.config.n_posts,), np.float32, -1.0, 1.0, name="residual_current")

    def observation_spec(self, physics: Physics) -> OrderedDict:
        return OrderedDict((name, specs.Array((part.stop - part.start,), np.float32, name=name))
                           for name, part in self.tracking.observation_parts().items())

    def get_observation(self, physics: Physics) -> OrderedDict:
        obs = self.tracking.observation(physics, readings=self._readings)[0]
        self._readings = None  # taken: a second call reads the state anew
        return OrderedDict((name, obs[part]) for name, part in self.tracking.observation_parts().items())

    def get_reward(self, physics: Physics) -> float:
        return float(self.tracking.reward()[0])

    def get_termination(self, physics: Physics):
        if self.tracking.terminated()[0]:
            return 0.0
        if self.tracking.truncated()[0]:
            return 1.0
        return None


def load(domain_name: str, task_name: str = "track_road", task_kwargs: dict | None = None,
         environment_kwargs: dict | None = None) -> control.Environment:
    """The dm_env environment of ``domain_name`` (``DOMAINS``) and ``task_name`` (``TASKS``)."""
    if domain_name not in DOMAINS:
        raise ValueError(f"domain_name = {domain_name!r}; allowed: {', '.join(DOMAINS)}")
    if task_name not in TASKS:
        raise ValueError(f"task_name = {task_name!r}; allowed: {', '.join(TASKS)}")
    if task_name in tasks.TASKS and domain_name != "four_post":
        raise ValueError(f"task_name = {task_name!r} with domain_name = {domain_name!r}; allowed: the benchmark's "
                         "tasks on 'four_post', 'track_road' on either")
    kwargs = {**(tasks.TASKS[task_name].kwargs() if task_name in tasks.TASKS else {}), **(task_kwargs or {})}
    random = kwargs.pop("random", None)
    if domain_name == "single_actuator":
        kwargs.setdefault("vehicle_accelerations", False)
    config = RigEnvConfig(rig=domain_name, **kwargs)
    load_plugin()
    model = config.build({})
    physics = Physics.from_rig(model, config.layout(model))
    task = TrackRoad(config, model, random=random)
    return control.Environment(physics, task, n_sub_steps=config.substeps, **(environment_kwargs or {}))
