"""International Roughness Index by ASTM E1926 (Sayers' quarter-car algorithm).

The Golden Car (k1 = k_t/m_s = 653, k2 = k_s/m_s = 63.3, c = c_s/m_s = 6.0 1/s,
mu = m_u/m_s = 0.15) runs at 80 km/h over the profile's slope, smoothed by a 250 mm
moving average, with an 11 m lead-in that sets the initial states. IRI is the mean
rectified suspension slope |z_s' - z_u'| in m/km.

Sample counts as the standard's reference program (Sayers' BASIC/FORTRAN code of World
Bank Technical Paper 46 and ASTM E1926) takes them: the nearest integer with halves away
from zero, NINT(x) = floor(x + 0.5) for x > 0 (Python's ``round`` takes halves to even:
round(2.5) = 2). The moving-average base spans k = max(1, NINT(0.25 / dx)) intervals
(k = 3 at 0.1 m, a 0.3 m base); the initial slope z_s' = z_u' = (y(11 m) - y(0)) / 11 m
uses the sample NINT(11 / dx) (the profile's length where it is shorter), the
velocities start at zero.

Each slope sample u_n = (y[n+k] - y[n]) / (k dx) is held over one step dx / V; the
states follow exactly per step, x_n = ST x_{n-1} + PR u_n with ST = exp(A dt) and
PR = A^-1 (ST - I) B. That recursion runs in the Golden Car's modes (ST = W diag(mu)
W^-1): each mode is a first-order recursion, filtered by ``scipy.signal.lfilter`` in
chunks whose end state starts the next chunk, so a long profile costs no Python loop per
sample and memory of one array of its length. Sample n is the step over
[x_n, x_n + dx]: a profile of N samples (at least k + 1) has N - k steps, covering
0 to (N - k) dx (499.8 m of the bundled road's 500 m at dx = 0.1 m, k = 3), and
``iri_segments`` sums them per segment with the car carried on through the segment ends.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import linalg, signal

K1, K2, C, MU = 653.0, 63.3, 6.0, 0.15
SPEED = 80.0 / 3.6  # m/s
BASE_LENGTH = 0.25  # m, moving-average base
LEAD_IN = 11.0  # m
CHUNK = 1 << 16
"""Steps per ``lfilter`` call (bounds the temporary arrays, not the result)."""

IN_PER_MI = 0.0254 / 1.609344
"""m/km in one in/mi (170 in/mi = 2.683 m/km)."""


def golden_car():
    """(A, B, C) of the Golden Car with slope input and output z_s' - z_u' (per unit time)."""
    a = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-K2, -C, K2, C],
                  [0.0, 0.0, 0.0, 1.0],
                  [K2 / MU, C / MU, -(K1 + K2) / MU, -C / MU]])
    b = np.array([0.0, 0.0, 0.0, K1 / MU])
    c = np.array([1.0, 0.0, -1.0, 0.0])
    return a, b, c


def response(wavenumber):
    """|H(n)|: rectified-slope gain of the Golden Car at spatial frequency n [cycles/m]."""
    a, b, c = golden_car()
    s = 2j * np.pi * np.asarray(wavenumber, dtype=float) * SPEED
    return np.abs([c @ np.linalg.solve(si * np.eye(4) - a, b) for si in np.atleast_1d(s)])


def nint(x: float) -> int:
    """Nearest integer, halves away from zero (FORTRAN NINT), of x >= 0; x is taken to 1e-9
    relative so that 0.25 / 0.1 counts as the half it is meant to be."""
    return math.floor(x * (1 + 1e-9) + 0.5)


def base_samples(spacing: float) -> int:
    """k: intervals of the 250 mm moving-average base at ``spacing`` [m]."""
    return max(1, nint(BASE_LENGTH / spacing))


def discrete_golden_car(spacing: float):
    """(ST, PR): the exact step of the Golden Car over dt = spacing / V for a held input."""
    a, b, _ = golden_car()
    st = linalg.expm(a * spacing / SPEED)
    return st, np.linalg.solve(a, (st - np.eye(4)) @ b)


def rectified_slope(elevation, spacing: float) -> np.ndarray:
    """|z_s' - z_u'| [m/m] after each of the profile's N - k steps (module docstring)."""
    z = np.asarray(elevation, dtype=float)
    if z.ndim != 1 or z.size < 3 or not np.all(np.isfinite(z)):
        raise ValueError("elevation must be a finite 1-D array of at least 3 samples")
    if not spacing > 0:
        raise ValueError(f"spacing = {spacing!r} must be > 0")
    base = base_samples(spacing)
    if z.size < base + 1:
        raise ValueError(f"profile of {z.size} samples; allowed: at least {base + 1}, one slope across the "
                         f"250 mm moving-average base ({base} intervals at {spacing:g} m)")
    lead = nint(LEAD_IN / spacing)
    first = min(lead, z.size - 1)
    y0 = (z[first] - z[0]) / (LEAD_IN if first == lead else first * spacing)
    st, pr = discrete_golden_car(spacing)
    mu, w = np.linalg.eig(st)
    beta = np.linalg.solve(w, pr)
    gain = golden_car()[2] @ w
    q = np.linalg.solve(w, np.array([y0, 0.0, y0, 0.0]))  # modal states
    steps = z.size - base
    out = np.empty(steps)
    for start in range(0, steps, CHUNK):
        stop = min(start + CHUNK, steps)
        u = (z[start + base:stop + base] - z[start:stop]) / (base * spacing)  # the slope averaged over the base
        y = np.zeros(stop - start)
        for m in range(4):
            qm, _ = signal.lfilter([beta[m]], [1.0, -mu[m]], u, zi=[mu[m] * q[m]])
            q[m] = qm[-1]
            y += (gain[m] * qm).real
        np.abs(y, out=out[start:stop])
    return out


def iri(elevation, spacing: float) -> float:
    """IRI [m/km] of a profile sampled every ``spacing`` [m]."""
    return 1000.0 * float(np.mean(rectified_slope(elevation, spacing)))


def iri_segments(elevation, spacing: float, segment_m: float):
    """(start_m, end_m, IRI [m/km]) per segment of ``segment_m`` [m] from the profile's
    first sample, the car carried on through the segment ends: step n (over
    [n dx, (n + 1) dx]) belongs to the segment holding its start; the last segment ends
    with the last step, at (N - k) dx (module docstring). The steps' count weights make
    the length-weighted mean of the segments the whole profile's IRI."""
    if not (np.isfinite(segment_m) and segment_m >= spacing):
        raise ValueError(f"segment_m = {segment_m!r} must be a finite length >= the spacing {spacing:g} m")
    rs = rectified_slope(elevation, spacing)
    index = np.floor(np.arange(rs.size) * spacing / segment_m + 1e-9).astype(np.int64)
    first = np.flatnonzero(np.diff(index, prepend=-1))
    counts = np.diff(np.append(first, rs.size))
    return first * spacing, (first + counts) * spacing, 1000.0 * np.add.reduceat(rs, first) / counts
