"""The env's fast paths against the plain computation: the physics steps without sensors
(backends.step_data) give the same state and, after the final forward pass, the same
sensors bit for bit as mj_step with every sensor on."""

import mujoco
import numpy as np

from roadsim.envs import backends
from roadsim.envs.rig_env import FourPostEnv


def test_steps_without_sensors_end_in_the_same_state_and_sensors():
    env = FourPostEnv()
    env.reset(seed=1)
    model = env.model
    plain, fast = mujoco.MjData(model), mujoco.MjData(model)
    for d in (plain, fast):
        mujoco.mj_resetDataKeyframe(model, d, env.core.keyframe)
        d.ctrl[:] = 1e-3  # a residual current [A] on each post's loop
        mujoco.mj_forward(model, d)
    for _ in range(20):
        mujoco.mj_step(model, plain, nstep=env.config.substeps)
        mujoco.mj_forward(model, plain)
        backends.step_data(model, fast, env.config.substeps)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR == 0  # restored
    for field in ("qpos", "qvel", "plugin_state", "sensordata"):
        assert np.array_equal(getattr(plain, field), getattr(fast, field)), field
    assert np.ptp(plain.sensordata) > 0
