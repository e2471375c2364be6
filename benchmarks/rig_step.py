"""The four-poster's ``mj_step`` against the same mechanics without the plugins, and the
cost of the supply and return lines per line mode.

* ``fourpost_step_vs_bare_mechanics_ratio``: ``mj_step`` of the bus on the rig with the
  NLC loops run natively (5 kHz, no lines) over ``mj_step`` of the same bodies, joints and
  post friction on MuJoCo's own position actuators and tendon springs
  (``FourPosterRig.plain_model``).
* ``fourpost_lines_full_step_vs_bare_mechanics_ratio``: the same with every post fed by the
  test system's full supply and return lines (2 sides x 2 sections x 6 modes, accumulators).
* ``lines_step_cost_per_mode_us``: {modes: (t_lines - t_none) / modes [us]}, the extra
  ``mj_step`` time of the single-actuator rig with full lines of ``modes`` modes per
  section, per mode: flat in ``modes`` when the line update is linear in them.

Each ratio is the median over rounds of candidate and baseline timed in turn
(``timing.interleaved``).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from roadsim.assets import four_poster
from roadsim.assets.single_actuator import SingleActuatorRig, with_lines
from roadsim.benchmarks.timing import interleaved, median_ratio
from roadsim.envs.road_evaluation import rig_for
from roadsim.hydraulics.parameters import TEST_SYSTEM_LINES

LINE_MODES = (6, 20)


def _stepper(model: mujoco.MjModel, steps: int, keyframe: bool):
    data = mujoco.MjData(model)
    if keyframe:
        four_poster.reset(model, data)
    else:
        data.ctrl[:] = 1e-3
    return lambda: mujoco.mj_step(model, data, nstep=steps)


def fourpost_ratios(steps: int, rounds: int) -> dict:
    rig = four_poster.FourPosterRig()
    lined = dataclasses.replace(rig, actuator=rig.actuator.replace(lines=TEST_SYSTEM_LINES))
    runs = {"bare": _stepper(rig.plain_model(), steps, keyframe=False),
            "nlc": _stepper(rig_for("nlc").model(), steps, keyframe=True),
            "nlc_lines": _stepper(rig_for("nlc", rig=lined).model(), steps, keyframe=True)}
    t = interleaved(runs, rounds)
    return {"fourpost_bare_step_us": float(1e6 * t["bare"].min() / steps),
            "fourpost_step_vs_bare_mechanics_ratio": median_ratio(t, "nlc", "bare"),
            "fourpost_lines_full_step_vs_bare_mechanics_ratio": median_ratio(t, "nlc_lines", "bare")}


def lines_cost_per_mode(steps: int, rounds: int) -> dict:
    rig = SingleActuatorRig()
    runs = {"none": _stepper(rig.model(), steps, keyframe=False)}
    for m in LINE_MODES:
        lined = with_lines(rig, "full")
        lined = dataclasses.replace(lined, params=lined.params.replace(
            lines=dataclasses.replace(lined.params.lines, modes=m)))
        runs[m] = _stepper(lined.model(), steps, keyframe=False)
    t = interleaved(runs, rounds)
    per_mode = {str(m): float(1e6 * np.median(t[m] - t["none"]) / steps / m) for m in LINE_MODES}
    return {"lines_step_cost_per_mode_us": per_mode}


def run(steps: int = 2000, rounds: int = 31) -> dict:
    return {**fourpost_ratios(steps, rounds), **lines_cost_per_mode(5 * steps, rounds)}
