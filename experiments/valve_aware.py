"""The thesis's NLC against the valve-aware NLC with the 140 Hz spool (chirp and fig4.27 steps).

Both controllers with the same poles: the NLC position controller (Eq 4.37, static-valve
design) and the valve-aware NLC, which inverts the spool dynamics with the measured spool
state (spool-error poles at w_s = 600 rad/s). On the chirp of ``experiments.chirp``
(valve plant, 10 kHz, poles -500) and on the fig4.27 steps of
``experiments.position_step`` (test system with full lines, poles -300).
"""

from __future__ import annotations

from dataclasses import dataclass

from tqdm import tqdm

from roadsim.experiments import chirp, position_step
from roadsim.experiments.protocol import Result, columns
from roadsim.settings import SECONDS, check_ranges, option
from roadsim.hydraulics.parameters import TEST_ACTUATOR
from roadsim.setups import TEST_SYSTEM, axle_controllers

VALVE_AWARE_BANDWIDTH = 600.0
"""Spool-error bandwidth w_s of the valve-aware NLC [rad/s]: about the fastest that keeps
the chirp below saturation (700 rad/s saturates at 4.85 s)."""

CONTROLLERS = {"nlc": "nlc", "valve_aware": "nlc_valve"}
"""The compared controllers: name in the record -> ``roadsim.setups`` controller kind."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment valve-aware``."""

    t_chirp: float = option(chirp.CHIRP.duration, "length of the chirp runs [s]", allowed=SECONDS)

    def __post_init__(self):
        check_ranges(self)


def controller(name: str, pole: float, params=TEST_ACTUATOR):
    """The controller ``name`` (``CONTROLLERS``) of the test system (10 kHz, 12 kg;
    ``setups.axle_controllers``) with a triple pole at ``pole`` [1/s], spool-error poles at
    ``VALVE_AWARE_BANDWIDTH``, on the nominal model ``params``."""
    gains = TEST_SYSTEM.gains.replace(nlc_poles=(pole, pole), spool_bandwidth=VALVE_AWARE_BANDWIDTH)
    return axle_controllers(CONTROLLERS[name], TEST_SYSTEM, params=params, gains=gains)[0]


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    cases = []
    rig, nominal = position_step.position_rig("fig4.27")
    jobs = [("chirp", kind) for kind in CONTROLLERS] + [("fig4.27", kind) for kind in CONTROLLERS]
    for test, kind in tqdm(jobs, desc="valve-aware", disable=not progress):
        if test == "chirp":
            metrics, _ = chirp.chirp_run("valve", controller(kind, chirp.CHIRP_POLES[0]), settings.t_chirp)
            cases.append({"test": "chirp", "controller": kind, **metrics})
        else:
            case, _ = position_step.step_case(rig, controller(kind, position_step.CASES["fig4.27"][3], nominal), kind)
            cases.append({"test": "fig4.27", **case})
    return Result({"cases": cases, "spool_bandwidth_rad_s": VALVE_AWARE_BANDWIDTH})


def table(result: Result) -> str:
    return columns(result["cases"], ["test", "controller", "peak_error_pct", "peak_error_mm",
                                     "peak_current_mA", "saturation_onset_s"])
