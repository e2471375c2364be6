"""The settings of a training run and of an evaluation: ``TrainSettings`` (the keywords of
``residual.train``, the options of ``roadsim train``, a sweep's ``train`` target) and
``EvaluateSettings`` (``roadsim evaluate``, the ``evaluate`` target).

They live here, beside what they configure, rather than with the sweep targets
(``roadsim.experiments.targets``) or the command line (``roadsim.commands``): both of
those sit above ``train`` and import them from here. Each refuses a bad setting in one
line when it is made, so a sweep's cases are checked when its spec is made, before any
case runs.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from roadsim.assets.catalog import DEFAULT_VEHICLE, post_rig, rig_option, vehicle_option
from roadsim.envs.tasks import TASKS
from roadsim.roads.drive import SPEED_RANGE_MPH
from roadsim.settings import SECONDS, SEED, Range, check_ranges, option
from roadsim.train.residual import ALGOS, BACKENDS, BASES


@dataclass(frozen=True)
class TrainSettings:
    """A training run: ``residual.train``'s keywords besides its folder and progress bar
    (``roadsim train``'s options besides ``--out``, ``--seeds`` and how they run; in a
    sweep, the folder is the case's)."""

    base: str = option(help="the base loop the residual is added to: PID+Delta p, NLC or valve-aware NLC",
                       choices=BASES)
    timesteps: int = option(help="environment steps to train for, all simulations counted", allowed=Range(1))
    algo: str = option("sac", "stable-baselines3 algorithm", choices=ALGOS)
    n_envs: int = option(8, "batched simulations", allowed=Range(1, 1024))
    seed: int = option(0, "seed of the training roads, randomization and learner", allowed=SEED)
    eval_every: int | None = option(None, "environment steps between evaluations on the validation road (default: "
                                          "a tenth of --timesteps)", allowed=Range(1))
    randomize: bool = option(False, "randomize beta_e, C_v, C_L, friction (Ch. 4 ranges)")
    mismatch: bool = option(False, "plant beta_e -50 %, C_v +15 % against the controller")
    agent_rate_hz: float = option(500.0, "agent steps per second [Hz]", allowed=Range(0.0, 5000.0, low_open=True))
    residual_fraction: float = option(0.1, "residual range as a fraction of i_max",
                                      allowed=Range(0.0, 1.0, low_open=True))
    minutes: float | None = option(None, "stop after this much wall time [min] (default: no limit)",
                                   allowed=Range(0.0, 525_600.0, low_open=True))
    tracking_scale_mm: float | None = option(None, "reward error scale [mm] (default: each post's base-loop error "
                                                   "on training roads)",
                                             allowed=Range(0.0, 1000.0, low_open=True))
    utd: float | None = option(None, "update-to-data ratio: gradient steps per collected transition, all "
                                     "simulations counted (sac, td3; k/n-envs or 1/(k n-envs); default 2 per vector "
                                     "step, 0.25 at 8 simulations)", metavar="RATIO",
                               allowed=Range(0.0, 1000.0, low_open=True))
    backend: str = option("sb3", "stable-baselines3 (PyTorch) or sbx, its JAX build (extra 'sbx'; sac only)",
                          choices=tuple(BACKENDS))
    vehicle: str = vehicle_option()
    rig: str | None = rig_option()
    task: str | None = option(None, "train on a benchmark task's env (roadsim benchmark; --base its base loop, "
                                    "pid_dp; the task sets plant, vehicle and sensing)", choices=tuple(TASKS))

    def __post_init__(self):
        """Refuses a bad setting (``residual.checked``: the learner's, the seed, the minutes
        and the env's, built from the same keywords the run gets) in one line naming it,
        its value and what is allowed, as ``residual.train`` does before it builds,
        removes or makes anything: a sweep's train cases (``roadsim train --seeds`` among
        them) are checked when the spec is made, before any case runs."""
        from roadsim.train import residual

        check_ranges(self)
        residual.checked(**dataclasses.asdict(self))


@dataclass(frozen=True)
class EvaluateSettings:
    """The options of ``roadsim evaluate``."""

    policy: str = option(help="a training DIR or bundled:<name> (pid_dp, nlc_mismatch)")
    base: str | None = option(None, "the base loop (default: the policy's)", choices=BASES)
    speed_mph: float = option(35.0, "vehicle speed [mph]", allowed=SPEED_RANGE_MPH)
    road: str = option("default", "'default' (the bundled 500 m IRI-170 road) or a profile file")
    seconds: float | None = option(None, "only the road's first seconds [s] (default: all)", allowed=SECONDS)
    vehicle: str | None = vehicle_option(None, "the vehicle on the rig and on the road (default: the policy's; "
                                               "another of as many wheels tests the policy beyond its training)")
    rig: str | None = rig_option()

    def __post_init__(self):
        """Refuses a bad speed, road or seconds in one line naming it, its value and what
        is allowed, as ``evaluation.Evaluator`` does before it runs: a sweep's evaluate
        cases are checked when the spec is made, before any case runs (the fewest seconds,
        at the policy's agent rate, when its case runs: ``evaluation.check_length``)."""
        from roadsim.train import evaluation

        check_ranges(self)
        evaluation.require_fixed_road(self.road)
        # an unknown or unreadable vehicle or rig file (the vehicle's posts are checked with the policy)
        post_rig(self.vehicle or DEFAULT_VEHICLE, self.rig)
