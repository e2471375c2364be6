"""Measurement chains between the plant and a controller (Sec. 4.2.1, 4.2.2).

* ``IdealMeasurement``: the plant's states as they are.
* ``FilteredMeasurement``: the experiment's chain: position (with seeded Gaussian noise)
  low-pass filtered by a 2nd-order Butterworth at ``cutoff_hz`` and differentiated for
  velocity and again for acceleration, at the controller's sample rate; pressures with
  their own noise. Same seed, same noise.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import signal

from roadsim.controllers.base import Measurement


class IdealMeasurement:
    def reset(self, seed=None):
        pass

    def __call__(self, m: Measurement) -> Measurement:
        return m


class FilteredMeasurement:
    def __init__(self, rate_hz: float, cutoff_hz: float = 40.0, position_noise: float = 0.0,
                 pressure_noise: float = 0.0, seed: int = 0):
        if not 0 < cutoff_hz < rate_hz / 2:
            raise ValueError(f"cutoff_hz = {cutoff_hz!r} must lie in (0, rate_hz/2 = {rate_hz / 2})")
        for name, v in (("position_noise", position_noise), ("pressure_noise", pressure_noise)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} = {v!r} must be >= 0 (standard deviation, SI)")
        self.dt = 1.0 / rate_hz
        self.sos = signal.butter(2, cutoff_hz, fs=rate_hz, output="sos")
        self.position_noise, self.pressure_noise, self.seed = position_noise, pressure_noise, seed
        self.reset()

    def reset(self, seed=None):
        self.rng = np.random.default_rng(self.seed if seed is None else seed)
        self._zi = None
        self._x = self._v = None

    def __call__(self, m: Measurement) -> Measurement:
        x = m.x_p + self.position_noise * self.rng.standard_normal(np.shape(m.x_p))
        if self._zi is None:  # start the filter at rest on the first sample
            self._zi = signal.sosfilt_zi(self.sos)[(...,) + (None,) * np.ndim(x)] * x
        xf, self._zi = signal.sosfilt(self.sos, np.asarray(x)[None], axis=0, zi=self._zi)
        xf = xf[0]
        v = np.zeros_like(xf) if self._x is None else (xf - self._x) / self.dt
        a = np.zeros_like(xf) if self._v is None else (v - self._v) / self.dt
        self._x, self._v = xf, v
        noise = lambda p: p + self.pressure_noise * self.rng.standard_normal(np.shape(p))  # noqa: E731
        return dataclasses.replace(m, x_p=xf, v_p=v, a_p=a, p_b=noise(m.p_b), p_t=noise(m.p_t))
