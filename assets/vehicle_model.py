"""The N-axle vehicle's static loads, linear model and modes (Eq 5.1-5.6 generalized,
VEHICLE_MODEL.md), from a ``vehicle_file.Vehicle``; and the MuJoCo model's poles by
finite differences (``mjd_transitionFD``) to check them against.

Coordinates (VEHICLE_MODEL.md): x forward from the CG, y left, z up; a body point at
(x, y) moves by z + x theta + y phi (Eq 5.4, with theta positive nose up: the thesis's
-l_f theta is the same model with theta's sign flipped). A beam axle's point at y moves by
z_a + y phi_a (Eq 5.5); an independent wheel by its own z_w. As in Eq 5.3-5.5 (and the
MuJoCo model), a suspension element acts between the body at (x_a, s spring_y) and the
wheel centre z_u at s wheel_y, s = +1 left, -1 right.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy import linalg, optimize

from roadsim.assets.vehicle_file import G, Axle, Vehicle, Wheel, as_dict

BODY_DOFS = ("bounce", "pitch", "roll")


def table_slope(table: np.ndarray, x: float) -> float:
    """Slope of the piecewise-linear table at x, as the plugin interpolates it; at a
    breakpoint, the mean of the two adjacent segments (what a central difference sees)."""
    xs, ys = table[:, 0], table[:, 1]
    slopes = np.diff(ys) / np.diff(xs)
    k = np.searchsorted(xs, x)
    if 0 < k < len(xs) and np.isclose(xs[k], x, atol=1e-12):
        return 0.5 * (slopes[k - 1] + slopes[k])
    return float(slopes[np.clip(k - 1, 0, len(slopes) - 1)])


def spring_rate(w: Wheel, compression: float = 0.0) -> float:
    """The suspension spring's rate [N/m] at ``compression`` [m] from design height (a
    table's local slope; its preload shifts forces, not slopes)."""
    return w.spring_stiffness if w.spring_table is None else table_slope(np.array(w.spring_table), compression)


def damper_rate(w: Wheel) -> float:
    """The damper's rate at rest [N s/m] (a table's local slope at zero rate)."""
    return w.damper_damping if w.damper_table is None else table_slope(np.array(w.damper_table), 0.0)


def spring_table(w: Wheel) -> tuple:
    """The wheel's spring as (compression [m], force [N]) points, not yet preloaded: its
    file table, or a linear spring over +-1 m."""
    k = w.spring_stiffness
    return w.spring_table if w.spring_table is not None else ((-1.0, -k), (1.0, k))


def damper_table(w: Wheel) -> tuple:
    """The wheel's damper as (compression rate [m/s], force [N]) points: its file table, or
    a linear damper over +-2 m/s."""
    c = w.damper_damping
    return w.damper_table if w.damper_table is not None else ((-2.0, -2.0 * c), (2.0, 2.0 * c))


def preloaded(table, load: float) -> np.ndarray:
    """A spring table's points shifted so that the design height (compression 0) carries ``load`` [N]."""
    table = np.array(table, dtype=float)
    table[:, 1] += load - np.interp(0.0, table[:, 0], table[:, 1])
    return table


def series_rate(w: Wheel) -> float:
    """The wheel's rate to ground [N/m]: suspension in series with the tire, k_s k_t / (k_s + k_t)."""
    k_s = spring_rate(w)
    return k_s * w.tire_stiffness / (k_s + w.tire_stiffness)


def static_axle_loads(v: Vehicle) -> dict[str, float]:
    """Each axle's share of the sprung weight [N] by axle name: the file's ``static_load_n``
    where given; else with two axles the lever rule, with three the rigid body (free in heave
    and pitch, level in roll) on each wheel's series rate (VEHICLE_MODEL.md, Static loads)."""
    if v.axles[0].static_load is not None:
        return {a.name: a.static_load for a in v.axles}
    if len(v.axles) == 2:
        front, rear = v.axles
        l_f, l_r = front.x, -rear.x
        wheelbase = l_f + l_r
        return {front.name: v.mass * G * l_r / wheelbase, rear.name: v.mass * G * l_f / wheelbase}
    k = np.array([sum(series_rate(w) for w in a.wheels) for a in v.axles])  # K_a [N/m]
    x = np.array([a.x for a in v.axles])
    # sum F_a = M_s g and sum x_a F_a = 0 with F_a = K_a (z + x_a theta), z and theta the
    # body's static deflection (down) and pitch
    z, theta = np.linalg.solve([[k.sum(), (k * x).sum()], [(k * x).sum(), (k * x * x).sum()]], [v.mass * G, 0.0])
    return {a.name: float(k_a * (z + x_a * theta)) for a, k_a, x_a in zip(v.axles, k, x)}


def static_spring_loads(v: Vehicle) -> dict[str, float]:
    """The sprung weight each wheel's suspension carries [N] by wheel name: its axle's share
    split by the moment balance of the body attachments (the left wheel carries
    F d_R / (d_L + d_R))."""
    loads = {}
    for a in v.axles:
        f = static_axle_loads(v)[a.name]
        d_l, d_r = a.left.spring_y, a.right.spring_y
        loads[a.left.name] = f * d_r / (d_l + d_r)
        loads[a.right.name] = f * d_l / (d_l + d_r)
    return loads


def static_wheel_loads(v: Vehicle) -> dict[str, float]:
    """Each wheel's static load on the ground [N] by wheel name: its spring's load and half
    its axle's own weight."""
    springs = static_spring_loads(v)
    return {name: springs[name] + a.mass * G / 2 for name, (a, _) in v.wheels.items()}


def design_heights(v: Vehicle) -> dict[str, float]:
    """Design z [m] above the ground of each axle (``<axle>_axle``: the wheel radius less
    the mean static tire deflection) and of the body CG (``cg``: the body attachments
    ``suspension_height`` above their axles, the CG on their least-squares line at x = 0,
    exact with two axles, and ``cg_height`` above it)."""
    wheel_loads = static_wheel_loads(v)
    heights = {f"{a.name}_axle": v.wheel_radius - _tire_deflection(a, wheel_loads) for a in v.axles}
    x = np.array([a.x for a in v.axles])
    z = np.array([heights[f"{a.name}_axle"] + a.suspension_height for a in v.axles])
    _, intercept = np.polyfit(x, z, 1)
    return {k: float(h) for k, h in heights.items()} | {"cg": float(intercept) + v.cg_height}


def _tire_deflection(a: Axle, wheel_loads: dict) -> float:
    """The axle's static tire deflection at design height [m]: its wheels' mean (the axle
    level; unequal left/right loads then roll it a little, ``static_compressions``)."""
    return float(np.mean([wheel_loads[w.name] / w.tire_stiffness for w in a.wheels]))


@dataclass(frozen=True)
class LinearModel:
    """M q'' + C q' + K q = (post inputs), posts held, about the static equilibrium."""

    dofs: tuple[str, ...]  # q's names, each also the name of the mode it dominates
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray


def dof_names(v: Vehicle) -> tuple[str, ...]:
    """q = (z, theta, phi, then per beam axle z_a, phi_a, per independent axle z_L, z_R),
    named bounce, pitch, roll, <axle>_hop, <axle>_tramp, <wheel>_hop."""
    names = list(BODY_DOFS)
    for a in v.axles:
        names += [f"{a.name}_hop", f"{a.name}_tramp"] if a.suspension == "beam" else [f"{w.name}_hop" for w in a.wheels]
    return tuple(names)


def _rows(v: Vehicle) -> tuple[tuple[str, ...], list[float], dict, list]:
    """(q's names, M's diagonal, each wheel's (suspension extension, wheel centre) gradient
    rows in q by wheel name, the auxiliary torques' (row, stiffness, damping))."""
    dofs = dof_names(v)
    n = len(dofs)
    index = {name: i for i, name in enumerate(dofs)}
    masses = [v.mass, v.pitch_inertia, v.roll_inertia]
    for a in v.axles:
        masses += [a.mass, a.roll_inertia] if a.suspension == "beam" else [a.mass / 2, a.mass / 2]
    wheels, aux = {}, []
    for a in v.axles:
        for w in a.wheels:
            wheel = np.zeros(n)  # z_u of the wheel centre, Eq 5.5
            if a.suspension == "beam":
                wheel[index[f"{a.name}_hop"]], wheel[index[f"{a.name}_tramp"]] = 1.0, w.side * w.wheel_y
            else:
                wheel[index[f"{w.name}_hop"]] = 1.0
            body = np.zeros(n)
            body[:3] = 1.0, a.x, w.side * w.spring_y  # z_s of the attachment, Eq 5.4
            wheels[w.name] = (body - wheel, wheel)
        # Eq 5.6: T_ar on the relative roll phi_a - phi; independent wheels' anti-roll bar on
        # the wheels' roll (z_L - z_R) / (y_L + y_R)
        roll = np.zeros(n)
        roll[2] = -1.0
        if a.suspension == "beam":
            roll[index[f"{a.name}_tramp"]] = 1.0
        else:
            span = a.left.wheel_y + a.right.wheel_y
            roll[index[f"{a.left.name}_hop"]], roll[index[f"{a.right.name}_hop"]] = 1.0 / span, -1.0 / span
        aux.append((roll, a.aux_roll_stiffness, a.aux_roll_damping))
    pitch = np.zeros(n)
    pitch[1] = 1.0
    aux.append((pitch, v.aux_pitch_stiffness, v.aux_pitch_damping))  # T_ap, Eq 5.6
    return dofs, masses, wheels, aux


def _assemble(v: Vehicle, compressions: dict) -> LinearModel:
    """K and C as sums over elements of k J J^T, the springs at their slopes at
    ``compressions`` (by wheel name)."""
    dofs, masses, wheels, aux = _rows(v)
    n = len(dofs)
    k_mat, c_mat = np.zeros((n, n)), np.zeros((n, n))
    for name, (axle, w) in v.wheels.items():
        extension, wheel = wheels[name]
        k_mat += spring_rate(w, compressions[name]) * np.outer(extension, extension)  # Eq 5.3
        c_mat += damper_rate(w) * np.outer(extension, extension)
        k_mat += w.tire_stiffness * np.outer(wheel, wheel)  # Eq 5.2, the post held
        c_mat += w.tire_damping * np.outer(wheel, wheel)
    for row, k, c in aux:
        k_mat += k * np.outer(row, row)
        c_mat += c * np.outer(row, row)
    return LinearModel(dofs, np.diag(masses), c_mat, k_mat)


def static_compressions(v: Vehicle, iterations: int = 4) -> dict[str, float]:
    """Each suspension's compression [m] at the static equilibrium by wheel name: zero at
    the design pose (each spring preloaded there to carry its static load), less the
    deflection K dq = f of the force the tires leave unbalanced there (each axle's tires at
    their mean deflection carry K_t times it, not their wheel's load: unequal left and right
    loads roll the axle), K at the springs' slopes at the compressions found (iterated)."""
    loads = static_wheel_loads(v)
    _, _, wheels, _ = _rows(v)
    f = sum((w.tire_stiffness * _tire_deflection(a, loads) - loads[name]) * wheels[name][1]
            for name, (a, w) in v.wheels.items())
    compressions = {name: 0.0 for name in v.wheels}
    for _ in range(iterations):
        dq = np.linalg.solve(_assemble(v, compressions).stiffness, f)
        compressions = {name: float(-wheels[name][0] @ dq) for name in v.wheels}
    return compressions


def linear_model(v: Vehicle) -> LinearModel:
    """Eq 5.1-5.6 linearized at the static equilibrium (``static_compressions``): tabulated
    springs at their local slopes there, dampers at zero rate (VEHICLE_MODEL.md)."""
    return _assemble(v, static_compressions(v))


@dataclass(frozen=True)
class Mode:
    name: str
    frequency_hz: float  # |lambda| / 2 pi; an overdamped pair's sqrt(lambda1 lambda2) / 2 pi
    damping_ratio: float  # -Re lambda / |lambda|; an overdamped pair's -(l1 + l2) / (2 sqrt(l1 l2)) >= 1


def modes(v: Vehicle) -> list[Mode]:
    """One mode per degree of freedom, by frequency: the eigenvalues of A = [[0, I],
    [-M^-1 K, -M^-1 C]], a complex pair once, an overdamped DOF's two real roots together,
    each named by the DOF that dominates its eigenvector (kinetic-energy share |v_i|^2 M_ii,
    one DOF per mode)."""
    lm = linear_model(v)
    n = len(lm.dofs)
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(lm.mass, lm.stiffness), -np.linalg.solve(lm.mass, lm.damping)]])
    ev, vec = linalg.eig(a)
    share = np.abs(vec[:n]) ** 2 * np.diag(lm.mass)[:, None]
    share /= share.sum(axis=0)
    real = np.abs(ev.imag) <= 1e-9 * np.abs(ev)
    found = [((complex(ev[i]),), share[:, i]) for i in np.flatnonzero(~real & (ev.imag > 0))]
    shape = vec[:n].real * np.sqrt(np.diag(lm.mass))[:, None]  # real roots' eigenvectors are real
    shape /= np.linalg.norm(shape, axis=0)
    roots = list(np.flatnonzero(real))
    while roots:  # pair the real roots whose eigenvectors are most alike (M-weighted cosine)
        i = roots.pop(0)
        j = max(roots, key=lambda r: abs(shape[:, i] @ shape[:, r]))
        roots.remove(j)
        found.append(((ev[i].real, ev[j].real), (share[:, i] + share[:, j]) / 2))
    rows, cols = optimize.linear_sum_assignment(np.array([s for _, s in found]), maximize=True)
    result = []
    for row, col in zip(rows, cols):
        lam = found[row][0]
        if len(lam) == 1:
            omega = abs(lam[0])
            zeta = -lam[0].real / omega
        else:
            omega = np.sqrt(lam[0] * lam[1])
            zeta = -(lam[0] + lam[1]) / (2 * omega)
        result.append(Mode(lm.dofs[col], float(omega / (2 * np.pi)), float(zeta)))
    return sorted(result, key=lambda m: m.frequency_hz)


def mujoco_poles(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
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


def info(v: Vehicle) -> dict:
    """The vehicle's parameters, static loads per wheel [N], design heights [m] and linear
    modes, JSON-ready (``roadsim vehicle info --json``)."""
    return {"name": v.name, "file": v.source, "parameters": as_dict(v),
            "static_spring_load_n": static_spring_loads(v), "static_wheel_load_n": static_wheel_loads(v),
            "design_heights_m": design_heights(v),
            "modes": [{"name": m.name, "frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio}
                      for m in modes(v)]}


def info_text(v: Vehicle) -> str:
    """``info`` for the console."""
    d = info(v)
    lines = [f"{v.name} ({v.source}): {len(v.axles)} axles, sprung mass {v.mass:g} kg, wheelbase {v.wheelbase:g} m"]
    for a in v.axles:
        lines.append(f"  {a.name:<6} x {a.x:+.3f} m, {a.suspension}, unsprung {a.mass:g} kg")
    lines.append("  static load per wheel [N]   spring      ground")
    for name in d["static_wheel_load_n"]:
        lines.append(f"    {name:<24} {d['static_spring_load_n'][name]:>9.1f} {d['static_wheel_load_n'][name]:>11.1f}")
    lines.append("  design heights [m]: " + ", ".join(f"{k} {h:.4f}" for k, h in d["design_heights_m"].items()))
    lines.append("  modes                 frequency [Hz]  damping ratio")
    for m in d["modes"]:
        lines.append(f"    {m['name']:<20} {m['frequency_hz']:>14.3f} {m['damping_ratio']:>14.3f}")
    return "\n".join(lines)
