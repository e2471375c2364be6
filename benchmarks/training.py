"""The residual's training time (issue 15 item 4), read from the log of its run.

No training here: the bundled run ``train/policies/pid_dp_10min`` (``roadsim train --base
pid_dp --backend sbx --timesteps 2000000 --eval-every 20000 --minutes 10``, the
configuration the training study chose; docs/results.md, Training in ten minutes) keeps its
``config.json``, the validations' steps and wall times (``eval/evaluations.npz``) and its
checkpoints' held-out evaluations (``heldout/default_35mph_whole/``, by ``roadsim
experiment training-study``), and these keys are read from them (``train.heldout.curve``
without evaluating). Its wall times count from the training's start, each taken when a
checkpoint's validation began; the environments' construction (``setup_s``, 11.9 s) and
the imports before it are not counted:

* ``train_residual_minutes_to_target``: training wall time [min] at which the run's
  checkpoints first lowered every post's plate error on the held-out road (bundled IRI-170
  road, 35 mph, whole road) by at least 30 % (``heldout.TARGET_PCT``);
  ``train_residual_steps_to_target``: its agent steps, all simulations counted;
  ``train_residual_reduction_at_target_pct``: that checkpoint's reduction per post [%].
* ``train_residual_kept_reduction_pct``: the kept policy's (best on the validation road
  within the run) reduction per post [%]; ``train_residual_kept_minutes`` when its
  validation began (9.8: the held-out road's first passage above is earlier, 6.5).
* ``train_residual_wall_s``, ``train_residual_steps``: the run's training time and steps;
  ``train_residual_configuration``: algorithm, library and update-to-data ratio.

The wall times are the machine's of that run (2 cores shared with other work, 62 % of one
core to the run: ``cpu_s / wall_s`` of its ``config.json``), not this one's.
"""

from __future__ import annotations

from roadsim.experiments.training_study import summary
from roadsim.train import heldout
from roadsim.train.evaluation import POLICY_DIR

RUN = POLICY_DIR / "pid_dp_10min"


def run() -> dict:
    row = summary(heldout.curve(RUN, evaluate=False))
    return {"train_residual_configuration": row["label"], "train_residual_steps": row["steps"],
            "train_residual_wall_s": row["wall_s"], "train_residual_minutes_to_target": row["minutes_to_target"],
            "train_residual_steps_to_target": row["steps_to_target"],
            "train_residual_reduction_at_target_pct": row["reduction_at_target_pct"],
            "train_residual_kept_minutes": row["kept_minutes"],
            "train_residual_kept_reduction_pct": row["kept_reduction_pct"]}
