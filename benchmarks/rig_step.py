"""The four-poster's ``mj_step`` against the same mechanics without the plugins, and the
cost of the supply and return lines per line mode.

* ``fourpost_step_vs_bare_mechanics_ratio``: ``mj_step`` of the bus on the rig, at rest from
  the keyframe, with the NLC loops run natively (5 kHz, no lines) over ``mj_step`` of the
  same bodies, joints and post friction on MuJoCo's own position actuators and tendon
  springs (``FourPosterRig.plain_model``).
* ``fourpost_step_on_road_vs_bare_mechanics_ratio``: the same NLC rig's ``mj_step`` on a
  road (``FourPostEnv``'s first episode, seed 0, zero residuals: the bare MjData of
  ``env_step.following_data``), ``mj_step(nstep=10)`` per agent period and the next
  reference blocks written after it, over the bare mechanics stepped in the same loop (the
  same writes into a spare array). The rig's plugin costs more moving than at rest (its
  implicit pressure solves iterate until converged); the bare mechanics' cost barely
  changes (measured: within 3 % moving).
* ``fourpost_lines_full_step_vs_bare_mechanics_ratio``: the same with every post fed by the
  test system's full supply and return lines (2 sides x 2 sections x 6 modes, accumulators).
* ``sixpost_step_per_post_vs_fourpost_ratio``: the road run's rig step per post of the
  three-axle truck on its six posts over the bus's on its four, both under the
  valve-aware NLC (``rig_for("nlc_valve", rig=catalog.post_rig(vehicle))``), each
  ``rollout_rig`` over the first ``ROAD_STEPS`` of its prepared bundled road at 35 mph
  (``mujoco.rollout`` and each chunk's references, as ``experiment road`` times its run);
  ``fourpost_road_step_us`` and ``sixpost_road_step_us``: the whole rig's step [us], the
  medians. The vehicle is one body on either rig, so a post costs its plugin, loop and
  references plus a share of the mechanics.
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

from roadsim.assets import catalog, four_poster
from roadsim.assets.single_actuator import SingleActuatorRig, with_lines
from roadsim.benchmarks.env_step import follower, following_data
from roadsim.benchmarks.timing import interleaved, median_ratio, stepper
from roadsim.envs.rig_env import FourPostEnv
from roadsim.roads import spec
from roadsim.runs.road_evaluation import rig_for, road_setup, rollout_rig
from roadsim.hydraulics.parameters import TEST_SYSTEM_LINES

LINE_MODES = (6, 20)
ROAD_STEPS = 10_000
"""Steps of the per-post comparison's road runs: 2 s of the road at the 5 kHz step."""
POST_RIGS = {"fourpost": "bus", "sixpost": "truck3"}
"""The per-post comparison's rigs (``catalog.post_rig``): four posts under the bus, six
under the three-axle truck."""


def fourpost_ratios(steps: int, rounds: int) -> dict:
    rig = four_poster.FourPosterRig()
    lined = dataclasses.replace(rig, actuator=rig.actuator.replace(lines=TEST_SYSTEM_LINES))
    env = FourPostEnv(episode_length=40.0)
    env.reset(seed=0)
    road, follow = following_data(env)
    plain, period = rig.plain_model(), env.config.substeps
    spare = follower(env, {"userdata": np.zeros((1, env.model.nuserdata))})  # the same writes, read by none
    runs = {"bare": stepper(plain, steps),
            "nlc": stepper(rig_for("nlc").model(), steps, four_poster.reset),
            "bare_periods": by_periods(plain, mujoco.MjData(plain), steps, period, spare),
            "nlc_road": by_periods(env.model, road, steps, period, follow),
            "nlc_lines": stepper(rig_for("nlc", rig=lined).model(), steps, four_poster.reset)}
    t = interleaved(runs, rounds)
    return {"fourpost_bare_step_us": float(1e6 * t["bare"].min() / steps),
            "fourpost_step_vs_bare_mechanics_ratio": median_ratio(t, "nlc", "bare"),
            "fourpost_step_on_road_vs_bare_mechanics_ratio": median_ratio(t, "nlc_road", "bare_periods"),
            "fourpost_lines_full_step_vs_bare_mechanics_ratio": median_ratio(t, "nlc_lines", "bare")}


def by_periods(model: mujoco.MjModel, data: mujoco.MjData, steps: int, period: int,
               follow: Callable[[], None]) -> Callable[[], None]:
    """A run of ``steps`` ``mj_step`` calls on ``data`` (kept between runs) as ``steps /
    period`` calls of ``mj_step(nstep=period)``, each followed by ``follow()``: an agent's
    loop (period 10: 500 Hz on the 5 kHz rig)."""
    if steps % period:
        raise ValueError(f"steps = {steps}; allowed: a multiple of the agent period, {period} steps")

    def run():
        for _ in range(steps // period):
            mujoco.mj_step(model, data, nstep=period)
            follow()
    return run


def per_post_ratio(steps: int, rounds: int) -> dict:
    """The six-post rig's step per post over the four-post rig's, on the road (module
    docstring)."""
    road, runs, posts = spec.resolve(spec.parse("default")), {}, {}
    for name, vehicle in POST_RIGS.items():
        setup = road_setup("nlc_valve", 35.0, road, rig=catalog.post_rig(vehicle))
        model = setup.rig.model()
        runs[name] = lambda m=model, d=setup.drive: rollout_rig(m, d, steps, lambda *chunk: None)
        posts[name] = len(setup.rig.wheels)
    t = interleaved(runs, rounds)
    return {"fourpost_road_step_us": float(1e6 * np.median(t["fourpost"]) / steps),
            "sixpost_road_step_us": float(1e6 * np.median(t["sixpost"]) / steps),
            "sixpost_step_per_post_vs_fourpost_ratio": median_ratio(t, "sixpost", "fourpost") * posts["fourpost"]
            / posts["sixpost"]}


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
    return {**fourpost_ratios(steps, rounds), **per_post_ratio(ROAD_STEPS, rounds // 2),
            **lines_cost_per_mode(5 * steps, rounds)}
