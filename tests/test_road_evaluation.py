"""The Ch. 5 road evaluation, short: the rig reproduces the road for the vehicle."""

import numpy as np
import pytest

from roadsim.roads import spec
from roadsim.runs.road_evaluation import evaluate, road_setup


def run(kind, speed_mph, t_end, **setup):
    """``kind``'s loops on the bundled road at ``speed_mph`` for ``t_end`` [s]."""
    return evaluate(road_setup(kind, speed_mph, spec.resolve(spec.parse("default")), **setup), t_end=t_end)


@pytest.fixture(scope="module")
def valve_aware():
    return run("nlc_valve", 35, 2.5)


def test_rig_under_valve_aware_nlc_reproduces_the_on_road_body_response(valve_aware):
    r = valve_aware
    assert r["rms_accel_g"]["sprung"] == pytest.approx(r["rms_accel_on_road_g"]["sprung"], rel=0.02)
    assert max(r["euclidean_position_error_mm"].values()) < 0.05


def test_metrics_have_the_documented_keys(valve_aware):
    assert set(valve_aware["euclidean_position_error_mm"]) == {"FL", "FR", "RR", "RL"}
    assert set(valve_aware["rms_accel_g"]) == {"sprung", "front_unsprung", "rear_unsprung"}
    assert valve_aware["psd_euclidean_error"] >= 0 and valve_aware["realtime_factor"] > 0
    assert np.all(np.isfinite(valve_aware["psd"]["rig"]))


def test_unknown_controller_is_refused():
    with pytest.raises(ValueError, match="controller"):
        run("lqg", 35, 0.1)


def test_thesis_nlc_needs_a_spool_well_above_its_poles():
    """Why the thesis's NLC (poles -1000/-900 rad/s, static-valve design) loses to PID+Delta p
    here: with the 66 Hz spool (415 rad/s, below the poles) its loop settles into a
    limit cycle; with a 1 kHz spool (6300 rad/s) the same law tracks to micrometres."""
    slow = run("nlc", 35, 3.0)
    fast = run("nlc", 35, 3.0, spool_frequency=1000.0)
    assert min(slow["euclidean_position_error_mm"].values()) > 0.3
    assert max(fast["euclidean_position_error_mm"].values()) < 0.01


def test_pid_dp_tracks_the_road_near_the_thesis_table_5_1():
    r = run("pid_dp", 35, 6.0)
    e = r["euclidean_position_error_mm"]
    # thesis Table 5-1 (whole 500 m road): 0.166, 0.189 front, 0.645, 0.640 rear; the rear
    # posts' error is ~4x the front's with the softer rear gain (3.5 against 18 mA/cm)
    assert 0.05 < e["FL"] < 0.4 and 0.05 < e["FR"] < 0.4
    assert 2.0 < e["RR"] / e["FL"] < 8.0


def test_end_stop_contact_is_timed_on_the_post_that_touched_and_exits_3():
    """A drive beyond the stroke on RR alone (given to the rig unchecked): the piston rides
    into the cushion at +108 mm; Faults times it from the states, as the recorded positions
    count it, within the time the reference was beyond the stroke."""
    from roadsim.commands import protocol
    from roadsim.roads.drive import Drive
    from roadsim.runs.road_evaluation import Faults, post_addresses, rig_for, rollout_rig

    rate = 1000.0
    t = np.arange(0.0, 1.0, 1.0 / rate)
    d = np.zeros((t.size, 4))
    d[:, 2] = 0.13 * np.exp(-0.5 * ((t - 0.5) / 0.08) ** 2)
    rig = rig_for("nlc_valve")
    model = rig.model()
    faults, x = Faults(model, rig), []
    posts = post_addresses(model)
    rollout_rig(model, Drive.from_samples(d, rate), 4500, lambda k, s, y: (faults.add(s, y), x.append(s[:, posts])))
    record = faults.record()
    beyond = np.count_nonzero(np.abs(np.concatenate(x)) > 0.108, axis=0) * rig.timestep
    assert [record[w]["end_stop_s"] for w in ("FL", "FR", "RR", "RL")] == pytest.approx(beyond.tolist(), abs=1e-12)
    reference_beyond = 2 * 0.08 * np.sqrt(2 * np.log(0.13 / 0.108))  # |z| > 108 mm for 0.097 s
    assert 0.5 * reference_beyond < record["RR"]["end_stop_s"] < reference_beyond
    assert record["RR"]["fault_bits"] == ["end_stop"] and record["FL"]["end_stop_s"] == 0.0
    with pytest.raises(protocol.NotFollowed, match=r"^end-stop contact \(.*RR.*\): the rig could not follow"):
        protocol.require_followed({"faults": record})  # the command: exit status 3 after its JSON
    protocol.require_followed({"faults": record}, allow_faults=True)  # --allow-faults: exit status 0


def test_a_run_keeping_some_sensor_columns_keeps_the_full_runs_columns_bit_for_bit():
    """Over two chunks, the second shorter (its output arrays the first's, reused): the
    columns ``sensors`` asks for, in its order, and the same post positions."""
    from roadsim.roads.drive import Drive
    from roadsim.runs.road_evaluation import CHUNK_S, rig_for, run_on_rig

    rig = rig_for("pid_dp")
    model = rig.model()
    n = int(round(CHUNK_S / rig.timestep)) + 100
    t = np.arange(0.0, 1.0, 1e-3)
    drive = Drive.from_samples(np.outer(1e-3 * np.sin(2 * np.pi * 5 * t), np.ones(4)), 1000.0)
    full, kept = (run_on_rig(rig, drive, n, model=model, sensors=s) for s in (None, [7, 2, 30]))
    np.testing.assert_array_equal(kept.sensordata, full.sensordata[:, [7, 2, 30]])
    np.testing.assert_array_equal(kept.x, full.x)
    assert np.ptp(full.x[-100:]) > 0  # the last, shorter chunk moved


def test_thesis_columns_only_for_the_whole_bundled_road_at_35_and_55_mph():
    from roadsim.experiments.road import record

    partial = run("pid_dp", 35.0, 1.0)
    assert partial["bundled_road"] and not partial["whole_road"]
    assert record(partial)["thesis_euclidean_position_error_mm"]["FL"] is None  # 1 s of the road's 31
    whole = {**partial, "whole_road": True}  # the record of the whole road's run, but for its numbers
    assert record(whole)["thesis_euclidean_position_error_mm"]["FL"] == 0.166  # Table 5-1
    assert record({**whole, "speed_mph": 35.9})["thesis_euclidean_position_error_mm"]["FL"] is None


def test_road_seconds_prepare_and_check_only_the_stretch_played():
    """``--road-seconds 2`` on the bundled road: the drive is the 2 s stretch's own
    (to the next profile sample), its peaks within it, and the run no whole road; without
    it the drive is the whole road's."""
    from roadsim.experiments.road import Settings
    from roadsim.roads.road_profile import MPH

    setup = Settings(controller="nlc", road_seconds=2.0).setup()
    assert not setup.whole_road and setup.bundled_road
    assert 2.0 <= setup.drive.duration <= 2.0 + 0.05 / (35 * MPH)  # one 0.05 m sample beyond
    times = [p["t_s"] for posts in setup.report["peaks"].values() for p in posts.values()]
    assert 0.0 < min(times) and max(times) <= setup.drive.duration
    whole = Settings(controller="nlc").setup()
    assert whole.whole_road and whole.drive.duration > 30.0


def test_failed_posts_are_those_with_an_integration_or_divergence_bit():
    from roadsim.runs.road_evaluation import end_stop_posts, failed_posts

    quiet = {"end_stop_s": 0.0, "cavitation_s": 0.0, "current_saturated_s": 0.0, "fault_bits": []}
    record = {"runs": [{"faults": {"FL": {**quiet, "fault_bits": ["cavitation", "integration_failure"]},
                                   "FR": {**quiet, "end_stop_s": 0.25, "fault_bits": ["end_stop"]},
                                   "RR": {**quiet, "fault_bits": ["diverged"]}, "RL": quiet}}]}
    assert failed_posts(record) == ["runs[0]: FL integration_failure", "runs[0]: RR diverged"]
    assert end_stop_posts(record) == ["runs[0]: FR 0.25 s"]


def test_a_vehicle_file_on_the_rig_reproduces_its_ride_on_the_road(tmp_path):
    """The van of a file (written by the tests) on the four posts under the valve-aware
    NLC: its body's rms acceleration on the rig within 2 % of the same van on the road, the plates within
    0.05 mm, and no thesis column (the thesis's numbers are the bus's)."""
    from test_vehicle_file import VAN  # the issue's van, with its per-side override

    from roadsim.experiments import road

    path = tmp_path / "van.toml"
    path.write_text(VAN)
    result = road.run(road.Settings(controller="nlc_valve", vehicle=str(path), road_seconds=2.5), progress=False)
    assert result["vehicle"] == "van"
    assert result["rms_accel_g"]["sprung"] == pytest.approx(result["rms_accel_on_road_g"]["sprung"], rel=0.02)
    assert max(result["euclidean_position_error_mm"].values()) < 0.05
    assert set(result["thesis_euclidean_position_error_mm"].values()) == {None}


def test_the_truck_on_six_posts_reproduces_its_ride_on_the_road():
    """The three-axle truck on a post per wheel under the valve-aware NLC: every per-post
    and per-axle result keyed by name (FL FR ML MR RL RR; front, middle, rear), the plates
    within 0.05 mm, each axle's rms acceleration on the rig within 3 % of the truck's on
    the road (with the road's velocity in the on-road tires' damping, Eq 5.2; without it
    the truck's 9.2 kN s/m tires put them 25-30 % apart)."""
    from roadsim.experiments import road

    result = road.run(road.Settings(controller="nlc_valve", vehicle="truck3", road_seconds=2.5), progress=False)
    posts = ("FL", "FR", "ML", "MR", "RL", "RR")
    assert tuple(result["euclidean_position_error_mm"]) == posts and tuple(result["faults"]) == posts
    assert tuple(result["drive"]["limits"]["acceleration_mps2"]) == posts
    assert max(result["euclidean_position_error_mm"].values()) < 0.05
    accels = ("sprung", "front_unsprung", "middle_unsprung", "rear_unsprung")
    assert tuple(result["rms_accel_g"]) == accels
    for k in accels:
        assert result["rms_accel_g"][k] == pytest.approx(result["rms_accel_on_road_g"][k], rel=0.03)
    assert all(f["end_stop_s"] == 0.0 and not f["fault_bits"] for f in result["faults"].values())
