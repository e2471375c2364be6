"""Road tracking against the spool natural frequency (66 to 1056 Hz).

The road experiment (``experiments.road``) for each controller with the spool natural
frequency of plant and nominal model set to each of ``--frequencies``: the Euclidean
plate error per post, the sprung-mass PSD error, the rms accelerations and the real-time
factor of each run, and its ``faults`` (``experiments.road``).
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

from roadsim import plotting
from roadsim.controllers import kinds
from roadsim.roads import spec
from roadsim.roads.road_profile import WHEELS
from roadsim.runs.road_evaluation import evaluate, road_setup
from roadsim.experiments import road
from roadsim.experiments.protocol import Result
from roadsim.roads.drive import SPEED_RANGE_MPH
from roadsim.settings import check_ranges, option
from roadsim.setups import SPOOL_FREQUENCY_RANGE_HZ

REPORTS_FAULTS = True
"""Its records hold ``faults`` (the CLI's exit status 3 on end-stop contact)."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment spool-sweep``."""

    frequencies: tuple[float, ...] = option((66.0, 132.0, 264.0, 528.0, 1056.0), "spool natural frequencies [Hz]",
                                            allowed=SPOOL_FREQUENCY_RANGE_HZ)
    speed_mph: float = option(35.0, "vehicle speed [mph]", allowed=SPEED_RANGE_MPH)
    road: str = option("default", "'default' (the bundled 500 m IRI-170 road) or a profile file")

    def __post_init__(self):
        check_ranges(self)


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    rows = []
    played = spec.resolve(spec.parse(settings.road))
    for freq in settings.frequencies:
        for kind in kinds.NAMES:
            r = evaluate(road_setup(kind, settings.speed_mph, played, spool_frequency=freq), progress=progress)
            rows.append({"controller": kind, "spool_frequency_hz": float(freq),
                         "euclidean_position_error_mm": r["euclidean_position_error_mm"],
                         "psd_euclidean_error": r["psd_euclidean_error"],
                         "rms_accel_g": r["rms_accel_g"], "faults": r["faults"],
                         "realtime_factor": r["realtime_factor"]})
    return Result({"speed_mph": settings.speed_mph, "rows": rows})


def table(result: Result) -> str:
    lines = [f"Euclidean position error [mm] at {result['speed_mph']:g} mph against the spool natural frequency",
             f"{'controller':>10s} {'spool [Hz]':>10s} " + " ".join(f"{w:>8s}" for w in WHEELS)]
    for r in result["rows"]:
        lines.append(f"{r['controller']:>10s} {r['spool_frequency_hz']:10g} "
                     + " ".join(f"{v:8.4f}" for v in r["euclidean_position_error_mm"].values()))
    for r in result["rows"]:
        lines.extend(f"{r['controller']:>10s} {r['spool_frequency_hz']:10g} {line}" for line in road.fault_lines(r["faults"]))
    return "\n".join(lines)


def plots(result: Result, plot_dir) -> None:
    """Each controller's largest Euclidean plate error against the spool frequency."""
    plt = plotting.pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for kind in dict.fromkeys(r["controller"] for r in result["rows"]):
        rows = [r for r in result["rows"] if r["controller"] == kind]
        f = [r["spool_frequency_hz"] for r in rows]
        ax.loglog(f, [max(r["euclidean_position_error_mm"].values()) for r in rows], "o-", label=kind)
    ax.set(xlabel="spool natural frequency [Hz]", ylabel="largest Euclidean position error [mm]",
           title=f"Road tracking against spool bandwidth, {result['speed_mph']:g} mph")
    plotting.save(fig, pathlib.Path(plot_dir) / f"spool_sweep_{result['speed_mph']:g}mph.png", [ax])
