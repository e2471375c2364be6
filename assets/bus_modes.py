"""Linear modes of the seven-DOF vehicle: Eq 5.1-5.6 linearized directly (NumPy) and the
MuJoCo model linearized by finite differences (``mjd_transitionFD``), both at the static
equilibrium with the wheel bases held."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy import linalg

from roadsim.assets.vehicle_model import table_slope
from roadsim.assets.vehicles import VehicleParams


def equation_matrices(p: VehicleParams, compression: np.ndarray):
    """(M, C, K) of Eq 5.1-5.6 linearized about suspension compressions ``compression``
    (per corner, m) in q = (z_s, theta, phi, z_uf, phi_uf, z_ur, phi_ur)."""
    mass = np.diag([p.sprung_mass, p.pitch_inertia, p.roll_inertia, p.front_unsprung_mass,
                    p.front_axle_roll_inertia, p.rear_unsprung_mass, p.rear_axle_roll_inertia])
    k_mat, c_mat = np.zeros((7, 7)), np.zeros((7, 7))
    # Eq 5.4 / 5.5: z_si and z_ui as rows over q
    body = np.array([[1, -p.l_f, p.d[0], 0, 0, 0, 0], [1, -p.l_f, -p.d[1], 0, 0, 0, 0],
                     [1, p.l_r, -p.d[2], 0, 0, 0, 0], [1, p.l_r, p.d[3], 0, 0, 0, 0]], dtype=float)
    wheel = np.array([[0, 0, 0, 1, p.b[0], 0, 0], [0, 0, 0, 1, -p.b[1], 0, 0],
                      [0, 0, 0, 0, 0, 1, -p.b[2]], [0, 0, 0, 0, 0, 1, p.b[3]]], dtype=float)
    for k in range(4):
        a = body[k] - wheel[k]  # extension z_si - z_ui (compression is its negative)
        k_mat += table_slope(p.air_spring(k), compression[k]) * np.outer(a, a)  # Eq 5.3
        c_mat += table_slope(p.damper(k), 0.0) * np.outer(a, a)
        e = wheel[k]
        k_mat += p.tire_stiffness[k] * np.outer(e, e)  # Eq 5.2, bases held
        c_mat += p.tire_damping[k] * np.outer(e, e)
    for k_ar, c_ar, axle in ((p.aux_roll_stiffness[0], p.aux_roll_damping[0], 4),
                             (p.aux_roll_stiffness[1], p.aux_roll_damping[1], 6)):
        r = np.zeros(7)
        r[axle], r[2] = 1.0, -1.0  # phi_u - phi, Eq 5.6
        k_mat += k_ar * np.outer(r, r)
        c_mat += c_ar * np.outer(r, r)
    k_mat[1, 1] += p.aux_pitch_stiffness
    c_mat[1, 1] += p.aux_pitch_damping
    return mass, c_mat, k_mat


def modal_frequencies(mass, damping, stiffness) -> tuple[np.ndarray, np.ndarray]:
    """(undamped natural frequencies [Hz], eigenvectors) of M q'' + K q = 0, sorted."""
    w2, vec = linalg.eigh(stiffness, mass)
    order = np.argsort(w2)
    return np.sqrt(w2[order]) / (2 * np.pi), vec[:, order]


def damped_poles(mass, damping, stiffness) -> np.ndarray:
    """Eigenvalues of the first-order system, upper half-plane, by |s| [rad/s]."""
    n = mass.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    ev = np.linalg.eigvals(a)
    ev = ev[ev.imag > 0]
    return ev[np.argsort(np.abs(ev))]


def mujoco_poles(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "") -> np.ndarray:
    """Continuous-time poles of the vehicle DOFs from mjd_transitionFD at ``data`` (the
    other DOFs, e.g. actuators, must be absent or held), upper half-plane, by |s|."""
    nv = model.nv
    a = np.zeros((2 * nv + model.na, 2 * nv + model.na))
    mujoco.mjd_transitionFD(model, data, 1e-7, True, a, None, None, None)
    ev = np.linalg.eigvals(a)
    ev = ev[np.abs(ev) > 1e-12]
    s = np.log(ev.astype(complex)) / model.opt.timestep
    s = s[s.imag > 1e-6]
    return s[np.argsort(np.abs(s))]
