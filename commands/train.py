"""``roadsim train``: a residual policy trained here, or one per seed as a sweep.

Its settings are ``roadsim.train.settings.TrainSettings`` (the ``train`` sweep target's
too; refused in one line when made, before anything is built) and the command's own:
the run folder and how ``--seeds`` run. ``--seeds`` is one sweep case per seed
(``roadsim.commands.sweep.run_cases``), so it excludes ``--seed``, which is parsed with
default None to tell given from not (``roadsim.settings.option``'s ``excludes``).
``--out`` is the run's folder, made and filled by the run: not an ``output`` path tried
before it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from roadsim.commands import sweep as sweep_command
from roadsim.commands.protocol import Command, quiet_option
from roadsim.settings import SEED, option
from roadsim.train.settings import TrainSettings


@dataclass(frozen=True, kw_only=True)
class Settings:
    """The options of ``roadsim train``."""

    train: TrainSettings
    out: str = option(help="write the policy, config, logs and plots here", metavar="DIR")
    seeds: tuple[int, ...] | None = option(None, "train each seed as a Ray task (extra 'distributed'; cases in "
                                                 "DIR/cases/) and plot the mean learning curve with its range",
                                           metavar="SEED", excludes="seed", allowed=SEED)
    address: str | None = option(None, "with --seeds: a Ray cluster's address (default: this machine)", metavar="ADDR")
    serial: bool = option(False, "with --seeds: one seed after another, without Ray")
    quiet: bool = quiet_option()

    def __post_init__(self):
        """Refuses ``--address`` or ``--serial`` without ``--seeds`` in one line (they would
        be dropped)."""
        if not self.seeds and (self.address or self.serial):
            raise ValueError(f"--{'address' if self.address else 'serial'} without --seeds; allowed: with --seeds "
                             "only (a single run trains in this process)")


def _seeds(settings: Settings) -> int:
    """One sweep case per seed of ``settings`` (Ray tasks), then the mean learning curve."""
    from roadsim.experiments import sweep
    from roadsim.train import residual

    fixed = {k: v for k, v in dataclasses.asdict(settings.train).items() if k != "seed" and v is not None}
    spec = sweep.Spec.from_dict({"name": "train", "target": "train", "grid": {"seed": list(settings.seeds)},
                                 "settings": fixed})
    sweep.check_installed(settings.serial)
    results = sweep_command.run_cases(spec, settings.out, address=settings.address, serial=settings.serial,
                                      progress=not settings.quiet)
    records = [results.records[c.hash] for c in spec.cases]
    path = residual.plot_seed_curves([r["record"]["learning_curve"] for r in records],
                                     records[0]["record"]["validation_base_reward"], settings.train.base, settings.out)
    print(f"trained seeds {' '.join(map(str, settings.seeds))} in {results.cases_dir}/<hash>/; wrote {path} "
          "(and .svg)")
    return 0


def run(settings: Settings) -> int:
    """Trains into ``--out``, or with ``--seeds`` each seed as a sweep case."""
    from roadsim.train import residual

    if settings.seeds:
        return _seeds(settings)
    config = residual.train(out=settings.out, progress=not settings.quiet, **dataclasses.asdict(settings.train))
    kept, s = config["policy"], settings.train
    print(f"trained {s.algo} residual on {s.base} for {config['timesteps']} steps in {config['wall_s']:.0f} s, "
          f"{kept['evaluations']} evaluations on the validation road (every {config['eval_every']} steps and at the "
          "end)")
    print(f"policy.zip: the best on the validation road, step {kept['step']} (reward {kept['validation_reward']:.4g}; "
          f"the base loop alone {config['validation_base_reward']:.4g}); last_policy.zip: the last")
    print(f"wrote {settings.out}/policy.zip, last_policy.zip, config.json, logs/ (CSV, TensorBoard), "
          f"eval/evaluations.npz, checkpoints/ ({kept['evaluations']} policies), learning_curve.png and .svg")
    return 0


COMMAND = Command(
    "train a residual policy on the batched four-poster (extra 'train')", Settings, run,
    ("roadsim train --base pid_dp --algo sac --timesteps 200000 --out runs/pid_dp",
     "roadsim train --base nlc --timesteps 100000 --seeds 0 1 2 --serial --out runs/nlc_seeds"),
    "Train a residual policy (stable-baselines3) added to a base loop on the batched four-poster: training on ISO "
    "8608 A-C roads, evaluation on the validation road (class B, seed 1, 35 mph, 4 s); writes policy.zip (the best "
    "on the validation road), config.json, logs/ (CSV, TensorBoard), eval/, checkpoints/ and learning_curve.png to "
    "DIR.")
