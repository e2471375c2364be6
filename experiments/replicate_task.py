"""The replicate task's comparison: a learned gain schedule against the FRF update.

On the held-out targets of the ``replicate`` task (``envs.replication_env.HELDOUT``: 5 s
of ISO 8608 classes A, B, C under the nominal bus, and class B made by the bus with
20 % more sprung mass, a model error), each replicated for at most ``--iterations``
(the env's 5) corrections from one identification of the rig under PID+Delta p:

* the FRF update: beta = ``--gain`` (0.8, ``roadsim replicate``'s default) in every band,
  which gives ``roadsim replicate``'s iterations exactly (tests/test_replicate_task.py);
* a random policy: a gain per band drawn uniformly in [0, 1.5] at every iteration (seeded);
* the learned update: stable-baselines3 SAC (default hyperparameters, ``learning_starts``
  100) trained for ``--steps`` env steps (each a correction and a rig run) on targets drawn
  from the training seeds, then its deterministic action.

Per target and policy: the first iteration meeting the criteria (5 % rms error, damage
ratio 0.8-1.25 on every channel; None if none did), the worst channel's rms error after
each iteration and at the last, and why it stopped. Needs the extra ``benchmark``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from roadsim.controllers import replication
from roadsim.envs.replication_env import HELDOUT, ReplicateEnv
from roadsim.experiments.protocol import Result, columns
from roadsim.settings import SEED, Range, check_ranges, option


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment replicate-task``."""

    steps: int = option(400, "SAC's training budget [env steps: corrections, each one rig run]",
                        allowed=Range(0, 10**6))
    gain: float = option(replication.DEFAULT_GAIN, "the FRF update's beta", allowed=Range(0.0, replication.MAX_GAIN))
    seed: int = option(0, "seed of SAC, its training targets and the random policy", allowed=SEED)

    def __post_init__(self):
        check_ranges(self)


def constant(env: ReplicateEnv, gain: float):
    """The policy of beta = ``gain`` in every band."""
    action = np.full(env.action_space.shape, 2.0 * gain / replication.MAX_GAIN - 1.0, np.float32)
    return lambda obs: action


def episode(env: ReplicateEnv, target, policy) -> dict:
    """``policy`` (observation -> action) replicating ``target``: the first iteration that
    met the criteria, the worst rms error per iteration [%], the gains and the stop."""
    obs, info = env.reset(options={"target": target})
    worst, gains, done = [info["worst_rms_error_pct"]], [], info["met"]
    while not done:
        action = policy(obs)
        gains.append(list(env.gains(action)))
        obs, _, terminated, truncated, info = env.step(action)
        worst.append(info["worst_rms_error_pct"])
        done = terminated or truncated
    return {"target": vars(target), "converged_iteration": info["iteration"] if info["met"] else None,
            "worst_rms_error_pct": worst, "final_worst_rms_error_pct": worst[-1], "gains": gains,
            "stop": info["stop"]}


def run(settings: Settings, progress: bool = True) -> Result:
    from stable_baselines3 import SAC

    from roadsim.train import residual

    env = ReplicateEnv()
    rng = np.random.default_rng(settings.seed)
    policies = {"frf": constant(env, settings.gain),
                "random": lambda obs: rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)}
    start = time.perf_counter()
    training = ReplicateEnv()
    training.reset(seed=settings.seed)
    agent = SAC("MlpPolicy", training, seed=settings.seed, learning_starts=100, verbose=0)
    agent.learn(settings.steps, callback=residual.progress_bar() if progress else None)
    policies["learned"] = lambda obs: agent.predict(obs, deterministic=True)[0]
    training_s = time.perf_counter() - start
    runs = {name: [episode(env, target, policy) for target in HELDOUT] for name, policy in policies.items()}
    return Result({"steps": settings.steps, "gain": settings.gain, "seed": settings.seed, "algo": "sac",
                   "training_s": training_s, "iterations": env.iterations, "runs": runs})


LABELS = {"frf": "FRF update", "random": "random gains", "learned": "learned (SAC)"}


def table(result: Result) -> str:
    rows = []
    for name, episodes in result["runs"].items():
        for e in episodes:
            t = e["target"]
            rows.append({"policy": LABELS[name],
                         "target": f"{t['road_class']}:{t['road_seed']} {t['speed_mph']:g} mph"
                                   + ("" if t["sprung_mass_factor"] == 1 else f" sprung x{t['sprung_mass_factor']:g}"),
                         "iterations to criteria": "-" if e["converged_iteration"] is None else e["converged_iteration"],
                         "final worst rms error %": e["final_worst_rms_error_pct"],
                         "stop": e["stop"] or ""})
    return "\n".join([f"replicate task: SAC trained {result['steps']} env steps in {result['training_s']:.0f} s; "
                      f"FRF update beta {result['gain']:g}", columns(rows, list(rows[0]))])
