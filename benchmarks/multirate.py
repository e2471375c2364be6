"""The multi-rate rig's speed: the mechanics at a 1 ms MuJoCo step, the hydraulics, valves
and inner loops substepped inside it at the single-rate 0.2 ms (docs/plugin.md, Multi-rate).

* ``multirate_realtime_factor``: the realtime factor of ``roadsim experiment road
  --controller pid_dp --physics-step-ms 1`` (the whole bundled road at 35 mph), run as that
  command runs it (``realtime_factor``); PID+Delta p, the loop that stays within its
  single-rate Table 5-1 row by 2.5 % there (the NLCs do not: docs/speed.md, multi-rate).
* ``multirate_vs_single_rate_realtime_ratio``: its factor over the same run's single-rate
  one (0.2 ms), the median of the per-round ratios, the two run in turn in one process.
* ``fourpost_bare_realtime_factor``: {step [ms]: factor} of the rig's bare mechanics
  (``FourPosterRig.plain_model``) stepped alone at the single-rate and the multi-rate step,
  ``BARE_SECONDS`` simulated, the median over rounds timed in turn.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roadsim.assets import four_poster
from roadsim.benchmarks.timing import interleaved, stepper
from roadsim.experiments import road

MULTIRATE_STEP_MS = 1.0
BARE_SECONDS = 2.0


def road_factors(rounds: int, speed_mph: float = 35.0) -> dict:
    """The road run single-rate and multi-rate in turn, ``rounds`` times."""
    factors = {None: [], MULTIRATE_STEP_MS: []}
    for _ in range(rounds):
        for step, found in factors.items():
            settings = road.Settings(controller="pid_dp", speed_mph=speed_mph, physics_step_ms=step)
            found.append(road.run(settings, progress=False)["realtime_factor"])
    single, multi = (np.array(f) for f in factors.values())
    return {"multirate_realtime_factor": float(np.median(multi)),
            "multirate_vs_single_rate_realtime_ratio": float(np.median(multi / single))}


def bare_factors(rounds: int) -> dict:
    """The bare mechanics at the single-rate and the multi-rate step."""
    rig = four_poster.FourPosterRig()
    steps = {1e3 * rig.timestep: rig.timestep, MULTIRATE_STEP_MS: 1e-3 * MULTIRATE_STEP_MS}
    runs = {ms: stepper(dataclasses.replace(rig, timestep=dt).plain_model(), int(round(BARE_SECONDS / dt)))
            for ms, dt in steps.items()}
    t = interleaved(runs, rounds)
    return {"fourpost_bare_realtime_factor": {f"{ms:g}": float(BARE_SECONDS / np.median(t[ms])) for ms in runs}}


def run(rounds: int = 3) -> dict:
    return {**road_factors(rounds), **bare_factors(5 * rounds)}
