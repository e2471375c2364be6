"""Same inputs, same bits: repeated runs, and mujoco.batch against one MjData each."""

import mujoco
import numpy as np
from mujoco import batch as mj_batch

import roadsim
from roadsim.hydraulics import ServoActuators


def _controls(nsim, nstep, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.05, 0.05, size=(nsim, nstep))


def _single(model, ctrl):
    data = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    out = np.empty((ctrl.size, mujoco.mj_stateSize(model, spec)))
    for k, u in enumerate(ctrl):
        data.ctrl[0] = u
        mujoco.mj_step(model, data)
        mujoco.mj_getState(model, data, out[k], spec)
    return out


def test_same_run_twice_is_bit_identical():
    model = roadsim.load_model("single_actuator")
    ctrl = _controls(1, 500)[0]
    a, b = _single(model, ctrl), _single(model, ctrl)
    assert np.array_equal(a, b)
    # the hydraulic state is part of the compared vector, and it did evolve
    adr = ServoActuators(model).state_address(0, model)
    assert np.ptp(a[:, adr]) > 1e5  # p_b swings by more than 0.1 MPa


def test_batch_matches_one_mjdata_each_bit_for_bit():
    model = roadsim.load_model("single_actuator_specimen")
    nsim, nstep = 4, 300
    ctrl = _controls(nsim, nstep, seed=1)
    batch = mj_batch.Batch(model, nsim=nsim, nthread=2)
    b_ctrl = batch.bind("ctrl")
    b_qpos = batch.bind("qpos")
    b_state = batch.bind("plugin_state")
    batched_qpos, batched_state = [], []
    for k in range(nstep):
        b_ctrl[:, 0] = ctrl[:, k]
        batch.step()
        batched_qpos.append(np.array(b_qpos))
        batched_state.append(np.array(b_state))
    batched_qpos = np.stack(batched_qpos, axis=1)
    batched_state = np.stack(batched_state, axis=1)
    for s in range(nsim):
        data = mujoco.MjData(model)
        for k in range(nstep):
            data.ctrl[0] = ctrl[s, k]
            mujoco.mj_step(model, data)
            assert np.array_equal(data.qpos, batched_qpos[s, k])
            assert np.array_equal(data.plugin_state, batched_state[s, k])
    # different controls gave different hydraulics in each simulation
    assert len({batched_state[s, -1, 0] for s in range(nsim)}) == nsim


def test_batch_with_lines_matches_one_mjdata_each():
    import dataclasses

    from roadsim.assets.single_actuator import SingleActuatorRig
    from roadsim.hydraulics.parameters import TEST_ACTUATOR, TEST_SYSTEM_LINES

    model = SingleActuatorRig(params=TEST_ACTUATOR.replace(lines=TEST_SYSTEM_LINES)).model()
    nsim, nstep = 3, 200
    ctrl = _controls(nsim, nstep, seed=2)
    batch = mj_batch.Batch(model, nsim=nsim, nthread=2)
    b_ctrl, b_state = batch.bind("ctrl"), batch.bind("plugin_state")
    for k in range(nstep):
        b_ctrl[:, 0] = ctrl[:, k]
        batch.step()
    for s in range(nsim):
        data = mujoco.MjData(model)
        for k in range(nstep):
            data.ctrl[0] = ctrl[s, k]
            mujoco.mj_step(model, data)
        assert np.array_equal(data.plugin_state, b_state[s])
