"""The four-poster's ``mj_step`` against the same mechanics without the plugins, and the
cost of the supply and return lines per line mode.

* ``fourpost_step_vs_bare_mechanics_ratio``: ``mj_step`` of the bus on the rig, at rest from
  the keyframe, with the NLC loops run natively (5 kHz, no lines) over ``mj_step`` of the
  same bodies, joints and post friction on MuJoCo's own position actuators and tendon
  springs (``FourPosterRig.plain_model``).
* ``fourpost_step_on_road_vs_bare_mechanics_ratio``: the same NLC rig's ``mj_step`` on a
  road (``FourPostEnv``'s first episode, seed 0, zero residuals: the bare MjData of
  ``env_step.following_data``) over the same bare mechanics at rest (they cost the same
  moving: no iterations). At rest the pressure Newton solves converge at once; on a road
  they take more iterations, so this is the cost a road run sees.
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
from typing import Callable

import mujoco
import numpy as np

from roadsim.assets import four_poster
from roadsim.assets.single_actuator import SingleActuatorRig, with_lines
from roadsim.benchmarks.env_step import following_data
from roadsim.benchmarks.timing import interleaved, median_ratio, stepper
from roadsim.envs.rig_env import FourPostEnv
from roadsim.envs.road_evaluation import rig_for
from roadsim.hydraulics.parameters import TEST_SYSTEM_LINES

LINE_MODES = (6, 20)


def fourpost_ratios(steps: int, rounds: int) -> dict:
    rig = four_poster.FourPosterRig()
    lined = dataclasses.replace(rig, actuator=rig.actuator.replace(lines=TEST_SYSTEM_LINES))
    runs = {"bare": stepper(rig.plain_model(), steps),
            "nlc": stepper(rig_for("nlc").model(), steps, four_poster.reset),
            "nlc_road": on_road(steps),
            "nlc_lines": stepper(rig_for("nlc", rig=lined).model(), steps, four_poster.reset)}
    t = interleaved(runs, rounds)
    return {"fourpost_bare_step_us": float(1e6 * t["bare"].min() / steps),
            "fourpost_step_vs_bare_mechanics_ratio": median_ratio(t, "nlc", "bare"),
            "fourpost_step_on_road_vs_bare_mechanics_ratio": median_ratio(t, "nlc_road", "bare"),
            "fourpost_lines_full_step_vs_bare_mechanics_ratio": median_ratio(t, "nlc_lines", "bare")}


def on_road(steps: int) -> Callable[[], None]:
    """A run of ``steps`` ``mj_step`` calls of the NLC rig following ``FourPostEnv``'s road
    (its reference blocks written every agent period, ``env_step.following_data``), kept
    between runs."""
    env = FourPostEnv(episode_length=40.0)
    env.reset(seed=0)
    model, nsub = env.model, env.config.substeps
    data, follow = following_data(env)

    def run():
        for _ in range(steps // nsub):
            mujoco.mj_step(model, data, nstep=nsub)
            follow()
    return run


def lines_cost_per_mode(steps: int, rounds: int) -> dict:
    rig = SingleActuatorRig()
    runs = {"none": stepper(rig.model(), steps)}
    for m in LINE_MODES:
        lined = with_lines(rig, "full")
        lined = dataclasses.replace(lined, params=lined.params.replace(
            lines=dataclasses.replace(lined.params.lines, modes=m)))
        runs[m] = stepper(lined.model(), steps)
    t = interleaved(runs, rounds)
    per_mode = {str(m): float(1e6 * np.median(t[m] - t["none"]) / steps / m) for m in LINE_MODES}
    return {"lines_step_cost_per_mode_us": per_mode}


def run(steps: int = 2000, rounds: int = 31) -> dict:
    return {**fourpost_ratios(steps, rounds), **lines_cost_per_mode(5 * steps, rounds)}
