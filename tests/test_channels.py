"""A file's channels matched to posts and responses by name, by map and sign, in SI."""

import numpy as np
import pytest

from roadsim.roads import channels
from roadsim.roads.road_profile import WHEELS
from roadsim.roads.time_history import TimeHistory

SIX_POSTS = ("FL", "FR", "ML", "MR", "RL", "RR")


def _history(names, units=None):
    data = np.arange(10.0)[:, None] * (1 + np.arange(len(names)))  # column k is (k + 1) times the index
    return TimeHistory(data, 1000.0, tuple(names), tuple(units or ("m",) * len(names)))


def _order(names, posts=WHEELS, mapping=()):
    """Which file column (1-based, signed) each post gets."""
    data = channels.select(_history(names), posts, ("m",) * len(posts), "drive", mapping, posts=True)
    return tuple(int(round(c)) for c in data[1])


@pytest.mark.parametrize("names,expected", [
    (("FL", "FR", "RR", "RL"), (1, 2, 3, 4)),
    (("LF", "RF", "LR", "RR"), (1, 2, 4, 3)),  # the common alias order: the rear posts are not swapped
    (("post_rl", "Post_RR", "post_fr", "post_fl"), (4, 3, 2, 1)),
    (("LF_Z", "RF_Z", "RR_Z", "LR_Z"), (1, 2, 3, 4)),
])
def test_posts_are_matched_by_name_alias_and_word_in_any_order_and_case(names, expected):
    assert _order(names) == expected


def test_six_posts_match_by_the_same_rule():
    assert _order(("LF", "RF", "LM", "RM", "LR", "RR"), SIX_POSTS) == (1, 2, 3, 4, 5, 6)


@pytest.mark.parametrize("names,match", [
    (("FL", "FR", "RR", "XX"), r"channels FL, FR, RR, XX for FL FR RR RL: no channel for RL; unknown XX; allowed"),
    (("FL", "LF", "RR", "RL"), r"2 channels for FL \(FL, LF\); no channel for FR"),
    (("FL_RR", "FR", "RR", "RL"), r"FL_RR names posts FL and RR; no channel for FL"),
])
def test_missing_duplicate_ambiguous_and_unknown_channels_are_one_line(names, match):
    with pytest.raises(ValueError, match=match) as err:
        _order(names)
    assert "\n" not in str(err.value) and "--channel-map" in str(err.value)


def test_a_map_names_any_channel_and_flips_a_sign():
    names = ("disp1", "disp2", "LR_Z", "RR_Z")
    assert _order(names, mapping=("FL=-disp1", "FR=DISP2")) == (-1, 2, 4, 3)
    with pytest.raises(ValueError, match=r"no channel for FL"):
        _order(names, mapping=("FL=nothing", "FR=disp2"))
    for bad, why in (("XX=disp1", "not one of FL FR RR RL"), ("FL", "not TARGET=FILECHANNEL")):
        with pytest.raises(ValueError, match=rf"--channel-map = '{bad}': {why}"):
            _order(names, mapping=(bad,))


@pytest.mark.parametrize("unit,si,factor", [
    ("mm", "m", 1e-3), ("cm", "m", 1e-2), ("in", "m", 0.0254), ("", "m", 1.0), ("G", "m/s^2", 9.80665),
    ("m/s²", "m/s^2", 1.0), ("mm/s**2", "m/s^2", 1e-3), ("kN", "N", 1e3), ("N", "N", 1.0),
])
def test_units_are_converted_from_the_files_unit(unit, si, factor):
    data = channels.select(_history(["a"], [unit]), ("a",), (si,), "target")
    np.testing.assert_allclose(data[:, 0], factor * np.arange(10.0), rtol=1e-15)


def test_an_unknown_unit_is_refused_with_the_accepted_list():
    with pytest.raises(ValueError, match=r"^target: channel FL is in 'psi'; allowed: m, mm, cm, in "
                                         r"\(converted to m\)"):
        channels.select(_history(WHEELS, ("psi", "m", "m", "m")), WHEELS, ("m",) * 4, "target", posts=True)


def test_responses_match_by_name_and_leave_other_channels():
    history = _history(["time", "SPINDLE_ACCEL_FL", "accel_2"], ["s", "g", "m/s^2"])
    data = channels.select(history, ("spindle_accel_FL", "spindle_accel_FR"), ("m/s^2",) * 2, "target",
                           ("spindle_accel_FR=-accel_2",), "--target-channels")
    np.testing.assert_allclose(data[1], [2 * 9.80665, -3.0])
