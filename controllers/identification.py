"""Grey-box identification of beta_e, C_v,1..4 and C_L from a logged run (App. B).

Eq B.1-B.2 at each sample k, with the static-valve flow model of Eq 4.2-4.3, are linear in
the unknowns once dp/dt is taken from the logged pressures:

  bottom: [-(V_b + A_b x) p_b', D_1, -D_2, p_t - p_b] . [1/beta_b, C_v1, C_v2, C_Lb] = A_b x'
  top:    [ (V_t - A_t x) p_t', D_3, -D_4, p_t - p_b] . [1/beta_t, C_v3, C_v4, C_Lt] = A_t x'

with D_1..D_4 of Eq B.5-B.8 built from the current i and the nominal p_S, p_R. (Eq B.3-B.4
print +D_2 and +D_4; with Eq 3.39-3.40 those orifices drain the chamber, hence the minus
signs, which give positive estimates.) Each system is solved by least squares. The thesis
then averages the two beta and the two C_L estimates, as ``estimates`` does here.
"""

from __future__ import annotations

import numpy as np


def _root(dp):
    return np.sign(dp) * np.sqrt(np.abs(dp))


def identify(params, t, x_p, v_p, p_b, p_t, current, p_s=None, p_r=None,
             filter_hz: float | None = None) -> dict:
    """Least-squares estimates from logged samples (SI arrays of equal length).

    ``params`` supplies the geometry (areas, volumes) and the nominal p_S, p_R; dp/dt is
    the central difference of the logged pressures (end samples dropped). ``filter_hz``
    low-passes every logged signal alike (zero-phase 2nd-order Butterworth, offline) before
    the regression, which noisy pressures need before they are differentiated."""
    t, x, v, pb, pt, i = (np.asarray(a, dtype=float) for a in (t, x_p, v_p, p_b, p_t, current))
    if not (t.ndim == 1 and all(a.shape == t.shape for a in (x, v, pb, pt, i)) and t.size > 10):
        raise ValueError("t, x_p, v_p, p_b, p_t and current must be 1-D arrays of one length > 10")
    if filter_hz is not None:
        from scipy import signal

        fs = 1.0 / float(np.mean(np.diff(t)))
        if not 0 < filter_hz < fs / 2:
            raise ValueError(f"filter_hz = {filter_hz!r} must lie in (0, {fs / 2:g})")
        sos = signal.butter(2, filter_hz, fs=fs, output="sos")
        x, v, pb, pt, i = (signal.sosfiltfilt(sos, a) for a in (x, v, pb, pt, i))
    p_s = params.supply_pressure if p_s is None else np.asarray(p_s, dtype=float)
    p_r = params.return_pressure if p_r is None else np.asarray(p_r, dtype=float)
    dpb = np.gradient(pb, t)
    dpt = np.gradient(pt, t)
    core = slice(1, -1)
    i_bar = i - params.valve.current_offset
    pos, neg = np.maximum(i_bar, 0.0), np.maximum(-i_bar, 0.0)
    d1 = pos * _root(p_s - pb)  # Eq B.5
    d2 = neg * _root(pb - p_r)  # Eq B.6
    d3 = pos * _root(pt - p_r)  # Eq B.7
    d4 = neg * _root(p_s - pt)  # Eq B.8
    a_b, a_t = params.area_bottom, params.area_top
    rows_b = np.column_stack([-(params.volume_bottom + a_b * x) * dpb, d1, -d2, pt - pb])[core]
    rows_t = np.column_stack([(params.volume_top - a_t * x) * dpt, d3, -d4, pt - pb])[core]
    sol_b = np.linalg.lstsq(rows_b, (a_b * v)[core], rcond=None)[0]
    sol_t = np.linalg.lstsq(rows_t, (a_t * v)[core], rcond=None)[0]
    beta_b, beta_t = 1 / sol_b[0], 1 / sol_t[0]
    return {
        "bulk_modulus_bottom": float(beta_b), "bulk_modulus_top": float(beta_t),
        "bulk_modulus": float(0.5 * (beta_b + beta_t)),
        "cv1": float(sol_b[1]), "cv2": float(sol_b[2]), "cv3": float(sol_t[1]), "cv4": float(sol_t[2]),
        "leakage_bottom": float(sol_b[3]), "leakage_top": float(sol_t[3]),
        "leakage": float(0.5 * (sol_b[3] + sol_t[3])),
    }


def true_values(params) -> dict:
    cv = params.valve.cv
    return {"bulk_modulus": params.bulk_modulus, "cv1": cv[0], "cv2": cv[1], "cv3": cv[2],
            "cv4": cv[3], "leakage": params.leakage_internal}
