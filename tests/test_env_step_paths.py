"""The env's fast paths against the plain computation: the physics steps without sensors
(backends.step_data) give the same state and, after the final forward pass, the same
sensors bit for bit as mj_step with every sensor on; the termination checks, made over all
rows at once, keep their order."""

import mujoco
import numpy as np

from roadsim.envs import backends
from roadsim.hydraulics import schema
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


class _Readings:
    """Physics readings of three rows: 0 fine, 1 past the stroke with a pressure out of range
    (pressure comes first), 2 non-finite and flagged diverged (non-finite comes first)."""

    def __init__(self, p_s, half):
        self.x = np.array([[0.0, 0.0], [0.0, 1.1 * half], [0.0, 0.0]])
        self.p = np.full((3, 2, 2), 0.5 * p_s)
        self.p[1, 0, 1] = 1.6 * p_s
        self.f = np.zeros((3, 2), dtype=int)
        self.f[2, 1] = schema.FAULTS["diverged"][0]

    def state_is_finite(self):
        return np.array([True, True, False])

    def plate_positions(self):
        return self.x

    def chamber_pressures(self):
        return self.p

    def faults(self):
        return self.f


def test_termination_reasons_follow_the_documented_order():
    from roadsim.envs.task import TrackingTask

    env = FourPostEnv()
    task = TrackingTask(env.config, 3)
    cfg = env.config
    readings = _Readings(cfg.nominal.supply_pressure, 0.5 * cfg.nominal.stroke * (1 - cfg.stroke_margin))
    assert task._termination_reasons(readings)[0] == [None, "pressure", "non_finite"]
    readings.p[1, 0, 1] = 0.5 * cfg.nominal.supply_pressure
    reasons, ended = task._termination_reasons(readings)
    assert reasons == [None, "stroke", "non_finite"] and ended.tolist() == [False, True, True]
