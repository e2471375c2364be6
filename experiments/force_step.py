"""Force steps on the specimen: NLC force against PI, LSFI and sliding mode (Sec. 4.2.1).

Force steps of +-4 kN (Eq 4.70, T = 0.025 s, Sec. 4.2.1.2.2) in the pressure force above
the static load m_p g, on the specimen (950 kN/m, 500 N s/m) of the test system (full
lines, 140 Hz valve, m_p = 12 kg):

* the NLC force controller (Eq 4.13, k_o = 750 1/s) against the fastest PI force
  controller (a grid over K_p and K_I / K_p) and the fastest LSFI on the pressure force
  (four real poles at -a ... -1.3 a, a swept) whose first step overshoots by at most 5 %
  and settles within 2 % before the next step; the 10-90 % rise time of the first step;
* sliding mode (Eq 4.51-4.57; K = 3.4e7 kg cm/s^3, Phi = 100 N, tanh switching) on the
  plant the controllers assume (static valve, constant supply) with beta_e scaled by
  -40 ... +40 % and with K_v +18 %: the largest |F_p - F_pd| after the reaching phase
  against the boundary layer.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from roadsim import plotting
from roadsim.controllers.closed_loop import run as run_closed_loop
from roadsim.controllers.linear import LSFI, PIDForce, place_gains
from roadsim.controllers.nlc import NLCForce
from roadsim.controllers.references import SmoothSteps
from roadsim.controllers.sliding_mode import SlidingModeForce
from roadsim.experiments.protocol import Result, columns
from roadsim.settings import check_ranges, option
from roadsim.experiments.test_system import CONTROL_RATE_RANGE_HZ, ideal_plant, scaled_plant
from roadsim.hydraulics.parameters import TEST_ACTUATOR
from roadsim.setups import TEST_SYSTEM

FORCE_STEPS = SmoothSteps(levels=(0.0, 4000.0, -4000.0, 0.0), times=(0.05, 0.25, 0.45), sharpness=0.025)
"""0 -> 4 -> -4 -> 0 kN above m_p g [N], T = 0.025 s (Sec. 4.2.1.2.2)."""

SPECIMEN = (950e3, 500.0)
"""K_L [N/m], B_L [N s/m] of the specimen (Sec. 4.2.1.2.2)."""

RUN_S = 0.6
"""Length of each run [s]."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment force-step``."""

    rate_hz: float = option(TEST_SYSTEM.control_rate_hz, "control rate [Hz]", allowed=CONTROL_RATE_RANGE_HZ)

    def __post_init__(self):
        check_ranges(self)


def force_run(rig, controller, t_end: float = RUN_S):
    """The force steps under ``controller``, the reference offset by the static load m_p g;
    returns the run and the force error F_p - F_pd [N]."""
    weight = rig.piston_mass * rig.gravity

    def reference(t):
        r = FORCE_STEPS(t)
        r[0] = r[0] + weight
        return r

    r = run_closed_loop(rig, controller, reference, t_end)
    return r, r.force - r.reference


def _first_step(r, weight: float) -> tuple[float, float]:
    """(10 -> 90 % rise time [s], overshoot [-]) of the first step (0 -> 4 kN at 0.05 s)."""
    seg = (r.t > 0.0) & (r.t < 0.24)
    f = r.force[seg] - weight
    t = r.t[seg]
    return float(t[np.argmax(f >= 3600.0)] - t[np.argmax(f >= 400.0)]), float(f.max() / 4000.0 - 1)


def _case(label, r, err, weight) -> dict:
    rise, overshoot = _first_step(r, weight)
    return {"controller": label, "rise_time_s": rise, "overshoot": overshoot,
            "peak_current_mA": float(1e3 * np.abs(r.current).max()), "peak_error_n": float(np.abs(err).max())}


def _fastest(rig, candidates):
    """(case, run) of the candidate with the fastest 10-90 % rise among those whose first
    step overshoots by at most 5 % and settles within 2 % (80 N) before the next step, or None."""
    weight = rig.piston_mass * rig.gravity
    best = None
    for label, ctrl in candidates:
        r, err = force_run(rig, ctrl)
        if not np.all(np.isfinite(r.force)):
            continue
        case = _case(label, r, err, weight)
        settled = abs(r.force[np.searchsorted(r.t, 0.24)] - weight - 4000.0) <= 80.0
        if case["overshoot"] <= 0.05 and settled and (best is None or case["rise_time_s"] < best[0]["rise_time_s"]):
            best = (case, r)
    return best


def _pi_candidates(rate_hz):
    for k_p in np.geomspace(1e-6, 3e-5, 8):  # A/N
        for ratio in (5.0, 10.0, 20.0, 40.0, 80.0):  # K_I / K_p [1/s]
            yield (f"pi (K_p {k_p * 1e6:.3g} mA/kN, K_I/K_p {ratio:g} 1/s)",
                   PIDForce(TEST_ACTUATOR, rate_hz, k_p=k_p, k_i=ratio * k_p))


def _lsfi_candidates(rig, rate_hz):
    # LSFI on the pressure force (Eq D.14-D.18): four real poles at -a ... -1.3 a placed on
    # the App. D model with the specimen
    for a in np.geomspace(20.0, 400.0, 10):
        try:
            gains = place_gains(TEST_ACTUATOR, rig.piston_mass, [-a, -1.1 * a, -1.2 * a, -1.3 * a],
                                output="pressure_force", stiffness=SPECIMEN[0], damping=SPECIMEN[1])
        except ValueError:
            continue
        yield f"lsfi (poles -{a:.0f} ... -{1.3 * a:.0f})", LSFI(TEST_ACTUATOR, rate_hz, gains, output="pressure_force")


def sliding_mode_robustness(rate_hz: float = TEST_SYSTEM.control_rate_hz,
                            scales=(-0.4, -0.2, 0.0, 0.2, 0.4)) -> list[dict]:
    """Sliding mode on the force steps for plant beta_e scaled by 1 + s (each of ``scales``)
    and for plant K_v +18 %: the largest |F_p - F_pd| from 0.1 s after the first step
    (t > 0.15 s) on, against the boundary layer, and the std of the current's steps."""
    k_smc, phi = 3.4e7 * 1e-2, 100.0  # kg cm/s^3 -> N/s; N
    sweep = []
    # on the plant the controller assumes (static valve, constant supply): the robustness
    # claim concerns the matched parameter uncertainty of Eq 4.53-4.54
    for label, kw in [(f"beta_e {s:+.0%}", {"bulk_scale": 1 + s}) for s in scales] + \
                     [("K_v +18%", {"kv_scale": 1.18})]:
        plant = ideal_plant(specimen=SPECIMEN, **kw)
        smc = SlidingModeForce(TEST_ACTUATOR, rate_hz, k_smc, phi, switch="tanh")
        r, err = force_run(plant, smc)
        after = r.t > 0.05 + 0.1  # after the reaching phase of the first step
        sweep.append({"plant": label, "max_abs_error_after_reaching_n": float(np.abs(err[after]).max()),
                      "within_boundary_layer": bool(np.abs(err[after]).max() <= phi),
                      "current_step_std_mA": float(1e3 * np.std(np.diff(r.current[after])))})
    return sweep


def run(settings: Settings = Settings(), progress: bool = True) -> Result:
    rate = settings.rate_hz
    rig = scaled_plant(specimen=SPECIMEN)
    weight = rig.piston_mass * rig.gravity
    record = {"cases": []}
    with tqdm(total=4, desc="force steps", disable=not progress) as bar:
        r, err = force_run(rig, NLCForce(TEST_ACTUATOR, rate, 750.0))
        series = [("reference", r.t, [1e-3 * (r.reference - weight), None]),
                  ("nlc (k_o 750)", r.t, [1e-3 * (r.force - weight), 1e3 * r.current])]
        record["cases"].append(_case("nlc (k_o 750)", r, err, weight))
        bar.update()
        for name, candidates in (("pi", _pi_candidates(rate)), ("lsfi", _lsfi_candidates(rig, rate))):
            best = _fastest(rig, candidates)
            bar.update()
            if best is None:
                record[name] = "no tuning in the sweep gave a step within 5 % overshoot that settles within 2 %"
                continue
            case, r = best
            record["cases"].append(case)
            series.append((case["controller"], r.t, [1e-3 * (r.force - weight), 1e3 * r.current]))
        record["sliding_mode"] = sliding_mode_robustness(rate)
        bar.update()
    return Result(record, traces=series)


def table(result: Result) -> str:
    return "\n".join([columns(result["cases"], ["controller", "rise_time_s", "overshoot", "peak_current_mA"]),
                      columns(result["sliding_mode"], ["plant", "max_abs_error_after_reaching_n",
                                                       "within_boundary_layer"])])


def plots(result: Result, plot_dir) -> None:
    """Force above m_p g and current of the NLC and the best PI and LSFI (cf. Figs 4.12-4.13)."""
    plotting.traces(pathlib.Path(plot_dir) / "force_step.png", "Force steps on the specimen (cf. Figs 4.12-4.13)",
                    ["force above m g [kN]", "current [mA]"], result.traces)
