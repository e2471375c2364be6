"""What a sweep (``roadsim.experiments.sweep``) can run: ``TARGETS`` maps a spec's
``target`` to a ``Target``, its settings dataclass and how one case runs.

Targets: every ``roadsim experiment`` (``REGISTRY``; its ``Settings``), ``evaluate``
(``EvaluateSettings``, ``roadsim.train.evaluation.evaluate``) and ``train``
(``TrainSettings``, ``roadsim.train.residual.train``; each case trains into its own
folder). ``replicate`` is not here yet: a new target is one more ``Target`` in
``TARGETS``, a frozen settings dataclass with ``roadsim.settings.option`` fields and a
function (settings, case folder) -> JSON-ready record.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import types
import typing
from dataclasses import dataclass
from typing import Callable

from roadsim.experiments import REGISTRY
from roadsim.settings import option
from roadsim.train.residual import ALGOS, BACKENDS, BASES


@dataclass(frozen=True)
class Target:
    """One kind of case.

    Attributes:
      name: the spec's ``target``.
      settings_type: frozen dataclass of the case's settings (``roadsim.settings.option``
        fields).
      run: (settings, case folder) -> the case's record (JSON-ready, no NaN).
      ended_early: record -> the runs of it that ended early ("RUN: how"; exit status 3
        of the sweep, as of the target's own command), or None where a record has none.
    """

    name: str
    settings_type: type
    run: Callable[[object, pathlib.Path], dict]
    ended_early: Callable[[dict], list] | None = None

    def settings(self, values: dict):
        """The settings of ``values`` (the dataclass's defaults for the rest); raises
        ValueError naming a setting that is unknown, missing, of the wrong type or not
        among its choices."""
        fields = {f.name: f for f in dataclasses.fields(self.settings_type)}
        hints = typing.get_type_hints(self.settings_type)
        for name in values:
            if name not in fields:
                raise ValueError(f"setting {name!r} of target {self.name!r}; allowed: {', '.join(fields)}")
        missing = [n for n, f in fields.items() if f.default is dataclasses.MISSING and n not in values]
        if missing:
            raise ValueError(f"target {self.name!r} needs setting {missing[0]!r}")
        checked = {name: _checked(name, value, hints[name], fields[name].metadata.get("choices"))
                   for name, value in values.items()}
        return self.settings_type(**checked)


def _checked(name: str, value, annotation, choices):
    """``value`` as the field's type (an int as a float, a list as a tuple), or ValueError."""
    kind, optional = annotation, False
    if typing.get_origin(annotation) in (types.UnionType, typing.Union):
        kind, optional = next(a for a in typing.get_args(annotation) if a is not type(None)), True
    if value is None and optional:
        return None
    if typing.get_origin(kind) is tuple:
        element = typing.get_args(kind)[0]
        if not isinstance(value, (list, tuple)) or not value:
            raise ValueError(f"{name} = {value!r}; allowed: a non-empty list of {element.__name__}")
        return tuple(_checked(name, v, element, choices) for v in value)
    ok = {bool: lambda v: isinstance(v, bool),
          int: lambda v: isinstance(v, int) and not isinstance(v, bool),
          float: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and v == v and abs(v) != float("inf"),
          str: lambda v: isinstance(v, str)}[kind]
    if not ok(value):
        raise ValueError(f"{name} = {value!r}; allowed: {'a finite number' if kind is float else kind.__name__}")
    if choices is not None and value not in choices:
        raise ValueError(f"{name} = {value!r}; allowed: {', '.join(map(str, choices))}")
    return float(value) if kind is float else value


def _experiment(module) -> Target:
    def run(settings, folder):
        return dict(module.run(settings, progress=False))

    return Target(module.__name__.rsplit(".", 1)[1].replace("_", "-"), module.Settings, run,
                  getattr(module, "ended_early", None))


@dataclass(frozen=True)
class EvaluateSettings:
    """The options of ``roadsim evaluate``."""

    policy: str = option(help="a training DIR or bundled:<name> (pid_dp, nlc_mismatch)")
    base: str | None = option(None, "the base loop (default: the policy's)", choices=BASES)
    speed_mph: float = option(35.0, "vehicle speed [mph]")
    road: str = option("default", "'default' (the bundled 500 m IRI-170 road) or a profile file")
    seconds: float | None = option(None, "only the road's first seconds (default: all)")

    def __post_init__(self):
        """Refuses a bad speed, road or seconds in one line naming it, its value and what
        is allowed, as ``evaluation.Evaluator`` does before it runs: a sweep's evaluate
        cases are checked when the spec is made, before any case runs (the fewest seconds,
        at the policy's agent rate, when its case runs: ``evaluation.check_length``)."""
        from roadsim.roads.drive import require_speed_mph
        from roadsim.train import evaluation

        require_speed_mph(self.speed_mph)
        evaluation.require_fixed_road(self.road)
        evaluation.require_seconds(self.seconds)


def _ended_early(record: dict) -> list:
    from roadsim.train import evaluation

    return evaluation.ended_early(record)


def _evaluate(settings: EvaluateSettings, folder) -> dict:
    from roadsim.train import evaluation

    return evaluation.evaluate(settings.policy, settings.base, settings.speed_mph, settings.road,
                               seconds=settings.seconds)


@dataclass(frozen=True)
class TrainSettings:
    """The options of ``roadsim train`` (the command's own, besides ``--out``, ``--seeds``
    and how they run, are these fields; ``--out`` is a sweep case's folder)."""

    base: str = option(help="the base loop the residual is added to: PID+Delta p, NLC or valve-aware NLC",
                       choices=BASES)
    timesteps: int = option(help="environment steps to train for, all simulations counted")
    algo: str = option("sac", "stable-baselines3 algorithm", choices=ALGOS)
    n_envs: int = option(8, "batched simulations")
    seed: int = option(0, "seed of the training roads, randomization and learner")
    eval_every: int | None = option(None, "environment steps between evaluations on the validation road (default: "
                                          "a tenth of --timesteps)")
    randomize: bool = option(False, "randomize beta_e, C_v, C_L, friction (Ch. 4 ranges)")
    mismatch: bool = option(False, "plant beta_e -50 %, C_v +15 % against the controller")
    agent_rate_hz: float = option(500.0, "agent steps per second [Hz]")
    residual_fraction: float = option(0.1, "residual range as a fraction of i_max")
    minutes: float | None = option(None, "stop after this much wall time [min] (default: no limit)")
    tracking_scale_mm: float | None = option(None, "reward error scale [mm] (default: each post's base-loop error "
                                                   "on training roads)")
    utd: float | None = option(None, "update-to-data ratio: gradient steps per collected transition, all "
                                     "simulations counted (sac, td3; k/n-envs or 1/(k n-envs); default 2 per vector "
                                     "step, 0.25 at 8 simulations)", metavar="RATIO")
    backend: str = option("sb3", "stable-baselines3 (PyTorch) or sbx, its JAX build (extra 'sbx'; sac only)",
                          choices=tuple(BACKENDS))

    def __post_init__(self):
        """Refuses a bad setting (``residual.checked``: the learner's, the seed, the minutes
        and the env's, built from the same keywords the run gets) in one line naming it,
        its value and what is allowed, as ``residual.train`` does before it builds,
        removes or makes anything: a sweep's train cases (``roadsim train --seeds`` among
        them) are checked when the spec is made, before any case runs."""
        from roadsim.train import residual

        residual.checked(**dataclasses.asdict(self))


def _train(settings: TrainSettings, folder: pathlib.Path) -> dict:
    """Trains into ``folder``; the record: the validation rewards (the base loop alone's,
    the last and the best evaluation's) and the learning curve."""
    import numpy as np

    from roadsim.train import residual

    config = residual.train(out=folder, progress=False, **dataclasses.asdict(settings))
    log = residual.validation_log(folder)
    rewards = np.array(log["reward"])
    record = {"timesteps": config["timesteps"], "wall_s": config["wall_s"],
              "validation_base_reward": config["validation_base_reward"],
              "final_reward": float(rewards[-1]) if rewards.size else None,
              "best_reward": float(rewards.max()) if rewards.size else None,
              "learning_curve": {"timesteps": log["timesteps"], "reward": log["reward"]}}
    json.dumps(record, allow_nan=False)
    return record


TARGETS = {**{name: _experiment(module) for name, module in REGISTRY.items()},
           "evaluate": Target("evaluate", EvaluateSettings, _evaluate, _ended_early),
           "train": Target("train", TrainSettings, _train)}
"""Target name -> ``Target``: the experiments of ``REGISTRY``, ``evaluate``, ``train``."""
