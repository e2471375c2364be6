"""Upper bounds of a B-spline's derivatives' magnitudes, per knot span, for finding a
signal's peaks without evaluating it everywhere (``drive.peaks``).

On the knot span of x, a spline's k-th derivative is a convex combination of the B-spline
coefficients of that derivative active there (de Boor), so at most the largest of their
magnitudes. The direct evaluation (``spline(x, nu=k)``) sums the active coefficients after
differencing them k times, each difference scaled by at most 2 degree / (smallest knot
spacing), so its rounding is added: 64 eps |c|max (2 degree / dx)^k, with |c|max the
largest |coefficient| active on the span (a flat road at 1000 m has zero derivative
coefficients but derivatives of about eps 1000 (degree / dx)^k).
"""

from __future__ import annotations

import numpy as np
from scipy import interpolate


def spans(spline: interpolate.BSpline, x) -> np.ndarray:
    """The knot span of each x (at m - degree: 0 .. coefficients - degree - 1; x beyond the
    ends in the first or last span), the index into ``span_bounds``."""
    m = np.searchsorted(spline.t, x, side="right") - 1
    return np.clip(m, spline.k, spline.c.shape[0] - 1) - spline.k


def span_bounds(spline: interpolate.BSpline, k: int) -> np.ndarray:
    """(spans,) + the spline's trailing shape: per knot span, the largest |B-spline
    coefficient| of the k-th derivative active there (that derivative's coefficients
    m - degree .. m - k) plus the rounding of evaluating it directly (module docstring)."""
    windows = np.lib.stride_tricks.sliding_window_view
    c = np.abs((spline.derivative(k) if k else spline).c)
    count = spline.c.shape[0] - spline.k
    bound = windows(c, spline.k - k + 1, axis=0).max(axis=-1)[:count]
    dx = np.min(np.diff(spline.t)[spline.k:-spline.k])
    scale = windows(np.abs(spline.c), spline.k + 1, axis=0).max(axis=-1)
    return bound + 64 * np.finfo(float).eps * scale * (2 * spline.k / dx) ** k
