"""A response replication's iteration against a plain road run of the same road and length.

* ``replication_iteration_vs_road_run_ratio``: the wall time of one iteration of ``roadsim
  replicate --controller nlc_valve`` (the bundled road's on-road target at 35 mph, its whole
  31.6 s: the drive's correction, its check against the rig's limits, the rig run, the
  responses' decimation and the metrics; ``timing["iteration_s"]``) over that of one plain
  road run of the same road, controller and length (``--time-road-run``: ``experiment
  road``'s evaluation, the drive's preparation, the rig run and the bus on the road;
  ``timing["road_run_s"]``), both in the same ``replicate.run``; the median over
  ``rounds`` runs of the per-run ratio of the iterations' median to the road run.
* ``replication_iteration_vs_rig_run_ratio``: the iteration over its own rig run
  (``timing["rig_run_s"]``, the last run's ``rollout_rig``): what the iteration adds to the
  rig's physics and references.
* ``replication_iteration_s``, ``replication_road_run_s``, ``replication_rig_run_s``: the
  medians [s].

The FRF is identified once, in the first round, and read by the others (``--frf``): the
identification does not enter the iteration, and the rounds run the same iterations.
"""

from __future__ import annotations

import pathlib
import tempfile

import numpy as np

from roadsim.experiments import replicate

ITERATIONS = 2
"""Drive corrections per round (so three iterations timed)."""


def run(rounds: int = 3, **settings) -> dict:
    """``rounds`` replications (``replicate.Settings`` of ``settings`` over the defaults
    above) with their road runs."""
    ratios, rig_ratios, iteration, road, rig = [], [], [], [], []
    with tempfile.TemporaryDirectory() as folder:
        frf = str(pathlib.Path(folder) / "frf.npz")
        for r in range(rounds):
            chosen = replicate.Settings(**{"controller": "nlc_valve", "iterations": ITERATIONS, "all_iterations": True,
                                           "time_road_run": True, **({"frf": frf} if r else {"frf_out": frf}),
                                           **settings})
            result = replicate.run(chosen, progress=False)
            replicate.outputs(result, chosen)  # the first round writes the FRF the others read
            timing = result["timing"]
            iteration.append(float(np.median(timing["iteration_s"])))
            road.append(timing["road_run_s"])
            rig.append(timing["rig_run_s"])
            ratios.append(iteration[-1] / road[-1])
            rig_ratios.append(iteration[-1] / rig[-1])
    return {"replication_iteration_s": float(np.median(iteration)), "replication_road_run_s": float(np.median(road)),
            "replication_rig_run_s": float(np.median(rig)),
            "replication_iteration_vs_road_run_ratio": float(np.median(ratios)),
            "replication_iteration_vs_rig_run_ratio": float(np.median(rig_ratios))}
