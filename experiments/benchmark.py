"""The benchmark (``roadsim benchmark``): residual learners trained on the tasks of
``envs.tasks``, each run scored on its task's held-out episodes (``train.scores``), and the
scores aggregated the rliable way.

A run is one sweep case of the ``benchmark`` target (``RunSettings``: task, algorithm,
seed, budget), so a benchmark is resumable and runs on Ray or serially as every sweep
(``experiments.sweep``; the spec of every task x algorithm x seed is made by
``roadsim.commands.benchmark``, as the sweep imports this module): ``run_case`` trains a residual on the task's training env
(``residual.train(task=...)``; the kept policy is the best on the validation road, a
training road) for ``budget_steps`` environment steps, then scores every checkpoint (the
learning curve, ``evaluations`` + 1 points from step 0) and the kept policy on the
held-out set. ``references`` are the zero-residual loops on the same held-out set.

Aggregates (``aggregates``, rliable; ``BOOTSTRAP_REPS`` stratified-bootstrap draws, seed
``BOOTSTRAP_SEED``, 95 % percentile intervals): per algorithm the interquartile mean (IQM)
of the final scores over all runs and tasks with its CI (runs resampled within each task),
the mean per task with its CI, the performance profile (the fraction of runs scoring above
tau, tau in ``PROFILE_TAUS``) and, for each pair of algorithms, the probability of
improvement P(X > Y) averaged over tasks. Outputs (``write``): ``benchmark.json`` (every
run, its curve, the references, the aggregates), ``scores.md`` (the table), and
``learning_curves`` / ``performance_profile`` (PNG and SVG).
"""

from __future__ import annotations

import collections
import contextlib
import itertools
import json
import pathlib
import time
from dataclasses import dataclass

import numpy as np

from roadsim.envs import tasks
from roadsim.files import write_whole
from roadsim.settings import Range, option
from roadsim.train import scores
from roadsim.train.residual import ALGOS

BOOTSTRAP_REPS = 2000
BOOTSTRAP_SEED = 0
PROFILE_TAUS = np.linspace(-100.0, 150.0, 51)
"""The performance profile's score thresholds."""
RUN_SEEDS = Range(0, tasks.HELDOUT_SEEDS_FROM, high_open=True)
"""A run's seed: below the held-out reset seeds (``envs.tasks``)."""


@dataclass(frozen=True)
class RunSettings:
    """One benchmark run: the ``benchmark`` sweep target's settings."""

    task: str = option(help="the task (envs/tasks.py)", choices=tuple(tasks.TASKS))
    algo: str = option(help="the learner", choices=ALGOS)
    seed: int = option(0, "the run's seed (learner, training roads)", allowed=RUN_SEEDS)
    budget_steps: int = option(200_000, "environment steps to train for, all simulations counted", allowed=Range(1))
    n_envs: int = option(8, "batched simulations", allowed=Range(1, 1024))
    evaluations: int = option(5, "held-out scorings over the run after step 0 (the learning curve's points)",
                              allowed=Range(1, 100))

    def __post_init__(self):
        from roadsim.settings import check_ranges

        check_ranges(self)


def run_case(settings: RunSettings, folder) -> dict:
    """Trains the run into ``folder`` and scores it on the held-out set: its record
    {"task", "algo", "seed", "timesteps", "train_wall_s", "score_wall_s", "curve": {"steps",
    "error_mm", "ended_early"}, "final": the kept policy's ``heldout_error``}."""
    from roadsim.train import evaluation, heldout, residual

    every = max(settings.n_envs, settings.budget_steps // settings.evaluations)
    config = residual.train(scores.LOW, settings.algo, settings.budget_steps, folder, n_envs=settings.n_envs,
                            seed=settings.seed, eval_every=every, progress=False, task=settings.task)
    start = time.perf_counter()
    curve = {"steps": [], "error_mm": [], "ended_early": []}
    for point in heldout.checkpoints(residual.validation_log(folder)):
        result = scores.heldout_error(settings.task, evaluation.load(str(folder), point["checkpoint"])[0])
        curve["steps"].append(point["step"])
        curve["error_mm"].append(result["error_mm"])
        curve["ended_early"].append(result["ended_early"])
    final = scores.heldout_error(settings.task, evaluation.load(str(folder))[0])
    return {"task": settings.task, "algo": settings.algo, "seed": settings.seed, "timesteps": config["timesteps"],
            "kept_step": config["policy"]["step"], "train_wall_s": config["wall_s"] + config["setup_s"],
            "score_wall_s": time.perf_counter() - start, "curve": curve, "final": final}


def references(task_names) -> dict:
    """Per task: each zero-residual loop's held-out error and its score."""
    out = {}
    for name in task_names:
        refs = scores.references(name)
        out[name] = {"error_mm": {k: v["error_mm"] for k, v in refs.items()},
                     "ended_early": {k: v["ended_early"] for k, v in refs.items()},
                     "score": scores.reference_scores(refs)}
    return out


def normalized(error_mm, reference: dict):
    """Scores of ``error_mm`` (a number or array) against a task's ``references`` entry."""
    e = reference["error_mm"]
    return scores.score(np.asarray(error_mm, dtype=float), e[scores.LOW], e[scores.HIGH])


def score_matrix(runs: list[dict], refs: dict, task_names, algo: str) -> np.ndarray:
    """The final scores of ``algo``'s runs, (seeds, tasks) in ``task_names``' order (the
    seeds sorted)."""
    columns = []
    for name in task_names:
        mine = sorted((r for r in runs if r["task"] == name and r["algo"] == algo), key=lambda r: r["seed"])
        columns.append([float(normalized(r["final"]["error_mm"], refs[name])) for r in mine])
    return np.array(columns, dtype=float).T


@contextlib.contextmanager
def seeded_bootstrap():
    """NumPy's global generator seeded with ``BOOTSTRAP_SEED`` for one rliable call, and
    restored after it: rliable's bootstraps draw their indices from ``np.random`` whatever
    ``random_state`` they are given (rliable 1.2 ``StratifiedBootstrap.update_indices``),
    so this is what makes an aggregate the same on every run."""
    state = np.random.get_state()
    np.random.seed(BOOTSTRAP_SEED)
    try:
        yield
    finally:
        np.random.set_state(state)


def aggregates(matrices: dict[str, np.ndarray]) -> dict:
    """rliable's aggregates of the (runs, tasks) score ``matrices`` by algorithm (module
    docstring): IQM with CI, per-task means with CI, performance profiles, probabilities
    of improvement."""
    from rliable import library, metrics

    with seeded_bootstrap():
        iqm, iqm_ci = library.get_interval_estimates(matrices, lambda x: np.array([metrics.aggregate_iqm(x)]),
                                                     reps=BOOTSTRAP_REPS)
    with seeded_bootstrap():
        per_task, per_task_ci = library.get_interval_estimates(matrices, lambda x: np.mean(x, axis=0),
                                                               reps=BOOTSTRAP_REPS)
    with seeded_bootstrap():
        profile, profile_ci = library.create_performance_profile(matrices, PROFILE_TAUS, reps=BOOTSTRAP_REPS)
    out = {"iqm": {a: {"value": float(iqm[a][0]), "ci95": [float(v) for v in iqm_ci[a][:, 0]]} for a in matrices},
           "task_mean": {a: {"value": per_task[a].tolist(), "ci95": per_task_ci[a].tolist()} for a in matrices},
           "profile": {"tau": PROFILE_TAUS.tolist(),
                       **{a: {"fraction": profile[a].tolist(), "ci95": profile_ci[a].tolist()} for a in matrices}},
           "probability_of_improvement": {}}
    for x, y in itertools.permutations(matrices, 2):
        out["probability_of_improvement"][f"{x} > {y}"] = float(metrics.probability_of_improvement(matrices[x],
                                                                                                   matrices[y]))
    return out


def summary(runs: list[dict], refs: dict, task_names, algos) -> dict:
    """The benchmark's JSON: the references, every run with its scores, the aggregates."""
    scored = []
    for r in runs:
        ref = refs[r["task"]]
        scored.append({**r, "final_score": float(normalized(r["final"]["error_mm"], ref)),
                       "curve_score": normalized(r["curve"]["error_mm"], ref).tolist()})
    matrices = {a: score_matrix(runs, refs, task_names, a) for a in algos}
    return {"version": tasks.VERSION, "tasks": list(task_names), "algos": list(algos), "references": refs,
            "runs": scored, "aggregates": aggregates(matrices) if all(m.size for m in matrices.values()) else None}


def caption(result: dict) -> str:
    """What the table's learner rows are: seeds per cell, the budget, the statistics."""
    runs = result["runs"]
    counts = sorted(set(collections.Counter((r["task"], r["algo"]) for r in runs).values()))  # seeds are unique
    seeds = sorted({r["seed"] for r in runs})
    steps = sorted({r["timesteps"] for r in runs})
    taken = f"{steps[0]:,}" + (f"-{steps[-1]:,}" if steps[-1] != steps[0] else "")
    return (f"Benchmark v{result['version']}, final held-out scores. Seeds per cell: "
            f"{'-'.join(map(str, counts))} ({', '.join(map(str, seeds))}). Budget: "
            f"{result['command']['budget_steps']:,} environment steps per run ({taken} taken: PPO trains whole "
            f"rollouts). Per learner the mean over seeds per task and the IQM over every run and task, each with its "
            f"95 % stratified-bootstrap CI (rliable, {BOOTSTRAP_REPS} draws).")


def table(result: dict) -> str:
    """The score table (markdown): the references per task, each algorithm's mean final
    score per task (its 95 % CI) and IQM over tasks, the probabilities of improvement."""
    from roadsim.controllers import kinds

    names, refs = result["tasks"], result["references"]
    lines = [caption(result), "",
             "| | " + " | ".join(f"`{n}`" for n in names) + " | IQM [95 % CI] |",
             "|---|" + "---|" * (len(names) + 1)]
    for kind in kinds.NAMES:
        cells = [f"{refs[n]['score'][kind]:.1f} ({refs[n]['error_mm'][kind]:.3g} mm)" for n in names]
        lines.append(f"| {kinds.label(kind)} alone | " + " | ".join(cells) + " | |")
    agg = result["aggregates"]
    for algo in result["algos"]:
        if agg is None:
            break
        mean, ci = agg["task_mean"][algo]["value"], agg["task_mean"][algo]["ci95"]
        cells = [f"{mean[k]:.1f} [{ci[0][k]:.1f}, {ci[1][k]:.1f}]" for k in range(len(names))]
        iqm = agg["iqm"][algo]
        lines.append(f"| {algo.upper()} residual | " + " | ".join(cells)
                     + f" | {iqm['value']:.1f} [{iqm['ci95'][0]:.1f}, {iqm['ci95'][1]:.1f}] |")
    if agg and agg["probability_of_improvement"]:
        lines += ["", "Probability of improvement (averaged over tasks): "
                  + ", ".join(f"P({k}) = {v:.2f}" for k, v in agg["probability_of_improvement"].items())]
    return "\n".join(lines) + "\n"


def plots(result: dict, out) -> list[pathlib.Path]:
    """Learning curves per task (mean score over seeds with its 95 % bootstrap CI band,
    the references as lines) and the performance profiles with their CI bands; PNG and SVG."""
    from rliable import library

    from roadsim import plotting
    from roadsim.controllers import kinds

    plt = plotting.pyplot()
    out = pathlib.Path(out)
    names = result["tasks"]
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), squeeze=False)
    for ax, name in zip(axes[0], names):
        for algo in result["algos"]:
            runs = [r for r in result["runs"] if r["task"] == name and r["algo"] == algo]
            if not runs:
                continue
            n = min(len(r["curve_score"]) for r in runs)
            steps = runs[0]["curve"]["steps"][:n]
            curves = np.array([r["curve_score"][:n] for r in runs])[:, None, :]  # (runs, 1 task, points)
            with seeded_bootstrap():
                mean, ci = library.get_interval_estimates({algo: curves}, lambda x: np.mean(x, axis=0)[0],
                                                          reps=BOOTSTRAP_REPS)
            line, = ax.plot(steps, mean[algo], "o-", ms=3, label=f"{algo.upper()} ({len(runs)} seeds)")
            ax.fill_between(steps, ci[algo][0], ci[algo][1], color=line.get_color(), alpha=0.2)
        for k, kind in enumerate(kinds.NAMES):
            ax.axhline(result["references"][name]["score"][kind], color="k", lw=0.8, ls=("--", ":", "-.")[k % 3],
                       label=f"{kinds.label(kind)} alone")
        ax.set(title=name, xlabel="environment steps", ylabel="score (held-out)")
    axes[0, 0].legend(fontsize=7)
    curves_path = out / "learning_curves.png"
    plotting.save(fig, curves_path, axes.flat, legend=False)
    written = [curves_path]
    agg = result["aggregates"]
    if agg:
        fig, ax = plt.subplots(figsize=(6, 4))
        tau = np.array(agg["profile"]["tau"])
        for algo in result["algos"]:
            p = agg["profile"][algo]
            line, = ax.plot(tau, p["fraction"], label=algo.upper())
            ax.fill_between(tau, p["ci95"][0], p["ci95"][1], color=line.get_color(), alpha=0.2)
        ax.set(xlabel="score tau", ylabel="fraction of runs with score > tau",
               title=f"Performance profiles over {len(names)} task(s)")
        profile_path = out / "performance_profile.png"
        plotting.save(fig, profile_path, [ax])
        written.append(profile_path)
    return written


def write(result: dict, out) -> list[pathlib.Path]:
    """``benchmark.json``, ``scores.md`` and the plots into ``out``; the paths."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_whole(out / "benchmark.json", json.dumps(result, indent=1, allow_nan=False).encode())
    write_whole(out / "scores.md", table(result).encode())
    return [out / "benchmark.json", out / "scores.md", *plots(result, out)]


def evaluate_policy(policy_dir: str, task_names) -> dict:
    """A user's policy (a training folder or ``bundled:<name>``: ``evaluation.load``) scored
    on the held-out sets of ``task_names``, each of as many posts as the policy has
    actions (ValueError naming the task otherwise): per task its ``heldout_error``, score
    and the references."""
    from roadsim.envs.config import RigEnvConfig
    from roadsim.train import evaluation

    model, _ = evaluation.load(policy_dir)
    actions = model.action_space.shape[0]
    for name in task_names:
        posts = RigEnvConfig(**tasks.TASKS[name].kwargs()).n_posts
        if posts != actions:
            raise ValueError(f"task = {name!r}: {posts} posts; allowed: a task of as many posts as the policy's "
                             f"{actions} actions")
    refs = references(task_names)
    out = {}
    for name in task_names:
        result = scores.heldout_error(name, model)
        out[name] = {**result, "score": float(normalized(result["error_mm"], refs[name])), "references": refs[name]}
    return out
