"""The roadsim.suspension passive plugin: table forces, equilibrium, frequency, bad config."""

import mujoco
import numpy as np
import pytest

from roadsim.assets.suspension import attach_suspension

XML = """<mujoco><option timestep="1e-4"/><worldbody><site name="ground" pos="0 0 0"/>
<body name="mass" pos="0 0 0.5"><joint name="z" type="slide" axis="0 0 1"/>
<inertial pos="0 0 0" mass="100" diaginertia="1 1 1"/><site name="top" pos="0 0 -0.1"/></body>
</worldbody></mujoco>"""
MASS, G = 100.0, 9.81


def _model(spring, damper=None, body_site="top"):
    spec = mujoco.MjSpec.from_string(XML)
    attach_suspension(spec, "spring", body_site, "ground", -0.4, spring, damper)
    return spec.compile()


def test_progressive_spring_settles_where_its_table_carries_the_weight():
    # stiffening table: 50 kN/m up to 10 mm, 200 kN/m beyond
    spring = [(-0.1, -5000.0), (0.0, 0.0), (0.01, 500.0), (0.1, 18500.0)]
    model = _model(spring, damper=[(-1.0, -3000.0), (1.0, 3000.0)])
    data = mujoco.MjData(model)
    for _ in range(60000):
        mujoco.mj_step(model, data)
    expected = 0.01 + (MASS * G - 500.0) / 200e3  # inverse of the table at m g
    assert -data.qpos[0] == pytest.approx(expected, rel=1e-6)
    delta, rate, force = data.sensordata
    assert delta == pytest.approx(expected, rel=1e-6) and force == pytest.approx(MASS * G, rel=1e-6)


def test_linear_spring_rings_at_sqrt_k_over_m():
    k = 1e5
    model = _model([(-1.0, -k), (1.0, k)])
    data = mujoco.MjData(model)
    data.qpos[0] = -MASS * G / k + 1e-3
    t, z = [], []
    for _ in range(20000):
        mujoco.mj_step(model, data)
        t.append(data.time)
        z.append(data.qpos[0] + MASS * G / k)
    z, t = np.array(z), np.array(t)
    up = np.nonzero((z[:-1] < 0) & (z[1:] >= 0))[0]
    period = np.mean(np.diff(t[up]))
    assert 1 / period == pytest.approx(np.sqrt(k / MASS) / (2 * np.pi), rel=0.01)


@pytest.mark.parametrize("kwargs,match", [
    ({"body_site": "nowhere"}, "site"),
    ({"spring": [(0.1, 1.0), (0.0, 2.0)]}, "increase"),
])
def test_bad_configuration_is_refused(kwargs, match):
    spring = kwargs.pop("spring", [(-1.0, -1.0), (1.0, 1.0)])
    with pytest.raises(ValueError, match=match):
        _model(spring, **kwargs)


TREES = """<mujoco><option timestep="1e-4"/><worldbody><site name="ground" pos="0.1 -0.2 0"/>
<body name="car" pos="0 0 1"><freejoint/><inertial pos="0 0 0" mass="100" diaginertia="10 20 30"/>
<site name="corner" pos="0.7 -0.4 -0.2"/>
<body name="arm" pos="0.3 0.1 0"><joint name="hinge" type="hinge" axis="1 0.2 0"/>
<inertial pos="0 0 0" mass="5" diaginertia="1 1 1"/><site name="hub" pos="0.2 0.1 -0.3"/></body></body>
<body name="post" pos="0.5 0.2 0"><joint name="lift" type="slide" axis="0 0 1"/>
<inertial pos="0 0 0" mass="50" diaginertia="1 1 1"/><site name="plate" pos="0.01 0.02 0.1"/></body>
</worldbody></mujoco>"""
SPRING = [(-1.0, -2e5), (1.0, 2e5)]
DAMPER = [(-1.0, -3e3), (0.0, 0.0), (1.0, 8e3)]  # two segments: rebound and bump


def _table_value(points, v):
    """The plugin's Table: segment k, the first x[1..n-2] not below v, linear in it."""
    x, y = [p[0] for p in points], [p[1] for p in points]
    k = 1
    while k + 1 < len(x) and v > x[k]:
        k += 1
    w = (v - x[k - 1]) / (x[k] - x[k - 1])
    return y[k - 1] + w * (y[k] - y[k - 1])


def test_forces_and_sensors_are_mujocos_jacobian_and_velocities_bit_for_bit():
    # elements across two trees (hub on the hinged arm of a free car, to a post) and within
    # one (corner of the car to its arm's hub: the chains share the free joint), at a random
    # pose and velocity: every term of the sites' vertical motion w x (p - c) is non-zero
    elements = (("across", "hub", "plate", 0.3), ("within", "corner", "hub", -0.1), ("ground", "hub", "ground", -0.9))
    spec = mujoco.MjSpec.from_string(TREES)
    for name, body_site, axle_site, reference in elements:
        attach_suspension(spec, name, body_site, axle_site, reference, SPRING, DAMPER)
    model = spec.compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    data.qpos[:] += 0.3 * rng.standard_normal(model.nq)
    mujoco.mj_normalizeQuat(model, data.qpos)
    qvel = rng.standard_normal(model.nv)
    rates = []
    for sign in (1.0, -1.0):  # -qvel flips every rate's sign exactly: both damper segments
        data.qvel[:] = sign * qvel
        mujoco.mj_forward(model, data)
        expected = [0.0] * model.nv  # qfrc_passive: the elements' forces alone, in instance order
        for name, body_site, axle_site, reference in elements:
            jac = {}
            for site in (body_site, axle_site):
                jac[site] = np.zeros((3, model.nv))
                mujoco.mj_jacSite(model, data, jac[site], None, model.site(site).id)
            row = [float(a) - float(b) for a, b in zip(jac[axle_site][2], jac[body_site][2])]
            rate = 0.0
            for r, v in zip(row, data.qvel):
                rate += r * float(v)
            delta = (float(data.site(axle_site).xpos[2]) - float(data.site(body_site).xpos[2])) - reference
            force = _table_value(SPRING, delta) + _table_value(DAMPER, rate)
            expected = [e - force * r for e, r in zip(expected, row)]

            vel = {}
            for site in (body_site, axle_site):
                vel[site] = np.zeros(6)
                mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, model.site(site).id, vel[site], 0)
            sensed_rate = float(vel[axle_site][5]) - float(vel[body_site][5])
            rates.append(sensed_rate)
            sensed = [delta, sensed_rate, _table_value(SPRING, delta) + _table_value(DAMPER, sensed_rate)]
            assert data.sensor(name + "_suspension").data.tolist() == sensed
        assert data.qfrc_passive.tolist() == expected
    assert min(rates) < 0 < max(rates)
