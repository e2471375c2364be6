"""The benchmark's machinery (not its scores): the normalized score against an independent
computation, the held-out error against the plates' own positions, a CI-sized
``roadsim benchmark`` end to end (JSON, table, plots), its resumption, ``--evaluate-only``
and its one-line refusals."""

import json
import subprocess
import sys

import numpy as np
import pytest

from roadsim.envs import tasks
from roadsim.envs.rig_env import FourPostEnv
from roadsim.train import scores

pytest.importorskip("rliable")
pytest.importorskip("stable_baselines3")

CLI = [sys.executable, "-c", "import sys; from roadsim.cli import main; sys.exit(main(sys.argv[1:]))"]


def test_score_is_zero_at_pid_dp_and_hundred_at_the_valve_aware_nlc():
    low, high = 0.9, 0.1
    for error, expected in ((low, 0.0), (high, 100.0), (0.5, 50.0), (1.3, -50.0)):
        assert scores.score(error, low, high) == pytest.approx(expected, abs=1e-12)


def test_heldout_error_is_the_rms_plate_error_after_the_settling(monkeypatch):
    """One held-out episode, its error from the plates' positions and the references."""
    episode = tasks.HELDOUT[3]
    monkeypatch.setitem(tasks.TASKS, "track", tasks.Task("track", "Track", "", {}, (episode,)))
    got = scores.heldout_error("track")
    env = FourPostEnv(**tasks.TASKS["track"].kwargs())
    env.reset(seed=episode.seed, options=episode.reset_options())
    squares, skip, k = [], int(round(0.5 * env.config.agent_rate_hz)), 0
    while True:
        _, _, terminated, truncated, _ = env.step(np.zeros(4))
        k += 1
        if k > skip:
            squares.append((env.physics.plate_positions()[0] - env.task.reference([0])[0, 0]) ** 2)
        if terminated or truncated:
            break
    assert got["error_mm"] == pytest.approx(1e3 * np.sqrt(np.mean(squares)), rel=1e-9)
    assert got["ended_early"] == []


def test_a_ci_sized_benchmark_runs_end_to_end_and_resumes(tmp_path, monkeypatch, capsys):
    """1 task, 1 learner, 1 seed, 64 steps (PPO's first rollout, 1024), its held-out set
    cut to one 1 s episode here (the machinery, not the scores)."""
    from roadsim.cli import main

    monkeypatch.setitem(tasks.TASKS, "track", tasks.Task("track", "Track", "", {"episode_length": 1.0},
                                                         tasks.HELDOUT[:1]))
    out = tmp_path / "bench"
    args = ["benchmark", "--tasks", "track", "--algos", "ppo", "--seeds", "0", "--budget-steps", "64",
            "--n-envs", "2", "--evaluations", "1", "--serial", "--quiet", "--out", str(out),
            "--table", str(tmp_path / "table.md")]
    assert main(args) == 0
    result = json.loads((out / "benchmark.json").read_text())
    for name in ("learning_curves.png", "learning_curves.svg", "performance_profile.png",
                 "performance_profile.svg", "scores.md"):
        assert (out / name).is_file(), name
    assert (tmp_path / "table.md").read_text() == (out / "scores.md").read_text()
    assert (out / "scores.md").read_text().startswith(
        "Benchmark v1, final held-out scores. Seeds per cell: 1 (0). Budget: 64 environment steps per run "
        "(1,024 taken")
    refs = result["references"]["track"]
    assert refs["score"]["pid_dp"] == 0.0 and refs["score"]["nlc_valve"] == pytest.approx(100.0)
    (run_,) = result["runs"]
    assert run_["curve"]["steps"][0] == 0 and len(run_["curve"]["steps"]) >= 2
    # step 0 is PID+Delta p exactly (the output layer is zero): score 0
    assert run_["curve_score"][0] == pytest.approx(0.0, abs=1e-9)
    assert result["aggregates"]["iqm"]["ppo"]["value"] == pytest.approx(run_["final_score"])
    # a rerun trains nothing: the case is read back
    capsys.readouterr()
    assert main(args) == 0
    assert json.loads((out / "benchmark.json").read_text())["runs"] == result["runs"]
    case = next(p for p in (out / "cases").iterdir() if p.is_dir())
    assert main(["benchmark", "--tasks", "track", "--out", str(tmp_path / "mine"), "--evaluate-only", str(case)]) == 0
    scored = json.loads((tmp_path / "mine" / "evaluation.json").read_text())["tasks"]["track"]
    assert scored["score"] == pytest.approx(run_["final_score"])


@pytest.mark.parametrize("args, message", [
    (["--tasks", "walk"], "--tasks: invalid choice: 'walk'"),
    (["--seeds", "1", "1"], "seeds = 1 1; allowed: each once (1 twice)"),
    (["--seeds", str(2**30)], "--seeds = 1073741824; allowed: an integer >= 0 and < 1073741824"),
])
def test_bad_options_are_refused_in_one_line(tmp_path, args, message):
    run = subprocess.run(CLI + ["benchmark", "--out", str(tmp_path), *args], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 2 and message in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr


def test_a_policy_of_another_post_count_is_refused_naming_the_task(tmp_path):
    from roadsim.experiments import benchmark
    from roadsim.train import evaluation

    with pytest.raises(ValueError, match="task = 'track-truck': 6 posts"):
        benchmark.evaluate_policy(f"bundled:{evaluation.bundled()[0]}", ["track-truck"])


def test_the_bootstrap_intervals_are_the_same_whatever_numpy_s_global_state():
    """rliable draws its bootstrap indices from np.random: the aggregates seed it, so two
    runs of a finished benchmark write the same intervals, and leave the caller's state."""
    from roadsim.experiments import benchmark

    scores_ = np.random.default_rng(1).normal(30.0, 10.0, size=(5, 3))
    matrices = {"sac": scores_, "ppo": scores_ - 5.0}
    np.random.seed(7)
    first = benchmark.aggregates(matrices)
    after = np.random.random()
    np.random.seed(8)
    assert benchmark.aggregates(matrices) == first
    np.random.seed(7)
    assert np.random.random() == after  # the global generator as it was before the call
    lo, hi = first["iqm"]["sac"]["ci95"]
    assert lo < first["iqm"]["sac"]["value"] < hi
