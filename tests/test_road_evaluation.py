"""The Ch. 5 road evaluation, short: the rig reproduces the road for the vehicle."""

import numpy as np
import pytest

from roadsim.envs.road_evaluation import evaluate


@pytest.fixture(scope="module")
def valve_aware():
    return evaluate("nlc_valve", 35, t_end=2.5)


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
        evaluate("lqg", 35, t_end=0.1)
