"""Residual RL end to end, short: train, save, load in a fresh interpreter, evaluate; and
the zero-initialized residual reproduces the base loop exactly. (Learning itself is shown
by the benchmark runs of the bundled policies, not here.)"""

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from roadsim.envs.rig_env import FourPostEnv  # noqa: E402
from roadsim.train import evaluation, residual  # noqa: E402


def single_env_run(env, policy):
    """The single env driven by hand (seed 0, to the end): plate errors [m] and sprung
    acceleration [g] after each agent step, the reference for ``run_rows``'s rows."""
    obs, _ = env.reset(seed=0)
    errors, accel = [], []
    while True:
        action = np.zeros(env.action_space.shape) if policy is None else policy.predict(obs, deterministic=True)[0]
        obs, _, terminated, truncated, _ = env.step(action)
        errors.append(env.unwrapped.task.last_error[0].copy())
        accel.append(env.unwrapped.physics.vehicle_accelerations()[0, 0] / 9.81)
        if terminated or truncated:
            return {"error_m": np.array(errors), "sprung_g": np.array(accel)}


def test_zero_initialized_residual_reproduces_the_base_loop_exactly():
    from stable_baselines3 import SAC

    from roadsim.envs.vector import RigVectorEnv

    kwargs = {"controller": "pid_dp", "episode_length": 0.3}
    model = SAC("MlpPolicy", FourPostEnv(**kwargs), seed=0, device="cpu", policy_kwargs={"net_arch": [16, 16]})
    residual.zero_output_layer(model)
    with_policy, alone = evaluation.run_rows(RigVectorEnv(2, **kwargs), [model, None])
    np.testing.assert_array_equal(with_policy["error_m"], alone["error_m"])
    np.testing.assert_array_equal(with_policy["sprung_g"], alone["sprung_g"])
    assert np.ptp(alone["error_m"]) > 0


def test_zero_initialized_sbx_residual_reproduces_the_base_loop_exactly():
    pytest.importorskip("sbx")
    from roadsim.envs.vector import RigVectorEnv

    kwargs = {"controller": "pid_dp", "episode_length": 0.3}
    model = residual.algorithm_class("sac", "sbx")("MlpPolicy", FourPostEnv(**kwargs), seed=0, device="cpu",
                                                   policy_kwargs={"net_arch": [16, 16]})
    residual.zero_output_layer(model)
    with_policy, alone = evaluation.run_rows(RigVectorEnv(2, **kwargs), [model, None])
    np.testing.assert_array_equal(with_policy["error_m"], alone["error_m"])
    np.testing.assert_array_equal(with_policy["sprung_g"], alone["sprung_g"])
    # exploration starts at std 0.1 around the zero mean: tanh(N(0, 0.1^2)) samples
    obs = np.zeros(model.observation_space.shape, np.float32)
    samples = np.array([model.predict(obs)[0] for _ in range(200)])
    assert 0.07 < samples.std() < 0.13 and abs(samples.mean()) < 0.02


def test_the_rows_run_together_are_the_single_env_runs_bit_for_bit():
    from stable_baselines3 import SAC

    from roadsim.envs.vector import RigVectorEnv

    kwargs = {"controller": "pid_dp", "episode_length": 0.2}
    model = SAC("MlpPolicy", FourPostEnv(**kwargs), seed=1, device="cpu", policy_kwargs={"net_arch": [16, 16]})
    base, with_policy = evaluation.run_rows(RigVectorEnv(2, **kwargs), [None, model])
    env = FourPostEnv(**kwargs)
    for run, policy in ((base, None), (with_policy, model)):
        single = single_env_run(env, policy)
        for key in ("error_m", "sprung_g"):
            np.testing.assert_array_equal(run[key], single[key])
    assert not np.array_equal(base["error_m"], with_policy["error_m"])  # the policy acts


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("policy")
    residual.train("nlc", "sac", 600, out, n_envs=2, eval_every=300, progress=False, mismatch=True)
    return out


def test_smoke_training_writes_policy_logs_and_curve(trained):
    for name in ("policy.zip", "last_policy.zip", "config.json", "learning_curve.png", "learning_curve.svg",
                 "logs/progress.csv"):
        assert (trained / name).exists(), name
    config = json.loads((trained / "config.json").read_text())
    assert config["base"] == "nlc" and config["env"]["plant"] == residual.MISMATCH
    assert len(config["env"]["tracking_scale_mm"]) == 4
    # evaluated at step 0 (the zero residual: the base loop alone), every 300 steps and at the end
    curve = np.load(trained / "eval" / "evaluations.npz")
    assert curve["timesteps"].tolist() == [0, 300, 600] == sorted(
        int(p.stem.split("_")[1]) for p in (trained / "checkpoints").glob("policy_*_steps.zip"))
    assert curve["results"][0, 0] == pytest.approx(config["validation_base_reward"], rel=1e-9)
    kept = config["policy"]
    assert kept["validation_reward"] == curve["results"][:, 0].max()
    assert kept["step"] == curve["timesteps"][curve["results"][:, 0].argmax()]
    assert curve["plate_error_mm"].shape == (3, 4) and curve["residual_rms_ma"][0] == 0.0
    header = (trained / "logs" / "progress.csv").read_text().splitlines()[0].split(",")
    assert {"validation/plate_error_mm_RL", "validation/residual_rms_ma", "rollout/plate_error_mm_FL",
            "rollout/residual_mean_square"} <= set(header)


def test_training_study_finds_the_first_checkpoint_at_the_mark_on_the_runs_clock(trained, tmp_path):
    from roadsim.experiments import training_study
    from roadsim.train import heldout

    log = np.load(trained / "eval" / "evaluations.npz")
    assert log["wall_s"].tolist() == sorted(log["wall_s"]) and log["wall_s"][0] >= 0
    # the step-0 checkpoint is the zero residual, the base loop exactly: 0 % at every post,
    # so a mark of 0 % is first reached there, at its validation's wall time
    # (a mark the study's settings refuse: heldout.curve and the study's row directly)
    at_zero = heldout.curve(trained, 0.0, seconds=1.0)
    row = training_study.summary(at_zero)
    assert row["steps_to_target"] == 0 and set(row["reduction_at_target_pct"].values()) == {0.0}
    assert row["minutes_to_target"] == log["wall_s"][0] / 60 and len(at_zero["checkpoints"]) == 1
    assert row["steps_to_hold_target"] is None  # only known with every checkpoint evaluated
    # 2 gradient steps per vector step of 2 simulations
    assert row["utd"] == 1.0 and row["label"] == "SAC, stable-baselines3, UTD 1"
    # a mark no checkpoint's reduction reaches: never reached, every checkpoint evaluated
    never = training_study.run(training_study.Settings(runs=(str(trained),), target_pct=99.9, seconds=1.0,
                                                       every_checkpoint=True), False)
    row = never["runs"][0]
    assert max(min(c["reduction_pct"].values()) for c in row["checkpoints"]) < 99.9
    assert row["steps_to_target"] is None and row["minutes_to_target"] is None and row["steps_to_hold_target"] is None
    assert [c["step"] for c in row["checkpoints"]] == log["timesteps"].tolist()
    # the kept policy's numbers are evaluate's; everything read back from heldout/ unrun
    kept = evaluation.evaluate(str(trained), seconds=1.0)["position_error_reduction_pct"]
    assert row["kept_reduction_pct"] == kept
    again = heldout.curve(trained, 99.9, evaluate=False, seconds=1.0)
    assert [c["reduction_pct"] for c in again["checkpoints"]] == [c["reduction_pct"] for c in row["checkpoints"]]
    with pytest.raises(ValueError, match="no held-out evaluation"):
        heldout.curve(trained, 99.9, evaluate=False, seconds=2.0)
    assert "not reached" in training_study.table(never)
    training_study.plots(never, tmp_path)
    assert (tmp_path / "training_study.png").exists() and (tmp_path / "training_study.svg").exists()


def test_the_update_to_data_ratio_is_gradient_steps_per_collected_transition():
    for n_envs in (1, 2, 8, 16):
        for utd in (1 / (3 * n_envs), 1 / (2 * n_envs), 1 / n_envs, 2 / n_envs, 0.5, 3.0):
            schedule = residual.update_schedule("sac", n_envs, utd)
            assert schedule["gradient_steps"] / (schedule["train_freq"] * n_envs) == pytest.approx(utd, rel=1e-12)
            assert residual.utd_ratio(schedule, n_envs) == pytest.approx(utd, rel=1e-12)
    assert residual.update_schedule("sac", 8) == {"train_freq": 1, "gradient_steps": 2}  # HYPERPARAMETERS: 0.25
    for bad in (0.3, 0.0, -0.25, float("nan"), float("inf"), True, "0.25"):
        with pytest.raises(ValueError, match=f"utd = {bad!r}; allowed: k / n_envs"):
            residual.update_schedule("sac", 8, bad)
    # a ratio off k / n_envs or 1 / (k n_envs) by more than UTD_TOLERANCE is refused, naming
    # the nearest allowed ones (0.25 + 1e-7 at 8 simulations: 2.0000008 gradient steps per step)
    with pytest.raises(ValueError, match=r"utd = 0.2500001; .*nearest: 0.25 or 0.375\)$"):
        residual.update_schedule("sac", 8, 0.2500001)
    with pytest.raises(ValueError, match=r"utd = 1.875e-07; .*nearest: 1.875001875e-07 or 1.8749990625e-07\)$"):
        residual.update_schedule("sac", 8, 1.875e-7)  # one gradient step every 666,666.67 vector steps
    # small exact ratios keep their period: one gradient step every 1 / (utd n_envs) vector steps
    assert residual.update_schedule("sac", 8, 1e-7) == {"train_freq": 1_250_000, "gradient_steps": 1}
    assert residual.update_schedule("sac", 8, 6.25e-7) == {"train_freq": 200_000, "gradient_steps": 1}
    assert residual.update_schedule("sac", 8, 0.25 * (1 + 1e-12)) == {"train_freq": 1, "gradient_steps": 2}
    with pytest.raises(ValueError, match="utd = 0.25 with algo = 'ppo'"):
        residual.update_schedule("ppo", 8, 0.25)
    with pytest.raises(ValueError, match="algo = 'ppo' with backend = 'sbx'; allowed: sac"):
        residual.algorithm_class("ppo", "sbx")
    with pytest.raises(ValueError, match="backend = 'jax'"):
        residual.algorithm_class("sac", "jax")


def test_the_bundled_10_minute_run_reached_the_mark_first_where_its_log_says():
    from roadsim.benchmarks import training
    from roadsim.train import heldout

    bench = training.run()
    log = np.load(training.RUN / "eval" / "evaluations.npz")
    steps = log["timesteps"].tolist()
    k = steps.index(bench["train_residual_steps_to_target"])
    assert bench["train_residual_minutes_to_target"] == log["wall_s"][k] / 60 <= 10
    assert min(bench["train_residual_reduction_at_target_pct"].values()) >= 30
    for step in steps[:k]:  # every checkpoint before it missed 30 % at some post
        stored = json.loads((heldout.store(training.RUN) / f"policy_{step}_steps.json").read_text())["result"]
        assert min(stored["position_error_reduction_pct"].values()) < 30, step
    assert min(bench["train_residual_kept_reduction_pct"].values()) >= 30
    assert bench["train_residual_wall_s"] <= 10 * 60 + 30  # the run's budget, its last validation beyond


def test_an_evaluator_shares_the_base_run_and_gives_each_policy_evaluates_bits(trained, tmp_path):
    import shutil

    import torch

    from roadsim.train import heldout

    run = tmp_path / "run"
    shutil.copytree(trained, run)
    kept = json.loads((run / "config.json").read_text())["policy"]["step"]
    assert heldout.same_policy(run, "policy.zip", f"checkpoints/policy_{kept}_steps.zip")
    # a policy that acts: the kept one with a random mean head (the trained one's is ~0)
    model, _ = evaluation.load(str(run))
    torch.manual_seed(0)
    with torch.no_grad():
        model.policy.actor.mu.weight.normal_(0.0, 0.3)
    model.save(run / "checkpoints" / "acting.zip")
    assert not heldout.same_policy(run, "policy.zip", "checkpoints/acting.zip")
    shared = evaluation.Evaluator(seconds=1.0)
    first, _ = shared(str(run), "policy.zip")
    acting, _ = shared(str(run), "checkpoints/acting.zip")  # its row alone, the base run reused
    assert acting["residual"] != first["residual"]  # the acting policy is another
    for checkpoint, result in (("policy.zip", first), ("checkpoints/acting.zip", acting)):
        assert result == evaluation.evaluate(str(run), seconds=1.0, checkpoint=checkpoint), checkpoint
    with pytest.raises(ValueError, match="env settings"):
        shared("bundled:pid_dp")  # trained without the mismatched plant


def test_the_study_refuses_bad_settings_and_runs_it_cannot_measure_in_one_line(tmp_path):
    from roadsim.experiments import training_study

    for bad in (float("nan"), 0.0, 100.0, float("inf")):
        with pytest.raises(ValueError, match=rf"target_pct = {bad:g}; allowed: a finite number > 0 and < 100 \[%\]"):
            training_study.Settings(runs=("bundled:pid_dp_10min",), target_pct=bad)
    for spec, lacks in ((str(tmp_path / "none"), "no config.json"), ("bundled:pid_dp", "no eval/evaluations.npz")):
        with pytest.raises(ValueError, match=f"runs = {spec!r}: {lacks}; allowed: a run folder"):
            training_study.run(training_study.Settings(runs=(spec,)), False)
    # the bundled run ships no checkpoints: only its stored settings (35 mph, whole road)
    with pytest.raises(ValueError, match="runs = 'bundled:pid_dp_10min': no checkpoints/ and no held-out"):
        training_study.run(training_study.Settings(runs=("bundled:pid_dp_10min",), speed_mph=50.0), False)
    # seconds: a finite number > 0 when the settings are made (a sweep's spec), and a run
    # too short for its metrics (0.3 s: 150 agent steps at 500 Hz, 260 needed) said so
    # before what it lacks on those settings
    for bad in (float("nan"), -1.0, 0.0):
        with pytest.raises(ValueError, match=rf"seconds = {bad:g}; allowed: a finite number > 0 and <= 86400 \[s\]"):
            training_study.Settings(runs=("bundled:pid_dp_10min",), seconds=bad)
    with pytest.raises(ValueError, match="road = 'iso8608:B'; allowed: 'default' or a profile file"):
        training_study.Settings(runs=("bundled:pid_dp_10min",), road="iso8608:B")  # no fixed road: no reference
    with pytest.raises(ValueError, match=r"seconds = 0.3: 150 agent steps .*; allowed: at least 0.52 s"):
        training_study.run(training_study.Settings(runs=("bundled:pid_dp_10min",), seconds=0.3), False)


def test_a_held_out_run_the_rig_could_not_follow_never_counts_at_the_mark():
    from roadsim.train import heldout

    point = {"reduction_pct": {"FL": 40.0, "FR": 50.0}, "followed": True}
    assert heldout.reached(point, 30.0) and not heldout.reached({**point, "followed": False}, 30.0)
    result = {"position_error_reduction_pct": point["reduction_pct"],
              "base": {"euclidean_position_error_mm": {}, "termination_reason": None},
              "residual": {"euclidean_position_error_mm": {}, "termination_reason": "stroke"}}
    assert heldout._point(result)["followed"] is False


def test_eval_every_defaults_to_a_tenth_of_the_run():
    assert residual.eval_interval(20_000, 8) == 2_000 and residual.eval_interval(40, 8) == 8
    assert residual.eval_interval(20_000, 8, 500) == 500
    with pytest.raises(ValueError, match="eval_every = 0"):
        residual.eval_interval(20_000, 8, 0)


def test_policy_loads_in_a_fresh_interpreter_and_runs_deterministically(trained):
    code = ("import json, sys; from roadsim.train import evaluation as e; "
            "r = e.evaluate(sys.argv[1], seconds=1.0); print(json.dumps(r['residual']))")
    runs = [json.loads(subprocess.run([sys.executable, "-c", code, str(trained)], check=True, capture_output=True,
                                      text=True, timeout=300).stdout.strip().splitlines()[-1]) for _ in range(2)]
    assert runs[0] == runs[1]
    here = evaluation.evaluate(str(trained), seconds=1.0)
    assert here["residual"] == runs[0]
    assert set(here["base"]["euclidean_position_error_mm"]) == {"FL", "FR", "RR", "RL"}
    # the mismatched plant tracks worse than the nominal one under the same base loop
    nominal = here["base_nominal_plant"]["euclidean_position_error_mm"]
    assert all(here["base"]["euclidean_position_error_mm"][w] > nominal[w] for w in nominal)
    assert set(here["mismatch_recovery_pct"]) == set(nominal)


def test_unknown_policy_and_base_are_refused(tmp_path):
    with pytest.raises(ValueError, match="policy"):
        evaluation.load(str(tmp_path))
    with pytest.raises(ValueError, match="base"):
        residual.env_kwargs("lqr")


def test_bundled_policies_ship_and_the_pid_dp_residual_lowers_every_posts_error():
    assert {"pid_dp", "nlc_mismatch"} <= set(evaluation.bundled())
    r = evaluation.evaluate("bundled:pid_dp", seconds=5.0)
    # the claim of the bundled policy (whole held-out road: -46...-63 %), on its first 5 s
    assert all(v >= 30.0 for v in r["position_error_reduction_pct"].values()), r["position_error_reduction_pct"]


def test_a_policy_trained_with_sbx_is_refused_without_it_naming_the_extra():
    import importlib.util

    if importlib.util.find_spec("sbx") is not None:
        pytest.skip("sbx is installed")
    with pytest.raises(ImportError, match=r"backend = 'sbx' needs sbx-rl \(pip install 'roadsim\[sbx\]'\)"):
        evaluation.load("bundled:pid_dp_10min")


def test_the_bundled_sbx_policy_reproduces_its_stored_held_out_evaluation():
    pytest.importorskip("sbx")
    from roadsim.benchmarks import training

    from roadsim.train import heldout

    stored = json.loads((heldout.store(training.RUN) / "policy.json").read_text())["result"]
    here = evaluation.evaluate("bundled:pid_dp_10min")  # the whole held-out road, as stored
    assert here["base"] == stored["base"] and here["residual"] == stored["residual"]


class ConstantPolicy:
    """A policy of one constant action on every post (``predict``'s face)."""

    def __init__(self, action: float):
        self.action = action

    def predict(self, obs, deterministic=True):
        return np.full(4, self.action), None


def test_a_held_out_run_that_ended_before_the_metrics_start_is_null_with_its_reason(monkeypatch, tmp_path, capsys):
    from roadsim import cli
    from roadsim.roads.road_profile import WHEELS
    from roadsim.train import heldout

    # open loop (base "none": the action is the whole current): a constant full current
    # drives the plates into their end stops within 0.1 s, before the metrics' 0.5 s
    config = {"base": "none", "algo": "sac", "env": {}}
    monkeypatch.setattr(evaluation, "load", lambda spec, checkpoint="policy.zip": (ConstantPolicy(1.0), config))
    result, runs = evaluation.Evaluator(seconds=1.0)("full-current")
    ended = result["residual"]
    assert ended["termination_reason"] == "stroke" and ended["steps"] == len(runs["residual"]["error_m"])
    assert ended["steps"] * runs["residual"]["period_s"] < evaluation.SKIP_S
    assert ended["euclidean_position_error_mm"] == dict.fromkeys(WHEELS) and ended["psd_euclidean_error"] is None
    for key in ("euclidean_position_error_mm_reason", "psd_euclidean_error_reason"):
        assert ended[key].startswith(f"the run ended (stroke) after {ended['steps']} steps: ")
    assert result["position_error_reduction_pct"] == dict.fromkeys(WHEELS)
    assert result["position_error_reduction_pct_reason"].startswith("residual: the run ended (stroke)")
    # the base loop alone (zero current: the plates at rest under the moving road) ran to the end
    base = result["base"]
    assert base["termination_reason"] is None and base["steps"] == 500
    assert all(e > 0 for e in base["euclidean_position_error_mm"].values()) and base["psd_euclidean_error"] > 0
    # stored as JSON (no NaN) and read back; the rig did not follow it: never at the mark
    stored = heldout.evaluation(tmp_path, "policy.zip", evaluator=evaluation.Evaluator(seconds=1.0))
    assert {**stored, "policy": "full-current"} == json.loads(json.dumps(result, allow_nan=False))
    point = heldout._point(stored)
    assert not point["followed"] and not heldout.reached(point, 0.0)
    # the command says so on the console and in its JSON, then exit status 3 (as a road
    # run's end-stop contact), one line on stderr naming the run; --allow-faults exits 0
    path = tmp_path / "evaluate.json"
    argv = ["evaluate", "--policy", "full-current", "--seconds", "1", "--quiet", "--json", str(path),
            "--plot-dir", str(tmp_path)]
    assert cli.main(argv) == cli.EXIT_END_STOP
    captured = capsys.readouterr()
    assert (tmp_path / "evaluate_none_default_35mph_errors.png").is_file()  # the ended run drawn to its end
    out = captured.out
    assert f"ended early, the rig could not follow: residual: stroke after {ended['steps']} steps" in out
    assert captured.err == (f"roadsim evaluate: ended early (residual: stroke after {ended['steps']} steps): the rig "
                            "could not follow the drive; --allow-faults to exit 0\n")
    assert json.loads(path.read_text())["residual"] == ended
    assert cli.main(argv + ["--allow-faults"]) == 0 and capsys.readouterr().err == ""
    # a sweep of the evaluate target says the same of its case and exits 3 as well
    spec = tmp_path / "ended.toml"
    spec.write_text('name = "ended"\ntarget = "evaluate"\n[grid]\npolicy = ["full-current"]\nseconds = [1.0]\n')
    sweep = ["sweep", str(spec), "--serial", "--out", str(tmp_path / "sweep")]
    assert cli.main(sweep) == cli.EXIT_END_STOP
    line = capsys.readouterr().err.rsplit("\r", 1)[-1].splitlines()[-1]  # after the progress bar
    assert line.startswith("roadsim sweep: ended early (case ") and f"residual: stroke after {ended['steps']} steps" in line
    assert cli.main(sweep + ["--allow-faults"]) == 0


def test_a_policys_metrics_do_not_depend_on_the_base_run_ending_early(monkeypatch):
    # the same policy's run (its row is the single env's run bit for bit), with the base
    # loop's run cut short at 0.2 s: the policy's run is compared with the bus on the road
    # over all of it, so its metrics are the same numbers
    config = {"base": "pid_dp", "algo": "sac", "env": {}}
    monkeypatch.setattr(evaluation, "load", lambda spec, checkpoint="policy.zip": (ConstantPolicy(0.5), config))
    whole, _ = evaluation.Evaluator(seconds=1.0)("constant")
    run_rows = evaluation.run_rows

    def base_cut_short(venv, policies, progress=False, desc=""):
        return [{**r, "error_m": r["error_m"][:100], "sprung_g": r["sprung_g"][:100], "termination_reason": "stroke"}
                if p is None else r for r, p in zip(run_rows(venv, policies, progress, desc), policies)]

    monkeypatch.setattr(evaluation, "run_rows", base_cut_short)
    cut, runs = evaluation.Evaluator(seconds=1.0)("constant")
    assert len(runs["base"]["error_m"]) == 100 and len(runs["residual"]["error_m"]) == 500
    assert cut["residual"] == whole["residual"] and whole["residual"]["psd_euclidean_error"] > 0
    assert cut["base"]["psd_euclidean_error"] is None and "base: the run ended (stroke) after 100 steps" in (
        cut["position_error_reduction_pct_reason"])


def test_the_training_study_lists_a_checkpoint_whose_held_out_run_ended_with_its_reason(monkeypatch, tmp_path,
                                                                                        capsys):
    from roadsim.experiments import training_study
    from roadsim.train import heldout

    # a run folder of two checkpoints, open loop (base "none"): step 0 the zero residual,
    # step 300 (also the kept policy) a full current that ends in the end stops at once;
    # their held-out evaluations stored, so the study reads them back
    run = tmp_path / "run"
    (run / "eval").mkdir(parents=True)
    np.savez(run / "eval" / "evaluations.npz", timesteps=np.array([0, 300]), results=np.array([[-1.0], [-2.0]]),
             wall_s=np.array([0.0, 60.0]), cpu_s=np.array([0.0, 60.0]))
    config = {"base": "none", "algo": "sac", "backend": "sb3", "utd": 1.0, "n_envs": 2, "hyperparameters": {},
              "timesteps": 300, "wall_s": 70.0, "validation_base_reward": -1.0, "env": {},
              "policy": {"kept": "best", "step": 300}}
    (run / "config.json").write_text(json.dumps(config))
    actions = {"checkpoints/policy_0_steps.zip": 0.0, "checkpoints/policy_300_steps.zip": 1.0, "policy.zip": 1.0}
    monkeypatch.setattr(evaluation, "load", lambda spec, checkpoint: (ConstantPolicy(actions[checkpoint]), config))
    evaluator = evaluation.Evaluator(seconds=1.0)
    for checkpoint in actions:
        heldout.evaluation(run, checkpoint, evaluator=evaluator)
    result = training_study.run(training_study.Settings(runs=(str(run),), seconds=1.0), False)
    row = result["runs"][0]
    assert [(c["step"], c["followed"], c["termination_reason"], c["base_termination_reason"])
            for c in row["checkpoints"]] == [(0, True, None, None), (300, False, "stroke", None)]
    assert row["kept_termination_reason"] == "stroke" and row["kept_base_termination_reason"] is None
    assert row["steps_to_target"] is None and row["not_followed_steps"] == [300]
    assert ("the rig could not follow the held-out run of checkpoint(s) 300 (residual stroke), the kept policy "
            "(residual stroke) to the end") in training_study.table(result)
    json.dumps(dict(result), allow_nan=False)
    # every null of the ended run with its reason beside (the JSON's rule)
    ended = row["checkpoints"][1]
    assert ended["reduction_pct"] == dict.fromkeys(ended["reduction_pct"]) and "reduction_pct_reason" not in (
        row["checkpoints"][0])
    for key, reason in (("kept_reduction_pct", "residual: the run ended (stroke)"),
                        ("kept_error_mm", "the run ended (stroke)")):
        assert set(row[key].values()) == {None} and row[f"{key}_reason"].startswith(reason), key
    assert ended["reduction_pct_reason"] == row["kept_reduction_pct_reason"]
    assert None not in row["base_error_mm"].values() and "base_error_mm_reason" not in row
    # the command: the JSON written, then exit status 3 naming the runs that ended early
    from roadsim import cli

    path = tmp_path / "study.json"
    argv = ["experiment", "training-study", "--runs", str(run), "--seconds", "1", "--quiet", "--json", str(path)]
    assert cli.main(argv) == cli.EXIT_END_STOP
    assert json.loads(path.read_text())["runs"][0]["not_followed_steps"] == [300]
    assert capsys.readouterr().err == (f"roadsim experiment training-study: ended early ({run} step 300: residual stroke; {run} kept "
                                       "policy: residual stroke): the rig could not follow the drive; --allow-faults "
                                       "to exit 0\n")
    assert cli.main(argv + ["--allow-faults"]) == 0
    training_study.plots(result, tmp_path)  # the ended run has no metrics: no point, the rest drawn
    assert (tmp_path / "training_study.png").is_file()


def test_the_held_out_store_writes_each_evaluation_whole_or_not_at_all(monkeypatch, tmp_path):
    import pathlib

    from roadsim.train import heldout

    settings = {"road": "default", "speed_mph": 35.0, "seconds": 1.0}
    heldout._store(tmp_path, "policy.zip", settings, {"x": 1.0})
    path = heldout._stored(tmp_path, "policy.zip", settings)
    before = path.read_bytes()

    def cut_short(self, data, *args, **kwargs):  # a write stopped halfway (the process killed, a full disk)
        with open(self, "wb" if isinstance(data, bytes) else "w") as f:
            f.write(data[:len(data) // 2])
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pathlib.Path, "write_bytes", cut_short)
    monkeypatch.setattr(pathlib.Path, "write_text", cut_short)
    with pytest.raises(OSError, match="No space left"):
        heldout._store(tmp_path, "policy.zip", settings, {"x": 2.0})
    # the stored evaluation as it was, readable, and no temporary file left beside it
    assert path.read_bytes() == before and json.loads(before)["result"] == {"x": 1.0}
    assert list(path.parent.iterdir()) == [path]


def test_train_settings_refuse_what_roadsim_train_refuses_in_one_line(tmp_path, capsys):
    from roadsim import cli
    from roadsim.commands.protocol import settings_from
    from roadsim.experiments import sweep
    from roadsim.train.settings import TrainSettings

    # 0.3 gradient steps per transition at 8 simulations is 2.4 per vector step: 2/8 or 3/8 the nearest
    bad = {"utd": (0.3, "utd = 0.3; allowed: k / n_envs or 1 / (k n_envs), k an integer >= 1 (n_envs = 8; "
                        "nearest: 0.25 or 0.375)"),
           "timesteps": (0, "timesteps = 0; allowed: an integer >= 1"),
           "n_envs": (0, "n_envs = 0; allowed: an integer >= 1 and <= 1024"),
           "eval_every": (-5, "eval_every = -5; allowed: an integer >= 1"),
           "algo": ("ppo2", "algo = 'ppo2' with backend = 'sb3'; allowed: sac, td3, ppo"),
           "base": ("lqr", "base = 'lqr'; allowed: pid_dp, nlc, nlc_valve")}
    for name, (value, message) in bad.items():
        with pytest.raises(ValueError) as refused:
            TrainSettings(**{"base": "pid_dp", "timesteps": 100, name: value})
        assert str(refused.value).startswith(message), str(refused.value)
    # a sweep of train cases is refused when its spec is made, before any case runs
    with pytest.raises(ValueError, match="utd = 0.3; allowed"):
        sweep.Spec.from_dict({"name": "t", "target": "train", "grid": {"seed": [0, 1]},
                              "settings": {"base": "pid_dp", "timesteps": 100, "utd": 0.3}})
    # the command's options are the settings' fields, with their defaults
    args = cli.build_parser().parse_args(["train", "--base", "nlc", "--timesteps", "100", "--out", str(tmp_path)])
    assert settings_from(args, TrainSettings) == TrainSettings(base="nlc", timesteps=100)
    assert cli.main(["train", "--base", "nlc", "--timesteps", "100", "--out", str(tmp_path), "--n-envs", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "roadsim train: --n-envs = 0; allowed: an integer >= 1 and <= 1024" and not any(tmp_path.iterdir())


def test_a_run_too_short_for_its_metrics_is_refused_before_it_runs_and_null_after(monkeypatch, tmp_path, capsys):
    from scipy import signal

    from roadsim import cli
    from roadsim.roads.road_profile import WHEELS
    from roadsim.experiments import training_study
    from roadsim.train import heldout

    period = 0.002  # 500 Hz
    # Welch's frequencies are k fs / nperseg: a segment of 9 samples at 500 Hz has none in
    # (0, 50] Hz, one of 10 has 50 Hz; the metrics skip 0.5 s = 250 steps first
    bins = {n: signal.welch(np.random.default_rng(0).normal(size=n), fs=1 / period, nperseg=n)[0] for n in (9, 10)}
    assert not np.any((bins[9] > 0) & (bins[9] <= 50)) and np.any((bins[10] > 0) & (bins[10] <= 50))
    assert evaluation.least_steps(period) == 250 + 10
    # 0.501 s is floor(250.5) = 250 agent steps, all skipped: refused before any run, one line
    config = {"base": "none", "algo": "sac", "env": {}}
    monkeypatch.setattr(evaluation, "load", lambda spec, checkpoint="policy.zip": (ConstantPolicy(0.0), config))
    with pytest.raises(ValueError, match=r"^seconds = 0.501: 250 agent steps \(0.5 s at 2 ms\); the metrics need at "
                                         r"least 260: .*allowed: at least 0.52 s"):
        evaluation.Evaluator(seconds=0.501)("zero")
    assert cli.main(["evaluate", "--policy", "zero", "--seconds", "0.501", "--quiet"]) == 2
    assert capsys.readouterr().err.startswith("roadsim evaluate: seconds = 0.501: 250 agent steps")
    # the training study refuses it for every run before any evaluation (its agent rate)
    run = tmp_path / "run"
    (run / "eval").mkdir(parents=True)
    (run / "checkpoints").mkdir()
    (run / "config.json").write_text(json.dumps({**config, "env": {"agent_rate_hz": 1000.0}}))
    np.savez(run / "eval" / "evaluations.npz", timesteps=np.array([0]), results=np.array([[-1.0]]))
    with pytest.raises(ValueError, match=r"^seconds = 0.509: 509 agent steps \(0.509 s at 1 ms\); the metrics need "
                                         r"at least 520"):
        training_study.run(training_study.Settings(runs=(str(run),), seconds=0.509), False)
    # a run that measured too few steps without ending (a short road) is null, worded so,
    # and never at the mark (no comparison of None)
    rng = np.random.default_rng(1)
    short = {"error_m": rng.normal(size=(255, 4)), "sprung_g": rng.normal(size=255), "period_s": period,
             "termination_reason": None, "posts": WHEELS}
    metrics = evaluation._metrics(short, rng.normal(size=300))
    assert metrics["euclidean_position_error_mm"] == dict.fromkeys(WHEELS) and metrics["psd_euclidean_error"] is None
    assert metrics["psd_euclidean_error_reason"].startswith("the run: 255 agent steps (0.51 s at 2 ms)")
    assert evaluation._metrics({**short, "error_m": short["error_m"][:4].repeat(65, 0)[:260],
                                "sprung_g": rng.normal(size=260)}, rng.normal(size=300))["psd_euclidean_error"] > 0
    result = {"position_error_reduction_pct": dict.fromkeys(WHEELS), "position_error_reduction_pct_reason": "short",
              "base": metrics, "residual": metrics}
    point = heldout._point(result)
    assert point["followed"] and point["reduction_pct_reason"] == "short" and not heldout.reached(point, 0.0)


def test_a_run_that_diverged_has_null_metrics_with_the_reason_and_is_stored(monkeypatch, tmp_path):
    from roadsim.roads.road_profile import WHEELS
    from roadsim.train import heldout

    # the env computes the last step's error before it terminates non_finite: that row is NaN
    config = {"base": "pid_dp", "algo": "sac", "env": {}}
    monkeypatch.setattr(evaluation, "load", lambda spec, checkpoint="policy.zip": (ConstantPolicy(0.0), config))
    run_rows = evaluation.run_rows

    def diverged(venv, policies, progress=False, desc=""):
        rows = run_rows(venv, policies, progress, desc)
        cut = rows[-1]["error_m"][:300].copy()
        cut[-1] = np.nan
        return rows[:-1] + [{**rows[-1], "error_m": cut, "sprung_g": rows[-1]["sprung_g"][:300],
                             "termination_reason": "non_finite"}]

    monkeypatch.setattr(evaluation, "run_rows", diverged)
    evaluator = evaluation.Evaluator(seconds=0.7)
    result, _ = evaluator("zero")
    ended = result["residual"]
    assert ended["euclidean_position_error_mm"] == dict.fromkeys(WHEELS) and ended["psd_euclidean_error"] is None
    assert ended["psd_euclidean_error_reason"] == ("the run ended (non_finite) after 300 steps: its samples are not "
                                                   "finite from step 300: not a number to compare")
    assert result["position_error_reduction_pct"] == dict.fromkeys(WHEELS)
    assert result["position_error_reduction_pct_reason"].startswith("residual: the run ended (non_finite)")
    assert all(v > 0 for v in result["base"]["euclidean_position_error_mm"].values())
    stored = heldout.evaluation(tmp_path, "policy.zip", evaluator=evaluator)  # JSON: no NaN
    assert not heldout.reached(heldout._point(stored), 0.0)


def test_a_mismatch_that_changes_nothing_has_no_recovery_and_says_why(monkeypatch):
    from roadsim.roads.road_profile import WHEELS

    # a plant "mismatch" of 0 % is the nominal plant: the base loop's error the same on both
    config = {"base": "pid_dp", "algo": "sac", "env": {"plant": {"bulk_modulus": 0.0}}}
    monkeypatch.setattr(evaluation, "load", lambda spec, checkpoint="policy.zip": (ConstantPolicy(0.2), config))
    result, _ = evaluation.Evaluator(seconds=0.6)("constant")
    err, nominal = result["base"]["euclidean_position_error_mm"], result["base_nominal_plant"]["euclidean_position_error_mm"]
    assert err == nominal and result["residual"]["euclidean_position_error_mm"] != err
    assert result["mismatch_recovery_pct"] == dict.fromkeys(WHEELS)
    assert result["mismatch_recovery_pct_reason"] == (", ".join(
        f"{w}: the base loop's error is {err[w]:.6g} mm on both plants" for w in WHEELS)
        + ": the mismatch raised nothing to recover")


def test_bad_train_settings_are_refused_before_the_run_folder_is_touched(tmp_path, capsys):
    from roadsim import cli
    from roadsim.train.settings import TrainSettings

    bad = {"agent_rate_hz": (0.0, "agent_rate_hz = 0; allowed: a finite number > 0 and <= 5000 [Hz]"),
           "residual_fraction": (-1.0, "residual_fraction = -1; allowed: a finite number > 0 and <= 1"),
           "tracking_scale_mm": (0.0, "tracking_scale_mm = 0; allowed: a finite number > 0 and <= 1000 [mm]"),
           "minutes": (0.0, "minutes = 0; allowed: a finite number > 0 and <= 525600 [min]"),
           "seed": (-1, "seed = -1; allowed: an integer >= 0")}
    stored = tmp_path / "heldout" / "default_35mph_whole" / "policy.json"
    stored.parent.mkdir(parents=True)
    stored.write_text("{}")
    for name, (value, message) in bad.items():
        with pytest.raises(ValueError) as refused:
            TrainSettings(base="pid_dp", timesteps=100, **{name: value})
        assert str(refused.value).startswith(message), str(refused.value)
        with pytest.raises(ValueError, match=f"^{name} = "):
            residual.train("pid_dp", "sac", 100, tmp_path, progress=False, **{name: value})
        option = "--" + name.replace("_", "-")
        assert cli.main(["train", "--base", "pid_dp", "--timesteps", "100", "--out", str(tmp_path), option,
                         str(value)]) == 2
        assert capsys.readouterr().err.startswith(f"roadsim train: --{message.replace('_', '-')}")
        # the earlier run's stored held-out evaluation kept, no folder made
        assert stored.read_text() == "{}" and sorted(p.name for p in tmp_path.iterdir()) == ["heldout"], name
    # --seed with --seeds would be dropped, --serial or --address without it ignored
    for extra, message in ((["--seed", "1", "--seeds", "0", "2"], "--seed = 1 with --seeds 0 2; allowed: one of them"),
                           (["--serial"], "--serial without --seeds; allowed: with --seeds only"),
                           (["--address", "ray://x:1"], "--address without --seeds; allowed: with --seeds only")):
        assert cli.main(["train", "--base", "pid_dp", "--timesteps", "100", "--out", str(tmp_path)] + extra) == 2
        assert capsys.readouterr().err.startswith(f"roadsim train: {message}")


def test_a_stopped_save_leaves_the_old_checkpoint_and_log(monkeypatch, tmp_path):
    import pathlib

    from stable_baselines3 import SAC

    model = SAC("MlpPolicy", FourPostEnv(controller="pid_dp", episode_length=0.1), seed=0, device="cpu",
                policy_kwargs={"net_arch": [8]})
    checkpoint, log = tmp_path / "policy_0_steps.zip", tmp_path / "evaluations.npz"
    residual.save_whole(checkpoint, model.save)
    residual.save_whole(log, lambda f: np.savez(f, timesteps=np.array([0])))
    before = {path: path.read_bytes() for path in (checkpoint, log)}
    assert SAC.load(checkpoint, device="cpu").policy.state_dict().keys() == model.policy.state_dict().keys()

    def cut_short(self, data, *args, **kwargs):  # a write stopped halfway (the process killed, a full disk)
        with open(self, "wb") as f:
            f.write(data[:len(data) // 2])
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pathlib.Path, "write_bytes", cut_short)
    with pytest.raises(OSError, match="No space left"):
        residual.save_whole(checkpoint, model.save)
    with pytest.raises(OSError, match="No space left"):
        residual.save_whole(log, lambda f: np.savez(f, timesteps=np.array([0, 300])))
    assert {path: path.read_bytes() for path in (checkpoint, log)} == before
    assert np.load(log)["timesteps"].tolist() == [0] and sorted(tmp_path.iterdir()) == sorted(before)


def test_evaluates_options_are_its_settings_fields():
    from roadsim import cli
    from roadsim.commands.protocol import settings_from
    from roadsim.train.settings import EvaluateSettings

    args = cli.build_parser().parse_args(["evaluate", "--policy", "bundled:pid_dp"])
    assert settings_from(args, EvaluateSettings) == EvaluateSettings(policy="bundled:pid_dp")
    args = cli.build_parser().parse_args(["evaluate", "--policy", "p", "--base", "nlc_valve", "--seconds", "2"])
    assert settings_from(args, EvaluateSettings) == EvaluateSettings(policy="p", base="nlc_valve", seconds=2.0)


@pytest.mark.parametrize("bad, message", [
    ({"seconds": [0.0]}, r"seconds = 0; allowed: a finite number > 0 and <= 86400 \[s\]"),
    ({"speed_mph": [500.0]}, r"speed_mph = 500; allowed: a finite number >= 1 and <= 150 \[mph\]"),
    ({"road": ["iso8608:B"]}, "road = 'iso8608:B'; allowed: 'default' or a profile file"),
])
def test_a_sweep_of_evaluate_cases_is_refused_when_its_spec_is_made(bad, message):
    # no case run: every case's settings checked as the spec is made, as roadsim evaluate's
    from roadsim.experiments import sweep

    with pytest.raises(ValueError, match="^" + message):
        sweep.Spec.from_dict({"name": "e", "target": "evaluate", "grid": {"policy": ["bundled:pid_dp"], **bad}})


def test_a_policy_is_evaluated_on_another_rig_file_and_vehicle_of_its_posts():
    """``evaluate --rig``/``--vehicle``: the bundled bus policy on the twin-valve rig (the
    record says so, and the base loop's errors change: the valves' gain doubled, Eq 3.39)
    and on the car (its four posts); a truck (six posts) is refused naming both vehicles."""
    from roadsim.assets import ASSETS_DIR

    twin = str(ASSETS_DIR / "rigs" / "twin_valve.toml")
    nominal = evaluation.evaluate("bundled:pid_dp", seconds=1.5)
    on_twin = evaluation.evaluate("bundled:pid_dp", seconds=1.5, rig=twin)
    assert on_twin["rig_file"] == twin and "rig_file" not in nominal
    assert on_twin["base"]["euclidean_position_error_mm"] != nominal["base"]["euclidean_position_error_mm"]
    car = evaluation.evaluate("bundled:pid_dp", seconds=1.5, vehicle="car")
    assert car["vehicle"] == "car" and tuple(car["base"]["euclidean_position_error_mm"]) == ("FL", "FR", "RR", "RL")
    with pytest.raises(ValueError, match=r"vehicle = 'truck3': posts FL FR ML MR RL RR; allowed: a vehicle of as "
                                         r"many posts as the policy's 'bus'"):
        evaluation.evaluate("bundled:pid_dp", seconds=1.5, vehicle="truck3")
