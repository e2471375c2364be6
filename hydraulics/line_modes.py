"""Modal (finite-dimensional, state-space) approximations of a transmission line.

* ``PressureOutputModes``: the pressure-input/pressure-output causality of Eq 3.2,
  u = (p_u, q_d), y = (p_d, q_u), Eq 3.8-3.14: n quadratic modes at the blocked-line
  frequencies w_ci = pi (i - 1/2) c / l (Eq 3.9), the input-matrix steady-state correction
  G (Eq 3.12-3.14), and optional per-mode frequency-dependent corrections alpha_i, beta_i
  (Yang and Tobler): with them mode i has w_n = w_ci / alpha_i and zeta = 4 w_c beta_i / w_ci,
  and ``correction="dissipative"`` chooses alpha_i, beta_i so that these equal the poles of
  the exact dissipative model (found numerically from cosh Gamma = 0); ``"none"`` keeps the
  linear-friction modes (alpha = beta = 1).
* ``FlowOutputModes``: the pressures-input/flows-output causality of Eq 3.16,
  u = (p_u, p_d), y = (q_u, q_d), Eq 3.21-3.29: a first-order (R-L) term plus n quadratic
  modes at lambda_i = i pi / D_n; exact at steady state without correction.

Eq 3.11 prints the steady-state resistance as 8 D_n; dimensionally it is 8 Z_0 D_n (as in
Eq 3.14), the Poiseuille resistance, which is what is used here. Eq 3.26 prints the output
row of q_d as [1, (-1)^i]; Eq 3.21 gives q_d,i = (-1)^i q_u,i, i.e. [0, (-1)^i], used here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadsim.hydraulics.transmission_line import (
    LineSection,
    blocked_line_pole,
    pole_frequency_damping,
)

CORRECTIONS = ("none", "dissipative")


@dataclass(frozen=True)
class StateSpace:
    """x' = a x + b u, y = c x + d u (SI time)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray

    def frequency_response(self, s: np.ndarray) -> np.ndarray:
        """Transfer matrix at complex frequencies s [rad/s], shape (len(s), ny, nu)."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        n = self.a.shape[0]
        resolvent = s[:, None, None] * np.eye(n) - self.a
        return self.c @ np.linalg.solve(resolvent, np.broadcast_to(self.b, (len(s),) + self.b.shape)) + self.d

    def steady_state_gain(self) -> np.ndarray:
        """y/u at s = 0: d - c a^-1 b."""
        return self.d - self.c @ np.linalg.solve(self.a, self.b)

    def steady_state(self, u: np.ndarray) -> np.ndarray:
        """The state at rest for constant input u: -a^-1 b u (Eq 3.15)."""
        return -np.linalg.solve(self.a, self.b @ np.asarray(u, dtype=float))


def dissipative_corrections(line: LineSection, modes: int) -> tuple[np.ndarray, np.ndarray]:
    """(alpha_i, beta_i), i = 1..modes, that place the modal poles of Eq 3.8 on the exact
    dissipative model's blocked-line poles."""
    dn = line.dissipation_number
    alpha, beta = np.empty(modes), np.empty(modes)
    for i in range(1, modes + 1):
        w_ci = np.pi * (i - 0.5) / dn  # normalised by w_c
        w_n, zeta = pole_frequency_damping(blocked_line_pole(i, dn, "dissipative"))
        alpha[i - 1] = w_ci / w_n
        beta[i - 1] = zeta * w_ci / 4
    return alpha, beta


class PressureOutputModes:
    """Eq 3.8-3.14 for one line section with ``modes`` modes."""

    def __init__(self, line: LineSection, modes: int, correction: str = "dissipative"):
        if not (isinstance(modes, (int, np.integer)) and modes >= 1):
            raise ValueError(f"modes = {modes!r} must be an integer >= 1")
        if correction not in CORRECTIONS:
            raise ValueError(f"correction = {correction!r}; allowed: {', '.join(CORRECTIONS)}")
        self.line, self.modes, self.correction = line, int(modes), correction
        if correction == "dissipative":
            self.alpha, self.beta = dissipative_corrections(line, self.modes)
        else:
            self.alpha, self.beta = np.ones(self.modes), np.ones(self.modes)
        self.system = self._build()

    def _blocks(self):
        line = self.line
        z0, wc, c, l = line.impedance, line.viscosity_frequency, line.wave_speed, line.length
        for i in range(1, self.modes + 1):
            sign = (-1.0) ** (i + 1)
            w_ci = np.pi * (i - 0.5) * c / l  # Eq 3.9
            al, be = self.alpha[i - 1], self.beta[i - 1]
            a_i = np.array([[0.0, sign * z0 * w_ci], [-sign * w_ci / (z0 * al**2), -8 * wc * be / al]])
            b_i = np.array([[0.0, -2 * z0 * c / l], [2 * c / (l * z0 * al**2), 0.0]])
            yield a_i, b_i

    def _build(self) -> StateSpace:
        blocks = list(self._blocks())
        n = 2 * self.modes
        a = np.zeros((n, n))
        b = np.zeros((n, 2))
        total = np.zeros((2, 2))
        for k, (a_i, b_i) in enumerate(blocks):
            a[2 * k:2 * k + 2, 2 * k:2 * k + 2] = a_i
            b[2 * k:2 * k + 2] = b_i
            total += np.linalg.solve(a_i, b_i)
        target = np.array([[1.0, -self.line.resistance], [0.0, 1.0]])  # Eq 3.11 (8 Z_0 D_n)
        g = -np.linalg.solve(total, target)  # Eq 3.14
        c = np.tile(np.eye(2), (1, self.modes))  # Eq 3.10
        return StateSpace(a=a, b=b @ g, c=c, d=np.zeros((2, 2)))

    def modal_poles(self) -> np.ndarray:
        """Upper-half-plane eigenvalues of the modal system [rad/s], by mode."""
        ev = np.linalg.eigvals(self.system.a)
        ev = ev[ev.imag > 0]
        return ev[np.argsort(np.abs(ev))]


class FlowOutputModes:
    """Eq 3.21-3.29 for one line section: the first-order term plus ``modes`` quadratic modes."""

    def __init__(self, line: LineSection, modes: int):
        if not (isinstance(modes, (int, np.integer)) and modes >= 0):
            raise ValueError(f"modes = {modes!r} must be an integer >= 0")
        self.line, self.modes = line, int(modes)
        self.system = self._build()

    def _build(self) -> StateSpace:
        line = self.line
        zd = line.impedance * line.dissipation_number
        wc = line.viscosity_frequency
        blocks = [(-8 * np.eye(2), np.array([[1.0, -1.0], [1.0, -1.0]]) / zd, np.eye(2))]  # Eq 3.25
        for i in range(1, self.modes + 1):
            lam = i * np.pi / line.dissipation_number  # Eq 3.20
            sign = (-1.0) ** i
            blocks.append((np.array([[0.0, -lam**2], [1.0, -8.0]]),
                           2 / zd * np.array([[0.0, 0.0], [1.0, -sign]]),
                           np.array([[0.0, 1.0], [0.0, sign]])))
        n = 2 * len(blocks)
        a, b, c = np.zeros((n, n)), np.zeros((n, 2)), np.zeros((2, n))
        for k, (a_i, b_i, c_i) in enumerate(blocks):
            a[2 * k:2 * k + 2, 2 * k:2 * k + 2] = a_i
            b[2 * k:2 * k + 2] = b_i
            c[:, 2 * k:2 * k + 2] = c_i
        return StateSpace(a=wc * a, b=wc * b, c=c, d=np.zeros((2, 2)))  # Eq 3.22: (1/w_c) x' = A x + B u
