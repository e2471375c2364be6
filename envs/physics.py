"""Named accessors of the rig's simulations (cf. dm_control's ``suite/cartpole.py``
``Physics.cart_position()``): the task reads and writes the rig through them (and, for its
native step, through the arrays they read, ``envs/task_step.py``).

``RigPhysics`` works on state arrays with a leading simulation axis, whatever holds them:
one ``MjData`` (``mjdata_array``), a ``mujoco.batch.Batch`` (its ``bind``) or the
dm_control ``Physics`` of ``envs/suite.py`` (a subclass). The same code then serves the
single, the vectorized and the dm_env environment, which is what makes their trajectories
bit-identical. ``arrays`` returns the same array for a field until its MjData changes (new
models, a new MjData), so the native step takes their addresses once. ``RigLayout`` holds
every address into those arrays: the one place that knows the plugin's state and sensor
layout (hydraulics/plugin/servo_actuator.h).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import mujoco
import numpy as np

from roadsim.assets.vehicles import vertical_acceleration_address
from roadsim.controllers.native import REFERENCE_SIZE
from roadsim.hydraulics import schema
from roadsim.hydraulics.mjcf import SENSOR_SUFFIX

# offsets inside one servo-actuator's plugin state and sensor and a suspension sensor, from
# the plugin's schema (hydraulics/plugin/*_schema.h)
_P_BOTTOM, _P_TOP, _FAULTS, _REST_CURRENT = (schema.ACTUATOR_STATE[k].offset
                                             for k in ("p_b", "p_t", "faults", "rest_current"))
_SENSOR_CURRENT = schema.SERVOACTUATOR_SENSOR["valve_current"].offset  # i_v applied over the last step
_SUSPENSION_FORCE = schema.SUSPENSION_SENSOR["force"].offset  # a tire's force


@dataclass(frozen=True)
class RigLayout:
    """Addresses of the servo-actuated posts' quantities in MjData arrays, in actuator order.

    ``RigLayout.of(model, load_sensors, vehicle_prefix)``: ``load_sensors`` names per post a
    suspension sensor whose force is the post's load, or is None to use the joint's spring
    and damper (a specimen); ``accelerometers`` names the vehicle's ``framelinacc`` sensors
    whose vertical values are its accelerations (a vehicle model's ``accelerometers``, each
    one sensor, prefixed as on the rig), or is None for a rig without vehicle. Models of
    one rig with other plant parameters share the layout.
    """

    qpos: np.ndarray
    dof: np.ndarray
    ctrl: np.ndarray
    state: np.ndarray  # start of each actuator's plugin state
    current: np.ndarray  # sensordata of i_v
    load: np.ndarray | None  # sensordata of the tire force
    spring: np.ndarray  # K_L [N/m] of a specimen
    damper: np.ndarray  # B_L [N s/m] of a specimen
    accelerometers: np.ndarray | None  # sensordata of the vertical accelerations
    gravity: float  # [m/s^2]
    sizes: tuple[int, int, int, int]  # nq, nv, the plugin state's and sensordata's sizes

    @classmethod
    def of(cls, model: mujoco.MjModel, load_sensors=None, accelerometers=None) -> "RigLayout":
        ids = [i for i in range(model.nactuator) if model.actuator_plugin[i] >= 0]
        joints = model.actuator_trnid[ids, 0]
        dof = model.jnt_dofadr[joints]
        return cls(
            qpos=model.jnt_qposadr[joints], dof=dof, ctrl=model.actuator_ctrladr[ids],
            state=model.plugin_stateadr[model.actuator_plugin[ids]],
            current=np.array([model.sensor(model.actuator(i).name + SENSOR_SUFFIX).adr[0] + _SENSOR_CURRENT
                              for i in ids]),
            load=None if load_sensors is None else np.array(
                [model.sensor(s).adr[0] + _SUSPENSION_FORCE for s in load_sensors]),
            spring=model.jnt_stiffness[joints].copy(), damper=model.dof_damping[dof].copy(),
            accelerometers=None if accelerometers is None else np.array(
                [vertical_acceleration_address(model, s) for s in accelerometers]),
            gravity=float(-model.opt.gravity[2]), sizes=(model.nq, model.nv, model.npluginstate, model.nsensordata))

    @property
    def n_posts(self) -> int:
        return len(self.qpos)

    @cached_property
    def chambers(self) -> np.ndarray:
        """Plugin-state addresses of (p_b, p_t) per post, (n_posts, 2), made once."""
        return np.stack([self.state + _P_BOTTOM, self.state + _P_TOP], axis=-1)

    @cached_property
    def ctrl_columns(self) -> slice | np.ndarray:
        """``ctrl`` as a slice where the posts' controls are contiguous and in order."""
        contiguous = np.array_equal(self.ctrl, np.arange(self.ctrl[0], self.ctrl[0] + len(self.ctrl)))
        return slice(int(self.ctrl[0]), int(self.ctrl[0]) + len(self.ctrl)) if contiguous else self.ctrl


def mjdata_array(data: mujoco.MjData, name: str) -> np.ndarray:
    """The field ``name`` of one MjData as a live (1, size) view."""
    return np.asarray(getattr(data, name)).reshape(1, -1)


class RigPhysics:
    """Named quantities of the posts, in actuator order, each (nsim, n_posts) unless stated.

    ``arrays(name)`` returns the MjData field ``name`` as a live (nsim, size) array (a
    subclass may define it as a method). Readings: ``plate_positions()`` [m],
    ``plate_velocities()`` [m/s], ``chamber_pressures()`` and ``load_pressures()`` [Pa],
    ``load_forces()`` [N], ``valve_currents()`` [A], ``vehicle_accelerations()`` [m/s^2],
    ``rest_currents()`` [A], ``faults()``, ``state_is_finite()``; writes:
    ``set_residuals()`` (ctrl [A]), ``set_reference_blocks()`` (userdata).
    """

    def __init__(self, layout: RigLayout, arrays):
        self.layout, self.arrays = layout, arrays

    def plate_positions(self) -> np.ndarray:
        """x_p [m], 0 at mid-stroke."""
        return self.arrays("qpos")[:, self.layout.qpos]

    def plate_velocities(self) -> np.ndarray:
        """v_p [m/s]."""
        return self.arrays("qvel")[:, self.layout.dof]

    def chamber_pressures(self) -> np.ndarray:
        """(p_b, p_t) [Pa], (nsim, n_posts, 2)."""
        return self.arrays("plugin_state")[:, self.layout.chambers]

    def load_pressures(self) -> np.ndarray:
        """p_L = p_b - p_t [Pa], Eq 4.18."""
        s, chambers = self.arrays("plugin_state"), self.layout.chambers
        return s[:, chambers[:, 0]] - s[:, chambers[:, 1]]

    def rest_currents(self) -> np.ndarray:
        """The valve currents [A] that hold each spool where the plugin's reset put it
        (attribute ``reset_spool``)."""
        return self.arrays("plugin_state")[:, self.layout.state + _REST_CURRENT]

    def faults(self) -> np.ndarray:
        """Fault bitmasks (hydraulics.accessor.FAULTS), int."""
        return self.arrays("plugin_state")[:, self.layout.state + _FAULTS].astype(int)

    def state_is_finite(self) -> np.ndarray:
        """Whether qpos, qvel and the plugin state of each simulation are finite, (nsim,)."""
        return (np.isfinite(self.arrays("qpos")).all(axis=1) & np.isfinite(self.arrays("qvel")).all(axis=1)
                & np.isfinite(self.arrays("plugin_state")).all(axis=1))

    def load_forces(self) -> np.ndarray:
        """Force of the load on each plate [N]: the tire's (sensor, as of the last forward
        pass) or the specimen's K_L x_p + B_L v_p."""
        if self.layout.load is not None:
            return self.arrays("sensordata")[:, self.layout.load]
        return self.layout.spring * self.plate_positions() + self.layout.damper * self.plate_velocities()

    def valve_currents(self) -> np.ndarray:
        """i_v [A] applied over the last step (sensor)."""
        return self.arrays("sensordata")[:, self.layout.current]

    def vehicle_accelerations(self) -> np.ndarray:
        """Vertical accelerations [m/s^2] of the sprung mass and each axle (the vehicle
        model's ``accelerometers``), gravity removed, (nsim, accelerometers); (nsim, 0)
        without a vehicle."""
        if self.layout.accelerometers is None:
            return np.zeros((self.arrays("qpos").shape[0], 0))
        return self.arrays("sensordata")[:, self.layout.accelerometers] - self.layout.gravity

    def set_residuals(self, currents, rows=None) -> None:
        """Residual valve currents [A] (ctrl of the posts) of simulations ``rows`` (None:
        all), (rows, n_posts)."""
        columns = self.layout.ctrl_columns
        if rows is not None:
            rows = np.asarray(rows) if isinstance(columns, slice) else np.asarray(rows)[:, None]
        self.arrays("ctrl")[slice(None) if rows is None else rows, columns] = currents

    def set_reference_blocks(self, blocks, rows=None) -> None:
        """Each post's reference block of simulations ``rows`` (None: all), (rows, n_posts
        REFERENCE_SIZE): per post t_ref [s], then x_d and its first three derivatives at
        t_ref; the plugin continues it as a cubic."""
        self.arrays("userdata")[slice(None) if rows is None else rows, :REFERENCE_SIZE * self.layout.n_posts] = blocks
