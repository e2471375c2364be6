"""A quintic interpolating spline of a long uniformly sampled series, fitted window by window
so that its memory does not grow with the series' length.

The series' samples ``a`` to ``b`` (exclusive) are asked for when a window is first
evaluated: ``values(a, b)`` (shape (b - a, ...)) at the abscissae ``knots(a, b)``. Window
``w`` owns the samples ``w * window`` to ``(w + 1) * window`` and is fitted with
``SPLINE_MARGIN`` more samples on either side, then evaluated only on its own span (the
first and last windows out to the series' ends and beyond, as the whole spline
extrapolates). A series of up to ``window + SPLINE_MARGIN`` samples is one window: the
whole spline, bit for bit. A window equals the whole spline to rounding: an interpolating
quintic's response to a change decays by 0.43 a knot (the largest root magnitude of the
quintic B-spline's interpolation polynomial, de Boor, A Practical Guide to Splines, ch.
XIII), 1e-47 over the margin (tests/test_drive.py, tests/test_roads.py: bit for bit or
within 1e-12 of the peak).

``bound`` gives upper bounds of the derivatives' magnitudes per knot span (de Boor's
convex hull).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy import interpolate

from roadsim.roads import spline_bound

SPLINE_WINDOW, SPLINE_MARGIN = 1 << 18, 128
"""Samples a window owns (262 s of a drive at 1 kHz, 26 km of a profile at 0.1 m: the
bundled road at any spacing down to 2 mm, and its drive at any speed above 1.2 mph, is one
window) and the samples fitted beyond either end of it (response 0.43^128 = 1e-47)."""

KEPT_WINDOWS = 2
"""Fitted windows kept (the ones evaluated last): what a chunk of a few seconds reaches
(the front and rear axles' wheels may straddle a window's end), so that going through a
series in order fits each window once."""

DEGREE = 5
"""Quintic: the derivatives up to the third (what the NLC needs, Eq 4.37) are continuous."""


class WindowedSpline:
    """The quintic interpolating spline of ``points`` samples (module docstring) at about
    ``origin + k / rate`` (``rate``: samples per unit of abscissa, which only places a
    point in its window; ``knots(a, b)`` gives samples ``a`` to ``b``'s abscissae exactly)."""

    def __init__(self, knots: Callable[[int, int], np.ndarray], values: Callable[[int, int], np.ndarray],
                 points: int, rate: float, origin: float = 0.0, window: int = SPLINE_WINDOW):
        self._knots, self._values, self.points, self.window = knots, values, int(points), int(window)
        self._origin, self._per_window = origin, rate / window  # windows per unit of abscissa
        self.windows = max(1, -(-(self.points - SPLINE_MARGIN) // self.window))
        self._fitted = {}  # window -> (spline, {k: span bounds}), the KEPT_WINDOWS evaluated last

    def parts(self, u: np.ndarray) -> list[tuple]:
        """(window, the index of the points of ``u`` [abscissa] it evaluates: a mask, or
        ``...`` for all) for each window that ``u``'s points lie in."""
        if self.windows == 1:
            return [(0, ...)]
        index = np.clip(np.floor((u - self._origin) * self._per_window), 0, self.windows - 1).astype(int)
        return [(int(w), index == w) for w in np.unique(index)]

    def _window(self, w: int) -> tuple[interpolate.BSpline, dict]:
        """Window ``w``'s spline and its span bounds by derivative, fitted when first asked
        for (kept for the next calls)."""
        if w in self._fitted:
            self._fitted[w] = self._fitted.pop(w)  # the last one evaluated, at the end
        else:
            a = 0 if w == 0 else w * self.window - SPLINE_MARGIN
            b = self.points if w == self.windows - 1 else (w + 1) * self.window + SPLINE_MARGIN
            while len(self._fitted) >= KEPT_WINDOWS:
                del self._fitted[next(iter(self._fitted))]
            spline = interpolate.make_interp_spline(self._knots(a, b), self._values(a, b), k=DEGREE, axis=0)
            self._fitted[w] = spline, {}
        return self._fitted[w]

    def __call__(self, u, derivatives: int) -> np.ndarray:
        """(derivatives,) + u.shape + the samples' shape: the spline's first ``derivatives``
        derivatives (0th, 1st, ...) at the abscissae ``u``, window by window."""
        u = np.asarray(u, dtype=float)
        out = None
        for w, here in self.parts(u):
            spline = self._window(w)[0]
            if out is None:
                out = np.empty((derivatives,) + u.shape + spline.c.shape[1:])
            for k in range(derivatives):
                out[k][here] = spline(u[here], nu=k)
        return out

    def bound(self, u, derivatives: int) -> np.ndarray:
        """(derivatives,) + u.shape + the samples' shape: upper bounds of the magnitudes
        ``self(u, derivatives)`` takes: on the knot span of a point, a spline's k-th
        derivative is a convex combination of the B-spline coefficients of that derivative
        active there (de Boor), so at most the largest of their magnitudes, with the rounding
        of the direct evaluation added (``spline_bound.span_bounds``)."""
        u = np.asarray(u, dtype=float)
        out = None
        for w, here in self.parts(u):
            spline, cache = self._window(w)
            if out is None:
                out = np.empty((derivatives,) + u.shape + spline.c.shape[1:])
            span = spline_bound.spans(spline, u[here])
            for k in range(derivatives):
                if k not in cache:
                    cache[k] = spline_bound.span_bounds(spline, k)
                out[k][here] = cache[k][span]
        return out
