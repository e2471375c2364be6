"""Interleaved timing: a candidate and its baseline run in turn, many times, in one process,
and the median of the per-round ratios is kept, so a load that changes over the run (other
processes on a shared machine) falls on both alike."""

from __future__ import annotations

import time
from typing import Callable

import mujoco
import numpy as np


def seconds(run: Callable[[], None]) -> float:
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def interleaved(runs: dict[str, Callable[[], None]], rounds: int) -> dict[str, np.ndarray]:
    """Each ``runs`` callable timed once per round, in turn, after one untimed warm-up round;
    the wall times [s] by name, one per round."""
    for run in runs.values():
        run()
    times = {name: np.empty(rounds) for name in runs}
    for r in range(rounds):
        for name, run in runs.items():
            times[name][r] = seconds(run)
    return times


def median_ratio(times: dict[str, np.ndarray], numerator: str, denominator: str) -> float:
    return float(np.median(times[numerator] / times[denominator]))


def stepper(model: mujoco.MjModel, steps: int,
            prepare: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None) -> Callable[[], None]:
    """A run of ``steps`` ``mj_step`` calls on one ``MjData`` of ``model`` from the same state
    each time: the data prepared once by ``prepare(model, data)`` (e.g. a keyframe), else
    ctrl = 1e-3, and that state restored before each run (else a rig under a constant
    current drifts into its end stop over the rounds and the later rounds time it there)."""
    data = mujoco.MjData(model)
    if prepare is not None:
        prepare(model, data)
    else:
        data.ctrl[:] = 1e-3
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    start = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, start, spec)

    def run():
        mujoco.mj_setState(model, data, start, spec)
        mujoco.mj_step(model, data, nstep=steps)
    return run
