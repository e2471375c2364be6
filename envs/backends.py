"""What steps the rig's simulations: one ``MjData`` (``SingleBackend``) or n simulations of a
``mujoco.batch.Batch`` (``BatchBackend``), behind one interface over a leading simulation
axis: ``arrays(name)`` (live (nsim, size) state arrays, for ``RigPhysics``),
``set_models`` (one model per simulation: plant draws), ``reset(rows, keyframe)``,
``forward(rows)``, ``step(nstep)``, and ``get_state()`` / ``set_state(state)`` (every
simulation's ``mjSTATE_INTEGRATION`` row, plugin state included: what a copy of the env
carries instead of the MjData, whose ``plugin_data`` points at the plugin's C++ object).

An agent step is ``nstep`` physics steps followed by a forward pass, so the sensors
(valve currents, tire forces, accelerations) describe the state the agent observes. The
physics steps run with the sensors disabled (``mjDSBL_SENSOR``): nothing in the dynamics
reads ``sensordata`` (the plugins' loops measure the state, not their sensors), so the
trajectory and what the final forward pass senses stay the same bit for bit
(tests/test_env_step_paths.py), with one sensor pass per agent step instead of nstep + 1.
``reset_data`` and ``step_data`` are that on one MjData, shared with the dm_control
``Physics`` of ``envs/suite.py``. The batch steps its simulations in one call without
sensors and senses them in a second.
"""

from __future__ import annotations

import mujoco
import numpy as np

from roadsim.envs.physics import mjdata_array

_SENSORS = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
STATE = mujoco.mjtState.mjSTATE_INTEGRATION
"""The state a copy carries: time, qpos, qvel, act, warmstart, plugin state, ctrl,
applied forces, mocap, userdata (the references): all that the next step reads."""


def reset_data(model: mujoco.MjModel, data: mujoco.MjData, keyframe: int) -> None:
    """Resets ``data`` to ``keyframe`` (-1: the model's defaults), plugin state included."""
    if keyframe >= 0:
        mujoco.mj_resetDataKeyframe(model, data, keyframe)
    else:
        mujoco.mj_resetData(model, data)


def without_sensors(options, run, *args) -> None:
    """``run(*args)`` with ``mjDSBL_SENSOR`` set in each of ``options`` (each model's
    ``opt`` once), then restored."""
    flags = []
    for o in options:
        flags.append(o.disableflags)
        o.disableflags = flags[-1] | _SENSORS
    try:
        run(*args)
    finally:
        for o, f in zip(options, flags):
            o.disableflags = f


def step_data(model: mujoco.MjModel, data: mujoco.MjData, nstep: int) -> None:
    """``nstep`` physics steps (``mj_step``) without sensors, then a forward pass with them."""
    without_sensors((model.opt,), mujoco.mj_step, model, data, nstep)
    mujoco.mj_forward(model, data)


class SingleBackend:
    """One MjData stepped with mj_step."""

    def __init__(self, model):
        self.set_models([model])

    def set_models(self, models):
        self.model = models[0]
        self.data = mujoco.MjData(self.model)
        self._arrays = {}

    def arrays(self, name):
        """The live view, made once per MjData."""
        if name not in self._arrays:
            self._arrays[name] = mjdata_array(self.data, name)
        return self._arrays[name]

    def reset(self, rows, keyframe):
        reset_data(self.model, self.data, keyframe)

    def forward(self, rows):
        mujoco.mj_forward(self.model, self.data)

    def step(self, nstep):
        step_data(self.model, self.data, nstep)

    def get_state(self) -> np.ndarray:
        state = np.empty((1, mujoco.mj_stateSize(self.model, STATE)))
        mujoco.mj_getState(self.model, self.data, state[0], STATE)
        return state

    def set_state(self, state) -> None:
        mujoco.mj_setState(self.model, self.data, np.asarray(state, dtype=float)[0], STATE)


class BatchBackend:
    """n simulations of a ``mujoco.batch.Batch`` (persistent, one MjData per simulation),
    always on the caller's models (``set_models``: the batch's own copy would not see the
    sensor switch of ``step``)."""

    def __init__(self, model, nsim, nthread):
        from mujoco import batch

        self.model = model
        self.batch = batch.Batch(model, nsim, nthread, persistent=True)
        self.set_models([model] * nsim)

    def set_models(self, models):
        self.models = list(models)
        self.batch.set_models(self.models)
        self._options = [m.opt for m in {id(m): m for m in self.models}.values()]  # each model once: step's sensor switch
        self._arrays = {}

    def arrays(self, name):
        """The live ``bind`` view, made once per set of models."""
        if name not in self._arrays:
            self._arrays[name] = self.batch.bind(name)
        return self._arrays[name]

    def reset(self, rows, keyframe):
        self.batch.reset(ids=np.asarray(rows), keyframe=keyframe, stage=mujoco.mjtStage.mjSTAGE_NONE)

    def forward(self, rows):
        self.batch.forward(ids=np.asarray(rows))

    def step(self, nstep):
        without_sensors(self._options, self.batch.step, None, nstep, mujoco.mjtStage.mjSTAGE_NONE)  # every simulation
        self.batch.forward()

    def get_state(self) -> np.ndarray:
        return np.array(self.batch.state)  # the batch's mjSTATE_INTEGRATION rows

    def set_state(self, state) -> None:
        self.batch.state[:] = state
