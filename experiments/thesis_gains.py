"""The thesis's Ch. 5 gains on this plant: what makes PID+Delta p ring at rest and the NLC cavitate.

Two symptoms of the Sec. 5.5 loops (``roadsim.setups.ROAD_SIMULATOR``) on the Table E-1
four-poster under the transit bus, each measured on the thesis plant and with one factor
changed at a time (``FACTORS``): the spool much faster (valve lag), the physics and the
loops at 10 kHz (sampling), the plant's friction smoothed or removed, the load plate
lighter or heavier, the tires softer or stiffer.

* PID+Delta p at rest, front gain K_p at the thesis's 18 mA/cm and at 12 mA/cm (Delta p
  gain and rear loops unchanged), twice: from the static equilibrium under a zero
  reference, and kicked (the reference steps by ``KICK`` at ``KICK_TIME``), since a limit
  cycle the equilibrium does not excite may still be reached from a disturbance. After
  ``settle_s`` the front posts' plate motion over ``rest_s``: peak to peak and, unless
  below ``QUIET``, the dominant frequency (peak of the Hann-windowed spectrum about a
  quadratic trend, ``open_loop_step.dominant_ripple``).
* The thesis's NLC on the bundled road at ``speed_mph`` for its first ``road_s``: each
  post's time with a chamber at the pressure floor (cavitation; within ``road_evaluation.FLOOR_MARGIN``)
  and its cavitation fault bit at the end.

A changed plate mass, tire stiffness or friction enters the loops' nominal model as well
(the NLC's moving mass, the load-stiffness feedforward, its friction estimate), as a
changed spool frequency does in ``roadsim experiment spool-sweep``.
"""

from __future__ import annotations

import dataclasses
import pathlib
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from roadsim import plotting
from roadsim.assets import four_poster
from roadsim.runs.road_evaluation import Faults, rig_for, rollout_rig, run_on_rig
from roadsim.roads.road_profile import MPH, WHEELS, WheelInputs, load
from roadsim.experiments.open_loop_step import dominant_ripple
from roadsim.experiments.protocol import Result
from roadsim.roads.drive import SPEED_RANGE_MPH
from roadsim.settings import SECONDS, check_ranges, option
from roadsim.hydraulics import units as u
from roadsim.hydraulics.parameters import FrictionParams
from roadsim.setups import ROAD_SIMULATOR

FRONT_GAINS = (18 * u.MA / u.CM, 12 * u.MA / u.CM)
"""PID+Delta p front K_p [A/m]: the thesis's 18 mA/cm (Sec. 5.5) and a quieter 12 mA/cm."""

FAST_SPOOL_HZ = 1056.0
"""The much faster spool of ``spool_1056hz`` [Hz]: 16 times Table E-1's 66 Hz, the top of
the spool sweep."""

FAST_TIMESTEP = 1e-4
"""The 10 kHz physics and loop step [s] (the thesis plant: 5 kHz, 2e-4 s)."""

KICK = 20e-6
"""Reference step of the kicked runs [m]: of the size of the thesis plant's limit cycle
(~60 um peak to peak), small against the road's millimetres."""

KICK_TIME = 0.1
"""Time of the kick after the start [s]."""

QUIET = 1e-6
"""Peak-to-peak plate motion [m] below which a post counts as quiet (no frequency given)."""

SCALE = 2.0
"""Factor by which plate mass and tire stiffness are lowered (``_half``) and raised (``_double``)."""

def _scaled_vehicle(rig, factor: float):
    v = rig.vehicle
    return dataclasses.replace(v, tire_stiffness=tuple(factor * k for k in v.tire_stiffness))


FACTORS = {
    "thesis": lambda rig: rig,
    "spool_1056hz": lambda rig: dataclasses.replace(rig, actuator=rig.actuator.replace(
        valve=dataclasses.replace(rig.actuator.valve, frequency=FAST_SPOOL_HZ))),
    "sampling_10khz": lambda rig: dataclasses.replace(rig, timestep=FAST_TIMESTEP),
    "friction_smooth": lambda rig: dataclasses.replace(rig, actuator=rig.actuator.replace(
        friction=dataclasses.replace(rig.actuator.friction, model="smooth"))),
    "friction_off": lambda rig: dataclasses.replace(rig, actuator=rig.actuator.replace(
        friction=FrictionParams())),
    "plate_mass_half": lambda rig: dataclasses.replace(rig, plate_mass=rig.plate_mass / SCALE),
    "plate_mass_double": lambda rig: dataclasses.replace(rig, plate_mass=rig.plate_mass * SCALE),
    "tire_stiffness_half": lambda rig: dataclasses.replace(rig, vehicle=_scaled_vehicle(rig, 1 / SCALE)),
    "tire_stiffness_double": lambda rig: dataclasses.replace(rig, vehicle=_scaled_vehicle(rig, SCALE)),
}
"""Single-factor changes of the thesis plant (``FourPosterRig`` -> ``FourPosterRig``):
name -> change; "thesis" is the plant unchanged."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment thesis-gains``."""

    settle_s: float = option(1.0, "PID+Delta p at rest: time left out after the start [s]", allowed=SECONDS)
    rest_s: float = option(2.0, "PID+Delta p at rest: analysed time after settling [s]", allowed=SECONDS)
    road_s: float = option(3.0, "NLC: time on the road [s]", allowed=SECONDS)
    speed_mph: float = option(35.0, "NLC: vehicle speed [mph]", allowed=SPEED_RANGE_MPH)
    factors: tuple[str, ...] = option(tuple(FACTORS), "the single-factor changes to run", choices=tuple(FACTORS))

    def __post_init__(self):
        check_ranges(self)


@dataclass(frozen=True)
class _AtRest:
    """Reference of every post (position and three derivatives), t -> (4, 4, len(t)): zero,
    or with ``step`` [m] from ``KICK_TIME`` on."""

    step: float = 0.0

    def __call__(self, t):
        ref = np.zeros((4, len(WHEELS), np.size(t)))
        ref[0] = np.where(np.asarray(t) >= KICK_TIME, self.step, 0.0)
        return ref


def _steps(rig, seconds: float) -> int:
    return int(round(seconds / rig.timestep))


def pid_at_rest(rig, front_gain: float, kicked: bool, settle_s: float, rest_s: float) -> dict:
    """PID+Delta p holding the rig at rest with front K_p = ``front_gain`` [A/m], from
    equilibrium or ``kicked``; per post the plate's peak-to-peak motion [m] and dominant
    frequency [Hz] (None: quiet) over ``rest_s`` after ``settle_s``, and the run's trace of
    the front-left plate."""
    (k_p_front, k_dp_front), rear = ROAD_SIMULATOR.gains.pid
    gains = ROAD_SIMULATOR.gains.replace(pid=((front_gain, k_dp_front), rear))
    run = run_on_rig(rig_for("pid_dp", rig=rig, gains=gains), _AtRest(KICK if kicked else 0.0),
                     _steps(rig, settle_s + rest_s))
    t = np.arange(1, run.x.shape[0] + 1) * rig.timestep
    after = t > settle_s
    x = run.x[after]
    peak_to_peak = np.ptp(x, axis=0)
    frequency = [dominant_ripple(t[after], x[:, k])[0] if peak_to_peak[k] >= QUIET else None
                 for k in range(len(WHEELS))]
    return {"front_gain_mA_per_cm": front_gain / (u.MA / u.CM), "kicked": kicked,
            "peak_to_peak_m": dict(zip(WHEELS, peak_to_peak.tolist())),
            "dominant_frequency_hz": dict(zip(WHEELS, frequency)),
            "trace": (t[after], x[:, 0] - np.mean(x[:, 0]))}


def nlc_cavitation(rig, speed_mph: float, road_s: float) -> dict:
    """The thesis's NLC on the bundled road for ``road_s``: per post the time [s] with a
    chamber at the pressure floor and the cavitation fault bit after the run
    (``road_evaluation.Faults``)."""
    rig = rig_for("nlc", rig=rig)
    inputs = WheelInputs(load("default"), speed_mph * MPH, rig.vehicle.lags())
    model = rig.model()
    faults = Faults(model, rig)
    rollout_rig(model, inputs, _steps(rig, road_s), lambda k, states, sensors: faults.add(states, sensors))
    record = faults.record()
    return {"cavitation_time_s": {w: f["cavitation_s"] for w, f in record.items()},
            "cavitation_fault": {w: "cavitation" in f["fault_bits"] for w, f in record.items()}}


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    """Both symptoms for every factor of ``settings.factors``."""
    base = four_poster.FourPosterRig()
    rows, traces = [], {}
    for name in tqdm(settings.factors, desc="factors", disable=not progress):
        rig = FACTORS[name](base)
        row = {"factor": name, "timestep_s": rig.timestep, "spool_frequency_hz": rig.actuator.valve.frequency}
        for gain in FRONT_GAINS:
            for kicked in (False, True):
                case = pid_at_rest(rig, gain, kicked, settings.settle_s, settings.rest_s)
                traces[(name, case["front_gain_mA_per_cm"], kicked)] = case.pop("trace")
                row.setdefault("pid_dp_at_rest", []).append(case)
        row["nlc_road"] = nlc_cavitation(rig, settings.speed_mph, settings.road_s)
        rows.append(row)
    return Result({"settle_s": settings.settle_s, "rest_s": settings.rest_s, "road_s": settings.road_s,
                   "speed_mph": settings.speed_mph, "rows": rows}, traces=traces)


def _case_label(case: dict) -> str:
    return f"{case['front_gain_mA_per_cm']:g} mA/cm{', kicked' if case['kicked'] else ''}"


def table(result: Result) -> str:
    cases = result["rows"][0]["pid_dp_at_rest"]
    lines = [f"PID+Delta p at rest: front posts' plate motion (FL/FR) peak to peak [um] @ dominant frequency [Hz] "
             f"({result['rest_s']:g} s after {result['settle_s']:g} s; '-': quiet, below {QUIET * 1e6:g} um)",
             f"NLC at {result['speed_mph']:g} mph, first {result['road_s']:g} s of the road: time with a chamber "
             f"at the pressure floor [ms]",
             f"{'factor':>22s}" + "".join(f"{_case_label(c):>24s}" for c in cases) + f"{'NLC FL/FR/RR/RL [ms]':>24s}"]
    for row in result["rows"]:
        cells = ""
        for c in row["pid_dp_at_rest"]:
            pp, f = c["peak_to_peak_m"], c["dominant_frequency_hz"]
            freq = "/".join("-" if f[w] is None else f"{f[w]:.0f}" for w in ("FL", "FR"))
            cells += f"{pp['FL'] * 1e6:>10.2f}/{pp['FR'] * 1e6:<.2f} @ {freq:<7s}"
        cav = row["nlc_road"]["cavitation_time_s"]
        lines.append(f"{row['factor']:>22s}{cells}{' / '.join(f'{cav[w] * 1e3:.0f}' for w in WHEELS):>24s}")
    return "\n".join(lines)


def plots(result: Result, plot_dir) -> None:
    """The front-left plate's motion at rest under PID+Delta p, per factor, gain and start."""
    plt = plotting.pyplot()
    cases = result["rows"][0]["pid_dp_at_rest"]
    fig, axes = plt.subplots(len(cases), 1, figsize=(7, 2.5 * len(cases)), sharex=True, squeeze=False)
    axes = list(axes[:, 0])
    for ax, case in zip(axes, cases):
        for row in result["rows"]:
            t, x = result.traces[(row["factor"], case["front_gain_mA_per_cm"], case["kicked"])]
            ax.plot(t, x * 1e6, lw=0.8, label=row["factor"])
        ax.set(ylabel="FL plate - mean [um]", title=f"PID+Delta p at rest, front K_p {_case_label(case)}")
    axes[-1].set(xlabel="time [s]")
    axes[0].legend(fontsize=7, ncol=2)
    plotting.save(fig, pathlib.Path(plot_dir) / "thesis_gains_pid_at_rest.png", axes, legend=False)
