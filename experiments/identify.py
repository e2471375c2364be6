"""Grey-box identification of beta_e, C_v,1..4 and C_L from a logged run (App. B).

A closed-loop chirp (3 mm, 0.5 -> 5 Hz in 3 s) under the test system's position loop
(``roadsim.setups.TEST_SYSTEM``: P 40 mA/cm at 10 kHz) of the 12 kg static-valve test
actuator against the specimen (950 kN/m, 500 N s/m: high load pressures make the leakage
identifiable) is logged, and the least squares of ``roadsim.controllers.identification``
estimate the parameters: once from the plant's states, once through the experiment's
measurement chain (40 Hz Butterworth position, differentiated; 20 um and 20 kPa noise,
seeded), the logs low-passed offline at 200 Hz.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np
from tqdm import tqdm

from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.controllers.closed_loop import rig_measurement
from roadsim.controllers.identification import identify, true_values
from roadsim.controllers.measurement import FilteredMeasurement
from roadsim.controllers.references import Chirp
from roadsim.experiments.protocol import Result
from roadsim.settings import option
from roadsim.hydraulics.accessor import ServoActuators
from roadsim.hydraulics.parameters import TEST_ACTUATOR
from roadsim.setups import TEST_SYSTEM, axle_controllers

IDENTIFICATION_FILTER_HZ = 200.0
"""Offline zero-phase low-pass applied to the noisy logs before identification [Hz]."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment identify``."""

    noise_free_only: bool = option(False, "only the noise-free log, not the measurement chain")


def identification_run(noise: bool, t_end: float = 3.0):
    """The logged chirp run (module docstring); returns the plant's parameters and the log
    (t, x_p, v_p, p_b, p_t, i) as the identification sees it: the plant's states, or with
    ``noise`` through the measurement chain."""
    valve = dataclasses.replace(TEST_ACTUATOR.valve, model="static")
    params = TEST_ACTUATOR.replace(valve=valve)
    rig = SingleActuatorRig(params=params, piston_mass=TEST_SYSTEM.moving_mass, specimen_stiffness=950e3,
                            specimen_damping=500.0).balanced(0.0)
    model = rig.model()
    data = mujoco.MjData(model)
    act = ServoActuators(model)
    pid, _ = axle_controllers("pid_dp", TEST_SYSTEM, params=params)
    ref = Chirp(0.003, 0.5, 5.0, t_end)
    chain = FilteredMeasurement(pid.rate_hz, 40.0, position_noise=2e-5, pressure_noise=2e4, seed=7) if noise else None
    n = int(round(t_end / rig.timestep))
    log = np.zeros((6, n))
    for k in range(n):
        t = k * rig.timestep
        mujoco.mj_forward(model, data)
        m = rig_measurement(rig, model, data, act)
        seen = chain(m) if chain is not None else m
        i = pid(t, seen, ref(t)[:, None])
        act.set_currents(data, i)
        log[:, k] = (t, seen.x_p[0], seen.v_p[0], seen.p_b[0], seen.p_t[0], i[0])
        mujoco.mj_step(model, data)
    return params, log


def _estimate(noise: bool) -> dict:
    params, log = identification_run(noise)
    est = identify(params, *log, filter_hz=IDENTIFICATION_FILTER_HZ if noise else None)
    truth = true_values(params)
    return {"estimates": est, "true": truth, "relative_error": {k: est[k] / truth[k] - 1 for k in truth}}


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    """``estimates``, ``true`` and ``relative_error`` from the noise-free log, and the same
    under ``measurement_chain`` from the noisy, filtered log."""
    logs = (False,) if settings.noise_free_only else (False, True)
    estimates = {noise: _estimate(noise) for noise in tqdm(logs, desc="identification", disable=not progress)}
    record = estimates[False]
    if True in estimates:
        record["measurement_chain"] = estimates[True]
    return Result(record)


def table(result: Result) -> str:
    lines = []
    for label, r in (("noise-free plant data", result), ("through the measurement chain",
                                                         result.get("measurement_chain"))):
        if r is None:
            continue
        lines.append(label)
        for k, truth in r["true"].items():
            lines.append(f"  {k:14s} true {truth:11.4g}  estimate {r['estimates'][k]:11.4g}  "
                         f"error {r['relative_error'][k]:+8.2%}")
    return "\n".join(lines)
