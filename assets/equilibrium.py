"""Static equilibrium of a vehicle on fixed bases, solved from the force balance."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy import optimize

from roadsim.assets.vehicles import VEHICLE_DOFS


def vehicle_dof_addresses(model: mujoco.MjModel, prefix: str = "") -> np.ndarray:
    """qpos (= dof, all scalar joints) addresses of the seven vehicle joints."""
    return np.array([model.jnt_qposadr[model.joint(prefix + name).id] for name in VEHICLE_DOFS])


def solve(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "", tol: float = 1e-10) -> np.ndarray:
    """Vehicle joint positions where all seven accelerations vanish at zero velocity, with
    every other joint held where ``data`` has it; leaves ``data`` there and returns them."""
    adr = vehicle_dof_addresses(model, prefix)
    dof = np.array([model.jnt_dofadr[model.joint(prefix + n).id] for n in VEHICLE_DOFS])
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
