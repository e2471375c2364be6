"""``roadsim rig info``: what each post of the rig can do under a vehicle (docs/rig.md): its
stroke, velocity and acceleration limits (``roads.drive.RigLimits``), its static load and
the loaded post's hydraulic natural frequency, for the setup's rig or one changed by a rig
file (``assets.rig_file``).

The natural frequency is that of the blocked post (valve closed) at mid-stroke,
w_h = sqrt((k_h + k_t) / m_p) (``hydraulics.open_loop.natural_frequency_hz``): the oil
columns k_h = beta_e (A_b^2 / V_b + A_t^2 / V_t) (Eq 3.36-3.37 with Eq 3.45, the volumes with
the lines to the valve) and the tire's rate k_t (Eq 5.2, the plate's load F_L of Eq 3.47)
act on the plate m_p together, in parallel: the tire's far end, the wheel, stays still at
w_h, because its unsprung share m_u on the tire rings at sqrt(k_t / m_u), some 9 Hz for the
bus, over 20 times lower (Table E-2), so it moves about k_t / (m_u w_h^2) of the plate's
amplitude (0.2 % for the bus); no unsprung mass moves with the plate.
"""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.assets import catalog
from roadsim.commands.protocol import Command, Group, json_option, write_json

GROUP = Group("the rig: its posts' limits, loads and natural frequencies, and your own rig files (docs/rig.md)",
              ("roadsim rig info", "roadsim rig info --vehicle car --rig assets/rigs/twin_valve.toml"))


@dataclass(frozen=True, kw_only=True)
class InfoSettings:
    """The options of ``roadsim rig info``."""

    vehicle: str = catalog.vehicle_option()
    rig: str | None = catalog.rig_option()
    json: str | None = json_option("each post's limits, load and natural frequency")


def post_limits(rig) -> dict[str, dict]:
    """Each post's limits by wheel (``RigLimits.of``: its own actuator at its own load)."""
    from roadsim.roads.drive import RigLimits

    limits = RigLimits.of(rig)
    return {w: {"stroke_m": s, "velocity_mps": v, "acceleration_mps2": a}
            for w, s, v, a in zip(limits.posts, limits.post_stroke_m, limits.post_velocity_mps,
                                  limits.acceleration_mps2)}


def info_of(rig) -> dict:
    """Per post (by wheel): limits, static load [N] and the load pressure carrying it [Pa],
    the oil columns' and tire's stiffness [N/m] and the loaded post's hydraulic natural
    frequency [Hz] (module docstring); with each post's attributes changed from the setup's
    actuator (``ROAD_SIMULATOR``)."""
    from roadsim.hydraulics.open_loop import hydraulic_stiffness, natural_frequency_hz
    from roadsim.setups import ROAD_SIMULATOR

    try:
        rig.model()  # every post as the rig builds it, checked by the plugin
    except ValueError as e:
        raise ValueError(f"the rig does not build: {str(e).strip().splitlines()[-1]}") from None
    limits, loads = post_limits(rig), rig.static_loads()
    setup = ROAD_SIMULATOR.actuator.plugin_config()
    posts = {}
    for w in rig.wheels:
        actuator, tire = rig.actuator_of(w), rig.vehicle.tire(w)[0]
        config = actuator.plugin_config()
        posts[w] = {**limits[w], "static_load_n": loads[w], "load_pressure_pa": loads[w] / actuator.area_bottom,
                    "hydraulic_stiffness_n_per_m": hydraulic_stiffness(actuator), "tire_stiffness_n_per_m": tire,
                    "natural_frequency_hz": natural_frequency_hz(actuator, rig.plate_mass, 0.0, tire),
                    "changed_attributes": {k: v for k, v in config.items() if setup.get(k) != v}}
    return {"plate_mass_kg": rig.plate_mass, "posts": posts}


def info_text(result: dict) -> str:
    """The console table of ``info``'s result, then the posts' changed attributes."""
    lines = [f"{result['vehicle']} on {len(result['posts'])} posts, {result['rig_file'] or 'the setup rig (Table E-1)'}"
             f"; plates {result['plate_mass_kg']:g} kg",
             f"{'post':4s} {'stroke':>8s} {'velocity':>9s} {'accel.':>8s} {'static load':>11s} {'p_L':>6s} "
             f"{'k_h':>7s} {'k_t':>7s} {'f_h':>6s}",
             f"{'':4s} {'[+-mm]':>8s} {'[m/s]':>9s} {'[m/s^2]':>8s} {'[kN]':>11s} {'[MPa]':>6s} {'[MN/m]':>7s} "
             f"{'[MN/m]':>7s} {'[Hz]':>6s}"]
    changes: dict[str, list[str]] = {}
    for w, p in result["posts"].items():
        lines.append(f"{w:4s} {p['stroke_m'] * 1e3:8.1f} {p['velocity_mps']:9.3f} {p['acceleration_mps2']:8.1f} "
                     f"{p['static_load_n'] * 1e-3:11.2f} {p['load_pressure_pa'] * 1e-6:6.2f} "
                     f"{p['hydraulic_stiffness_n_per_m'] * 1e-6:7.1f} {p['tire_stiffness_n_per_m'] * 1e-6:7.3f} "
                     f"{p['natural_frequency_hz']:6.1f}")
        changed = ", ".join(f"{k} = {v}" for k, v in p["changed_attributes"].items())
        if changed:
            changes.setdefault(changed, []).append(w)
    lines += [f"changed on {' '.join(posts)}: {changed}" for changed, posts in changes.items()]
    return "\n".join(lines)


def info(settings: InfoSettings) -> int:
    """Prints (and writes as JSON) each post's limits, static load and natural frequency."""
    rig = catalog.post_rig(settings.vehicle, settings.rig)
    result = {"vehicle": rig.vehicle.name, "rig_file": settings.rig, **info_of(rig)}
    print(info_text(result))
    write_json(result, settings.json)
    return 0


INFO = Command("each post's stroke, velocity and acceleration limits, static load and hydraulic natural frequency "
               "under a vehicle", InfoSettings, info,
               ("roadsim rig info", "roadsim rig info --vehicle car --json out/rig_car.json",
                "roadsim rig info --rig assets/rigs/twin_valve.toml"))
