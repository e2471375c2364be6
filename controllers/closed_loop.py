"""Closed-loop runs of a controller on the single-actuator rig."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from roadsim.controllers.base import Measurement
from roadsim.controllers.measurement import IdealMeasurement
from roadsim.hydraulics.accessor import ServoActuators


@dataclass(frozen=True)
class ClosedLoopRun:
    """Samples at every physics step [SI]."""

    t: np.ndarray
    x_p: np.ndarray
    reference: np.ndarray  # first entry of the reference (x_d or F_d)
    current: np.ndarray
    p_b: np.ndarray
    p_t: np.ndarray
    force: np.ndarray  # F_p
    load_force: np.ndarray

    def saturation_onset(self, current_max: float, after: float = 0.0):
        """First time after ``after`` [s] that |i| reached current_max, or None."""
        hit = np.nonzero((np.abs(self.current) >= current_max * (1 - 1e-9)) & (self.t > after))[0]
        return float(self.t[hit[0]]) if hit.size else None


def rig_measurement(rig, model, data, act: ServoActuators) -> Measurement:
    """The rig's true states; F_L = K_L x + B_L v from the specimen (0 without)."""
    x, v, a = data.qpos[:1].copy(), data.qvel[:1].copy(), data.qacc[:1].copy()
    p = act.chamber_pressures(data)[0]
    spool = act.spool(data)[0]
    k, b = rig.specimen_stiffness, rig.specimen_damping
    return Measurement(x_p=x, v_p=v, a_p=a, p_b=p[:1].copy(), p_t=p[1:].copy(),
                       load_force=k * x + b * v, load_force_rate=k * v + b * a,
                       x_v=spool[:1].copy(), v_v=spool[1:].copy())


def run(rig, controller, reference, t_end: float, *, x_p0: float = 0.0, measurement=None,
        measure=rig_measurement, progress: bool = False) -> ClosedLoopRun:
    """Runs ``controller`` on ``rig`` for t_end [s] from rest at x_p0 (load pressure
    balanced); ``reference(t)`` returns (value, 1st, 2nd, 3rd derivative). The controller is
    sampled at its own rate; the plant steps at the rig's timestep."""
    from tqdm import tqdm

    chain = IdealMeasurement() if measurement is None else measurement
    chain.reset()
    controller.reset()
    model = rig.balanced(x_p0).model()
    data = mujoco.MjData(model)
    data.qpos[0] = x_p0
    act = ServoActuators(model)
    n = int(round(t_end / rig.timestep))
    out = np.zeros((8, n))
    for k in tqdm(range(n), disable=not progress, desc="closed loop"):
        t = k * rig.timestep
        ref = reference(t)
        if controller.due(t):  # measure only when the controller samples
            mujoco.mj_forward(model, data)
            current = controller(t, chain(measure(rig, model, data, act)), ref[:, None])
            act.set_currents(data, current)
        p = act.chamber_pressures(data)[0]
        out[:, k] = (t, data.qpos[0], ref[0], data.ctrl[0], p[0], p[1],
                     rig.params.area_bottom * p[0] - rig.params.area_top * p[1],
                     rig.specimen_stiffness * data.qpos[0] + rig.specimen_damping * data.qvel[0])
        mujoco.mj_step(model, data)
    return ClosedLoopRun(*out)
