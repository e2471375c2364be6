"""The env's fast paths against the plain computation: the physics steps without sensors
(backends.step_data) give the same state and, after the final forward pass, the same
sensors bit for bit as mj_step with every sensor on; the termination checks, made over all
rows at once by the native step, keep their documented order; the step's observation
equals the accessors' quantities scaled as the Observation Space table states."""

import mujoco
import numpy as np
import pytest

from roadsim.envs import backends
from roadsim.hydraulics import schema
from roadsim.envs.rig_env import FourPostEnv


def test_steps_without_sensors_end_in_the_same_state_and_sensors():
    env = FourPostEnv()
    env.reset(seed=1)
    model = env.model
    plain, fast = mujoco.MjData(model), mujoco.MjData(model)
    for d in (plain, fast):
        mujoco.mj_resetDataKeyframe(model, d, env.core.keyframe)
        d.ctrl[:] = 1e-3  # a residual current [A] on each post's loop
        mujoco.mj_forward(model, d)
    for _ in range(20):
        mujoco.mj_step(model, plain, nstep=env.config.substeps)
        mujoco.mj_forward(model, plain)
        backends.step_data(model, fast, env.config.substeps)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR == 0  # restored
    for field in ("qpos", "qvel", "plugin_state", "sensordata"):
        assert np.array_equal(getattr(plain, field), getattr(fast, field)), field
    assert np.ptp(plain.sensordata) > 0


class _Rig:
    """``nsim`` simulations of ``env``'s rig as plain arrays (qpos, qvel, plugin state,
    sensors and userdata per row), and a ``TrackingTask`` of them mid-episode: what the
    task's step reads, set entry by entry."""

    def __init__(self, env, nsim, supply_factors=None):
        from roadsim.envs.physics import RigPhysics
        from roadsim.envs.task import TrackingTask

        layout, cfg = env.physics.layout, env.config
        self.arrays = {name: np.tile(env.physics.arrays(name), (nsim, 1)).astype(float)
                       for name in ("qpos", "qvel", "plugin_state", "sensordata", "userdata")}
        self.physics = RigPhysics(layout, self.arrays.get)
        self.task = task = TrackingTask(cfg, nsim)
        for r, factor in enumerate(supply_factors or [1.0] * nsim):
            task._set_plant(r, cfg.nominal.replace(supply_pressure=factor * cfg.nominal.supply_pressure))
        task._episode_steps[:] = 10**6
        self.n, self.layout = cfg.n_posts, layout
        self.half_stroke = 0.5 * cfg.nominal.stroke * (1 - cfg.stroke_margin)

    def reasons(self) -> list:
        """The task's reasons after one step from these arrays (the step count set back)."""
        self.task.k[:] = 5
        self.task.after_step(self.physics)
        return self.task.reasons

    def documented_reasons(self) -> list:
        """Each row's first reason in the documented order, from the named accessors."""
        ph, out = self.physics, []
        finite, words = ph.state_is_finite(), ph.faults()
        p, x = ph.chamber_pressures(), ph.plate_positions()
        for r in range(len(self.task.k)):
            p_s = self.task.params[r].supply_pressure
            if not finite[r]:
                out.append("non_finite")
            elif (words[r] & schema.FAULTS["diverged"][0]).any():
                out.append("diverged")
            elif (words[r] & schema.FAULTS["integration_failure"][0]).any():
                out.append("integration_failure")
            elif (p[r] < -0.1 * p_s).any() or (p[r] > 1.5 * p_s).any():
                out.append("pressure")
            elif (np.abs(x[r]) > self.half_stroke).any():
                out.append("stroke")
            else:
                out.append(None)
        return out


def test_termination_reasons_follow_the_documented_order():
    rig = _Rig(FourPostEnv(), 4)
    n, p_s, half, a, layout = rig.n, rig.task.params[0].supply_pressure, rig.half_stroke, rig.arrays, rig.layout
    faults = layout.state + schema.ACTUATOR_STATE["faults"].offset
    # rows: 0 fine; 1 past the stroke with a pressure out of range (pressure comes first);
    # 2 non-finite and flagged diverged (non-finite comes first); 3 integration failure and
    # a pressure below -0.1 p_S (the fault comes first)
    a["plugin_state"][:, layout.chambers] = 0.5 * p_s
    a["qpos"][:, layout.qpos] = 0.0
    a["qpos"][1, layout.qpos[1]] = 1.1 * half
    a["plugin_state"][1, layout.chambers[1, 1]] = 1.6 * p_s
    a["qvel"][2, 3] = np.inf
    a["plugin_state"][2, faults[1]] = schema.FAULTS["diverged"][0]
    a["plugin_state"][3, layout.chambers[2, 0]] = -0.2 * p_s
    a["plugin_state"][3, faults[3]] = schema.FAULTS["integration_failure"][0]
    assert rig.reasons() == [None, "pressure", "non_finite", "integration_failure"]
    a["plugin_state"][1, layout.chambers[1, 1]] = 0.5 * p_s
    a["plugin_state"][3, faults[3]] = 0
    assert rig.reasons() == [None, "stroke", "non_finite", "pressure"]
    assert rig.task.terminated().tolist() == [False, True, True, True] and not rig.task.truncated().any()
    a["qvel"][2, 3] = 0.0
    assert rig.reasons()[2] == "diverged"
    a["qpos"][1, layout.qpos[1]] = -half  # at the margin: still inside
    assert rig.reasons()[1] is None
    a["qpos"][1, layout.qpos[1]] = -1.01 * half
    assert rig.reasons()[1] == "stroke"


def test_the_steps_termination_reasons_are_the_documented_order_on_random_states():
    # rows on their bounds (inside), with non-ending fault bits (cavitation, end stop) and
    # finite states, then one entry of one row moved just past a bound, made non-finite or
    # given an ending fault bit: the step's reasons equal the documented order's
    rng = np.random.default_rng(0)
    rig = _Rig(FourPostEnv(), 8, supply_factors=list(rng.uniform(0.9, 1.1, 8)))
    n, a, layout = rig.n, rig.arrays, rig.layout
    faults = layout.state + schema.ACTUATOR_STATE["faults"].offset
    ending = [schema.FAULTS[k][0] for k in ("diverged", "integration_failure")]
    other = [schema.FAULTS[k][0] for k in ("cavitation", "end_stop")]
    p_s = np.array([rig.task.params[r].supply_pressure for r in range(8)])[:, None, None]
    lower, upper = np.broadcast_to(-0.1 * p_s, (8, n, 2)), np.broadcast_to(1.5 * p_s, (8, n, 2))
    for trial in range(400):
        p = rng.uniform(lower, upper)
        x = rng.uniform(-rig.half_stroke, rig.half_stroke, (8, n))
        on_bound = rng.random(p.shape) < 0.1
        p[on_bound] = np.where(rng.random(p.shape) < 0.5, lower, upper)[on_bound]
        x[rng.random(x.shape) < 0.1] = rig.half_stroke
        a["plugin_state"][:, faults] = rng.choice([0] + other, (8, n))
        a["qvel"][:] = rng.normal(size=a["qvel"].shape)
        r, kind = rng.integers(8), trial % 5
        if kind == 1:
            post, side = rng.integers(n), rng.integers(2)
            p[r, post, side] = np.nextafter(upper[r, post, side], np.inf) if rng.random() < 0.5 else np.nextafter(
                lower[r, post, side], -np.inf)
        elif kind == 2:
            a["qvel"][r, rng.integers(a["qvel"].shape[1])] = rng.choice([np.inf, -np.inf, np.nan])
        elif kind == 3:
            a["plugin_state"][r, faults[rng.integers(n)]] += rng.choice(ending)
        elif kind == 4:
            x[r, rng.integers(n)] = np.nextafter(-rig.half_stroke, -np.inf)
        a["plugin_state"][:, layout.chambers] = p
        a["qpos"][:, layout.qpos] = x
        documented = rig.documented_reasons()
        assert rig.reasons() == documented
        assert rig.task.terminated().tolist() == [d is not None for d in documented]
        assert (documented[r] is not None) == (kind != 0)


def _table_observation(env) -> np.ndarray:
    """The Observation Space table computed from the named accessors, entry by entry, in
    float64."""
    from roadsim.envs import task as t

    ph, task, cfg = env.physics, env.task, env.config
    x, v, ref = ph.plate_positions()[0], ph.plate_velocities()[0], task.reference([0], 0, cfg.preview + 1)[0]
    p_s = task.params[0].supply_pressure
    i_max = cfg.nominal.valve.current_max
    out = []
    for p in range(cfg.n_posts):
        out += [x[p] / t.POSITION_SCALE, v[p] / t.VELOCITY_SCALE, ph.load_pressures()[0, p] / p_s,
                (x[p] - ref[0, 0, p]) / t.ERROR_SCALE, ph.load_forces()[0, p] / t.FORCE_SCALE,
                ref[0, 1, p] / t.VELOCITY_SCALE, ph.valve_currents()[0, p] / i_max]
        out += [(ref[j, 0, p] - x[p]) / t.ERROR_SCALE for j in range(1, cfg.preview + 1)]
    if task.has_accelerations:
        out += list(ph.vehicle_accelerations()[0] / t.ACCEL_SCALE)
    return np.array(out)


def test_the_steps_observation_is_the_tables():
    # the native step's float64 observation equals the table's doubles, and the float32
    # observation their cast
    from roadsim.envs.rig_env import SingleActuatorEnv

    rng = np.random.default_rng(2)
    for env in (FourPostEnv(preview=3, randomize={"supply_pressure": 0.1}), SingleActuatorEnv()):
        obs, _ = env.reset(seed=4)
        assert np.array_equal(obs, _table_observation(env).astype(np.float32))
        for _ in range(30):
            obs, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            table = _table_observation(env)
            kernel = env.task._stepping(env.physics)
            kernel.observe(env.physics)
            assert np.array_equal(kernel.observations[0], table)
            assert np.array_equal(obs, table.astype(np.float32))
        assert np.ptp(obs) > 0


@pytest.mark.parametrize("controller", ["pid_dp", "none"])
def test_the_step_gives_the_next_reference_block_only_to_the_rows_that_go_on(controller):
    # rows: 0 goes on, 1 reaches its episode's last step (truncated), 2 leaves the stroke
    # (terminated): only row 0's userdata gets block k of its table (t_ref, x_d and its
    # derivatives per post), and without an inner loop no row's
    from roadsim.controllers.native import REFERENCE_SIZE

    rig = _Rig(FourPostEnv(controller=controller), 3)
    task, a, n = rig.task, rig.arrays, rig.n
    rng = np.random.default_rng(3)
    task._blocks = rng.uniform(-1e-3, 1e-3, (3, 20 + task.config.preview, n * REFERENCE_SIZE))
    a["qpos"][:, rig.layout.qpos] = 0.0
    a["qpos"][2, rig.layout.qpos[0]] = 1.5 * rig.half_stroke
    task._episode_steps[1] = 6
    before = a["userdata"].copy()
    assert rig.reasons() == [None, None, "stroke"]
    assert task.truncated().tolist() == [False, True, False] and task.terminated().tolist() == [False, False, True]
    assert task.k.tolist() == [6, 6, 6]
    if controller == "none":
        assert np.array_equal(a["userdata"], before)
    else:
        assert np.array_equal(a["userdata"][0, :n * REFERENCE_SIZE], task._blocks[0, 6])
        assert np.array_equal(a["userdata"][1:], before[1:])
        assert not np.array_equal(before[0, :n * REFERENCE_SIZE], task._blocks[0, 6])


def test_a_state_past_mujocos_limits_ends_the_episode_as_diverged_at_one_substep_per_step():
    # agent at the physics rate: each agent step is one mj_step, whose position check must
    # still see a coordinate past mjMAXVAL (1e10) and reset the state
    env = FourPostEnv(agent_rate_hz=5000.0)
    env.reset(seed=0)
    env.step(np.zeros(4, np.float32))
    env.data.qpos[-1] = 2e10
    mujoco.mj_forward(env.model, env.data)
    _, _, terminated, _, info = env.step(np.zeros(4, np.float32))
    assert terminated and info["termination_reason"] == "diverged"


@pytest.mark.parametrize("where, reason", [("p_t", "pressure"), ("x", "stroke")])
def test_a_step_past_a_bound_in_the_rig_state_ends_with_its_reason(where, reason):
    # end to end through the step: the bounds checked on the rig's own state
    env = FourPostEnv()
    env.reset(seed=0)
    task, physics, layout = env.task, env.physics, env.physics.layout
    if where == "p_t":  # the FR post's top chamber above 1.5 p_S
        env.data.plugin_state[layout.chambers[1, 1]] = 1.5 * task.params[0].supply_pressure * (1 + 1e-9)
    else:  # the RL plate past the stroke margin
        env.data.qpos[layout.qpos[3]] = 0.5 * task.params[0].stroke * (1 - env.config.stroke_margin) * (1 + 1e-9)
    task.after_step(physics)
    assert task.reasons[0] == reason and task.terminated()[0]


def test_the_step_reads_an_array_that_replaced_its_predecessor_and_refuses_a_wrong_shape():
    # the physics hands over a new plugin-state array (NaN in row 1): the step reads it, not
    # the old one's memory; an array of another row count is refused before the native call
    rig = _Rig(FourPostEnv(), 2)
    assert rig.reasons() == [None, None]
    replaced = rig.arrays["plugin_state"].copy()
    replaced[1, 0] = np.nan
    rig.arrays["plugin_state"] = replaced
    assert rig.reasons() == [None, "non_finite"]
    rig.arrays["qvel"] = rig.arrays["qvel"][:1].copy()
    with pytest.raises(ValueError, match=r"physics qvel of shape \(1, \d+\); allowed: \(2, \d+\)"):
        rig.reasons()
