"""The native inner loop: a Python controller's law run inside ``roadsim.servoactuator``.

``loop_config(controller, ...)`` turns an ``NLCPosition``, ``ValveAwareNLC`` or
``PIDDeltaP`` into the plugin's ``controller_*`` and ``nominal_*`` attributes
(hydraulics/plugin/inner_controller.h). The plugin then samples the same law at the
controller's rate every step, from the states at the step's start, with no Python in the
loop: the speed a 500 m road run and RL need. The Python controller stays the reference
(tests/test_inner_controller.py checks the two agree sample by sample).

The native law takes the chamber form of f_F, g_F (Eq 4.7-4.8) with the nonlinear friction
estimate, the nominal p_S, p_R (not measured ones), and the plant's areas, volumes, friction
law (up to a scale) and spool model; the controller's own beta_e, C_v, C_L, p_S, p_R and
friction scale are written as the ``nominal_*`` attributes, so a controller built on other
parameters than the plant's reproduces a model mismatch (hydraulics/uncertainty.py).
"""

from __future__ import annotations

import numpy as np

from roadsim.controllers.kinds import KINDS
from roadsim.hydraulics import schema
from roadsim.hydraulics.uncertainty import friction_ratio

REFERENCE_SIZE = 5
"""userdata entries per actuator: t_ref [s], x_d, x_d', x_d'', x_d''' at t_ref."""


def kind_of(controller) -> str:
    for kind in KINDS.values():  # the exact type: a ValveAwareNLC is an NLCPosition too
        if type(controller) is kind.law:
            return kind.name
    raise ValueError(f"controller {type(controller).__name__} has no native loop; allowed: "
                     + ", ".join(kind.law.__name__ for kind in KINDS.values()))


def loop_config(controller, plant, *, reference_address: int, load_site: str | None = None,
                load_stiffness: float = 0.0) -> dict[str, str]:
    """Plugin attributes running ``controller`` natively on an actuator with parameters
    ``plant`` (ServoActuatorParams); its reference at userdata[reference_address:+5]; the
    load-force rate k_L (v_p - v_z) of a spring ``load_stiffness`` [N/m] to ``load_site``."""
    kind = kind_of(controller)
    nominal = controller.params
    for name in ("area_bottom", "area_top", "volume_bottom", "volume_top"):
        if getattr(nominal, name) != getattr(plant, name):
            raise ValueError(f"the native loop takes {name} from the plant; the controller's differs")
    if nominal.valve.gain != plant.valve.gain or controller.current_max != plant.valve.current_max:
        raise ValueError("the native loop takes the valve gain and i_max from the plant")
    attrs = dict(controller=kind, controller_rate=controller.rate_hz,
                 controller_reference=reference_address, controller_load_stiffness=load_stiffness,
                 nominal_bulk_modulus=nominal.bulk_modulus,
                 nominal_flow_coefficient=float(np.mean(nominal.valve.cv)),
                 nominal_leakage_internal=nominal.leakage_internal,
                 nominal_supply_pressure=nominal.supply_pressure,
                 nominal_return_pressure=nominal.return_pressure,
                 nominal_friction_scale=friction_ratio(nominal.friction, plant.friction))
    if load_site is not None:
        attrs.update(controller_load_site=load_site)
    if kind == "pid_dp":
        attrs.update(controller_gains=[float(k) for k in
                                       (controller.k_p, controller.k_i, controller.k_d, controller.k_dp)])
    else:
        if controller.form != "chamber" or controller.use_measured_supply:
            raise ValueError("the native NLC uses the chamber form with nominal p_S, p_R")
        if controller.friction.kind != "nonlinear" or controller.friction.gamma != nominal.friction.smoothing:
            raise ValueError("the native NLC uses the nonlinear friction estimate with the plant's smoothing")
        attrs.update(controller_gains=[float(k) for k in controller.k], controller_mass=controller.mass,
                     controller_g_floor=controller.g_floor)
        if kind == "nlc_valve":
            if (controller.omega != 2 * np.pi * plant.valve.frequency
                    or controller.zeta != plant.valve.damping):
                raise ValueError("the native valve-aware NLC inverts the plant's spool model")
            attrs.update(controller_spool_bandwidth=controller.spool_bandwidth)
    return schema.config(schema.SERVOACTUATOR_ATTRIBUTES, attrs)
