"""Reference trajectories with analytic derivatives (Sec. 4.1.6.1).

Each reference returns, for times t [s], an array of shape (4,) + t.shape: the value and
its first three time derivatives (SI: m, m/s, m/s^2, m/s^3 for positions; N, N/s for
forces use the first two).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class Sine:
    amplitude: float
    frequency: float  # Hz
    offset: float = 0.0

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        w = 2 * np.pi * self.frequency
        s, c = np.sin(w * t), np.cos(w * t)
        a = self.amplitude
        return np.stack([self.offset + a * s, a * w * c, -a * w**2 * s, -a * w**3 * c])


@dataclass(frozen=True)
class Chirp:
    """Linear chirp X sin(phi), phi = 2 pi (f0 t + (f1 - f0) t^2 / (2 T)) (Fig 4.7)."""

    amplitude: float
    f_start: float  # Hz
    f_end: float  # Hz
    duration: float  # s, time to sweep from f_start to f_end

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        k = (self.f_end - self.f_start) / self.duration
        phi = 2 * np.pi * (self.f_start * t + 0.5 * k * t**2)
        d1 = 2 * np.pi * (self.f_start + k * t)
        d2 = 2 * np.pi * k
        s, c = np.sin(phi), np.cos(phi)
        x = self.amplitude
        return np.stack([x * s, x * c * d1, x * (-s * d1**2 + c * d2),
                         x * (-c * d1**3 - 3 * s * d1 * d2)])


@dataclass(frozen=True)
class SmoothSteps:
    """Steps between ``levels`` at ``times``, each the smooth step X tanh((t - t0)/T) of
    Eq 4.70 (scaled to go from one level to the next)."""

    levels: Sequence[float]  # len(times) + 1 levels
    times: Sequence[float]
    sharpness: float  # T [s]

    def __post_init__(self):
        if len(self.levels) != len(self.times) + 1:
            raise ValueError("SmoothSteps needs one more level than step times")
        if not self.sharpness > 0:
            raise ValueError(f"SmoothSteps.sharpness = {self.sharpness!r} must be > 0")

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        out = np.zeros((4,) + t.shape)
        out[0] = self.levels[0]
        big_t = self.sharpness
        for k, t0 in enumerate(self.times):
            half = 0.5 * (self.levels[k + 1] - self.levels[k])
            th = np.tanh((t - t0) / big_t)
            sech2 = 1 - th**2
            out[0] += half * (1 + th)
            out[1] += half * sech2 / big_t
            out[2] += half * (-2 * th * sech2) / big_t**2
            out[3] += half * 2 * sech2 * (2 * th**2 - sech2) / big_t**3
        return out
