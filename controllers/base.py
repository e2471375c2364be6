"""The interface every controller shares.

A controller is built from nominal actuator parameters (``ServoActuatorParams``) and its
gains, validated on construction. It runs at its own sample rate: ``__call__(t, m, r)``
is meant to be called every physics step and recomputes the current only when t reaches
the next sample, holding it otherwise (zero-order hold). Outputs are valve currents [A]
after the offset current is added and saturation at +-i_max. All quantities are NumPy
arrays whose last axis runs over actuators; any leading axes (a batch of simulations)
broadcast.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Measurement:
    """What a controller may read, SI, arrays of shape (..., n_actuators)."""

    x_p: np.ndarray  # piston position [m]
    v_p: np.ndarray  # piston velocity [m/s]
    a_p: np.ndarray  # piston acceleration [m/s^2]
    p_b: np.ndarray  # bottom-chamber pressure [Pa]
    p_t: np.ndarray  # top-chamber pressure [Pa]
    load_force: np.ndarray  # F_L estimate [N]
    load_force_rate: np.ndarray  # dF_L/dt estimate [N/s]
    p_s: np.ndarray | None = None  # supply pressure at the valve [Pa]
    p_r: np.ndarray | None = None  # return pressure at the valve [Pa]
    j_p: np.ndarray | None = None  # piston jerk [m/s^3] (load-force control only)
    x_v: np.ndarray | None = None  # spool position [m] (valve-aware control only)
    v_v: np.ndarray | None = None  # spool velocity [m/s]

    def select(self, index) -> "Measurement":
        """The record of the actuators ``index`` (last axis)."""
        return Measurement(**{name: None if value is None else value[..., index]
                              for name, value in vars(self).items()})


def _positive(name: str, value) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} must be a finite number > 0")
    return value


class Controller(abc.ABC):
    """Sampling, hold, offset and saturation around a control law ``_law``."""

    def __init__(self, params, rate_hz: float, current_max: float | None = None):
        self.params = params
        self.rate_hz = _positive("rate_hz", rate_hz)
        self.period = 1.0 / self.rate_hz
        self.current_max = _positive("current_max", params.valve.current_max if current_max is None else current_max)
        self.current_offset = params.valve.current_offset
        self.reset()

    def reset(self) -> None:
        self._t0 = None  # time of the first sample
        self._samples = 0  # samples taken; the next is due at t0 + samples * period
        self._held = None
        self._previous = None  # i at the previous sample, for the sign rule (Sec. 4.1.2.1)

    def due(self, t: float) -> bool:
        """Whether a call at time t [s] takes a new sample (on the grid t0 + k period)."""
        if self._t0 is None:
            return True
        return t >= self._t0 + self._samples * self.period - 1e-6 * self.period

    def __call__(self, t: float, measurement: Measurement, reference) -> np.ndarray:
        if not np.isfinite(t):
            raise ValueError(f"t = {t!r} must be finite")
        if self.due(t):
            i_bar = np.asarray(self._law(measurement, reference), dtype=float)
            current = np.clip(i_bar + self.current_offset, -self.current_max, self.current_max)
            self._previous = current - self.current_offset
            self._held = current
            if self._t0 is None:
                self._t0 = t
            # the next grid point after t (a late call does not bunch samples up)
            self._samples = int(np.floor((t - self._t0) / self.period + 1e-6)) + 1
        return self._held

    def previous_sign(self, shape) -> np.ndarray:
        """sgn of the previous sample's ī (>= 0 counts as +), the Near IO rule."""
        if self._previous is None:
            return np.ones(shape)
        return np.where(self._previous >= 0, 1.0, -1.0)

    @abc.abstractmethod
    def _law(self, measurement: Measurement, reference) -> np.ndarray:
        """ī_v = i_v - i_voff [A] at a sample, before saturation."""
