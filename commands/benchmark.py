"""``roadsim benchmark``: residual learners on the benchmark's tasks, scored on their
held-out sets (``roadsim.experiments.benchmark``), or a user's policy scored there
(``--evaluate-only``).

The runs are the cases of a sweep (``roadsim.commands.sweep.run_cases``: resumable, on
Ray or ``--serial``) in ``--out``/cases/; the references, scores, aggregates, table and
plots are written to ``--out`` when every run is done, the table also to ``--table``.
"""

from __future__ import annotations

import pathlib
import time
from dataclasses import dataclass

from roadsim.commands import sweep as sweep_command
from roadsim.commands.protocol import Command, check_output, quiet_option, write_json
from roadsim.envs.tasks import TASKS, VERSION
from roadsim.experiments import benchmark
from roadsim.settings import Range, option
from roadsim.train.residual import ALGOS


@dataclass(frozen=True, kw_only=True)
class Settings:
    """The options of ``roadsim benchmark``."""

    tasks: tuple[str, ...] = option(tuple(TASKS), "the tasks (envs/tasks.py)", choices=tuple(TASKS), metavar="TASK")
    algos: tuple[str, ...] = option(ALGOS, "the learners", choices=ALGOS, metavar="ALGO")
    seeds: tuple[int, ...] = option((0, 1, 2, 3, 4), "the runs' seeds per task and learner", metavar="SEED",
                                    allowed=benchmark.RUN_SEEDS)
    budget_steps: int = option(200_000, "environment steps per run, all simulations counted", allowed=Range(1))
    n_envs: int = option(8, "batched simulations per run", allowed=Range(1, 1024))
    evaluations: int = option(5, "held-out scorings per run after step 0 (the learning curves' points)",
                              allowed=Range(1, 100))
    out: str = option(help="write the runs (cases/), benchmark.json, scores.md and the plots here; a rerun finishes "
                           "what is missing", metavar="DIR")
    table: str | None = option(None, "also write the score table (markdown) here", output=True, metavar="PATH")
    evaluate_only: str | None = option(None, "score this policy (a training DIR or bundled:<name>) on the --tasks' "
                                             "held-out sets instead of training; writes DIR/evaluation.json",
                                       metavar="POLICY_DIR")
    address: str | None = option(None, "a Ray cluster's address (default: this machine)", metavar="ADDR")
    serial: bool = option(False, "the runs one after another in this process, without Ray")
    quiet: bool = quiet_option()

    def __post_init__(self):
        """Refuses a task, learner or seed given twice in one line (it would be one run)."""
        for name in ("tasks", "algos", "seeds"):
            values = getattr(self, name)
            twice = sorted({v for v in values if values.count(v) > 1}, key=str)
            if twice:
                raise ValueError(f"{name} = {' '.join(map(str, values))}; allowed: each once ({twice[0]} twice)")


def spec(settings: Settings):
    """The sweep spec of the benchmark's runs: every task x learner x seed of ``settings``."""
    from roadsim.experiments import sweep

    return sweep.Spec.from_dict({"name": "benchmark", "target": "benchmark",
                                 "grid": {"task": list(settings.tasks), "algo": list(settings.algos),
                                          "seed": list(settings.seeds)},
                                 "settings": {"budget_steps": settings.budget_steps, "n_envs": settings.n_envs,
                                              "evaluations": settings.evaluations}})


def _evaluate_only(settings: Settings) -> int:
    result = benchmark.evaluate_policy(settings.evaluate_only, settings.tasks)
    for name, r in result.items():
        print(f"{name:18s} score {r['score']:8.1f}  error {r['error_mm']:.4g} mm"
              + (f"  ended early: {'; '.join(r['ended_early'])}" if r["ended_early"] else ""))
    write_json({"policy": settings.evaluate_only, "version": VERSION, "tasks": result},
               pathlib.Path(settings.out) / "evaluation.json")
    return 0


def run(settings: Settings) -> int:
    """Trains and scores the missing runs, then writes the results (``--evaluate-only``:
    scores the policy)."""
    check_output("--out", settings.out, folder=True)
    if settings.evaluate_only:
        return _evaluate_only(settings)
    from roadsim.experiments import sweep

    cases = spec(settings)
    sweep.check_installed(settings.serial)
    start = time.perf_counter()
    results = sweep_command.run_cases(cases, settings.out, address=settings.address, serial=settings.serial,
                                      progress=not settings.quiet)
    runs = [results.records[c.hash]["record"] for c in cases.cases]
    refs = benchmark.references(settings.tasks)
    result = benchmark.summary(runs, refs, settings.tasks, settings.algos)
    result["wall_s"] = time.perf_counter() - start
    result["command"] = {k: list(v) if isinstance(v, tuple) else v for k, v in vars(settings).items()}
    for path in benchmark.write(result, settings.out):
        print(f"wrote {path}" + (" (and .svg)" if path.suffix == ".png" else ""))
    if settings.table:
        pathlib.Path(settings.table).write_text(benchmark.table(result))
        print(f"wrote {settings.table}")
    print(benchmark.table(result), end="")
    return 0


COMMAND = Command(
    "train residual learners on the benchmark's tasks and score them on the held-out sets (extra 'benchmark')",
    Settings, run,
    ("roadsim benchmark --tasks track track-mismatch --algos sac ppo --seeds 0 1 2 --budget-steps 200000 "
     "--out results/benchmark",
     "roadsim benchmark --tasks track --evaluate-only runs/my_policy --out results/mine"),
    "Train residual learners (stable-baselines3) on the benchmark's tasks (roadsim/Track-v1 ...) and score every run "
    "on its task's held-out episodes: 0 = PID+Delta p alone, 100 = the valve-aware NLC alone. Writes the runs "
    "(resumable sweep cases), benchmark.json, scores.md (IQM with stratified-bootstrap CIs, probability of "
    "improvement: rliable), learning_curves.png and performance_profile.png to DIR (docs/benchmark.md).")
