"""roadsim.metrics: the ISO 2631-1 weightings against the standard's Table 3, the weighted
rms and VDV of a sine against their closed forms, and rainflow pseudo-damage on ASTM
E1049's example."""

import numpy as np
import pytest

from roadsim.metrics import fatigue, iso2631

# ISO 2631-1:1997 Table 3 (principal weightings), factors x 1000 at the nominal one-third-
# octave frequencies 0.1 ... 80 Hz. Wd at 10 Hz is printed 212 in some copies, a misprint
# for 202: above f4 = 2 Hz the weighting falls as 1/f, and 253 at 8 Hz gives 202.4.
TABLE_3 = {
    "Wk": (31.2, 48.6, 79.0, 121, 182, 263, 352, 418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039,
           1054, 1036, 988, 902, 768, 636, 513, 405, 314, 246, 186, 132),
    "Wd": (62.4, 97.3, 158, 243, 365, 530, 713, 853, 944, 992, 1011, 1008, 968, 890, 776, 642, 512, 409,
           323, 253, 202, 161, 125, 100, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1),
}
BANDS_HZ = np.array([0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15,
                     4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0])


@pytest.mark.parametrize("name", ["Wk", "Wd"])
def test_weighting_matches_table_3(name):
    """The filter definition of Annex A against the tabulated factors, which are rounded to
    three significant figures: every factor within one unit of its third figure (copies of
    the table differ by one unit, e.g. Wk at 16 Hz 768 or 769; the filter gives 768.7)."""
    table = np.array(TABLE_3[name]) / 1000.0
    w = iso2631.weighting(name, BANDS_HZ)
    assert w.shape == BANDS_HZ.shape
    unit = 10.0 ** (np.floor(np.log10(table)) - 2)
    assert np.all(np.abs(w - table) <= unit), np.abs(w - table) / unit


def test_weighting_refuses_unknown_names():
    with pytest.raises(ValueError, match="Wk, Wd"):
        iso2631.weighting("Wz", 1.0)


@pytest.mark.parametrize("name,f", [("Wk", 5.0), ("Wk", 1.0), ("Wd", 2.0), ("Wd", 16.0)])
def test_weighted_rms_and_vdv_of_a_sine(name, f):
    """A steady sine of amplitude A: a_w = |W(f)| A / sqrt 2 (Eq 1) and VDV^4 = 3/8 T
    (|W(f)| A)^4 (Eq 5), over whole periods once the filter has settled."""
    rate, amplitude, settle, whole = 1000.0, 2.0, 20.0, 40.0
    t = np.arange(int((settle + whole) * rate)) / rate
    aw = iso2631.weighted(amplitude * np.sin(2 * np.pi * f * t), rate, name)[int(settle * rate):]
    w = iso2631.weighting(name, f)
    assert np.sqrt(np.mean(aw**2)) == pytest.approx(w * amplitude / np.sqrt(2), rel=2e-3)
    assert (np.sum(aw**4) / rate) ** 0.25 == pytest.approx((3 / 8 * whole) ** 0.25 * w * amplitude, rel=2e-3)
    steady = amplitude * np.sin(2 * np.pi * f * t[:int(whole * rate)])
    assert iso2631.weighted_rms(steady, rate, name) < amplitude / np.sqrt(2) * max(w, 1.0) * 1.01
    assert iso2631.vdv(steady, rate, name) > 0


def test_weighting_is_causal_from_rest():
    """The frequency-domain filter is the causal filter started from rest: before an
    impulse only the ringing of cutting its response at Nyquist (1e-3 of the peak), and
    the weighted impulse integrates to W(0) = 0 (a high pass)."""
    x = np.zeros(20000)
    x[5000] = 1.0
    y = iso2631.weighted(x, 1000.0, "Wk")
    assert np.max(np.abs(y[:4990])) < 1e-3 * np.max(np.abs(y))
    assert abs(np.sum(y)) < 1e-6 * np.sum(np.abs(y))


def test_rainflow_pseudo_damage_of_the_astm_example():
    """ASTM E1049-85 Fig. 6 (-2, 1, -3, 5, -1, 3, -4, 4, -2): counted by hand (Sec. 5.4.4)
    ranges 3 (half), 4 (one and a half), 6 (half), 8 (one), 9 (half)."""
    history = [-2, 1, -3, 5, -1, 3, -4, 4, -2]
    assert fatigue.cycles(history) == [(3.0, 0.5), (4.0, 1.5), (6.0, 0.5), (8.0, 1.0), (9.0, 0.5)]
    by_hand = 0.5 * 3**5 + 1.5 * 4**5 + 0.5 * 6**5 + 1.0 * 8**5 + 0.5 * 9**5
    assert fatigue.pseudo_damage(history) == pytest.approx(by_hand, rel=1e-12)
    assert fatigue.pseudo_damage(history, m=3) == pytest.approx(0.5 * 27 + 1.5 * 64 + 0.5 * 216 + 512 + 0.5 * 729)
    # Basquin: twice the amplitude, 2^m the damage
    assert fatigue.pseudo_damage(2.0 * np.array(history)) == pytest.approx(32 * by_hand)


def test_pseudo_damage_refuses_bad_exponent_and_signal():
    with pytest.raises(ValueError, match="m = -1"):
        fatigue.pseudo_damage([0.0, 1.0, 0.0], m=-1)
    with pytest.raises(ValueError, match="finite"):
        fatigue.pseudo_damage([0.0, np.nan, 1.0])
