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
