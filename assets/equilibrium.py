"""Static equilibrium of a vehicle on fixed bases, solved from the force balance.

The vehicle's joints are named by the caller (``vehicles.VEHICLE_DOFS``), so this module
imports nothing of the vehicle models that use it."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy import optimize


def joint_addresses(model: mujoco.MjModel, joints, prefix: str = "") -> np.ndarray:
    """qpos (= dof, all scalar joints) addresses of the vehicle's ``joints``."""
    return np.array([model.jnt_qposadr[model.joint(prefix + name).id] for name in joints])


def solve(model: mujoco.MjModel, data: mujoco.MjData, joints, prefix: str = "", tol: float = 1e-10) -> np.ndarray:
    """Positions of the vehicle's ``joints`` where their accelerations vanish at zero
    velocity, with every other joint held where ``data`` has it; leaves ``data`` there and
    returns them."""
    adr = joint_addresses(model, joints, prefix)
    dof = np.array([model.jnt_dofadr[model.joint(prefix + n).id] for n in joints])
    data.qvel[:] = 0

    def residual(q):
        data.qpos[adr] = q
        mujoco.mj_forward(model, data)
        return data.qacc[dof].copy()

    sol = optimize.root(residual, data.qpos[adr].copy(), method="hybr", tol=tol)
    # judged by the residual itself: from an exact start hybr reports "no progress"
    if np.max(np.abs(residual(sol.x))) > 1e-6:
        raise RuntimeError(f"static equilibrium not found: {sol.message}")
    return sol.x
