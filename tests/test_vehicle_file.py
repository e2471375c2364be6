"""Vehicle files (docs/vehicles.md): the bundled bus and car give the models roadsim has
always built, bit for bit; bad files are refused in one line naming the file and key."""

import mujoco
import numpy as np
import pytest

from roadsim.assets import catalog, vehicle_file
from roadsim.assets.four_poster import FourPosterRig, reset
from roadsim.assets.vehicles import VehicleParams, on_road_spec, params

# Table E-2, the bus as roadsim defined it in code before vehicle files: its air springs and
# dampers sized by VehicleParams (the tables bus.toml holds)
TABLE_E2_BUS = VehicleParams(
    name="bus", sprung_mass=15003.0, pitch_inertia=599400.0, roll_inertia=1498.0,
    front_unsprung_mass=758.0, rear_unsprung_mass=1571.0, front_axle_roll_inertia=1033.0,
    rear_axle_roll_inertia=1070.0, l_f=4.525, l_r=1.675, d=(1.0, 1.186, 1.0, 0.942),
    b=(1.093, 1.093, 0.971, 0.971), tire_stiffness=(1155382.0, 1155382.0, 2310764.0, 2310764.0),
    tire_damping=(75.0, 75.0, 150.0, 150.0), aux_pitch_stiffness=1000.0, aux_pitch_damping=5000.0,
    aux_roll_stiffness=(500.0, 500.0), aux_roll_damping=(0.0, 0.0))
# Project Chrono's Sedan as roadsim defined it in code (car.toml's provenance)
_MR2 = (0.62 - 0.445) ** 2 / (0.77 - 0.445) ** 2 * (0.5**2 / (0.1**2 + 0.5**2))
CHRONO_SEDAN = VehicleParams(
    name="car", sprung_mass=1250.0, pitch_inertia=944.1, roll_inertia=222.8,
    front_unsprung_mass=30.0, rear_unsprung_mass=30.0, front_axle_roll_inertia=2 * 15.0 * 0.798**2,
    rear_axle_roll_inertia=2 * 15.0 * 0.798**2, l_f=1.388, l_r=1.388, d=(0.52,) * 4, b=(0.798,) * 4,
    tire_stiffness=(200e3,) * 4, tire_damping=(100.0,) * 4, aux_pitch_stiffness=0.0, aux_pitch_damping=0.0,
    aux_roll_stiffness=(0.0, 0.0), aux_roll_damping=(0.0, 0.0), wheel_radius=0.3365, suspension_height=0.3,
    spring_rate=(500e3 * _MR2,) * 4, damper_rate=(20e3 * _MR2,) * 4)


def _arrays(model: mujoco.MjModel) -> dict:
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        value = getattr(model, name)
        if isinstance(value, np.ndarray) and value.dtype != object:
            out[name] = value
    return out


def _assert_same_model(a: mujoco.MjModel, b: mujoco.MjModel):
    arrays_a, arrays_b = _arrays(a), _arrays(b)
    assert arrays_a.keys() == arrays_b.keys() and len(arrays_a) > 100
    for name, value in arrays_a.items():
        assert value.shape == arrays_b[name].shape and np.array_equal(value, arrays_b[name], equal_nan=True), name


@pytest.mark.parametrize("name, reference", [("bus", TABLE_E2_BUS), ("car", CHRONO_SEDAN)])
def test_a_bundled_file_gives_the_model_bit_for_bit(name, reference):
    from_file = params(catalog.VEHICLES[name])
    _assert_same_model(on_road_spec(from_file).compile(), on_road_spec(reference).compile())
    rig_file, rig_code = FourPosterRig(vehicle=from_file).model(), FourPosterRig(vehicle=reference).model()
    _assert_same_model(rig_file, rig_code)
    states = []
    for model in (rig_file, rig_code):  # and the rig runs the same: 0.1 s from equilibrium, a bump on FL
        data = mujoco.MjData(model)
        currents = reset(model, data)
        data.ctrl[:] = currents
        data.ctrl[0] += 1e-3
        mujoco.mj_step(model, data, nstep=500)
        states.append(np.concatenate([data.qpos, data.qvel, data.act]))
    assert np.array_equal(states[0], states[1]) and np.ptp(states[0][: rig_file.nq]) > 0


def test_the_catalog_lists_the_bundled_files_and_resolves_files(tmp_path):
    assert {"bus", "car", "truck3"} <= set(catalog.VEHICLES) and catalog.DEFAULT_VEHICLE == "bus"
    assert catalog.vehicle("bus") is catalog.VEHICLES["bus"]
    path = tmp_path / "van.toml"
    path.write_text(VAN)
    assert catalog.vehicle(path).name == "van" and catalog.vehicle(str(path)).source == str(path)
    with pytest.raises(ValueError, match="unknown vehicle 'lorry'.*bus"):
        catalog.vehicle("lorry")


VAN = """\
name = "van"
wheel_radius_m = 0.35
[body]
mass_kg = 2500.0
pitch_inertia_kg_m2 = 4000.0
roll_inertia_kg_m2 = 900.0
[[axles]]
name = "front"
x_m = 1.6
suspension = "beam"
mass_kg = 120.0
roll_inertia_kg_m2 = 60.0
wheel_y_m = 0.80
spring_y_m = 0.60
tire_stiffness_n_per_m = 250e3
tire_damping_n_s_per_m = 100.0
spring_stiffness_n_per_m = 60e3
damper_damping_n_s_per_m = 4e3
[axles.left]
spring_y_m = 0.55
[[axles]]
name = "rear"
x_m = -1.4
suspension = "beam"
mass_kg = 150.0
roll_inertia_kg_m2 = 80.0
wheel_y_m = 0.80
spring_y_m = 0.60
tire_stiffness_n_per_m = 250e3
tire_damping_n_s_per_m = 100.0
spring_stiffness_n_per_m = 70e3
damper_damping_n_s_per_m = 4e3
"""


def test_the_van_of_the_issue_is_read_with_its_per_side_override():
    v = vehicle_file.parse(VAN, "van.toml")
    front, rear = v.axles
    assert (front.left.spring_y, front.right.spring_y, rear.left.spring_y) == (0.55, 0.60, 0.60)
    assert [w.name for w in (*front.wheels, *rear.wheels)] == ["FL", "FR", "RL", "RR"]
    assert front.left.side == 1 and front.right.side == -1 and v.wheelbase == pytest.approx(3.0)


def _edit(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


# (edit of VAN, the key the message must name, its line in the edited file or None, words it must hold)
BAD = [
    (("mass_kg = 2500.0", "mas_kg = 2500.0"), "body.mas_kg", 4, "did you mean 'mass_kg'"),
    (("pitch_inertia_kg_m2 = 4000.0\n", ""), "body.pitch_inertia_kg_m2", None, "missing"),
    (("mass_kg = 120.0", 'mass_kg = "120"'), "axles[0].mass_kg", 11, "finite number > 0"),
    (("mass_kg = 120.0", "mass_kg = true"), "axles[0].mass_kg", 11, "finite number > 0"),
    (("roll_inertia_kg_m2 = 900.0", "roll_inertia_kg_m2 = -900.0"), "body.roll_inertia_kg_m2", 6, "> 0"),
    (("tire_stiffness_n_per_m = 250e3", "tire_stiffness_n_per_m = 0.0"), "axles[0].tire_stiffness_n_per_m", 15,
     "> 0"),
    (("spring_y_m = 0.55", "spring_y_m = -0.55"), "axles[0].left.spring_y_m", 20, "> 0"),
    (("x_m = -1.4", "x_m = 1.7"), "axles[1].x_m", 23, "not ordered front to rear"),
    (('name = "rear"', 'name = "middle"'), "axles[1].name", 22, "not ordered front to rear"),
    (("x_m = -1.4", "x_m = 0.5"), "axles[1].x_m", 23, "CG outside the wheelbase"),
    (("spring_stiffness_n_per_m = 60e3", "spring_table = [[-0.1, 5000.0], [0.0, 4000.0], [0.1, 9000.0]]"),
     "axles[0].spring_table", 17, "not monotonic"),
    (("damper_damping_n_s_per_m = 4e3", "damper_table = [[-1.0, -4000.0], [1.0, 4000.0], [0.5, 5000.0]]"),
     "axles[0].damper_table", 18, "not monotonic"),
    (("spring_stiffness_n_per_m = 60e3", "spring_stiffness_n_per_m = 60e3\nspring_table = [[-0.1, 0.0], [0.1, 1.0]]"),
     "axles[0].spring_table", 18, "not both"),
    (("damper_damping_n_s_per_m = 4e3\n", ""), "axles[0].damper_damping_n_s_per_m", 7, "missing"),
    (('suspension = "beam"', 'suspension = "leaf"'), "axles[0].suspension", 10, "beam | independent"),
    (('suspension = "beam"', 'suspension = "independent"'), "axles[0].roll_inertia_kg_m2", 12, "beam axles only"),
    (("x_m = 1.6", "x_m = 1.6\nstatic_load_n = 9000.0"), "axles[1].static_load_n", 22,
     "missing: give static_load_n on every axle or on none"),
    (("wheel_radius_m = 0.35", "wheel_radius_m = 0.35 0.4"), None, 2, "not TOML"),
]


@pytest.mark.parametrize("edit, key, line, words", BAD, ids=[b[1] or b[3] for b in BAD])
def test_a_bad_file_is_refused_in_one_line_naming_file_and_key(edit, key, line, words):
    text = _edit(VAN, *edit)
    with pytest.raises(ValueError) as err:
        vehicle_file.parse(text, "van.toml")
    message = str(err.value)
    assert "\n" not in message and message.startswith("van.toml") and words in message, message
    if key is not None:
        assert key in message, message
    if line is not None:
        assert message.startswith(f"van.toml:{line}:"), message
        if key is not None and "missing" not in words:  # the named line holds the key
            assert key.rsplit(".", 1)[1] in text.splitlines()[line - 1], message


def test_given_static_loads_must_carry_the_weight_and_balance_pitch():
    weight = 2500.0 * 9.81
    front, rear = weight * 1.4 / 3.0, weight * 1.6 / 3.0  # the lever rule
    ok = _edit(_edit(VAN, "x_m = 1.6", f"x_m = 1.6\nstatic_load_n = {front * 1.004}"),
               "x_m = -1.4", f"x_m = -1.4\nstatic_load_n = {rear}")
    assert vehicle_file.parse(ok).axles[0].static_load == front * 1.004
    heavy = _edit(_edit(VAN, "x_m = 1.6", f"x_m = 1.6\nstatic_load_n = {front * 1.02}"),
                  "x_m = -1.4", f"x_m = -1.4\nstatic_load_n = {rear * 1.02}")
    with pytest.raises(ValueError, match=r"van.toml:10: axles\[0\].static_load_n = .*sprung weight"):
        vehicle_file.parse(heavy, "van.toml")
    tilted = _edit(_edit(VAN, "x_m = 1.6", f"x_m = 1.6\nstatic_load_n = {rear}"),
                   "x_m = -1.4", f"x_m = -1.4\nstatic_load_n = {front}")
    with pytest.raises(ValueError, match=r"axles\[0\].static_load_n = .*pitch moment"):
        vehicle_file.parse(tilted, "van.toml")


def test_a_spring_table_is_preloaded_to_carry_the_static_load_at_design_height():
    table = "spring_table = [[-0.1, -2000.0], [0.0, 1000.0], [0.1, 5000.0]]"
    v = vehicle_file.parse(_edit(VAN, "spring_stiffness_n_per_m = 60e3", table))
    p = params(v)
    weight = 2500.0 * 9.81
    fl = weight * 1.4 / 3.0 * 0.60 / (0.55 + 0.60)  # lever rule, then the attachments' moment balance
    spring = p.air_spring(0)
    assert np.interp(0.0, spring[:, 0], spring[:, 1]) == pytest.approx(fl, rel=1e-12)
    assert np.diff(spring[:, 1]) == pytest.approx([3000.0, 4000.0])  # the table's shape kept


def test_a_file_that_cannot_be_read_is_refused(tmp_path):
    with pytest.raises(ValueError, match="nothing.toml: cannot read"):
        vehicle_file.load(tmp_path / "nothing.toml")
