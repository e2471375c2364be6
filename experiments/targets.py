"""What a sweep (``roadsim.experiments.sweep``) can run: ``TARGETS`` maps a spec's
``target`` to a ``Target``, its settings dataclass and how one case runs.

Targets: every ``roadsim experiment`` (``REGISTRY``; its ``Settings``), ``evaluate``
(``EvaluateSettings``, ``roadsim.train.evaluation.evaluate``) and ``train``
(``TrainSettings``, ``roadsim.train.residual.train``; each case trains into its own
folder), ``benchmark`` (``experiments.benchmark.RunSettings``: a run trained and scored), their settings from ``roadsim.train.settings``. ``replicate`` is not here yet: a new target is one more ``Target`` in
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

from roadsim.experiments import REGISTRY, benchmark
from roadsim.train.settings import EvaluateSettings, TrainSettings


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


def _ended_early(record: dict) -> list:
    from roadsim.train import evaluation

    return evaluation.ended_early(record)


def _evaluate(settings: EvaluateSettings, folder) -> dict:
    from roadsim.train import evaluation

    return evaluation.evaluate(settings.policy, settings.base, settings.speed_mph, settings.road,
                               seconds=settings.seconds, vehicle=settings.vehicle, rig=settings.rig)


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
           "train": Target("train", TrainSettings, _train),
           "benchmark": Target("benchmark", benchmark.RunSettings, benchmark.run_case)}
"""Target name -> ``Target``: the experiments of ``REGISTRY``, ``evaluate``, ``train``,
``benchmark`` (one run of ``roadsim benchmark``)."""
