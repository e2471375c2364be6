"""The three-axle truck on six posts: posts named and placed by its wheels, each carrying
its wheel's static load, and at rest under the native valve-aware NLC it stays at
equilibrium (issue 25)."""

import mujoco
import numpy as np
import pytest

from roadsim.assets import catalog, vehicle_model
from roadsim.assets.four_poster import VEHICLE_PREFIX, PostRig, reset
from roadsim.assets.vehicles import from_file
from roadsim.setups import ROAD_SIMULATOR, axle_controllers

G = 9.81
TRUCK = catalog.VEHICLES["truck3"]


def _rig(kind: str | None = None) -> PostRig:
    """The truck on the road simulator's posts, with ``kind``'s native loops as
    ``runs.road_evaluation.rig_for`` configures them (the thesis's gains, 5 kHz)."""
    rig = PostRig(vehicle=from_file(TRUCK))
    if kind is None:
        return rig
    front, rear = axle_controllers(kind, ROAD_SIMULATOR, rate_hz=1.0 / rig.timestep, params=rig.actuator,
                                   moving_mass=rig.plate_mass)
    return PostRig(vehicle=rig.vehicle, controllers=rig.axle_loops(front, rear))


def test_six_posts_stand_under_the_wheels_and_carry_their_static_loads():
    rig = _rig()
    assert rig.wheels == ("FL", "FR", "ML", "MR", "RL", "RR")
    model = rig.model()
    data = mujoco.MjData(model)
    reset(model, data)
    assert [model.actuator(k).name for k in range(model.nu)] == [f"actuator_{w.lower()}" for w in rig.wheels]
    loads = vehicle_model.static_wheel_loads(TRUCK)
    for w, (axle, wheel) in TRUCK.wheels.items():
        plate = data.site(f"plate_{w.lower()}").xpos
        assert plate[:2] == pytest.approx([axle.x, wheel.side * wheel.wheel_y])
        assert data.site(f"{VEHICLE_PREFIX}wheel_{w.lower()}").xpos[:2] == pytest.approx(plate[:2], abs=1e-3)
        tire = data.sensor(f"tire_{w.lower()}_suspension").data[2]
        assert tire == pytest.approx(loads[w], rel=1e-4)
    total = TRUCK.mass + sum(a.mass for a in TRUCK.axles)
    assert sum(loads.values()) == pytest.approx(total * G, rel=1e-9)


def test_front_posts_run_the_front_loop_and_every_other_axle_the_rear():
    assert _rig().axle_loops("front", "rear") == ("front", "front", "rear", "rear", "rear", "rear")
    assert PostRig().wheels == ("FL", "FR", "RR", "RL")  # the bus keeps the thesis's post order
    assert PostRig().axle_loops("front", "rear") == ("front", "front", "rear", "rear")


def test_truck_on_six_posts_at_rest_stays_at_equilibrium():
    """Drift < 1 um over 2 s with nlc_valve: every post and the body (its spring
    attachments, so bounce, pitch and roll)."""
    model = _rig("nlc_valve").model()
    data = mujoco.MjData(model)
    reset(model, data)
    posts = [model.jnt_qposadr[model.joint(f"post_{w.lower()}").id] for w in TRUCK.wheels]
    body = [model.site(f"{VEHICLE_PREFIX}body_{w.lower()}").id for w in TRUCK.wheels]
    x0, b0 = data.qpos[posts].copy(), data.site_xpos[body, 2].copy()
    drift_posts, drift_body = np.zeros(len(posts)), np.zeros(len(body))
    for _ in range(int(round(2.0 / model.opt.timestep))):
        mujoco.mj_step(model, data)
        drift_posts = np.maximum(drift_posts, np.abs(data.qpos[posts] - x0))
        drift_body = np.maximum(drift_body, np.abs(data.site_xpos[body, 2] - b0))
    print("drift [um] posts", np.round(1e6 * drift_posts, 4), "body", np.round(1e6 * drift_body, 4))
    assert np.all(np.isfinite(data.qpos))
    assert drift_posts.max() < 1e-6 and drift_body.max() < 1e-6
