"""The N-axle linear model (VEHICLE_MODEL.md): its modes against Eq 5.1-5.6 written out
here, against MuJoCo linearized by finite differences, and the three-axle static loads
against the series-rate solution solved here."""

import json
import pathlib
import tomllib

import mujoco
import numpy as np
import pytest
from test_vehicle_file import VAN

from roadsim.assets import catalog, equilibrium, vehicle_file, vehicle_model
from roadsim.assets.vehicles import VEHICLE_DOFS, on_road_spec, params

G = 9.81


def _eq_5_1_matrices(p: dict):
    """M, C, K of Eq 5.1-5.6 for the two-beam-axle van in the thesis's symbols and signs
    (Eq 5.4: z_s - l_f theta), linear springs, posts held; q = (z_s, theta, phi, z_uf,
    phi_uf, z_ur, phi_ur)."""
    f, r = p["axles"]
    l_f, l_r = f["x_m"], -r["x_m"]
    d = (f["left"]["spring_y_m"], f["spring_y_m"], r["spring_y_m"], r["spring_y_m"])  # d_lf, d_rf, d_rr, d_lr
    b = (f["wheel_y_m"], f["wheel_y_m"], r["wheel_y_m"], r["wheel_y_m"])
    axle = (f, f, r, r)
    m = np.diag([p["body"]["mass_kg"], p["body"]["pitch_inertia_kg_m2"], p["body"]["roll_inertia_kg_m2"],
                 f["mass_kg"], f["roll_inertia_kg_m2"], r["mass_kg"], r["roll_inertia_kg_m2"]])
    z_s = np.array([[1, -l_f, d[0], 0, 0, 0, 0], [1, -l_f, -d[1], 0, 0, 0, 0],  # Eq 5.4
                    [1, l_r, -d[2], 0, 0, 0, 0], [1, l_r, d[3], 0, 0, 0, 0]], dtype=float)
    z_u = np.array([[0, 0, 0, 1, b[0], 0, 0], [0, 0, 0, 1, -b[1], 0, 0],  # Eq 5.5
                    [0, 0, 0, 0, 0, 1, -b[2]], [0, 0, 0, 0, 0, 1, b[3]]], dtype=float)
    k, c = np.zeros((7, 7)), np.zeros((7, 7))
    for i in range(4):
        s = z_s[i] - z_u[i]  # Eq 5.3: F_si on z_si - z_ui
        k += axle[i]["spring_stiffness_n_per_m"] * np.outer(s, s)
        c += axle[i]["damper_damping_n_s_per_m"] * np.outer(s, s)
        k += axle[i]["tire_stiffness_n_per_m"] * np.outer(z_u[i], z_u[i])  # Eq 5.2, x_pi = 0
        c += axle[i]["tire_damping_n_s_per_m"] * np.outer(z_u[i], z_u[i])
    return m, c, k


def test_modes_of_a_linear_file_vehicle_are_those_of_eq_5_1():
    p = tomllib.loads(VAN)
    m, c, k = _eq_5_1_matrices(p)
    a = np.block([[np.zeros((7, 7)), np.eye(7)], [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    ev, vec = np.linalg.eig(a)
    upper = ev.imag > 0
    assert upper.sum() == 7  # all seven DOFs underdamped
    lam, shapes = ev[upper], vec[:7, upper]
    order = np.argsort(np.abs(lam))
    dominant = np.argmax(np.abs(shapes) ** 2 * np.diag(m)[:, None], axis=0)
    names = ("bounce", "pitch", "roll", "front_hop", "front_tramp", "rear_hop", "rear_tramp")
    modes = vehicle_model.modes(vehicle_file.parse(VAN))
    assert [mo.name for mo in modes] == [names[dominant[i]] for i in order]
    np.testing.assert_allclose([mo.frequency_hz for mo in modes], np.abs(lam[order]) / (2 * np.pi), rtol=0.005)
    np.testing.assert_allclose([mo.damping_ratio for mo in modes], -lam[order].real / np.abs(lam[order]), rtol=0.005)


def _mujoco_eigenvalues(v) -> np.ndarray:
    """All continuous-time eigenvalues of the vehicle on the road model (tire bases held),
    from mjd_transitionFD at its static equilibrium, at a 10 us step (log z / dt is the
    continuous root within |lambda dt| / 2: 0.2 % for the car's fastest wheel root)."""
    model = on_road_spec(params(v), timestep=1e-5).compile()
    data = mujoco.MjData(model)
    equilibrium.solve(model, data, VEHICLE_DOFS)
    a = np.zeros((2 * model.nv, 2 * model.nv))
    mujoco.mjd_transitionFD(model, data, 1e-7, True, a, None, None, None)
    return np.log(np.linalg.eigvals(a).astype(complex)) / model.opt.timestep


@pytest.mark.parametrize("name", ["van", "bus", "car"])
def test_modes_of_a_two_axle_file_vehicle_are_mujocos(name):
    v = vehicle_file.parse(VAN, "van.toml") if name == "van" else catalog.VEHICLES[name]
    s = _mujoco_eigenvalues(v)
    modes = vehicle_model.modes(v)
    assert len(modes) == 7 and len({mo.name for mo in modes}) == 7
    for mo in modes:  # each mode's two roots, among MuJoCo's
        w, z = 2 * np.pi * mo.frequency_hz, mo.damping_ratio
        root = np.sqrt(complex(z * z - 1))
        for lam in (w * (-z + root), w * (-z - root)):
            assert np.min(np.abs(s - lam)) < 0.01 * abs(lam), (mo, lam)


def test_the_cars_overdamped_wheels_pair_their_own_roots():
    """The car's 15 kg wheels on 5.6 kN s/m dampers are overdamped; each wheel-hop mode
    pairs its wheel's two real roots: about the wheel alone on spring and tire, the body held
    (1250 kg against 15 kg), omega^2 = (k_s + k_t) / m, zeta = c / (2 sqrt((k_s + k_t) m))."""
    p = tomllib.loads(pathlib.Path(catalog.VEHICLES["car"].source).read_text())
    front = p["axles"][0]
    k = front["spring_stiffness_n_per_m"] + front["tire_stiffness_n_per_m"]
    c = front["damper_damping_n_s_per_m"] + front["tire_damping_n_s_per_m"]
    m = front["mass_kg"] / 2
    hops = [mo for mo in vehicle_model.modes(catalog.VEHICLES["car"]) if mo.name.endswith("_hop")]
    assert sorted(mo.name for mo in hops) == ["FL_hop", "FR_hop", "RL_hop", "RR_hop"]
    for mo in hops:
        assert mo.frequency_hz == pytest.approx(np.sqrt(k / m) / (2 * np.pi), rel=0.15)
        assert mo.damping_ratio == pytest.approx(c / (2 * np.sqrt(k * m)), rel=0.3) and mo.damping_ratio > 1


def test_the_bus_static_compressions_are_mujocos_equilibrium():
    bus = catalog.VEHICLES["bus"]
    model = on_road_spec(params(bus)).compile()
    data = mujoco.MjData(model)
    equilibrium.solve(model, data, VEHICLE_DOFS)
    linear = vehicle_model.static_compressions(bus)
    for corner in ("fl", "fr", "rr", "rl"):
        measured = data.sensor(f"suspension_{corner}_suspension").data[0]
        assert linear[corner.upper()] == pytest.approx(measured, abs=1e-6) and abs(measured) > 1e-4


def test_three_axle_static_loads_are_the_series_rate_solution():
    truck = catalog.VEHICLES["truck3"]
    p = tomllib.loads(pathlib.Path(truck.source).read_text())
    x = np.array([a["x_m"] for a in p["axles"]])
    k_s = np.array([a["spring_stiffness_n_per_m"] for a in p["axles"]])
    k_t = np.array([a["tire_stiffness_n_per_m"] for a in p["axles"]])
    k = 2 * k_s * k_t / (k_s + k_t)  # two wheels per axle, each spring in series with its tire
    weight = p["body"]["mass_kg"] * G
    # heave z and pitch theta of the rigid body: sum F = W, sum x F = 0, F = k (z + x theta)
    z, theta = np.linalg.solve([[k.sum(), (k * x).sum()], [(k * x).sum(), (k * x * x).sum()]], [weight, 0.0])
    expected = k * (z + x * theta)
    loads = vehicle_model.static_axle_loads(truck)
    np.testing.assert_allclose([loads[a] for a in ("front", "middle", "rear")], expected, rtol=1e-9)
    assert sum(loads.values()) == pytest.approx(weight, rel=1e-12)
    wheels = vehicle_model.static_wheel_loads(truck)
    unsprung = sum(a["mass_kg"] for a in p["axles"]) * G
    assert list(wheels) == ["FL", "FR", "ML", "MR", "RL", "RR"]
    assert sum(wheels.values()) == pytest.approx(weight + unsprung, rel=1e-12)


def test_given_static_loads_replace_the_series_rate_solution():
    truck = catalog.VEHICLES["truck3"]
    text = pathlib.Path(truck.source).read_text()
    weight = truck.mass * G
    # the front carries half; the others from sum F = W and sum x F = 0 about the CG
    x = {a.name: a.x for a in truck.axles}
    middle, rear = np.linalg.solve([[1.0, 1.0], [x["middle"], x["rear"]]], [0.5 * weight, -x["front"] * 0.5 * weight])
    given = {"front": 0.5 * weight, "middle": float(middle), "rear": float(rear)}
    for name, load in given.items():
        text = text.replace(f'name = "{name}"\n', f'name = "{name}"\nstatic_load_n = {load!r}\n', 1)
    v = vehicle_file.parse(text)
    assert vehicle_model.static_axle_loads(v) == given  # within 0.5 % of the weight: accepted as given
    springs = vehicle_model.static_spring_loads(v)
    assert springs["ML"] + springs["MR"] == pytest.approx(given["middle"], rel=1e-12)


def test_info_is_json_ready_and_holds_loads_heights_and_modes():
    for name, v in catalog.VEHICLES.items():
        info = json.loads(json.dumps(vehicle_model.info(v)))
        n = len(v.axles)
        assert len(info["modes"]) == 3 + 2 * n and len(info["static_wheel_load_n"]) == 2 * n
        assert all(m["frequency_hz"] > 0 and m["damping_ratio"] > 0 for m in info["modes"])
        assert set(info["design_heights_m"]) == {f"{a.name}_axle" for a in v.axles} | {"cg"}
        assert 0 < info["design_heights_m"]["front_axle"] < v.wheel_radius
        text = vehicle_model.info_text(v)
        assert all(m["name"] in text for m in info["modes"]) and name in text
