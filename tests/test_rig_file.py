"""Rig files and ``roadsim rig info`` (docs/rig.md): overrides land in their posts' plugin
instances, the rig without a file is the one roadsim has always built, the limits and the
natural frequency follow the thesis's equations, bad files are refused in one line."""

import dataclasses
import hashlib
import json
import math

import mujoco
import numpy as np
import pytest

from roadsim import cli
from roadsim.assets import ASSETS_DIR, catalog, rig_file
from roadsim.assets.four_poster import PostRig, reset
from roadsim.assets.vehicles import PASSENGER_CAR, from_file
from roadsim.commands import rig as rig_command
from roadsim.hydraulics import schema
from roadsim.hydraulics.parameters import TEST_SYSTEM_LINES
from roadsim.setups import ROAD_SIMULATOR

# Table E-1, SI
AREA = 81.3e-4  # A_b = A_t [m^2]
BULK_MODULUS = 850e6  # beta_e [Pa]
PLATE_MASS = 63.5  # m_p [kg]
K_V = 3.4521e4 * 1e-4 / 1e3  # 3.4521e4 cm^2/(s sqrt(MPa)) in m^2/(s sqrt(Pa))
SPOOL_TRAVEL = 0.170e-2  # +-0.170 cm (Sec. 5.1), below G_v i_max = 0.019 cm/mA * 9 mA
P_S, P_R = 20.7e6, 0.1e6
CHAMBER = 877.5e-6 + 100e-6  # V_b = V_t [m^3]: Table E-1 plus the 100 cm^3 manifold the plant assumes
# Table E-2: tire rates [N/m] and unsprung masses [kg] of the bus
K_T = {"FL": 1155382.0, "FR": 1155382.0, "RR": 2310764.0, "RL": 2310764.0}
M_U = {"FL": 758.0 / 2, "FR": 758.0 / 2, "RR": 1571.0 / 2, "RL": 1571.0 / 2}

BUS_RIG_XML_SHA256 = "b60d6cf8290c3bbef05ce619f02a12d48a9a073266648483bbef9a35817d72eb"
"""sha256 of ``PostRig().spec().to_xml()`` on the commit before per-post actuators and rig
files (2e0c447): the bus rig as roadsim has always built it."""


def _attributes(model: mujoco.MjModel, instance: str) -> dict[str, str]:
    """The config attributes of the servo-actuator plugin instance ``instance`` as compiled
    into ``model`` (``plugin_attr``: the plugin's table in order, NUL-separated)."""
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, instance)
    end = model.plugin_attradr[i + 1] if i + 1 < model.nplugin else len(model.plugin_attr)
    values = bytes(model.plugin_attr[model.plugin_attradr[i]:end]).decode().split("\0")
    return dict(zip(schema.SERVOACTUATOR_ATTRIBUTES, values))


def _write(tmp_path, text: str):
    path = tmp_path / "rig.toml"
    path.write_text(text)
    return path


def _stepped(rig: PostRig) -> np.ndarray:
    """The rig's state after 0.1 s from its equilibrium with a 1 mA step on every valve."""
    model = rig.model()
    data = mujoco.MjData(model)
    reset(model, data)
    data.ctrl[:] += 1e-3
    for _ in range(500):
        mujoco.mj_step(model, data)
    return np.concatenate([data.qpos, data.qvel, data.plugin_state, data.sensordata])


def test_override_lands_in_its_post_only(tmp_path):
    path = _write(tmp_path, "[actuator]\nendstop_damping = 3e4\n[posts.RL]\nvalve_frequency = 120\n"
                            "friction_coulomb_up = 900.0\n")
    model = rig_file.load(path).model()
    for w in ("FL", "FR", "RR", "RL"):
        attrs = _attributes(model, f"actuator_{w.lower()}")
        assert float(attrs["endstop_damping"]) == 3e4
        assert float(attrs["valve_frequency"]) == (120.0 if w == "RL" else 66.0)
        assert float(attrs["friction_coulomb_up"]) == (900.0 if w == "RL" else 800.0)
        assert float(attrs["stroke"]) == pytest.approx(0.216, rel=1e-12)  # untouched: Table E-1


def test_line_overrides_on_a_lined_actuator(tmp_path):
    lined = PostRig(actuator=ROAD_SIMULATOR.actuator.replace(lines=TEST_SYSTEM_LINES))
    path = _write(tmp_path, "[posts.FR]\nsupply_accumulator_capacity = 2e-3\noil_density = 900.0\nlines_modes = 4\n")
    rig = rig_file.load(path, lined)
    fr = rig.actuator_of("FR").lines
    # the oil is one attribute of every section's field
    assert {s.density for side in (fr.supply, fr.return_) for s in (side.section_1, side.section_2,
                                                                    side.accumulator_line)} == {900.0}
    assert fr.supply.accumulator.capacity == 2e-3 and fr.modes == 4
    attrs = _attributes(rig.model(), "actuator_fr")
    assert float(attrs["supply_accumulator_capacity"]) == 2e-3 and float(attrs["oil_density"]) == 900.0
    assert float(_attributes(rig.model(), "actuator_fl")["oil_density"]) == TEST_SYSTEM_LINES.supply.section_1.density


def test_without_a_rig_file_the_bus_rig_is_as_before(tmp_path):
    base = PostRig()
    assert hashlib.sha256(base.spec().to_xml().encode()).hexdigest() == BUS_RIG_XML_SHA256
    default = ROAD_SIMULATOR.actuator
    restated = rig_file.load(_write(tmp_path, f"plate_mass_kg = {PLATE_MASS}\n[actuator]\nstroke = {default.stroke!r}\n"
                                              f"[posts.FL]\nvalve_kv1 = {default.valve.kv[0]!r}\n"))
    assert restated.post_actuators["FL"] == default  # a post of its own, equal to every other
    for rig in (rig_file.parse(""), restated):
        assert rig.spec().to_xml() == base.spec().to_xml()
        np.testing.assert_array_equal(_stepped(rig), _stepped(base))


def test_plate_mass_adds_its_weight_to_each_post(tmp_path):
    rig = rig_file.load(_write(tmp_path, "plate_mass_kg = 80.0\n"))
    model = rig.model()
    assert model.body("post_fl").mass[0] == 80.0
    gravity = -model.opt.gravity[2]
    before, after = PostRig().static_loads(), rig.static_loads()
    for w in rig.wheels:  # the posts are held at mid-stroke: the tire forces stay
        assert after[w] - before[w] == pytest.approx((80.0 - PLATE_MASS) * gravity, rel=1e-9)


def test_natural_frequency_from_table_e1():
    posts = rig_command.info_of(PostRig())["posts"]
    k_h = BULK_MODULUS * 2 * AREA**2 / CHAMBER  # Eq 3.36-3.37, 3.45 at mid-stroke
    for w, post in posts.items():
        assert post["hydraulic_stiffness_n_per_m"] == pytest.approx(k_h, rel=1e-12)
        f = math.sqrt((k_h + K_T[w]) / PLATE_MASS) / (2 * math.pi)
        assert post["natural_frequency_hz"] == pytest.approx(f, rel=1e-12)
        # the plate and the wheel's unsprung share on the tire between them, exactly: the
        # higher root of m_p m_u w^4 - (m_p k_t + m_u (k_h + k_t)) w^2 + k_h k_t = 0 (the
        # wheel's suspension left out: softer still). The wheel stays still at w_h.
        m_u, k_t = M_U[w], K_T[w]
        b = PLATE_MASS * k_t + m_u * (k_h + k_t)
        w2 = (b + math.sqrt(b * b - 4 * PLATE_MASS * m_u * k_h * k_t)) / (2 * PLATE_MASS * m_u)
        assert post["natural_frequency_hz"] == pytest.approx(math.sqrt(w2) / (2 * math.pi), rel=2e-5)


def test_static_load_carries_the_bus():
    loads = rig_command.info_of(PostRig())["posts"]
    total = sum(p["static_load_n"] for p in loads.values())
    bus = 15003.0 + 758.0 + 1571.0  # Table E-2: sprung and unsprung masses [kg]
    assert total == pytest.approx((bus + 4 * PLATE_MASS) * 9.81, rel=1e-6)
    for p in loads.values():
        assert p["load_pressure_pa"] * AREA == pytest.approx(p["static_load_n"], rel=1e-12)


def test_twin_valves_double_the_velocity_limit():
    """Eq 3.39 at no load (p_b = p_t = (p_S + p_R) / 2), the spool at its travel: q_b = K_v
    x_v sqrt(p_S - p_b), v = q_b / A_b; two valves in parallel double K_v, hence v."""
    single = rig_command.post_limits(PostRig())
    twin = rig_command.post_limits(rig_file.load(ASSETS_DIR / "rigs" / "twin_valve.toml"))
    v = K_V * SPOOL_TRAVEL * math.sqrt(P_S - 0.5 * (P_S + P_R)) / AREA
    for w in single:
        assert single[w]["velocity_mps"] == pytest.approx(v, rel=1e-9)
        assert twin[w]["velocity_mps"] == pytest.approx(2 * v, rel=1e-9)
        assert twin[w]["acceleration_mps2"] == single[w]["acceleration_mps2"]  # the force capacity is the same


def test_per_post_limits_follow_their_own_actuator(tmp_path):
    rig = rig_file.load(_write(tmp_path, "[posts.RR]\nvalve_kv1 = 6.9042e-3\n"))
    limits = rig_command.post_limits(rig)
    assert limits["RR"]["velocity_mps"] == pytest.approx(2 * limits["FL"]["velocity_mps"], rel=1e-9)
    assert limits["RL"]["velocity_mps"] == limits["FL"]["velocity_mps"]


@pytest.mark.parametrize("text, line, key, allowed", [
    ("[actuator]\nvalve_kv5 = 1.0\n", 3, "actuator.valve_kv5 = 1.0", "(nearest: 'valve_kv4'); allowed: area_bottom"),
    ("[actuator]\nstroke = \"long\"\n", 3, "actuator.stroke = 'long'", "must be a finite number > 0 [m]"),
    ("[actuator]\nstroke = nan\n", 3, "actuator.stroke = nan", "must be a finite number > 0 [m]"),
    ("[actuator]\nbulk_modulus = inf\n", 3, "actuator.bulk_modulus = inf", "must be a finite number > 0 [Pa]"),
    ("[actuator]\nstroke = -0.2\n", 3, "actuator.stroke = -0.2", "must be a finite number > 0 [m]"),
    ("[posts.FL]\nsubsteps = 2.5\n", 3, "posts.FL.substeps = 2.5", "must be an integer >= 1 and <= 64"),
    ("[posts.FL]\nsubsteps = 100\n", 3, "posts.FL.substeps = 100", "must be an integer >= 1 and <= 64"),
    ("[actuator]\nvalve_model = \"fast\"\n", 3, "actuator.valve_model = 'fast'", "one of second_order | static"),
    ("[actuator]\nsupply1_length = 3.0\n", 3, "actuator.supply1_length = 3.0", "no supply and return lines"),
    ("[actuator]\ncontroller_mass = 60.0\n", 3, "actuator.controller_mass = 60.0", "the inner loop's attribute"),
    ("[actuator]\ninitial_load_pressure = 1e6\n", 3, "actuator.initial_load_pressure = 1000000.0", "set by the rig"),
    ("[posts.ML]\nstroke = 0.2\n", 2, "posts.ML", "the vehicle's posts are FL FR RR RL"),
    ("[posts.RR]\nvolume_bottom = 5e-4\n", 2, "posts.RR", "volume_bottom = 0.0005: attribute 'volume_bottom' must exceed"),
    ("plate_mass_kg = 0\n", 2, "plate_mass_kg = 0", "must be > 0 (kg)"),
    ("plates = 1\n", 2, "plates", "unknown key"),
    ("posts = 1\n", 2, "posts = 1", "must be a table"),
])
def test_bad_rig_file_refused_in_one_line(tmp_path, text, line, key, allowed):
    path = _write(tmp_path, "# a rig\n" + text)
    with pytest.raises(ValueError) as e:
        rig_file.load(path)
    message = str(e.value)
    assert "\n" not in message
    assert message.startswith(f"{path}:{line}: {key}")
    assert allowed in message


def test_bad_rig_file_names_the_key_line(tmp_path):
    path = _write(tmp_path, "[actuator]\nstroke = 0.216\n\nvalve_damping = -1.0\n")
    with pytest.raises(ValueError, match=rf"^{path}:4: actuator.valve_damping = -1.0: must be a finite number > 0"):
        rig_file.load(path)


def test_post_actuators_for_a_missing_post():
    with pytest.raises(ValueError, match="no post ML; the vehicle's posts: FL FR RR RL"):
        PostRig(post_actuators={"ML": ROAD_SIMULATOR.actuator})


@pytest.mark.parametrize("vehicle, wheels", [("bus", ("FL", "FR", "RR", "RL")), ("car", PASSENGER_CAR.wheels)])
def test_rig_info_json(tmp_path, vehicle, wheels):
    out = tmp_path / "rig.json"
    assert cli.main(["rig", "info", "--vehicle", vehicle, "--json", str(out)]) == 0
    result = json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in the JSON"))
    assert tuple(result["posts"]) == tuple(wheels)
    rig = PostRig(vehicle=from_file(catalog.VEHICLES[vehicle]))
    for w, post in result["posts"].items():
        assert 0.0 < post["stroke_m"] < 0.216 / 2  # a margin off the half stroke (Table E-1)
        assert post["velocity_mps"] == pytest.approx(K_V * SPOOL_TRAVEL * math.sqrt(0.5 * (P_S - P_R)) / AREA,
                                                     rel=1e-9)
        assert post["tire_stiffness_n_per_m"] == rig.vehicle.tire(w)[0]
        assert post["changed_attributes"] == {}


@pytest.mark.parametrize("args", [
    ["rig", "info", "--vehicle", "nope"],
    ["rig", "info", "--rig", "/nonexistent/rig.toml"],
])
def test_rig_info_bad_input_exit_2(args):
    assert cli.main(args) == 2


def test_rig_info_bad_rig_file_exit_2(tmp_path, capsys):
    path = _write(tmp_path, "[actuator]\nvalve_kv5 = 1.0\n")
    assert cli.main(["rig", "info", "--rig", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and f"{path}:2: actuator.valve_kv5" in err


def test_rig_info_a_rig_that_cannot_carry_its_load(tmp_path, capsys):
    """A supply pressure too low for the rear posts' static load pressure (7.8 MPa): the
    plugin refuses the rig as built, in one line."""
    path = _write(tmp_path, "[actuator]\nsupply_pressure = 5e6\n")
    assert cli.main(["rig", "info", "--rig", str(path)]) == 2
    assert "initial_load_pressure" in capsys.readouterr().err


def test_rig_info_truck3_six_posts(tmp_path):
    """The truck on six posts: every post by name, its static loads summing to the truck's
    and the plates' weight (the tires carry the whole vehicle, Eq 5.2), each acceleration
    limit (p_S - p_R) A_b less that load over the plate and half its axle (roads.drive)."""
    from roadsim.assets.catalog import VEHICLES

    out = tmp_path / "rig.json"
    assert cli.main(["rig", "info", "--vehicle", "truck3", "--json", str(out)]) == 0
    posts = json.loads(out.read_text())["posts"]
    assert tuple(posts) == ("FL", "FR", "ML", "MR", "RL", "RR")
    truck, g = VEHICLES["truck3"], 9.81
    weight = (truck.mass + sum(a.mass for a in truck.axles) + 6 * ROAD_SIMULATOR.moving_mass) * g
    assert sum(p["static_load_n"] for p in posts.values()) == pytest.approx(weight, rel=1e-3)
    force = (P_S - P_R) * AREA
    for axle in truck.axles:
        for wheel in axle.wheels:
            post = posts[wheel.name]
            mass = ROAD_SIMULATOR.moving_mass + axle.mass / 2
            assert post["acceleration_mps2"] == pytest.approx((force - post["static_load_n"]) / mass, rel=2e-3)


def test_the_documented_example_loads(tmp_path):
    """docs/rig.md's full example is a rig file the reader takes, each post as it says."""
    import pathlib
    import re

    text = (pathlib.Path(__file__).parents[1] / "docs" / "rig.md").read_text()
    example = re.search(r"```toml\n(# A rig with twin.*?)```", text, re.S).group(1)
    rig = rig_file.load(_write(tmp_path, example))
    assert rig.plate_mass == 70.0
    assert rig.actuator_of("RL").stroke == 0.25 and rig.actuator_of("RR").stroke == rig.actuator.stroke
    assert rig.actuator_of("RR").valve.kv == (6.9042e-3,) * 4 == rig.actuator_of("RL").valve.kv
    assert rig.actuator_of("FL").valve.kv == ROAD_SIMULATOR.actuator.valve.kv
    assert {rig.actuator_of(w).valve.frequency for w in rig.wheels} == {100.0}


def test_an_env_takes_a_rig_file_changing_every_post_and_refuses_per_post_ones(tmp_path):
    """``rig_file`` in the env: the twin valves land in every post's plugin (K_v doubled,
    Eq 3.39) and in the loops' nominal model, the episodes' drives are checked against the
    doubled no-load velocity; a file with a ``[posts.*]`` table is refused in one line."""
    import gymnasium as gym

    twin = str(ASSETS_DIR / "rigs" / "twin_valve.toml")
    env = gym.make("roadsim/FourPost-v0", rig_file=twin, episode_length=0.02)
    config = env.unwrapped.config
    assert config.nominal.valve.kv == (6.9042e-3,) * 4
    model = env.unwrapped.model
    for w in config.post_names:
        assert float(_attributes(model, f"actuator_{w.lower()}")["valve_kv1"]) == 6.9042e-3
    assert config.limits.velocity_mps == pytest.approx(2 * K_V * SPOOL_TRAVEL * math.sqrt(0.5 * (P_S - P_R)) / AREA,
                                                       rel=1e-9)
    env.reset(seed=0)
    env.step(np.zeros(4))
    per_post = _write(tmp_path, "[posts.RR]\nvalve_kv1 = 6.9042e-3\n")
    with pytest.raises(ValueError, match=r"^rig_file = .*allowed: a rig file changing every post alike"):
        gym.make("roadsim/FourPost-v0", rig_file=str(per_post))


def test_an_env_checks_its_controller_rate_on_the_rig_file_s_hydraulic_substep(tmp_path):
    """With ``substeps = 4`` the plugin steps its loops on 0.2 ms / 4 = 50 us: 20 kHz (one
    sample a substep) is taken, though it is faster than the physics rate of 5 kHz that
    refuses it without the file; 3 kHz divides neither grid and is refused naming the
    hydraulic rate of 20 kHz."""
    from roadsim.envs.config import RigEnvConfig

    four = str(_write(tmp_path, "[actuator]\nsubsteps = 4\n"))
    assert RigEnvConfig(rig_file=four, controller_rate_hz=20_000.0).nominal.substeps == 4
    with pytest.raises(ValueError, match="substeps / timestep = 20000 Hz"):
        RigEnvConfig(rig_file=four, controller_rate_hz=3_000.0)
    with pytest.raises(ValueError, match="1 / timestep = 5000 Hz"):
        RigEnvConfig(controller_rate_hz=20_000.0)


def test_a_multirate_step_refuses_posts_with_their_own_substeps():
    rig = PostRig()
    own = dataclasses.replace(rig, post_actuators={"FL": rig.actuator.replace(substeps=2)})
    with pytest.raises(ValueError, match=r"substeps of post FL differ from the rig's 1"):
        own.multirate(1e-3)
    assert rig.multirate(1e-3).actuator.substeps == round(1e-3 / rig.timestep)
