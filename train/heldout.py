"""A training run's checkpoints on the held-out road: when it first reached a target.

``residual.train`` keeps the policy that did best on the validation road (``policy.zip``)
and saves a checkpoint at every validation (``checkpoints/policy_<step>_steps.zip``, its
step and wall time in ``eval/evaluations.npz``). ``curve`` evaluates them afterwards on the
held-out road (``evaluation.evaluate``: the bundled IRI-170 road, 35 mph, whole road) in
step order up to the first that lowers every post's plate error by at least
``target_pct`` (or all, ``every=True``), and the kept policy: a measurement of when the
run got there, never a choice of policy (the held-out road chooses nothing). One
``evaluation.Evaluator`` per curve runs the base loop alone and the bus on the road once
for all of them, and the kept policy, saved beside its checkpoint at the same step, takes
that checkpoint's evaluation where the two files hold the same bytes (``same_policy``). A checkpoint
whose held-out run the rig could not follow to the end (``reached``) never counts. Each
evaluation is stored as JSON in ``DIR/heldout/<road>_<speed>mph_<seconds>/`` (``store``; each
file written whole or not at all, ``files.write_whole``)
with the road, speed and seconds it ran on, and read back instead of run again for the
same ones (``evaluate=False``: only read
back; a missing one is an error), so a run's folder is its own log of these numbers.
"""

from __future__ import annotations

import json
import pathlib
import zipfile

from roadsim.files import write_whole
from roadsim.train import residual

TARGET_PCT = 30.0
"""Issue 15 item 4: at least 30 % lower plate error at every post on the held-out road (the
bundled ``pid_dp`` residual's claim)."""


def checkpoints(run_log: dict) -> list[dict]:
    """The run's checkpoints in step order (``run_log``: ``residual.validation_log``): {"step", "wall_s",
    "cpu_s" (None in a log without that clock), "checkpoint" (path in the run's folder)}."""
    steps = run_log["timesteps"]
    clocks = {k: run_log[k] if run_log[k] is not None else [None] * len(steps) for k in ("wall_s", "cpu_s")}
    return [{"step": step, "wall_s": wall, "cpu_s": cpu, "checkpoint": f"checkpoints/policy_{step}_steps.zip"}
            for step, wall, cpu in zip(steps, clocks["wall_s"], clocks["cpu_s"])]


def store(run_dir, speed_mph: float = 35.0, road: str = "default", seconds: float | None = None) -> pathlib.Path:
    """The folder of the run's held-out evaluations on one road, speed and length:
    ``DIR/heldout/<road>_<speed>mph_<seconds>s`` (``..._whole``: the whole road), one JSON
    per checkpoint (``<checkpoint name>.json``), so that evaluations on other settings
    never replace them (each also keeps the settings it ran on, checked when read)."""
    length = "whole" if seconds is None else f"{seconds:g}s"
    return pathlib.Path(run_dir) / "heldout" / f"{pathlib.PurePosixPath(road).stem}_{speed_mph:g}mph_{length}"


def evaluated_on(speed_mph: float = 35.0, road: str = "default", seconds: float | None = None) -> dict:
    """The settings a held-out evaluation runs on, as stored with it (``_store``) and
    keyed by (``store``)."""
    return {"road": road, "speed_mph": speed_mph, "seconds": seconds}


def _stored(run_dir, checkpoint: str, on: dict) -> pathlib.Path:
    return store(run_dir, **on) / (pathlib.PurePosixPath(checkpoint).stem + ".json")


def missing(run_dir, speed_mph: float = 35.0, road: str = "default", seconds: float | None = None) -> str | None:
    """What the run folder lacks for ``curve`` on these settings, in words (None: nothing):
    its ``config.json`` and ``eval/evaluations.npz``, and its ``checkpoints/`` unless every
    checkpoint's and the kept policy's evaluation is stored (a bundled run ships no
    checkpoints)."""
    run_dir = pathlib.Path(run_dir)
    for name in ("config.json", "eval/evaluations.npz"):
        if not (run_dir / name).is_file():
            return f"no {name}"
    if (run_dir / "checkpoints").is_dir():
        return None
    on = evaluated_on(speed_mph, road, seconds)
    needed = [c["checkpoint"] for c in checkpoints(residual.validation_log(run_dir))] + ["policy.zip"]
    if not all(_stored(run_dir, c, on).is_file() for c in needed):
        return f"no checkpoints/ and no held-out evaluation of every checkpoint stored in {store(run_dir, **on)}"
    return None


def _store(run_dir, checkpoint: str, settings: dict, result: dict) -> None:
    """Stores ``result`` (``evaluation``'s) of ``checkpoint`` on ``settings``, whole or not at
    all (``files.write_whole``: a run stopped mid-write leaves no half JSON to read back)."""
    path = _stored(run_dir, checkpoint, settings)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_whole(path, json.dumps({"on": {"checkpoint": checkpoint, **settings}, "result": result}, indent=1,
                                 allow_nan=False).encode())


def evaluation(run_dir, checkpoint: str, speed_mph: float = 35.0, road: str = "default",
               seconds: float | None = None, evaluate: bool = True, progress: bool = False,
               evaluator=None) -> dict:
    """``evaluation.evaluate`` of ``checkpoint`` of the run, read back from ``store``
    when stored there for the same road, speed and seconds, else run by ``evaluator`` and
    stored (``evaluate=False``: a ValueError instead of a run). ``evaluator``: an
    ``evaluation.Evaluator`` with the run's own base loop (``base`` None), shared by a
    curve's evaluations, whose road, speed and seconds are the evaluation's; without one,
    a new one on ``speed_mph``, ``road``, ``seconds``."""
    from roadsim.train import evaluation as heldout_evaluation

    run_dir = pathlib.Path(run_dir)
    if evaluator is None:
        evaluator = heldout_evaluation.Evaluator(speed_mph=speed_mph, road=road, seconds=seconds, progress=progress)
    settings = evaluated_on(evaluator.speed_mph, evaluator.road, evaluator.seconds)
    on = {"checkpoint": checkpoint, **settings}
    path = _stored(run_dir, checkpoint, settings)
    if path.exists():
        stored = json.loads(path.read_text())
        if stored["on"] == on:
            return stored["result"]
    if not evaluate:
        raise ValueError(f"{path}: no held-out evaluation of {checkpoint} on {on} stored; allowed: a run folder "
                         f"evaluated by roadsim experiment training-study")
    result = evaluator(str(run_dir), checkpoint)[0]
    _store(run_dir, checkpoint, settings, result)
    return result


def same_policy(run_dir, a: str, b: str) -> bool:
    """Whether the run's saved policies ``a`` and ``b`` (paths in its folder) are the same:
    both files there, with the same members holding the same bytes (the zip entries' own
    timestamps aside). ``residual.train`` saves the kept ``policy.zip`` right after its
    checkpoint, with nothing learned between."""
    def members(name):
        path = pathlib.Path(run_dir) / name
        if not path.is_file():
            return None
        with zipfile.ZipFile(path) as z:
            return {m: z.read(m) for m in z.namelist()}

    first = members(a)
    return first is not None and first == members(b)


def _point(result: dict) -> dict:
    """A checkpoint's held-out numbers of its evaluation ``result``: reductions, errors,
    how its runs ended; a null's reason (``evaluation._metrics``) beside it as
    ``<key>_reason``."""
    reasons = {run: result[run]["termination_reason"] for run in ("base", "residual")}
    return {**beside("reduction_pct", result, "position_error_reduction_pct"),
            **beside("error_mm", result["residual"], "euclidean_position_error_mm"),
            **beside("base_error_mm", result["base"], "euclidean_position_error_mm"),
            "termination_reason": reasons["residual"], "base_termination_reason": reasons["base"],
            "followed": all(reason is None for reason in reasons.values())}


def beside(name: str, values: dict, key: str) -> dict:
    """``{name: values[key]}``, with ``values``' ``<key>_reason`` (why it is null) beside
    as ``<name>_reason`` where it has one."""
    reason = values.get(f"{key}_reason")
    return {name: values[key]} if reason is None else {name: values[key], f"{name}_reason": reason}


def reached(point: dict, target_pct: float) -> bool:
    """Every post's error lower by at least ``target_pct`` [%] on a run the rig followed
    to its end (base loop and residual: no termination, ``envs.task`` reasons) and
    measured (no reduction None: a run too short or not finite, ``evaluation._metrics``);
    a run cut short by an end stop, cavitation, saturation or divergence never counts."""
    return point["followed"] and all(v is not None and v >= target_pct for v in point["reduction_pct"].values())


def curve(run_dir, target_pct: float = TARGET_PCT, every: bool = False, evaluate: bool = True,
          progress: bool = False, **on) -> dict:
    """The run on the held-out road: its checkpoints in step order (each {"step", "wall_s",
    "reduction_pct", "error_mm", "followed", ...}) up to the first at ``target_pct`` (all
    with ``every``), ``first_at_target`` (that checkpoint, or None: not reached),
    ``held_at_target`` (with ``every``: the first checkpoint from which on all are at the
    mark; None if the last is not, or without ``every``), ``not_followed`` (the steps of
    the evaluated checkpoints whose run the rig could not follow to the end: ``reached``),
    ``kept`` (the kept ``policy.zip``: its step, wall time, reductions and whether the rig
    followed it; its checkpoint's evaluation where that was evaluated and ``same_policy``),
    the run's ``config`` and its validation log (``residual.validation_log``); ``on``: ``speed_mph``, ``road``,
    ``seconds`` of the curve's one ``evaluation.Evaluator`` (``evaluation``)."""
    from roadsim.train import evaluation as heldout_evaluation

    run_dir = pathlib.Path(run_dir)
    config = json.loads((run_dir / "config.json").read_text())
    run_log = residual.validation_log(run_dir)
    every_checkpoint = checkpoints(run_log)
    evaluator = heldout_evaluation.Evaluator(progress=progress, **on)  # runs nothing until called
    points, results, first = [], {}, None
    for c in every_checkpoint:
        results[c["step"]] = evaluation(run_dir, c["checkpoint"], evaluate=evaluate, evaluator=evaluator)
        point = {**c, **_point(results[c["step"]])}
        points.append(point)
        if first is None and reached(point, target_pct):
            first = point
            if not every:
                break
    held = None  # from where on every checkpoint is at the mark (all evaluated only)
    if every:
        for point in reversed(points):
            if not reached(point, target_pct):
                break
            held = point
    kept_step = config["policy"]["step"]
    at_kept = next((c for c in every_checkpoint if c["step"] == kept_step), None)
    kept_wall = None if at_kept is None else at_kept["wall_s"]
    settings = evaluated_on(**on)
    if (evaluate and kept_step in results and not _stored(run_dir, "policy.zip", settings).exists()
            and same_policy(run_dir, "policy.zip", at_kept["checkpoint"])):
        kept_result = results[kept_step]  # the same policy: its checkpoint's evaluation, stored as its own
        _store(run_dir, "policy.zip", settings, kept_result)
    else:
        kept_result = evaluation(run_dir, "policy.zip", evaluate=evaluate, evaluator=evaluator)
    kept = {"step": kept_step, "wall_s": kept_wall, "checkpoint": "policy.zip", **_point(kept_result)}
    not_followed = [p["step"] for p in points if not p["followed"]]
    return {"run": str(run_dir), "target_pct": target_pct, "checkpoints": points, "first_at_target": first,
            "held_at_target": held, "not_followed": not_followed, "kept": kept, "config": config, "log": run_log}
