"""The N-axle vehicle's static loads (Eq 5.1-5.6 generalized, VEHICLE_MODEL.md), from a
``vehicle_file.Vehicle``.

Coordinates (VEHICLE_MODEL.md): x forward from the CG, y left, z up; a body point at
(x, y) moves by z + x theta + y phi (Eq 5.4, with theta positive nose up: the thesis's
-l_f theta is the same model with theta's sign flipped). A beam axle's point at y moves by
z_a + y phi_a (Eq 5.5); an independent wheel by its own z_w. As in Eq 5.3-5.5 (and the
MuJoCo model), a suspension element acts between the body at (x_a, s spring_y) and the
wheel centre z_u at s wheel_y, s = +1 left, -1 right.
"""

from __future__ import annotations

import numpy as np

from roadsim.assets.vehicle_file import G, Axle, Vehicle, Wheel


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
