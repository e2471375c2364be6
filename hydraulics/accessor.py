"""Physics-style accessor for the servo-actuators of a model (cf. dm_control's
``suite/cartpole.py`` ``Physics.cart_position()``): controllers and tests read named
quantities in SI units and never index MuJoCo arrays themselves.

States (chamber pressures, spool, faults) come from ``plugin_state`` and are always
current. Derived quantities (p_S and p_R at the valve, port flows, forces) come from the
plugin's sensor, which MuJoCo computes in ``mj_forward``, so after ``mj_step`` they
describe the state at the start of that step, like every MuJoCo sensor. The plugins'
sensors are evaluated at the acceleration stage (``kSensorStage``,
hydraulics/plugin/bound_instance.h): ``mj_forward``, ``mj_step2`` and a batch's
``mjSTAGE_ACC`` write them, ``mj_step1`` alone and a batch step's ``mjSTAGE_VEL`` do not.
"""

from __future__ import annotations

import mujoco
import numpy as np

from roadsim.hydraulics import schema
from roadsim.hydraulics.mjcf import SENSOR_SUFFIX

STATE_SIZE = len(schema.ACTUATOR_STATE)
"""Plugin state per actuator before any line or loop states (``schema.ACTUATOR_STATE``)."""

FAULTS = {bit: name for name, (bit, _) in schema.FAULTS.items()}
"""Fault bits of the fault state (``schema.FAULTS``), sticky until ``mj_resetData``."""

LINE_STATE = {name: slot.offset for name, slot in schema.LINE_STATE.items()}
"""Plugin-state offsets of the line quantities (with lines = close_coupled or full); the
supply side's modal states start at ``LINE_MODES_OFFSET``, the return side's follow, in the
coordinates z of ``supply_lines.LineSideModel.modal_basis`` (x = T z)."""
LINE_MODES_OFFSET = schema.LINE_MODES_OFFSET

_S = {name: slot.offset for name, slot in schema.ACTUATOR_STATE.items()}
_Y = {name: slot.offset for name, slot in schema.SERVOACTUATOR_SENSOR.items()}


class ServoActuators:
    """Every ``roadsim.servoactuator`` in ``model``, in actuator order (or those ``names``)."""

    def __init__(self, model: mujoco.MjModel, names: list[str] | None = None):
        if names is None:
            ids = [i for i in range(model.nactuator) if model.actuator_plugin[i] >= 0]
        else:
            ids = [model.actuator(n).id for n in names]
        if not ids:
            raise ValueError("the model has no servo-actuator (plugin actuator)")
        self.names = [model.actuator(i).name for i in ids]
        self._ids = np.array(ids)
        self._out = model.actuator_outadr[self._ids]
        self._ctrl = model.actuator_ctrladr[self._ids]
        instances = model.actuator_plugin[self._ids]
        for name, inst in zip(self.names, instances):
            if model.plugin_statenum[inst] < STATE_SIZE:
                raise ValueError(f"actuator {name!r} is not driven by roadsim.servoactuator")
        self._base = model.plugin_stateadr[instances]  # each instance's first plugin state
        self._state = self._base[:, None] + np.arange(STATE_SIZE)
        sensors = {model.sensor(i).name: model.sensor_adr[i] for i in range(model.nsensor)}
        missing = [n for n in self.names if n + SENSOR_SUFFIX not in sensors]
        self._sensor = None if missing else np.array([sensors[n + SENSOR_SUFFIX] for n in self.names])
        self._missing_sensors = missing

    def state_address(self, k: int, model: mujoco.MjModel) -> int:
        """Index of actuator k's plugin state (``schema.ACTUATOR_STATE`` offsets from it) in the
        mjSTATE_FULLPHYSICS vector."""
        before = mujoco.mjtState.mjSTATE_FULLPHYSICS & (mujoco.mjtState.mjSTATE_PLUGIN - 1)
        return int(mujoco.mj_stateSize(model, before) + self._base[k])

    def __len__(self) -> int:
        return len(self.names)

    def _states(self, data, k):
        return data.plugin_state[self._state[:, k]]

    def _sensors(self, data, k):
        if self._sensor is None:
            raise ValueError(
                f"the model lacks the plugin sensors {[n + SENSOR_SUFFIX for n in self._missing_sensors]}"
                "; add <sensor><plugin instance=... name=.../></sensor> for each actuator")
        return data.sensordata[self._sensor + k]

    def valve_currents(self, data) -> np.ndarray:
        """Valve currents i_v [A] (saturated): with an inner loop the one applied over the
        last step, else ``ctrl`` (sensor)."""
        return self._sensors(data, _Y["valve_current"])

    def currents(self, data) -> np.ndarray:
        """Commanded valve currents i_v [A] (``ctrl``), shape (n,)."""
        return data.ctrl[self._ctrl].copy()

    def set_currents(self, data, currents) -> None:
        """Writes the valve currents [A] to ``ctrl``."""
        data.ctrl[self._ctrl] = currents

    def piston_positions(self, data) -> np.ndarray:
        """x_p [m], 0 at mid-stroke (actuator length, as of the last mj_forward)."""
        return data.actuator_length[self._out].copy()

    def piston_velocities(self, data) -> np.ndarray:
        """v_p [m/s] (actuator velocity, as of the last mj_forward)."""
        return data.actuator_velocity[self._out].copy()

    def chamber_pressures(self, data) -> np.ndarray:
        """(p_b, p_t) [Pa], shape (n, 2)."""
        return np.stack([self._states(data, _S["p_b"]), self._states(data, _S["p_t"])], axis=1)

    def load_pressures(self, data) -> np.ndarray:
        """p_L = p_b - p_t [Pa], Eq 4.18."""
        return self._states(data, _S["p_b"]) - self._states(data, _S["p_t"])

    def spool(self, data) -> np.ndarray:
        """(x_v [m], v_v [m/s]) of the servovalve spool, shape (n, 2)."""
        return np.stack([self._states(data, _S["x_v"]), self._states(data, _S["v_v"])], axis=1)

    def supply_return_pressures(self, data) -> np.ndarray:
        """(p_S, p_R) at the valve ports [Pa], shape (n, 2) (sensor)."""
        return np.stack([self._sensors(data, _Y["supply_port_pressure"]), self._sensors(data, _Y["return_port_pressure"])],
                        axis=1)

    def port_flows(self, data) -> np.ndarray:
        """(q_b into the bottom, q_t out of the top chamber) [m^3/s], shape (n, 2) (sensor)."""
        return np.stack([self._sensors(data, _Y["q_b"]), self._sensors(data, _Y["q_t"])], axis=1)

    def pressure_forces(self, data) -> np.ndarray:
        """F_p = A_b p_b - A_t p_t [N], Eq 3.45 (sensor)."""
        return self._sensors(data, _Y["pressure_force"])

    def friction_forces(self, data) -> np.ndarray:
        """F_f [N], Eq 3.48 (sensor)."""
        return self._sensors(data, _Y["friction_force"])

    def rest_currents(self, data) -> np.ndarray:
        """The valve currents [A] that hold the spools where the plugin's reset put them
        (``reset_spool``: 0 with the valve closed), shape (n,)."""
        return self._states(data, _S["rest_current"])

    def fault_flags(self, data) -> np.ndarray:
        """Fault bitmasks (see ``FAULTS``), shape (n,), int."""
        return self._states(data, _S["faults"]).astype(int)

    def faults(self, data) -> dict[str, list[str]]:
        """Names of the faults raised since reset, per actuator with any."""
        out = {}
        for name, flags in zip(self.names, self.fault_flags(data)):
            raised = [label for bit, label in FAULTS.items() if flags & bit]
            if raised:
                out[name] = raised
        return out

    def line_state(self, data, name: str) -> np.ndarray:
        """A line quantity of ``LINE_STATE`` (SI), shape (n,); only for models with lines."""
        return data.plugin_state[self._base + LINE_STATE[name]]

    def set_spool(self, data, x_v, v_v=0.0) -> None:
        """Overwrites the spool states (position [m], velocity [m/s])."""
        data.plugin_state[self._state[:, _S["x_v"]]] = x_v
        data.plugin_state[self._state[:, _S["v_v"]]] = v_v

    def set_chamber_pressures(self, data, p_b, p_t) -> None:
        """Overwrites the chamber-pressure states [Pa] (e.g. to start in equilibrium)."""
        data.plugin_state[self._state[:, _S["p_b"]]] = p_b
        data.plugin_state[self._state[:, _S["p_t"]]] = p_t
