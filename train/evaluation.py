"""Base loop alone against base + residual policy on the held-out road (Table 5-1, 5-3).

Both runs go through the same environment (``FourPostEnv``, agent 500 Hz, the base loop
natively at 5 kHz) over the whole road: the base run with a zero residual, the other with
the policy's deterministic action, stepped together as the two rows of one
``RigVectorEnv`` (``run_rows``; each row the single env's run bit for bit; ``Evaluator``
evaluates several policies on one road with the base loop's run and the bus on the road
made once, each later policy's row alone, the same bits). Metrics after the first 0.5 s:
the Euclidean plate error per post (Eq 5.15, sampled at the agent rate) and the Euclidean
error between the sprung-mass acceleration PSDs on the rig and on the road (Welch at the
agent rate, band 0-50 Hz, [g^2/Hz]); a run too short for them (``too_short``) or whose
samples are not finite has none of them (``_metrics``: null with the reason beside). A
run that ended early (terminated) keeps its ``termination_reason`` (``ended_early``: what
``roadsim evaluate`` names on stderr, exit status 3 unless ``--allow-faults``). A policy is
a directory with ``policy.zip`` and
``config.json`` (``residual.train``'s output) or ``bundled:<name>``
(``train/policies/<name>``).
"""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
from scipy import signal

from roadsim.roads import spec
from roadsim.settings import SECONDS
from roadsim.roads.road_profile import MPH

POLICY_DIR = pathlib.Path(__file__).resolve().parent / "policies"
SKIP_S = 0.5
BAND_HZ = 50.0  # the PSD error's band, 0-50 Hz (Table 5-3)
RUNS = ("base", "residual", "base_nominal_plant")
"""The runs of an ``evaluate`` result, each with its metrics (the last for a policy
trained against a plant mismatch only)."""


def bundled() -> list[str]:
    """Names of the bundled policies."""
    return sorted(p.name for p in POLICY_DIR.iterdir() if (p / "policy.zip").exists()) if POLICY_DIR.exists() else []


def policy_path(spec: str) -> pathlib.Path:
    if spec.startswith("bundled:"):
        name = spec.split(":", 1)[1]
        path = POLICY_DIR / name
        if not (path / "policy.zip").exists():
            raise ValueError(f"policy {spec!r}; bundled: {', '.join('bundled:' + b for b in bundled()) or 'none'}")
        return path
    path = pathlib.Path(spec)
    if not (path / "policy.zip").exists() or not (path / "config.json").exists():
        raise ValueError(f"policy {spec!r}: a directory with policy.zip and config.json, or bundled:<name>")
    return path


def load(spec: str, checkpoint: str = "policy.zip"):
    """(model: stable-baselines3's, or sbx's for a run trained with it; its training
    config) of a policy directory or ``bundled:<name>``: its
    kept ``policy.zip``, or another ``checkpoint`` of the run (a path in the directory,
    e.g. ``checkpoints/policy_60000_steps.zip``).

    Torch runs on one thread, as in training (``residual.train``): the policy's small
    layers at batch 1 gain nothing from more, and on a loaded machine their
    synchronization made each ``predict`` ~5 ms instead of ~0.1 ms. The off-policy
    algorithms' replay buffer, which evaluation never fills, is made with one entry
    instead of the saved ``buffer_size`` (its allocation took ~10 s). A policy trained with
    sbx (``config["backend"]``) loads with sbx."""
    import torch

    from roadsim.train.residual import algorithm_class

    path = policy_path(spec)
    config = json.loads((path / "config.json").read_text())
    cls = algorithm_class(config["algo"], config.get("backend", "sb3"))
    torch.set_num_threads(1)
    unused = {"buffer_size": 1} if config["algo"] in ("sac", "td3") else None
    if not (path / checkpoint).is_file():
        raise ValueError(f"checkpoint = {checkpoint!r}: not a file in {path}; allowed: policy.zip, last_policy.zip, "
                         "checkpoints/policy_<step>_steps.zip")
    return cls.load(path / checkpoint, device="cpu", custom_objects=unused), config


def run_rows(venv, policies: list, progress: bool = False, desc: str = "") -> list[dict]:
    """Drives every row of ``venv`` (a ``RigVectorEnv``, each row reset with seed 0) to the
    end of its road, stepped together: row r with a zero residual where ``policies[r]`` is
    None, else that policy's deterministic action, until it ends. Each row is the single
    env's run bit for bit (the vector env's rows are), one batched step for all. Returns per
    row the plate errors [m], (steps, n), and the sprung acceleration [g] after each agent
    step, the termination reason if any, and the posts' names (the env's ``post_names``)."""
    from tqdm import tqdm

    rows = range(venv.num_envs)
    obs, _ = venv.reset(seed=[0 for _ in rows])
    task, physics = venv.core.task, venv.core.physics
    errors, accel, reasons, live = [[] for _ in rows], [[] for _ in rows], [None for _ in rows], [True for _ in rows]
    action = np.zeros(venv.action_space.shape)
    for _ in tqdm(range(task.episodes[0].steps), disable=not progress, desc=desc, unit="step"):
        for r in rows:
            action[r] = policies[r].predict(obs[r], deterministic=True)[0] if live[r] and policies[r] is not None else 0.0
        obs, _, terminated, truncated, _ = venv.step(action)
        sprung = physics.vehicle_accelerations()[:, 0] / 9.81
        for r in rows:
            if live[r]:
                errors[r].append(task.last_error[r].copy())
                accel[r].append(sprung[r])
                if terminated[r] or truncated[r]:
                    reasons[r], live[r] = task.reasons[r], False
        if not any(live):
            break
    return [{"error_m": np.array(errors[r]), "sprung_g": np.array(accel[r]), "period_s": task.episodes[0].period,
             "termination_reason": reasons[r], "posts": venv.config.post_names} for r in rows]


def skip_steps(period_s: float) -> int:
    """The agent steps of ``period_s`` [s] the metrics leave out, ``SKIP_S``."""
    return int(round(SKIP_S / period_s))


def least_steps(period_s: float) -> int:
    """The fewest agent steps of ``period_s`` [s] a run's metrics need: the
    ``skip_steps`` before they start, and after them a Welch segment with a
    frequency above 0 in the PSD's band, ``nperseg >= fs / BAND_HZ`` samples (10 at
    500 Hz; Welch's frequencies are k fs / nperseg): a shorter segment's band holds 0 Hz
    alone, where the detrended segment leaves only its windowed remainder of the mean,
    none of the band's content to compare."""
    return skip_steps(period_s) + math.ceil(1.0 / (period_s * BAND_HZ) - 1e-9)


def too_short(steps: int, period_s: float) -> str | None:
    """Why a run of ``steps`` agent steps of ``period_s`` [s] has no metrics, in words
    (None: it has them, ``least_steps``): the one check of a run's length, on what it
    measured (``_metrics``) and on what it will run before it runs (``check_length``)."""
    least = least_steps(period_s)
    if steps >= least:
        return None
    skip = skip_steps(period_s)
    return (f"{steps} agent steps ({steps * period_s:.4g} s at {period_s * 1e3:g} ms); the metrics need at least "
            f"{least}: {skip} before they start at {SKIP_S:g} s and {least - skip} for a PSD in the "
            f"0-{BAND_HZ:g} Hz band")


def require_seconds(seconds: float | None) -> None:
    """Refuses ``seconds`` of the road in one line unless it is None (all) or a finite
    number > 0 (what a run's length is checked on before its agent rate is known; the
    fewest it may be, ``check_length``)."""
    if seconds is not None:
        SECONDS.check(seconds, "seconds", "s")


def require_fixed_road(road: str) -> None:
    """Refuses ``road`` in one line unless it is one fixed road, 'default' or a profile
    file (``roads.spec.parse``): the bus on it is the reference of the metrics; an
    ISO 8608 class draws a new road per episode."""
    if spec.parse(road).synthesized:
        raise ValueError(f"road = {road!r}; allowed: 'default' or a profile file (a fixed road: the bus on it "
                         "is the reference; an ISO 8608 class draws a new road per episode)")


def check_length(seconds: float | None, period_s: float) -> None:
    """Refuses ``seconds`` of the road (None: all, measured after the run, ``_metrics``)
    in one line unless the run of its ``floor(seconds / period_s)`` agent steps (the
    episode's count) can be measured (``too_short``): before any run (``Evaluator``, the
    training study's runs)."""
    require_seconds(seconds)
    if seconds is None:
        return
    short = too_short(int(math.floor(seconds / period_s + 1e-9)), period_s)
    if short is not None:
        raise ValueError(f"seconds = {seconds!r}: {short}; allowed: at least "
                         f"{least_steps(period_s) * period_s:.4g} s at this agent rate, or none: the whole road")


def _metrics(run: dict, road_sprung_g: np.ndarray) -> dict:
    """The run's metrics after ``SKIP_S`` (module docstring) against the bus on the road's
    sprung acceleration ``road_sprung_g`` [g], with its ``termination_reason`` and
    ``steps``.

    A run too short to measure (``too_short``: it ended, terminated by an end stop,
    cavitation, saturation or divergence, at or soon after ``SKIP_S``, or the road's
    seconds were that few) has each metric None (JSON null), every post's error and the
    PSD error, with ``<key>_reason`` beside saying why and when it ended. Not a number of
    the samples before ``SKIP_S`` (the base loop's settling from rest, which the metrics
    leave out on every other run, so such a number would compare with nothing), nor the
    NaN of an empty mean (which the JSON cannot hold), nor an error raised (the run is a
    result: the rig could not follow this policy, which a study of checkpoints must list,
    ``heldout.reached``). A run whose samples are not all finite (it diverged: the env
    computes the error of its last step before it terminates ``non_finite``, so that
    step's row is NaN) has its metrics None too, with the reason: the samples before the
    divergence are a run heading into it, no tracking error to compare, and dropping
    the last row would report them as one. A run that ended later is measured over what
    it ran, its ``termination_reason`` beside."""
    steps, period = len(run["error_m"]), run["period_s"]
    ended = run["termination_reason"]
    how = f"the run ended ({ended}) after {steps} steps" if ended else "the run"
    reason = too_short(steps, period)
    if reason is not None:
        reason = f"{how}: {reason}: nothing measured"
    elif not (np.all(np.isfinite(run["error_m"])) and np.all(np.isfinite(run["sprung_g"]))):
        first = int(np.argmin(np.all(np.isfinite(run["error_m"]), axis=1) & np.isfinite(run["sprung_g"])))
        reason = f"{how}: its samples are not finite from step {first + 1}: not a number to compare"
    if reason is not None:
        return {"euclidean_position_error_mm": {w: None for w in run["posts"]},
                "euclidean_position_error_mm_reason": reason,
                "psd_euclidean_error": None, "psd_euclidean_error_reason": reason,
                "termination_reason": ended, "steps": steps}
    skip = skip_steps(period)
    err = run["error_m"][skip:]
    fs = 1.0 / period
    n = min(len(run["sprung_g"]), len(road_sprung_g))
    nperseg = min(4096, n - skip)
    f, p_rig = signal.welch(run["sprung_g"][skip:n], fs=fs, nperseg=nperseg)
    _, p_road = signal.welch(road_sprung_g[skip:n], fs=fs, nperseg=nperseg)
    band = f <= BAND_HZ
    return {"euclidean_position_error_mm": {w: float(1e3 * np.sqrt(np.mean(err[:, i] ** 2)))
                                            for i, w in enumerate(run["posts"])},
            "psd_euclidean_error": float(np.sqrt(np.mean((p_rig[band] - p_road[band]) ** 2))),
            "termination_reason": ended, "steps": steps}


def _unmeasured(result: dict, names) -> str | None:
    """Which of the runs ``names`` of ``result`` have no metrics (ended early, too short
    or not finite: ``_metrics``), each with its reason; None: every one was measured."""
    ended = [f"{name}: {result[name]['psd_euclidean_error_reason']}" for name in names
             if "psd_euclidean_error_reason" in result[name]]
    return "; ".join(ended) or None


def agent_period(config: dict) -> float:
    """The agent step [s] of a policy trained with ``config``: its env's agent rate, by
    default the environments' (``RigEnvConfig``)."""
    from roadsim.envs.config import RigEnvConfig

    return 1.0 / config["env"].get("agent_rate_hz", RigEnvConfig.agent_rate_hz)


def env_settings(config: dict, base: str, speed_mph: float, road: str, seconds: float | None,
                 vehicle: str | None = None, rig: str | None = None) -> dict:
    """The ``RigVectorEnv`` keywords of an evaluation of a policy trained with ``config``
    under the base loop ``base`` on ``road`` at ``speed_mph`` over its first ``seconds``
    (None: all): the training's agent rate, residual range, plant (mismatch), rig file
    (or ``rig``) and vehicle, or ``vehicle`` (one of as many wheels: the policy acts on a
    post each; ValueError naming both otherwise)."""
    from roadsim.assets import catalog

    kwargs = {"controller": base, "road": road, "speed_mph": speed_mph, "episode_length": seconds}
    for key in ("agent_rate_hz", "residual_fraction"):
        if key in config["env"]:
            kwargs[key] = config["env"][key]
    if config["env"].get("plant"):
        kwargs["plant"] = config["env"]["plant"]
    trained = config["env"].get("vehicle", catalog.DEFAULT_VEHICLE)
    vehicle = trained if vehicle is None else vehicle
    posts, trained_posts = (catalog.vehicle_model(v).wheels for v in (vehicle, trained))
    if len(posts) != len(trained_posts):
        raise ValueError(f"vehicle = {vehicle!r}: posts {' '.join(posts)}; allowed: a vehicle of as many posts as the "
                         f"policy's {trained!r} ({' '.join(trained_posts)})")
    if vehicle != catalog.DEFAULT_VEHICLE:
        kwargs["vehicle"] = vehicle
    rig = config["env"].get("rig_file") if rig is None else rig
    if rig is not None:
        kwargs["rig_file"] = rig
    return kwargs


class Evaluator:
    """``evaluate`` for any number of policies on one road, speed and length, the runs that
    do not depend on the policy made once: the base loop alone (side by side with the first
    policy as the two rows of one ``RigVectorEnv``; each later policy then runs alone, one
    row: every row is the single env's run bit for bit, so each result is the one
    ``evaluate`` gives), the vehicle on the road, and for a plant mismatch the base loop on
    the nominal plant. ``evaluator(spec, checkpoint)``: (``evaluate``'s JSON, the runs
    {"base", "residual"} of ``run_rows``); every policy must have been trained on the same
    env settings (``env_settings``; a ValueError otherwise). ``vehicle``: the policies'
    own (None) or another of as many wheels (a bus policy on the car, say)."""

    def __init__(self, base: str | None = None, speed_mph: float = 35.0, road: str = "default",
                 seconds: float | None = None, progress: bool = False, vehicle: str | None = None,
                 rig: str | None = None):
        require_fixed_road(road)
        self.base, self.speed_mph, self.road, self.seconds, self.progress = base, speed_mph, road, seconds, progress
        self.vehicle, self.rig = vehicle, rig
        self.kwargs = self.base_run = self.road_sprung_g = self.nominal_run = None

    def _shared(self, kwargs: dict, base_run: dict, config, steps: int) -> None:
        """The runs every policy's metrics compare with on the env settings ``kwargs`` (the
        env's ``config``), from the base loop's ``base_run`` (each result's metrics of them
        computed anew: no result shares a mapping with another); the env's vehicle on the
        road over the episode's ``steps`` agent steps, the base run's own when it ran to
        the end, so that a policy's run is compared over all of it where the base run ended
        early."""
        from roadsim.assets.vehicles import run_on_road, vertical_acceleration_address
        from roadsim.envs.episode import file_drive
        from roadsim.envs.vector import RigVectorEnv

        period, substeps = base_run["period_s"], config.substeps
        inputs, _ = file_drive(self.road, self.speed_mph * MPH, tuple(config.lags().items()),  # the env's drive
                               config.track_m, config.limits)
        _, sensors, road_model = run_on_road(config.vehicle_model, inputs, (steps + 1) * period)
        adr = vertical_acceleration_address(road_model, "acc_body")
        road_sprung_g = ((sensors[substeps::substeps, adr] - 9.81) / 9.81)[:steps]  # at t = k T, k = 1, 2, ...
        if "plant" in kwargs:
            nominal = RigVectorEnv(1, **{k: v for k, v in kwargs.items() if k != "plant"})
            desc = f"{kwargs['controller']} alone, nominal plant"
            self.nominal_run = run_rows(nominal, [None], self.progress, desc)[0]
        self.kwargs, self.base_run, self.road_sprung_g = kwargs, base_run, road_sprung_g

    def __call__(self, spec: str, checkpoint: str = "policy.zip") -> tuple[dict, dict]:
        from roadsim.envs.vector import RigVectorEnv

        policy, config = load(spec, checkpoint)
        check_length(self.seconds, agent_period(config))
        base = config["base"] if self.base is None else self.base
        kwargs = env_settings(config, base, self.speed_mph, self.road, self.seconds, self.vehicle, self.rig)
        if self.kwargs is None:
            venv = RigVectorEnv(2, **kwargs)
            base_run, run = run_rows(venv, [None, policy], self.progress, f"{base} alone and + residual")
            self._shared(kwargs, base_run, venv.config, venv.core.task.episodes[0].steps)
        elif kwargs != self.kwargs:
            raise ValueError(f"policy {spec!r} ({checkpoint}): env settings {kwargs}; allowed: those of the "
                             f"evaluator's first policy, {self.kwargs}")
        else:
            run = run_rows(RigVectorEnv(1, **kwargs), [policy], self.progress, f"{base} + residual")[0]
        runs = {"base": self.base_run, "residual": run}
        result = {"policy": spec, "base_controller": base, "speed_mph": self.speed_mph, "road": self.road,
                  "plant": kwargs.get("plant"), "config": config}
        result.update({key: kwargs[key] for key in ("vehicle", "rig_file") if key in kwargs})
        posts = run["posts"]
        for name, r in runs.items():
            result[name] = _metrics(r, self.road_sprung_g)
        err = {name: result[name]["euclidean_position_error_mm"] for name in ("base", "residual")}
        # None where a run has no metrics (too short, not finite: _metrics), the reason beside
        unmeasured = _unmeasured(result, ("base", "residual"))
        result["position_error_reduction_pct"] = {
            w: None if unmeasured else 100 * (1 - err["residual"][w] / err["base"][w]) for w in posts}
        if unmeasured:
            result["position_error_reduction_pct_reason"] = unmeasured
        if "plant" in kwargs:
            # how much of the mismatch's error increase the residual recovers,
            # (e_mismatch - e_residual) / (e_mismatch - e_nominal)
            result["base_nominal_plant"] = _metrics(self.nominal_run, self.road_sprung_g)
            e_nom = result["base_nominal_plant"]["euclidean_position_error_mm"]
            unmeasured = _unmeasured(result, RUNS)
            # None where the mismatch did not change the error: nothing to recover (0 / 0; JSON has no NaN)
            unchanged = [] if unmeasured else [w for w in posts if err["base"][w] == e_nom[w]]
            result["mismatch_recovery_pct"] = {
                w: 100 * (err["base"][w] - err["residual"][w]) / (err["base"][w] - e_nom[w])
                if not unmeasured and w not in unchanged else None for w in posts}
            if unmeasured or unchanged:
                result["mismatch_recovery_pct_reason"] = unmeasured or (
                    ", ".join(f"{w}: the base loop's error is {err['base'][w]:.6g} mm on both plants" for w in unchanged)
                    + ": the mismatch raised nothing to recover")
        return result, runs


def ended_early(result: dict) -> list[str]:
    """The runs of an ``evaluate`` result that ended early (terminated: the rig could not
    follow), each as "NAME: REASON after N steps"; empty where every run went to its end."""
    return [f"{name}: {result[name]['termination_reason']} after {result[name]['steps']} steps"
            for name in RUNS
            if name in result and result[name]["termination_reason"] is not None]


def evaluate(spec: str, base: str | None = None, speed_mph: float = 35.0, road: str = "default",
             progress: bool = False, seconds: float | None = None, checkpoint: str = "policy.zip",
             vehicle: str | None = None, rig: str | None = None) -> dict:
    """The ``evaluate`` JSON: {"base": metrics, "residual": metrics, "policy", "config"};
    over the whole road, or its first ``seconds`` (enough for the metrics:
    ``check_length``). For a policy trained against a plant mismatch also the base loop on the
    nominal plant and ``mismatch_recovery_pct``. ``checkpoint``: which of the run's
    policies (``load``); ``vehicle``: another than the policy's, of as many wheels; ``rig``:
    another rig file than the policy's.
    (``Evaluator`` for several policies on the same road.)"""
    return Evaluator(base, speed_mph, road, seconds, progress, vehicle, rig)(spec, checkpoint)[0]


def plot(runs: dict, result: dict, plot_dir) -> None:
    """Each post's plate error, the base loop alone and with the residual, over the whole
    run (left) and 2 s from mid-run (right): ``evaluate_<base>_<road>_<speed>mph_errors``
    (PNG and SVG); a run that ended early drawn up to its end."""
    from roadsim import plotting
    from roadsim.controllers import kinds

    period = runs["base"]["period_s"]
    n = max(len(run["error_m"]) for run in runs.values())
    zoom = slice(n // 2, n // 2 + int(2.0 / period))
    t = np.arange(n) * period
    base = kinds.label(result["base_controller"])
    labels = {"base": f"{base} alone", "residual": f"{base} + residual"}
    road = pathlib.Path(result["road"]).stem
    name = f"evaluate_{result['base_controller']}_{road}_{result['speed_mph']:g}mph_errors.png"
    plotting.posts_whole_and_zoom(pathlib.Path(plot_dir) / name, t, zoom,
                                  [(1e3 * _padded(run["error_m"], n), dict(lw=0.8, label=labels[run_name]))
                                   for run_name, run in runs.items()],
                                  runs["base"]["posts"], "{post} error [mm]",
                                  (f"Plate error, {base} alone and + residual: whole run", "2 s from mid-run"))


def _padded(error_m: np.ndarray, n: int) -> np.ndarray:
    """A run's plate errors (steps, posts) as ``n`` rows, NaN after its end (no line drawn)."""
    return np.vstack([error_m, np.full((n - len(error_m), error_m.shape[1]), np.nan)])
