"""One episode's road: which profile, at what speed, and the posts' references on the
agent's time grid (with the preview the observation shows).

``road`` is ``"default"`` (the bundled IRI-170 road), a profile file (CSV or ERD,
``road_profile.load``), or ``"iso8608:<classes>"`` with classes a letter (``"iso8608:C"``)
or a range (``"iso8608:B-D"``), one class drawn per episode, synthesized with a seed drawn
from the episode's generator. ``speed_mph`` is a number or a (low, high) range drawn per
episode. References are the road's prepared drive (``roads.drive.prepare``, as the road
experiment plays it: high-passed, faded in and out, checked against the rig's limits), the
posts' displacements relative to the start (each axle's wheels its distance behind the front one) with three
time derivatives. An episode's drive beyond the rig's limits (a rough ISO class at a high
speed) is scaled down to fit, and its road's name (``info["road"]``) says by how much.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from roadsim.roads import drive, spec
from roadsim.roads.road_profile import MPH, RoadProfile


def check_road(road: str) -> spec.RoadSpec:
    """``road`` parsed (``spec.parse``), and a road file read (once): ValueError now, not
    at reset."""
    parsed = spec.parse(road)
    if not parsed.synthesized:
        spec.file_profile(parsed.text)
    return parsed


ROAD_SEEDS = (0, 2**31)
"""The synthesis seeds an ``iso8608`` road draws from per episode by default, [low, high):
[0, 2^31) (``road_seeds`` of the environments narrows it: a benchmark task's training
episodes draw from a range its held-out episodes' seeds lie outside, ``envs/tasks.py``)."""

RESET_OPTIONS = ("road", "speed_mph", "road_seed")
"""The keys ``reset(options=...)`` accepts, for that episode: ``road`` (as the argument),
``speed_mph`` (a number or a (low, high) range), ``road_seed`` (the synthesis seed of an
``iso8608`` road, an integer >= 0)."""


def parse_options(options: dict | None) -> dict:
    """``options`` of ``reset`` validated: ValueError naming a key outside ``RESET_OPTIONS``
    or a bad value; ``speed_mph`` as (low, high)."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options = {options!r}; allowed: None or a dict over {', '.join(RESET_OPTIONS)}")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(f"reset option {unknown[0]!r}; allowed: {', '.join(RESET_OPTIONS)}")
    out = dict(options)
    if "road" in out:
        check_road(out["road"])
    if "speed_mph" in out:
        out["speed_mph"] = parse_speed(out["speed_mph"])
    if "road_seed" in out:
        seed = out["road_seed"]
        if not (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and 0 <= seed < 2**31):
            raise ValueError(f"road_seed = {seed!r}; allowed: an integer in [0, 2^31)")
    return out


def parse_speed(speed_mph) -> tuple[float, float]:
    """``speed_mph`` as (low, high) [mph]: a number, or a (low, high) pair of numbers drawn
    from per episode; ValueError naming it otherwise (a string too, even of a number)."""
    pair = (speed_mph, speed_mph) if np.isscalar(speed_mph) else tuple(np.ravel(speed_mph))
    if len(pair) != 2 or not all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in pair):
        raise ValueError(f"speed_mph = {speed_mph!r}; allowed: a number [mph] or a (low, high) pair of numbers")
    lo, hi = float(pair[0]), float(pair[1])
    drive.require_speed_mph(lo)
    drive.require_speed_mph(hi)
    if lo > hi:
        raise ValueError(f"speed_mph = {speed_mph!r}; allowed: a number or (low, high) with low <= high")
    return lo, hi


def prepared(profile: RoadProfile, speed: float, lags: tuple[tuple[str, float], ...], limits: drive.RigLimits):
    """(drive, report) of ``profile`` at ``speed`` [m/s] under the wheels of ``lags`` (each
    wheel and its distance behind the front axle [m]) as the episodes play it:
    ``drive.prepare`` checked against the rig's ``limits`` and scaled to fit (reported)."""
    return drive.prepare(profile, speed, dict(lags), limits=limits, scale_to_fit=True)


@lru_cache(maxsize=8)
def file_drive(road: str, speed: float, lags: tuple[tuple[str, float], ...], track_m: float,
               limits: drive.RigLimits):
    """``prepared`` of the road file ``road`` (``spec.file_profile``, an OpenCRG surface at
    the track ``track_m``), made once per road, speed [m/s], vehicle and rig (every reset
    of a fixed-speed episode on a file road reuses it)."""
    return prepared(spec.file_profile(road, track_m), speed, lags, limits)


@dataclass
class Episode:
    """The references of one episode on the agent grid t_k = k * period."""

    road_name: str
    speed: float  # m/s
    period: float  # agent step [s]
    steps: int  # agent steps until truncation
    reference: np.ndarray  # (steps + preview + 1, 4 derivatives, n posts)

    @classmethod
    def draw(cls, rng: np.random.Generator, road, speed_range, *, period: float, lags: dict[str, float],
             limits: drive.RigLimits, track_m: float, wheels: tuple[int, ...], preview: int,
             episode_length: float | None, road_seed: int | None = None,
             road_seeds: tuple[int, int] = ROAD_SEEDS) -> "Episode":
        """The episode from ``rng``: the speed, an ISO road's class and synthesis seed (drawn
        from ``road_seeds``, [low, high); that seed drawn even where ``road_seed`` replaces
        it, so the stream stays the same); the
        road under the vehicle's wheels of ``lags`` (by name, each its distance behind the
        front axle [m]) checked against ``limits``, the posts following ``wheels`` (indices)."""
        lags, wheelbase = tuple(lags.items()), max(lags.values())
        classes = spec.parse(road).iso_classes
        speed = float(rng.uniform(*speed_range)) if speed_range[0] != speed_range[1] else speed_range[0]
        speed *= MPH
        if classes:
            road_class = classes[int(rng.integers(len(classes)))]
            seed = int(rng.integers(*road_seeds))
            seed = seed if road_seed is None else int(road_seed)
            duration = max(drive.TAPER_S, 20.0 if episode_length is None else episode_length)
            # the episode, the preview, and the drive's fade-out after them
            length = wheelbase + speed * (duration + drive.TAPER_S + (preview + 2) * period) + 5.0
            profile = spec.iso8608_profile(road_class, seed, length)
            inputs, report = prepared(profile, speed, lags, limits)
        else:
            profile = spec.file_profile(road, track_m)
            inputs, report = file_drive(road, speed, lags, track_m, limits)
        name = profile.name if report["scale"] == 1.0 else f"{profile.name} (scaled {report['scale']:.4g} to the rig's limits)"
        available = inputs.duration - (preview + 1) * period
        duration = available if episode_length is None else min(episode_length, available)
        steps = int(np.floor(duration / period + 1e-9))
        if steps < 1:
            raise ValueError(f"road {profile.name!r} is too short for one agent step at {speed / MPH:g} mph")
        t = np.arange(steps + preview + 1) * period
        z = inputs(t)  # (4 derivatives, wheels, n)
        z[0] -= inputs(np.zeros(1))[0]
        return cls(name, speed, period, steps, np.ascontiguousarray(z[:, list(wheels)].transpose(2, 0, 1)))
