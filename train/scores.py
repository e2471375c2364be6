"""The benchmark's normalized score of a policy on a task's held-out episodes
(``envs.tasks``).

The error e of a run on a task: the mean over the task's held-out episodes of each
episode's rms tracking error over posts and time, sqrt(mean_posts mean_t (x_p - x_d)^2)
[mm], sampled at the agent rate after the first ``evaluation.SKIP_S`` (the loops' settling
from rest, left out as in every evaluation of roadsim). It is the quantity the reward
penalizes (the squared plate error) and the thesis's Table 5-1 measure (the Euclidean
plate error per post, Eq 5.15) pooled over posts: one number per episode, in mm. An
episode that terminates early (an end stop, cavitation, divergence) counts as
``ENDED_ERROR`` half strokes of error: the rig could not follow, worse than any error it
tracks with.

The score: ``score = 100 (e_PIDdp - e) / (e_PIDdp - e_NLCvalve)``, e_PIDdp and e_NLCvalve
the errors of PID+Delta p and of the valve-aware NLC alone (zero residual) on the same
held-out episodes (``references``): PID+Delta p alone scores 0 (where every residual
starts: its output layer is zero), the valve-aware NLC 100, the thesis's NLC between
(``reference_scores``); a residual that tracks worse than PID+Delta p alone scores below 0.
"""

from __future__ import annotations

import numpy as np

from roadsim.controllers import kinds
from roadsim.envs import tasks
from roadsim.train.evaluation import skip_steps

LOW, HIGH = kinds.BASELINE, "nlc_valve"
"""The references: PID+Delta p alone scores 0, the valve-aware NLC alone 100."""
ENDED_ERROR = 1.0
"""The error of an episode that terminated early [half strokes]."""


def score(error_mm: float, low_mm: float, high_mm: float) -> float:
    """``100 (low - error) / (low - high)``: 0 at the ``LOW`` reference's error, 100 at the
    ``HIGH`` one's."""
    return 100.0 * (low_mm - error_mm) / (low_mm - high_mm)


def episode_error_mm(errors_m: np.ndarray, period_s: float) -> float:
    """The rms over posts and time of one episode's plate errors (steps, posts) [m], after
    ``SKIP_S``, in mm."""
    return float(1e3 * np.sqrt(np.mean(errors_m[skip_steps(period_s):] ** 2)))


def heldout_error(task: str, policy=None, controller: str | None = None) -> dict:
    """The error of ``policy`` (``predict(obs, deterministic=True)``, stable-baselines3's;
    None: a zero residual) on ``task``'s held-out episodes, the posts under the task's
    base loop or ``controller``: {"error_mm" (the mean), "episodes_mm" (each episode's),
    "ended_early" (the episodes that terminated: "k: reason after N steps")}."""
    from roadsim.envs.rig_env import FourPostEnv

    spec = tasks.task(task)
    env = FourPostEnv(**{**spec.kwargs(), **({} if controller is None else {"controller": controller})})
    ended_mm = 1e3 * ENDED_ERROR * 0.5 * env.config.nominal.stroke
    errors, ended = [], []
    for k, episode in enumerate(spec.heldout):
        obs, _ = env.reset(seed=episode.seed, options=episode.reset_options())
        zero, rows = np.zeros(env.action_space.shape, dtype=np.float32), []
        while True:
            action = zero if policy is None else policy.predict(obs, deterministic=True)[0]
            obs, _, terminated, truncated, _ = env.step(np.clip(action, -1.0, 1.0))
            rows.append(env.task.last_error[0].copy())
            if terminated or truncated:
                break
        if terminated:
            ended.append(f"{k}: {env.task.reasons[0]} after {len(rows)} steps")
            errors.append(ended_mm)
        else:
            errors.append(episode_error_mm(np.array(rows), env.task.episodes[0].period))
    env.close()
    return {"error_mm": float(np.mean(errors)), "episodes_mm": errors, "ended_early": ended}


def references(task: str) -> dict[str, dict]:
    """``heldout_error`` of every inner-loop kind alone (zero residual) on ``task``, by kind."""
    return {name: heldout_error(task, controller=name) for name in kinds.NAMES}


def reference_scores(refs: dict[str, dict]) -> dict[str, float]:
    """Each reference's score (``references``' errors): ``LOW`` 0, ``HIGH`` 100, the rest
    measured."""
    low, high = refs[LOW]["error_mm"], refs[HIGH]["error_mm"]
    return {name: score(r["error_mm"], low, high) for name, r in refs.items()}
