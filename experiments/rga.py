"""Time-domain RGA of the decentralized post loops (Sec. 5.3-5.4, Eq 5.10-5.13).

On the four-poster with the bus under the thesis's loops (``--controller``, native at
5 kHz), one post at a time gets an 80 mm smooth step (Eq 4.70, T = 0.05 s, centred at
0.4 s) in its reference while the others hold zero; the step-response integrals from
0.3 s before the step's centre (where the step is < 1e-5 of its size) form g_hat(t),
column j from the run that stepped post j, and ``roadsim.controllers.relative_gain``
gives RGA(t) and the RGA number. Outputs (``--output``): the plate positions (Sec. 5.4.2,
the loops' own outputs) or the spindles' vertical accelerations (Sec. 5.4.3, what a
cascaded loop would control). Plots in the style of Figs 5.6, 5.10.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from roadsim import plotting
from roadsim.assets import four_poster
from roadsim.assets.vehicles import CORNERS, vertical_acceleration_address
from roadsim.controllers.references import SmoothSteps
from roadsim.controllers.relative_gain import rga, rga_number, step_gains
from roadsim.runs.road_evaluation import rig_for, run_on_rig
from roadsim.roads.road_profile import WHEELS
from roadsim.experiments.protocol import Result
from roadsim.settings import SECONDS, check_ranges, option

OUTPUTS = ("position", "spindle_accel")
STEP_M, SHARPNESS_S, STEP_TIME_S = 0.08, 0.05, 0.4
"""The step's size [m], T [s] and centre [s] (Sec. 5.4)."""
START_S = STEP_TIME_S - 6 * SHARPNESS_S
"""The integrals start here [s] (the step is < 1e-5 of its size before)."""


@dataclass(frozen=True)
class Settings:
    """Options of ``roadsim experiment rga``."""

    controller: str = option(help="the posts' inner loops (thesis gains)", choices=("nlc", "pid_dp"))
    output: str = option("position", "the outputs whose interaction is measured", choices=OUTPUTS)
    duration: float = option(1.6, "length of each step run [s]; at least 1 s after the step's centre",
                             allowed=SECONDS)

    def __post_init__(self):
        check_ranges(self)


class _StepOn:
    """Wheel-base reference with the smooth step on post j only, zero elsewhere."""

    def __init__(self, post: int):
        self.post = post
        self.step = SmoothSteps([0.0, STEP_M], [STEP_TIME_S], SHARPNESS_S)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        out = np.zeros((4, 4) + t.shape)
        out[:, self.post] = self.step(t)
        return out


def run(settings: Settings, progress: bool = True) -> Result:
    """The four step runs; returns time [s] (from the step's centre), the RGA number, the
    diagonal of RGA(t) and under ``summary`` the RGA number's statistics (``summary``)."""
    if settings.output not in OUTPUTS:
        raise ValueError(f"output = {settings.output!r}; allowed: {', '.join(OUTPUTS)}")
    if not settings.duration >= STEP_TIME_S + 1.0:
        raise ValueError(f"duration = {settings.duration!r} must leave >= 1 s after the step ({STEP_TIME_S + 1.0} s)")
    rig = rig_for(settings.controller)
    dt = rig.timestep
    n = int(round(settings.duration / dt))
    t = np.arange(1, n + 1) * dt
    first = int(np.searchsorted(t, START_S))  # y[first] is the pre-step value; integrals from there
    g_hat = np.empty((n - first - 1, 4, 4))
    for j in tqdm(range(4), desc=f"{settings.controller} steps", disable=not progress):
        step_run = run_on_rig(rig, _StepOn(j), n)
        if settings.output == "position":
            y = step_run.x
        else:
            adr = [vertical_acceleration_address(step_run.model, f"{four_poster.VEHICLE_PREFIX}acc_spindle_{c}")
                   for c in CORNERS]
            y = step_run.sensordata[:, adr]
        g_hat[:, :, j] = step_gains(y[first + 1:] - y[first], dt, STEP_M)
    gains = rga(g_hat)
    record = {"controller": settings.controller, "output": settings.output,
              "time_s": (t[first + 1:] - STEP_TIME_S).tolist(),
              "rga_number": rga_number(gains).tolist(),
              "rga_diagonal": {w: gains[:, i, i].tolist() for i, w in enumerate(WHEELS)}}
    return Result({**record, "summary": summary(record)})


def summary(result: dict) -> dict:
    """RGA-number statistics: the time (from the step's centre) after which it stays below
    0.1 to the end (None if it never does), and its maximum and median over the second half
    of the run."""
    t, num = np.array(result["time_s"]), np.array(result["rga_number"])
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    above = np.flatnonzero(~(num < 0.1))
    settled = None if above.size and above[-1] == t.size - 1 else float(t[above[-1] + 1] if above.size else t[0])
    return {"stays_below_0.1_after_s": settled, "second_half_max": float(num[half].max()),
            "second_half_median": float(np.median(num[half]))}


def table(result: Result) -> str:
    lines = [f"RGA of {result['controller']} with {result['output']} outputs "
             f"(80 mm smooth steps, T = 0.05 s, one post at a time)"]
    lines += [f"  {key}: {value}" for key, value in result["summary"].items()]
    return "\n".join(lines)


def plots(result: Result, plot_dir) -> None:
    """Fig 5.6 / 5.10 style: diagonal RGA elements and the RGA number against time."""
    plt = plotting.pyplot()
    t = np.array(result["time_s"])
    fig, (ax_d, ax_n) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for w, values in result["rga_diagonal"].items():
        ax_d.plot(t, values, lw=0.9, label=f"lambda {w}")
    ax_d.set(ylabel="RGA diagonal", ylim=(-1, 3),
             title=f"{result['controller']}, {result['output']} outputs (cf. Fig 5.6/5.10)")
    ax_n.semilogy(t, np.maximum(result["rga_number"], 1e-6), "k", lw=0.9)
    ax_n.axhline(0.1, color="r", lw=0.6, ls="--")
    ax_n.set(xlabel="time after the step's centre [s]", ylabel="RGA number")
    ax_d.legend(fontsize=8, ncol=4)
    plotting.save(fig, pathlib.Path(plot_dir) / f"rga_{result['controller']}_{result['output']}.png",
                  (ax_d, ax_n), legend=False)
