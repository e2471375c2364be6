"""Training a residual policy with stable-baselines3 (SAC, TD3 or PPO), on PyTorch or on JAX (sbx).

The agent adds a residual current to the base loop (``pid_dp``, ``nlc`` or ``nlc_valve``) of each post of
the batched four-poster (``envs/sb3.py``), at the agent rate (500 Hz by default; up to the
loops' 5 kHz) with up to ``residual_fraction`` of i_max. Training roads are ISO 8608 classes A-C with
random seeds and speeds 20-60 mph (``TRAIN_ENV``); the reward counts each post's error
relative to the base loop's own rms error on training roads (``base_error_scale``); the
bundled IRI-170 road is never trained on nor selected on: evaluation runs on a fixed validation road (class B,
seed 1, 35 mph, 4 s) before training (step 0: the base loop, the output layer being zero),
every ``eval_every`` steps (default a tenth of the run) and at the end, always;
``policy.zip`` is the policy that did best there (the last one is ``last_policy.zip``; the
choice and its step are in ``config.json["policy"]``), and the final evaluation
(``evaluation.py``) runs on the bundled road. Each evaluation logs the validation reward,
each post's plate error [mm] and the residual's rms action and current [mA] to the CSV and
TensorBoard logs (``validation/...``), as the training episodes' plate errors and the
residual's effort are (``rollout/...``). Optional: randomization of beta_e, C_v, C_L and friction
per episode within the Ch. 4 ranges (beta_e +-40 %, C_v +-16 %, C_L +-200 %, friction
+-100 %; the controllers keep the nominal values), and a fixed plant mismatch (beta_e
-50 %, C_v +15 %). The policy's output layer starts at zero, so training starts from the
base loop exactly (residual RL practice). Writes ``policy.zip``, ``config.json``, CSV and
TensorBoard logs, a checkpoint per evaluation, the evaluations (``eval/evaluations.npz``)
and the learning curve (PNG and SVG) to DIR.
"""

from __future__ import annotations

import io
import json
import math
import pathlib
import shutil
import time

import numpy as np

from roadsim.assets.catalog import DEFAULT_VEHICLE
from roadsim.controllers import kinds
from roadsim.envs import tasks
from roadsim.files import write_whole
from roadsim.hydraulics.uncertainty import MISMATCH, THESIS_RANGES

ALGOS = ("sac", "td3", "ppo")
UTD_TOLERANCE = 1e-9  # relative: a utd within it of k / n_envs or 1 / (k n_envs) is that ratio (float rounding)
BACKENDS = {"sb3": ALGOS, "sbx": ("sac",)}  # the library: its algorithms offered here
BASES = kinds.NAMES
TRAIN_ENV = tasks.TRAINING_EPISODES  # the benchmark tasks' training episodes too
VALIDATION_ENV = {"road": "iso8608:B", "speed_mph": 35.0, "episode_length": 4.0}
VALIDATION_SEED = 1  # one fixed class-B road: periodic evaluation and the kept policy
HYPERPARAMETERS = {
    "sac": {"learning_rate": 3e-4, "buffer_size": 300_000, "batch_size": 256, "gamma": 0.95, "tau": 0.01,
            "train_freq": 1, "gradient_steps": 2, "learning_starts": 2000, "policy_kwargs": {"net_arch": [128, 128]}},
    "td3": {"learning_rate": 3e-4, "buffer_size": 300_000, "batch_size": 256, "gamma": 0.95, "tau": 0.01,
            "train_freq": 1, "gradient_steps": 2, "learning_starts": 2000, "policy_kwargs": {"net_arch": [128, 128]}},
    "ppo": {"learning_rate": 3e-4, "n_steps": 512, "batch_size": 512, "gamma": 0.95, "gae_lambda": 0.9,
            "n_epochs": 5, "policy_kwargs": {"net_arch": [128, 128]}},
}


def env_kwargs(base: str, *, randomize: bool = False, mismatch: bool = False, agent_rate_hz: float = 500.0,
               residual_fraction: float = 0.1, vehicle: str = DEFAULT_VEHICLE, rig: str | None = None,
               task: str | None = None) -> dict:
    """The environment arguments of a training run (without road and speed; ``vehicle``
    and the rig file ``rig`` only where they are not the defaults, the bus on the setup's
    rig, so the bus's configs stay as they were). A benchmark ``task`` (``envs.tasks``)
    sets the base loop, plant, vehicle and sensing itself: ``base`` must be its base loop,
    ``randomize``, ``mismatch``, ``vehicle`` and ``rig`` left at their defaults (a ValueError
    naming the one given)."""
    if base not in BASES:
        raise ValueError(f"base = {base!r}; allowed: {', '.join(BASES)}")
    if task is not None:
        spec = tasks.task(task)
        given = [f"{k} = {v!r}" for k, v, default in (("base", base, spec.kwargs()["controller"]),
                                                     ("randomize", randomize, False), ("mismatch", mismatch, False),
                                                     ("vehicle", vehicle, DEFAULT_VEHICLE), ("rig", rig, None))
                 if v != default]
        if given:
            raise ValueError(f"{given[0]} with task = {task!r}; allowed: the task's own (base "
                             f"{spec.kwargs()['controller']!r}, plant and vehicle set by the task)")
        own = {k: v for k, v in spec.kwargs().items() if k not in TRAIN_ENV}
        return {**own, "agent_rate_hz": agent_rate_hz, "residual_fraction": residual_fraction}
    kwargs = {"controller": base, "agent_rate_hz": agent_rate_hz, "residual_fraction": residual_fraction}
    if vehicle != DEFAULT_VEHICLE:
        kwargs["vehicle"] = vehicle
    if rig is not None:
        kwargs["rig_file"] = rig
    if randomize:
        kwargs["randomize"] = dict(THESIS_RANGES)
    if mismatch:
        kwargs["plant"] = dict(MISMATCH)
    return kwargs


def base_error_scale(kwargs: dict, episodes: int = 4, seconds: float = 2.0) -> list[float]:
    """Each post's rms tracking error [mm] of the base loop alone on training roads
    (``TRAIN_ENV``, seeds 10000 + k): the reward's per-post scale, so that every post's
    error counts relative to what the base loop achieves there (the front PID+Delta p
    posts track ~4x better than the rear ones and would otherwise hardly count)."""
    from roadsim.envs.rig_env import FourPostEnv

    env_args = {k: v for k, v in kwargs.items() if k != "randomize"}
    env = FourPostEnv(**{**TRAIN_ENV, "episode_length": seconds}, **env_args)
    squares, count = np.zeros(env.config.n_posts), 0
    for k in range(episodes):
        env.reset(seed=10_000 + k)
        while True:
            _, _, terminated, truncated, _ = env.step(np.zeros(env.config.n_posts))
            squares += env.task.last_error[0] ** 2
            count += 1
            if terminated or truncated:
                break
    return [float(v) for v in 1e3 * np.sqrt(squares / count)]


def validation_base_reward(kwargs: dict) -> float:
    """Episode reward of the base loop alone (zero residual) on the validation road: the
    level the learning curve starts from."""
    from roadsim.envs.sb3 import RigSB3VecEnv

    env = RigSB3VecEnv.make(1, seed=VALIDATION_SEED, **VALIDATION_ENV,
                            **{k: v for k, v in kwargs.items() if k != "randomize" and k not in VALIDATION_ENV})
    env.reset()
    total = 0.0
    while True:
        _, reward, done, _ = env.step(np.zeros((1, env.action_space.shape[0])))
        total += float(reward[0])
        if done[0]:
            return total


def zero_output_layer(model, exploration_std: float = 0.1) -> None:
    """Sets the policy's action output (mean) layer to zero: the residual starts at 0; a
    SAC policy's log-std layer starts at log(exploration_std) for every state. sbx
    policies (flax parameters) through ``_zero_output_layer_flax``."""
    import torch

    policy = model.policy
    if hasattr(policy, "actor_state"):
        _zero_output_layer_flax(policy, exploration_std)
        return
    layers = []
    log_std = getattr(getattr(policy, "actor", None), "log_std", None)
    if isinstance(log_std, torch.nn.Linear):
        with torch.no_grad():
            log_std.weight.zero_()
            log_std.bias.fill_(float(np.log(exploration_std)))
    if hasattr(policy, "actor") and hasattr(policy.actor, "mu"):  # SAC, TD3
        actors = [policy.actor] + ([policy.actor_target] if getattr(policy, "actor_target", None) is not None else [])
        for actor in actors:  # the mean head: a Linear, or the last Linear of a Sequential
            mu = actor.mu
            linear = [mu] if isinstance(mu, torch.nn.Linear) else [m for m in mu if isinstance(m, torch.nn.Linear)]
            layers.append(linear[-1])
    elif hasattr(policy, "action_net"):  # PPO
        layers.append(policy.action_net)
    if not layers:
        raise ValueError(f"no action output layer found in {type(policy).__name__}")
    with torch.no_grad():
        for layer in layers:
            layer.weight.zero_()
            layer.bias.zero_()


def _zero_output_layer_flax(policy, exploration_std: float) -> None:
    """sbx's SAC actor (``sbx.common.policies.SquashedGaussianActor``): its last two Dense
    layers are the mean and the log-std heads, made 0 and log(exploration_std)."""
    import jax.numpy as jnp

    params = policy.actor_state.params["params"]
    mean, log_std = sorted(params, key=lambda name: int(name.rsplit("_", 1)[1]))[-2:]
    heads = {mean: {k: jnp.zeros_like(v) for k, v in params[mean].items()},
             log_std: {"kernel": jnp.zeros_like(params[log_std]["kernel"]),
                       "bias": jnp.full_like(params[log_std]["bias"], np.log(exploration_std))}}
    policy.actor_state = policy.actor_state.replace(params={"params": {**params, **heads}})


def algorithm_class(algo: str, backend: str = "sb3"):
    """The learner class of ``algo`` in ``backend``: stable-baselines3 (PyTorch) or sbx
    (its JAX build, extra ``sbx``; SAC only here). XLA's CPU threads are left as JAX makes
    them: ``XLA_FLAGS`` "--xla_cpu_multi_thread_eigen=false" (with or without TensorFlow's
    "intra_op_parallelism_threads=1", which is no XLA flag) changed neither the threads of
    a jitted MLP update loop (21 in jax 0.10.2) nor its CPU time per wall second (1.08-1.09
    against 1.09 without flags; 2-core machine, loaded), so none is set."""
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}; allowed: {', '.join(BACKENDS)}")
    if algo not in BACKENDS[backend]:
        raise ValueError(f"algo = {algo!r} with backend = {backend!r}; allowed: {', '.join(BACKENDS[backend])}")
    if backend == "sbx":
        try:
            import sbx
        except ImportError as e:
            raise ImportError(f"backend = 'sbx' needs sbx-rl (pip install 'roadsim[sbx]'): {e}") from None
        return {"sac": sbx.SAC}[algo]
    from stable_baselines3 import PPO, SAC, TD3

    return {"sac": SAC, "td3": TD3, "ppo": PPO}[algo]


def update_schedule(algo: str, n_envs: int, utd: float | None = None) -> dict:
    """The off-policy learner's ``train_freq`` (vector steps between updates) and
    ``gradient_steps`` (per update) for an update-to-data ratio ``utd``: gradient steps per
    collected transition, all simulations counted, utd = gradient_steps / (train_freq
    n_envs). Default (None): ``HYPERPARAMETERS`` (2 per vector step, utd 0.25 at 8
    simulations). A utd is one of k / n_envs (one update each vector step, k gradient steps)
    or 1 / (k n_envs) (one gradient step every k vector steps), k a positive integer, to
    ``UTD_TOLERANCE`` (anything else, a bool or a non-finite value is a ValueError naming
    the nearest allowed ratios). PPO
    has no such ratio (its updates follow its rollouts: ``n_epochs`` passes over
    ``n_steps`` x n_envs transitions in batches of ``batch_size``)."""
    defaults = HYPERPARAMETERS[algo]
    if utd is None:
        return {k: defaults[k] for k in ("train_freq", "gradient_steps") if k in defaults}
    if algo == "ppo":
        raise ValueError(f"utd = {utd!r} with algo = 'ppo'; allowed: utd with sac or td3 only")
    allowed = f"allowed: k / n_envs or 1 / (k n_envs), k an integer >= 1 (n_envs = {n_envs}"
    if isinstance(utd, bool) or not isinstance(utd, (int, float)) or not (math.isfinite(utd) and utd > 0):
        raise ValueError(f"utd = {utd!r}; {allowed}: {1 / n_envs:.12g}, {2 / n_envs:.12g}, ... or "
                         f"{1 / (2 * n_envs):.12g}, {1 / (4 * n_envs):.12g}, ...)")
    per_step = utd * n_envs  # gradient steps per vector step
    many = per_step >= 1  # k gradient steps each vector step, else one every k vector steps
    k = per_step if many else 1 / per_step
    if abs(k - round(k)) > UTD_TOLERANCE * k:
        near = [c for c in (math.floor(k), math.ceil(k)) if c >= 1]
        raise ValueError(f"utd = {utd!r}; {allowed}; nearest: "
                         f"{' or '.join(f'{(c if many else 1 / c) / n_envs:.12g}' for c in near)})")
    return {"train_freq": 1, "gradient_steps": round(k)} if many else {"train_freq": round(k), "gradient_steps": 1}


def utd_ratio(hyperparameters: dict, n_envs: int) -> float | None:
    """Gradient steps per collected transition of an off-policy run's ``hyperparameters``
    (``update_schedule``); None for PPO."""
    if "gradient_steps" not in hyperparameters:
        return None
    return hyperparameters["gradient_steps"] / (hyperparameters["train_freq"] * n_envs)


def eval_interval(timesteps: int, n_envs: int, eval_every: int | None = None) -> int:
    """Environment steps between validations: ``eval_every``, by default a tenth of
    ``timesteps`` (at least one batched step, ``n_envs``)."""
    if eval_every is None:
        return max(n_envs, timesteps // 10)
    if not (isinstance(eval_every, int) and eval_every > 0):
        raise ValueError(f"eval_every = {eval_every!r}; allowed: an integer > 0 (default: timesteps / 10)")
    return eval_every


def validate(model, env, scale_a: float) -> dict:
    """One deterministic episode of ``model`` on the validation ``env`` (``RigSB3VecEnv``,
    one simulation, fixed seed): its reward, each post's plate error [mm] (Eq 5.15 over
    the episode), the residual's rms action and rms current [mA] (``scale_a``: A per unit)."""
    obs = env.reset()
    total, squares, count = 0.0, 0.0, 0
    while True:
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, done, infos = env.step(action)
        total += float(reward[0])
        squares += float(np.mean(np.clip(action, -1, 1) ** 2))
        count += 1
        if done[0]:
            rms = float(np.sqrt(squares / count))
            return {"reward": total, "plate_error_mm": infos[0]["euclidean_position_error_mm"],
                    "residual_rms": rms, "residual_rms_ma": 1e3 * scale_a * rms}


def _callbacks(out, eval_env, eval_every: int, n_envs: int, scale_a: float, start: tuple[float, float],
               minutes):
    """The training's callbacks: the validation (step 0, every ``eval_every`` steps, the
    end; best policy, checkpoints, ``eval/evaluations.npz``, logs), the training episodes'
    plate errors and effort in the logs, and the wall clock."""
    from stable_baselines3.common.callbacks import BaseCallback

    out = pathlib.Path(out)

    class Validation(BaseCallback):
        def __init__(self):
            super().__init__()
            self.steps, self.results, self.errors, self.effort, self.wall, self.cpu = [], [], [], [], [], []
            self.best = (-np.inf, 0)
            self.next = 0

        def _evaluate(self):
            step = int(self.model.num_timesteps)
            if self.steps and self.steps[-1] == step:
                return
            self.wall.append(time.perf_counter() - start[0])  # when the policy was reached [s]
            self.cpu.append(time.process_time() - start[1])  # this process's CPU time by then [s]
            r = validate(self.model, eval_env, scale_a)
            self.steps.append(step)
            self.results.append([r["reward"]])
            self.errors.append(list(r["plate_error_mm"].values()))
            self.effort.append(r["residual_rms_ma"])
            self.logger.record("validation/reward", r["reward"])
            for post, e in r["plate_error_mm"].items():
                self.logger.record(f"validation/plate_error_mm_{post}", e)
            self.logger.record("validation/residual_rms", r["residual_rms"])
            self.logger.record("validation/residual_rms_ma", r["residual_rms_ma"])
            self.logger.dump(step)
            save_whole(out / "checkpoints" / f"policy_{step}_steps.zip", self.model.save)
            if r["reward"] > self.best[0]:
                self.best = (r["reward"], step)
                save_whole(out / "best" / "policy.zip", self.model.save)
            log = {"timesteps": self.steps, "results": self.results, "plate_error_mm": self.errors,
                   "residual_rms_ma": self.effort, "wall_s": self.wall, "cpu_s": self.cpu}
            # rewritten at each validation, read back by validation_log
            save_whole(out / "eval" / "evaluations.npz", lambda f: np.savez(f, **{k: np.array(v) for k, v in log.items()}))
            self.next = step + eval_every

        def _on_training_start(self):
            self._evaluate()

        def _on_step(self) -> bool:
            if self.model.num_timesteps >= self.next:
                self._evaluate()
            return True

        def _on_training_end(self):
            self._evaluate()

    class TrainingEpisodes(BaseCallback):
        """The training episodes' running plate error per post [mm] (Eq 5.15 so far) and
        the residual's mean square action, averaged over each logging interval."""

        def _on_step(self) -> bool:
            actions = self.locals.get("actions")
            if actions is not None:
                self.logger.record_mean("rollout/residual_mean_square", float(np.mean(np.square(actions))))
            for info in self.locals.get("infos", ()):
                for post, e in info["euclidean_position_error_mm"].items():
                    self.logger.record_mean(f"rollout/plate_error_mm_{post}", e)
            return True

    class WallClock(BaseCallback):
        def _on_step(self) -> bool:
            return minutes is None or time.perf_counter() - start[0] < 60.0 * minutes

    return Validation(), TrainingEpisodes(), WallClock()


def progress_bar():
    """A stable-baselines3 callback showing a tqdm bar of environment steps (the one
    progress-bar library of roadsim)."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class Progress(BaseCallback):
        def _on_training_start(self):
            self.bar = tqdm(total=self.locals["total_timesteps"], desc="training", unit="step")

        def _on_step(self) -> bool:
            self.bar.update(self.model.num_timesteps - self.bar.n)
            return True

        def _on_training_end(self):
            self.bar.close()

    return Progress()


def save_whole(path, save) -> None:
    """Writes the file ``save(file object)`` makes (a model's ``save``: stable-baselines3's
    or sbx's zip; ``np.savez``) to ``path`` whole or not at all, through memory
    (``files.write_whole``): the checkpoints, policies and validation log are read back by
    evaluation and the training study, and a stopped run must leave the old file or the
    new one."""
    buffer = io.BytesIO()
    save(buffer)
    write_whole(path, buffer.getvalue())


def checked(base: str, algo: str, timesteps: int, *, n_envs: int, seed: int, randomize: bool, mismatch: bool,
            eval_every: int | None, agent_rate_hz: float, residual_fraction: float, minutes: float | None,
            tracking_scale_mm: float | None, utd: float | None, backend: str, vehicle: str = DEFAULT_VEHICLE,
            rig: str | None = None, task: str | None = None) -> tuple:
    """Every setting of a run (``train``'s keywords) checked before anything is built,
    removed or made (``train``, and ``settings.TrainSettings`` before a sweep of train cases
    starts): the learner (``learner``), the seed (an integer >= 0: the learner's and the
    roads' generators), the wall-time limit (``minutes`` > 0 or None) and the env settings
    of the run as its training env gets them (``env_kwargs`` into ``RigEnvConfig``, with
    ``tracking_scale_mm`` where given: agent rate, residual range, reward scale). Returns
    (``learner``'s tuple, the env keywords); a bad one is a one-line ValueError (ImportError)."""
    from roadsim.envs.config import RigEnvConfig

    settings = learner(algo, backend, timesteps, n_envs, utd, eval_every)
    if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
        raise ValueError(f"seed = {seed!r}; allowed: an integer >= 0")
    if minutes is not None and not (isinstance(minutes, (int, float)) and not isinstance(minutes, bool)
                                    and math.isfinite(minutes) and minutes > 0):
        raise ValueError(f"minutes = {minutes!r}; allowed: a finite number > 0 [min], or none: no limit")
    kwargs = env_kwargs(base, randomize=randomize, mismatch=mismatch, agent_rate_hz=agent_rate_hz,
                        residual_fraction=residual_fraction, vehicle=vehicle, rig=rig, task=task)
    scale = {} if tracking_scale_mm is None else {"tracking_scale_mm": tracking_scale_mm}
    RigEnvConfig(**TRAIN_ENV, **kwargs, **scale)
    return settings, kwargs


def learner(algo: str, backend: str, timesteps: int, n_envs: int, utd: float | None = None,
            eval_every: int | None = None) -> tuple:
    """The checked learner settings of a run, before anything is built (``train``, and
    ``roadsim train --seeds`` before its sweep starts): the algorithm's class
    (``algorithm_class``), the validations' interval (``eval_interval``) and the
    hyperparameters with the update schedule (``update_schedule``); a ValueError or
    ImportError (one line) for a bad one."""
    cls = algorithm_class(algo, backend)
    for name, value in (("timesteps", timesteps), ("n_envs", n_envs)):
        if not (isinstance(value, int) and not isinstance(value, bool) and value > 0):
            raise ValueError(f"{name} = {value!r}; allowed: an integer > 0")
    return (cls, eval_interval(timesteps, n_envs, eval_every),
            {**HYPERPARAMETERS[algo], **update_schedule(algo, n_envs, utd)})


def train(base: str, algo: str, timesteps: int, out, *, n_envs: int = 8, seed: int = 0, randomize: bool = False,
          mismatch: bool = False, eval_every: int | None = None, progress: bool = True, agent_rate_hz: float = 500.0,
          residual_fraction: float = 0.1, minutes: float | None = None,
          tracking_scale_mm: float | None = None, utd: float | None = None, backend: str = "sb3",
          vehicle: str = DEFAULT_VEHICLE, rig: str | None = None, task: str | None = None) -> dict:
    """Trains a residual on ``base`` for ``timesteps`` environment steps (all simulations
    counted), or until ``minutes`` of wall time have passed; returns the run's config with
    its wall time, the steps it took and the kept policy (``policy``: ``kept`` "best",
    its ``step`` and validation ``reward``). ``eval_every`` defaults to a tenth of
    ``timesteps``. The reward's error scale is ``tracking_scale_mm``, or by default each
    post's base-loop error on training roads (``base_error_scale``). ``utd``: gradient
    steps per collected transition (``update_schedule``; SAC and TD3); ``backend``: sb3 or
    sbx (``algorithm_class``); ``vehicle`` and ``rig``: the env's vehicle (a post per wheel)
    and rig file (``envs.config.RigEnvConfig.rig_file``); ``task``: a benchmark task's
    training env instead (``env_kwargs``). ``wall_s`` counts from the first validation (the
    ``minutes`` limit's clock; ``cpu_s`` this process's CPU time over it: on a shared
    machine their ratio is the share it got), ``setup_s`` the environments' construction
    and the base loop's error scale before it."""
    import torch
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor

    from roadsim.envs.sb3 import RigSB3VecEnv

    (cls, eval_every, hyperparameters), kwargs = checked(
        base, algo, timesteps, n_envs=n_envs, seed=seed, randomize=randomize, mismatch=mismatch, eval_every=eval_every,
        agent_rate_hz=agent_rate_hz, residual_fraction=residual_fraction, minutes=minutes,
        tracking_scale_mm=tracking_scale_mm, utd=utd, backend=backend, vehicle=vehicle, rig=rig,
        task=task)  # before anything is made
    entered = time.perf_counter()
    out = pathlib.Path(out)
    # held-out evaluations stored by an earlier run into this folder belong to its policies
    # (train.heldout reads them back by checkpoint name): gone with them
    shutil.rmtree(out / "heldout", ignore_errors=True)
    for folder in ("eval", "checkpoints", "best"):
        (out / folder).mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    kwargs["tracking_scale_mm"] = tuple(base_error_scale(kwargs)) if tracking_scale_mm is None else tracking_scale_mm
    venv = VecMonitor(RigSB3VecEnv.make(n_envs, **TRAIN_ENV, **kwargs))  # episode stats in the logs
    venv.seed(seed)
    eval_kwargs = {k: v for k, v in kwargs.items() if k != "randomize"}
    eval_env = RigSB3VecEnv.make(1, seed=VALIDATION_SEED, **VALIDATION_ENV, **eval_kwargs)
    model = cls("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **hyperparameters)
    zero_output_layer(model)
    model.set_logger(configure(str(out / "logs"), ["csv", "tensorboard"]))
    start = (time.perf_counter(), time.process_time())  # the training's clocks: wall, this process's CPU
    scale_a = eval_env.env.core.task.action_scale
    validation, episodes, wall_clock = _callbacks(out, eval_env, eval_every, n_envs, scale_a, start, minutes)
    callbacks = [validation, episodes, wall_clock] + ([progress_bar()] if progress else [])
    model.learn(total_timesteps=timesteps, callback=callbacks)
    wall, cpu = time.perf_counter() - start[0], time.process_time() - start[1]
    save_whole(out / "last_policy.zip", model.save)
    write_whole(out / "policy.zip", (out / "best" / "policy.zip").read_bytes())
    best_reward, best_step = validation.best
    config = {"base": base, "task": task, "algo": algo, "backend": backend, "timesteps": int(model.num_timesteps), "n_envs": n_envs,
              "seed": seed,
              "randomize": randomize, "mismatch": mismatch, "eval_every": eval_every, "env": {**TRAIN_ENV, **kwargs},
              "hyperparameters": hyperparameters, "utd": utd_ratio(hyperparameters, n_envs),
              "torch_threads": torch.get_num_threads(), "wall_s": wall, "cpu_s": cpu,
              "setup_s": start[0] - entered,
              "validation_base_reward": validation_base_reward(kwargs),
              "policy": {"kept": "best", "step": best_step, "validation_reward": best_reward,
                         "evaluations": len(validation.steps)}}
    write_whole(out / "config.json", json.dumps(config, indent=2, allow_nan=False).encode())
    plot_learning_curve(out)
    return config


def validation_log(out) -> dict:
    """The run's validation log (``eval/evaluations.npz``, written by ``train``'s
    evaluation callback, read once): "timesteps", "reward" (the validation reward: the mean
    over its episodes), "wall_s" (seconds since training started, when each validation
    began) and "cpu_s" (the training process's CPU seconds by then), lists; a clock the log
    lacks is None."""
    data = np.load(pathlib.Path(out) / "eval" / "evaluations.npz")
    return {"timesteps": [int(s) for s in data["timesteps"]], "reward": data["results"].mean(axis=1).tolist(),
            **{k: data[k].tolist() if k in data.files else None for k in ("wall_s", "cpu_s")}}


def plot_learning_curve(out) -> None:
    """The validation reward against environment steps (step 0: the base loop) beside
    the base loop alone: ``learning_curve.png`` and ``.svg``."""
    from roadsim import plotting

    plt = plotting.pyplot()
    out = pathlib.Path(out)
    log = validation_log(out)
    config = json.loads((out / "config.json").read_text()) if (out / "config.json").exists() else {}
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(log["timesteps"], log["reward"], "o-", ms=3, label="base + residual")
    if "validation_base_reward" in config:
        ax.axhline(config["validation_base_reward"], color="k", ls="--", lw=0.8,
                   label=f"{kinds.label(config['base'])} alone")
    ax.set(xlabel="environment steps", ylabel="episode reward, validation road (4 s)",
           title=f"Residual policy on {kinds.label(config.get('base', ''))}: "
                 "learning curve")
    plotting.save(fig, out / "learning_curve.png", [ax])


def plot_seed_curves(curves: list[dict], base_reward: float, base: str, out) -> pathlib.Path:
    """The mean evaluation reward over seeds against environment steps with the seeds'
    min-max band (``curves``: each seed's {"timesteps", "reward"}, evaluated at the same
    steps), beside the base loop alone; ``learning_curve_seeds.png`` and ``.svg`` in ``out``."""
    from roadsim import plotting

    plt = plotting.pyplot()
    n = min(len(c["reward"]) for c in curves)
    steps = np.asarray(curves[0]["timesteps"][:n])
    rewards = np.array([c["reward"][:n] for c in curves])
    fig, ax = plt.subplots(figsize=(7, 4))
    line, = ax.plot(steps, rewards.mean(axis=0), "o-", ms=3, label=f"base + residual, mean of {len(curves)} seeds")
    ax.fill_between(steps, rewards.min(axis=0), rewards.max(axis=0), color=line.get_color(), alpha=0.2,
                    label="range over seeds")
    ax.axhline(base_reward, color="k", ls="--", lw=0.8, label=f"{kinds.label(base)} alone")
    ax.set(xlabel="environment steps", ylabel="episode reward, validation road (4 s)",
           title="Residual policy: learning curve over seeds")
    path = pathlib.Path(out) / "learning_curve_seeds.png"
    plotting.save(fig, path, [ax])
    return path
