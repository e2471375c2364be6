"""The multi-rate rig (docs/plugin.md, Multi-rate): MuJoCo steps the mechanics at a coarse
step and the plugin substeps the hydraulics, valves and inner loops inside it at 0.2 ms. Its
single-rate case, one substep, steps as a model without the attribute; multi-rate, the rig
stays at rest at rest and tracks a road as the single-rate rig does."""

import mujoco
import numpy as np
import pytest

from roadsim.assets.four_poster import PostRig
from roadsim.experiments import road
from roadsim.roads import spec
from roadsim.runs.road_evaluation import evaluate, rig_for, road_setup, run_on_rig


def _still(t):
    """A reference at rest: every post's x_d and its derivatives 0."""
    return np.zeros((4, 4, len(t)))


def test_one_substep_steps_bit_for_bit_as_a_model_without_the_attribute():
    rig = rig_for("nlc")
    with_attribute = rig.spec()
    without = rig.spec()
    for instance in without.plugins:
        if instance.plugin_name == "roadsim.servoactuator":
            assert instance.config["substeps"] == "1"
            instance.config = {k: v for k, v in instance.config.items() if k != "substeps"}
    road_drive = road_setup("nlc", 35.0, spec.resolve(spec.parse("default"))).drive
    runs = [run_on_rig(rig, road_drive, 1000, model=s.compile()) for s in (with_attribute, without)]
    assert np.abs(runs[0].x).max() > 1e-4  # on the road, not at rest
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    np.testing.assert_array_equal(runs[0].sensordata, runs[1].sensordata)


def test_the_rig_runs_its_substeps_at_the_hydraulic_step():
    rig = PostRig().multirate(1e-3)
    assert rig.timestep == 1e-3 and rig.actuator.substeps == 5
    assert rig.hydraulic_step == pytest.approx(PostRig().timestep, rel=1e-12)
    built = rig_for("pid_dp", rig=rig).spec()
    assert built.option.timestep == 1e-3
    rates = [float(p.config["controller_rate"]) for p in built.plugins if p.plugin_name == "roadsim.servoactuator"]
    assert rates == pytest.approx([5000.0] * 4, rel=1e-12)


@pytest.mark.parametrize("kind", ["nlc", "nlc_valve"])
def test_at_rest_the_multirate_rig_stays_at_its_equilibrium(kind):
    # from the keyframe's static equilibrium with a reference at rest, 1 s at 1 ms: the NLCs
    # hold every plate within 0.1 um (measured: 19 nm; single-rate 8 nm)
    rig = rig_for(kind, rig=PostRig().multirate(1e-3))
    run = run_on_rig(rig, _still, 1000)
    assert np.abs(run.x).max() < 1e-7


def test_at_rest_pid_droops_as_it_does_single_rate():
    # PID+Delta p without integral action droops under the load (0.14-0.15 mm at the rear
    # posts; the front ones ring in a +-30 um limit cycle, +-22 um at 1 ms): over the second
    # half of 1 s at 1 ms each plate's mean lies within 1.5 um of the single-rate one's
    # (measured: 0.7 um)
    means = []
    for r in (PostRig(), PostRig().multirate(1e-3)):
        n = int(round(1.0 / r.timestep))
        means.append(run_on_rig(rig_for("pid_dp", rig=r), _still, n).x[n // 2:].mean(axis=0))
    assert np.abs(means[0]).max() > 1e-4
    np.testing.assert_allclose(means[1], means[0], rtol=0, atol=1.5e-6)


@pytest.mark.parametrize("step, tolerance", [(4e-4, 0.01), (1e-3, 0.03)])
def test_multirate_pid_tracks_the_road_as_the_single_rate_rig_does(step, tolerance):
    # the bundled road, 2 s at 35 mph under PID+Delta p: each post's rms plate error within
    # 1 % of the single-rate rig's at 0.4 ms (measured -0.7 %) and 3 % at 1 ms (-2.6 %;
    # first order in the step, docs/speed.md)
    played = spec.resolve(spec.parse("default"))
    errors = [evaluate(road_setup("pid_dp", 35.0, played, rig=r), t_end=2.0)["euclidean_position_error_mm"]
              for r in (PostRig(), PostRig().multirate(step))]
    for post, single in errors[0].items():
        assert abs(errors[1][post] / single - 1) < tolerance, (post, errors)


def test_a_step_off_the_hydraulic_grid_is_refused_naming_it():
    with pytest.raises(ValueError, match=r"timestep = 0.0005 s; allowed: a whole multiple \(1 to 64\) of the "
                                         r"hydraulic step 0.0002 s"):
        PostRig().multirate(5e-4)
    with pytest.raises(ValueError, match="timestep = 0.0005 s"):
        road.Settings(controller="pid_dp", physics_step_ms=0.5)


def test_a_substep_count_out_of_range_is_refused_naming_it():
    rig = PostRig(timestep=1e-3, actuator=PostRig().actuator.replace(substeps=0))
    with pytest.raises(ValueError, match=r"'substeps' = 0 is out of range; allowed: an integer in \[1, 64\]"):
        rig.model()
