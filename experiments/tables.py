"""Tables 5-1 to 5-3: NLC, valve-aware NLC and PID+Delta p on the road at 35 and 55 mph.

``--vehicle`` runs the tables for another vehicle on its rig (a post per wheel); the
thesis's columns are the bus's and are shown for it only (``experiments.road.record``).

``make run``: the road experiment (``experiments.road``) for the three controllers at each
speed, printed beside the thesis's Tables 5-1 (Euclidean plate error per post), 5-2 (rms
sprung and unsprung accelerations, rig and road) and 5-3 (sprung-mass PSD error), with
the NLCs' reductions against PID+Delta p (position error per post and PSD error [%]) and
whether their rms sprung acceleration is closer to the on-road value. Each run's road is
its prepared drive and its record holds its ``faults`` (``experiments.road``).
"""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.assets import catalog
from roadsim.roads.drive import SPEED_RANGE_MPH
from roadsim.controllers import kinds
from roadsim.roads import spec
from roadsim.runs.road_evaluation import evaluate, road_setup
from roadsim.experiments import road
from roadsim.experiments.road import highpass_option, physics_step_option, rig_with_step, scale_option, unit_option
from roadsim.experiments.protocol import Result
from roadsim.settings import check_ranges, option

REPORTS_FAULTS = True
"""Its records hold ``faults`` (the CLI's exit status 3 on end-stop contact)."""

CONTROLLERS = kinds.NAMES
"""The controllers run at every speed; the baseline (``kinds.BASELINE``, PID+Delta p) is the
reference of the reductions."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment tables``."""

    speeds: tuple[float, ...] = option((35.0, 55.0), "vehicle speeds [mph]", allowed=SPEED_RANGE_MPH)
    road: str = option("default", "'default' (the bundled 500 m IRI-170 road) or a profile file")
    vehicle: str = catalog.vehicle_option()
    rig: str | None = catalog.rig_option()
    highpass_wavelength_m: float = highpass_option()
    scale_to_fit: bool = scale_option()
    physics_step_ms: float | None = physics_step_option()
    elevation_unit: str = unit_option("elevations")
    distance_unit: str = unit_option("distances")

    def __post_init__(self):
        check_ranges(self)
        # an unknown or unreadable vehicle or rig file, or a step off the hydraulic grid, is refused before any work
        rig_with_step(catalog.post_rig(self.vehicle, self.rig), self.physics_step_ms)


def _key(kind: str, speed: float) -> str:
    return f"{kind}_{speed:g}mph"


def reductions(base: dict, other: dict) -> dict:
    """``other``'s position-error and PSD-error reductions against ``base`` [%], and whether
    its rms sprung acceleration is closer to the on-road value."""
    e0, e1 = base["euclidean_position_error_mm"], other["euclidean_position_error_mm"]
    road_rms = base["rms_accel_on_road_g"]["sprung"]
    return {
        "position_error_reduction_pct": {w: 100 * (1 - e1[w] / e0[w]) for w in e0},
        "psd_error_reduction_pct": 100 * (1 - other["psd_euclidean_error"] / base["psd_euclidean_error"]),
        "sprung_rms_closer_to_road": bool(abs(other["rms_accel_g"]["sprung"] - road_rms)
                                          < abs(base["rms_accel_g"]["sprung"] - road_rms)),
    }


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    runs, evaluations = {}, []
    rig = rig_with_step(catalog.post_rig(settings.vehicle, settings.rig), settings.physics_step_ms)
    played = spec.resolve(spec.parse(settings.road), elevation_unit=settings.elevation_unit,
                          distance_unit=settings.distance_unit, track_m=spec.front_track_m(rig.vehicle),
                          posts=rig.wheels)
    for speed in settings.speeds:
        for kind in CONTROLLERS:
            evaluation = evaluate(road_setup(kind, speed, played, rig=rig,
                                             highpass_wavelength_m=settings.highpass_wavelength_m,
                                             scale_to_fit=settings.scale_to_fit), progress=progress)
            evaluations.append(evaluation)
            runs[_key(kind, speed)] = road.record(evaluation)
    claims = {_key(kind, speed): reductions(runs[_key(kinds.BASELINE, speed)], runs[_key(kind, speed)])
              for speed in settings.speeds for kind in CONTROLLERS if kind != kinds.BASELINE}
    return Result({"road": str(settings.road), "vehicle": rig.vehicle.name, "runs": runs, "claims": claims},
                  traces=evaluations)


def _ours_thesis(value: float, thesis, fmt: str, missing: str = "-") -> str:
    return f"{value:{fmt}}/" + (missing if thesis is None else f"{thesis:{fmt}}")


def table(result: Result) -> str:
    runs = result["runs"]
    first = next(iter(runs.values()))
    posts, accels = list(first["euclidean_position_error_mm"]), list(first["rms_accel_g"])
    other = result["vehicle"] != road.TRANSIT_BUS.name
    lines = [f"the {result['vehicle']} on its rig (no thesis columns: they are the bus's)"] if other else []
    lines += ["Table 5-1: Euclidean position error [mm] (ours / thesis)",
             f"{'mph':>4s} {'controller':>10s} " + " ".join(f"{w:>15s}" for w in posts)]
    for r in runs.values():
        thesis = r["thesis_euclidean_position_error_mm"]
        cells = [f"{r['euclidean_position_error_mm'][w]:7.4f}/"
                 + (f"{'  -  ':>7s}" if thesis[w] is None else f"{thesis[w]:>7.3f}") for w in posts]
        lines.append(f"{r['speed_mph']:4g} {r['controller']:>10s} " + " ".join(f"{c:>15s}" for c in cells))
    lines.append("Table 5-2: rms accelerations [g] (ours / thesis), rig and road")
    for r in runs.values():
        row = [f"{k} " + _ours_thesis(r["rms_accel_g"][k], r["thesis_rms_accel_g"][k], ".4f") for k in accels]
        lines.append(f"{r['speed_mph']:4g} {r['controller']:>10s}  " + "  ".join(row))
    speeds = dict.fromkeys(r["speed_mph"] for r in runs.values())
    for speed in speeds:
        r = runs[_key(kinds.BASELINE, speed)]
        row = [f"{k} " + _ours_thesis(r["rms_accel_on_road_g"][k], r["thesis_rms_accel_on_road_g"][k], ".4f")
               for k in accels]
        lines.append(f"{speed:4g} {'road':>10s}  " + "  ".join(row))
    lines.append("Table 5-3: Euclidean error of the sprung-mass acceleration PSD [1e-6 g^2/Hz] (ours / thesis)")
    for r in runs.values():
        t = r["thesis_psd_euclidean_error"]
        lines.append(f"{r['speed_mph']:4g} {r['controller']:>10s} {r['psd_euclidean_error'] * 1e6:10.4f} / "
                     + ("-" if t is None else f"{t * 1e6:.4f}"))
    lines.append("NLC against PID+Delta p (thesis: position error -62..89 % at 35 mph, -55..80 % at 55 mph; "
                 "PSD -52/-73 %)")
    for name, c in result["claims"].items():
        red = " ".join(f"{w} {v:+.0f}%" for w, v in c["position_error_reduction_pct"].items())
        lines.append(f"{name:>18s}: position error reduction {red}; PSD error reduction "
                     f"{c['psd_error_reduction_pct']:+.0f}%; sprung rms closer to road: {c['sprung_rms_closer_to_road']}")
    for name, r in runs.items():
        lines.extend(f"{name:>18s} {line}" for line in road.fault_lines(r["faults"]))
    return "\n".join(lines)


def plots(result: Result, plot_dir) -> None:
    """``road.plot_run`` of every run."""
    for evaluation in result.traces:
        road.plot_run(evaluation, plot_dir)
