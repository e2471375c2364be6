"""Interaction between the decentralized post loops: the time-domain RGA of Sec. 5.3-5.4.

One post at a time gets an 80 mm smooth step (Eq 4.70, T = 0.05 s) in its reference while
the others hold zero; the integrals of each output's deviation from its value before the
step (Eq 5.11), divided by the step, form g_hat(t) (Eq 5.12), column j from the run that
stepped post j. Then RGA(t) = g_hat .* (g_hat^-1)^T (Eq 5.13) and the RGA number is
||RGA - I||_sum (Eq 5.10). Outputs: plate positions (Sec. 5.4.2, the loops' own outputs)
or spindle vertical accelerations (Sec. 5.4.3, what a cascaded loop would control).
"""

from __future__ import annotations

import numpy as np

from roadsim.assets import four_poster
from roadsim.assets.vehicles import CORNERS
from roadsim.controllers.references import SmoothSteps
from roadsim.envs.road_evaluation import rig_for, run_on_rig
from roadsim.envs.road_profile import WHEELS

OUTPUTS = ("position", "spindle_accel")
STEP_M, SHARPNESS_S, STEP_TIME_S = 0.08, 0.05, 0.4  # the step's size, T, and centre
START_S = STEP_TIME_S - 6 * SHARPNESS_S  # the integrals start here (the step is < 1e-5 of its size before)


def rga(g_hat: np.ndarray) -> np.ndarray:
    """Eq 5.13 for (..., n, n) matrices: g .* (g^-1)^T."""
    return g_hat * np.swapaxes(np.linalg.inv(g_hat), -1, -2)


def rga_number(gain_array: np.ndarray) -> np.ndarray:
    """Eq 5.10: the sum norm of RGA - I, (...,)."""
    n = gain_array.shape[-1]
    return np.abs(gain_array - np.eye(n)).sum(axis=(-1, -2))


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


def run(controller: str, output: str = "position", duration: float = 1.6, progress: bool = False) -> dict:
    """The four step runs under ``controller`` (nlc or pid_dp, thesis gains, 5 kHz);
    returns time [s] (from the step's centre), the RGA number and the diagonal of RGA(t)."""
    if output not in OUTPUTS:
        raise ValueError(f"output = {output!r}; allowed: {', '.join(OUTPUTS)}")
    if not duration >= STEP_TIME_S + 1.0:
        raise ValueError(f"duration = {duration!r} must leave >= 1 s after the step ({STEP_TIME_S + 1.0} s)")
    rig = rig_for(controller)
    dt = rig.timestep
    n = int(round(duration / dt))
    t = np.arange(1, n + 1) * dt
    first = int(np.searchsorted(t, START_S))  # y[first] is the pre-step value; integrals from there
    g_hat = np.empty((n - first - 1, 4, 4))
    for j in range(4):
        run = run_on_rig(rig, _StepOn(j), n, progress, f"{controller} step on {WHEELS[j]}")
        if output == "position":
            y = run.x
        else:
            adr = [run.model.sensor(f"{four_poster.VEHICLE_PREFIX}acc_spindle_{c}").adr[0] + 2 for c in CORNERS]
            y = run.sensordata[:, adr]
        dev = y[first + 1:] - y[first]
        g_hat[:, :, j] = np.cumsum(dev, axis=0) * dt / STEP_M  # Eq 5.11-5.12
    gains = rga(g_hat)
    return {"controller": controller, "output": output, "time_s": (t[first + 1:] - STEP_TIME_S).tolist(),
            "rga_number": rga_number(gains).tolist(),
            "rga_diagonal": {w: gains[:, i, i].tolist() for i, w in enumerate(WHEELS)}}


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


def plot(result: dict, plot_dir) -> None:
    """Fig 5.6 / 5.10 style: diagonal RGA elements and the RGA number against time."""
    import pathlib

    from roadsim import plotting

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
