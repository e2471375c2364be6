"""Roads: IRI against its analytic value, ISO 8608 synthesis, the bundled road, loaders,
and the wheel time signals."""

import json
import pathlib

import numpy as np
import pytest
from scipy import signal

from roadsim import cli
from roadsim.envs import iri, iso8608
from roadsim.envs.road_profile import ProfileFormatError, RoadProfile, WheelInputs, load

SHARED_PROFILE = (pathlib.Path(__file__).resolve().parents[1].parent / "shared" / "data" / "profiles"
                  / "sroubek_sorel_profile_1.txt")


def test_iri_of_a_sinusoid_matches_the_golden_car_gain():
    lam, a, dx = 10.0, 0.005, 0.025
    x = np.arange(0.0, 400.0, dx)
    numeric = iri.iri(a * np.sin(2 * np.pi * x / lam), dx)
    analytic = 1000 * (2 / np.pi) * iri.response(1 / lam)[0] * np.sinc(0.25 / lam) * 2 * np.pi * a / lam
    assert analytic == pytest.approx(2.516, abs=0.002)
    assert numeric == pytest.approx(analytic, rel=0.005)


@pytest.mark.parametrize("road_class", ["B", "C", "D"])
def test_iso_8608_roads_follow_the_iri_psd_relation(road_class):
    gd = iso8608.class_psd(road_class)
    values = [iri.iri(iso8608.synthesize(600.0, 0.1, gd, seed=s, harmonics=1000)[1], 0.1) for s in range(8)]
    assert np.mean(values) == pytest.approx(543 * np.sqrt(gd), rel=0.05)


def test_synthesized_psd_and_coherence():
    gd = iso8608.class_psd("C")
    x, left, right = iso8608.synthesize(4000.0, 0.1, gd, seed=3, track_width=2.1)
    f, p_l = signal.welch(left, fs=10.0, nperseg=8192)
    band = (f > 0.05) & (f < 2.0)
    # band power of the one-sided Welch PSD against the integral of G_d
    assert np.trapezoid(p_l[band], f[band]) == pytest.approx(
        np.trapezoid(iso8608.psd(f[band], gd), f[band]), rel=0.1)

    def band_correlation(lo, hi):
        sos = signal.butter(4, [lo, hi], btype="band", fs=10.0, output="sos")
        a, b = signal.sosfiltfilt(sos, left), signal.sosfiltfilt(sos, right)
        return np.corrcoef(a, b)[0, 1]

    # long waves are shared by both tracks, short ones independent (g(n) = u K1(u))
    assert band_correlation(0.02, 0.04) > 0.8
    assert abs(band_correlation(2.0, 4.0)) < 0.1
    assert iso8608.coherence(1e-4, 2.1) == pytest.approx(1.0, abs=1e-3)


def test_bundled_road_meets_its_iri(tmp_path):
    out = tmp_path / "road.json"
    assert cli.main(["road", "info", "default", "--json", str(out)]) == 0
    info = json.loads(out.read_text())
    target = 170 * iri.IN_PER_MI
    assert target == pytest.approx(2.683, abs=1e-3)
    assert info["length_m"] == pytest.approx(500.0)
    assert info["iri_left_m_per_km"] == pytest.approx(target, rel=0.02)
    assert info["iri_right_m_per_km"] == pytest.approx(target, rel=0.02)


def test_bundled_road_is_what_the_seeded_script_makes():
    from roadsim.envs import default_road

    made, stored = default_road.generate(), load("default")
    np.testing.assert_allclose(stored.left, made.left, atol=1e-6)  # stored with 1 um resolution
    np.testing.assert_allclose(stored.right, made.right, atol=1e-6)


def test_loaders(tmp_path):
    if not SHARED_PROFILE.is_file():
        pytest.skip(f"{SHARED_PROFILE} (shared/ beside the checkout) is not here")
    shared = load(SHARED_PROFILE)
    assert shared.spacing == pytest.approx(0.25) and np.array_equal(shared.left, shared.right)
    assert 0.5 < shared.iri()[0] < 20
    csv = tmp_path / "p.csv"
    csv.write_text("distance,left,right\n0,0,0.001\n0.5,0.002,0.001\n1.0,0.001,0.0\n1.5,0,0\n")
    p = load(csv)
    assert p.right[0] == 0.001 and p.spacing == 0.5
    erd = tmp_path / "p.erd"
    erd.write_text("ERD FILE V2.0\nNCHAN,2\nNSAMPLES,4\nDX,0.25\nXUNITS,m\nYUNITS,mm\nENDHEADER\n"
                   "1.0 2.0\n1.5 2.5\n2.0 2.0\n1.0 1.5\n")
    e = load(erd)
    assert e.left[1] == pytest.approx(1.5e-3) and e.right[0] == pytest.approx(2e-3) and e.spacing == 0.25


@pytest.mark.parametrize("text,match", [
    ("0,0\n1,x\n2,0\n", "not a number"),
    ("0,0\n1,0,0\n2,0\n", "columns"),
    ("0,0\n1,0\n3,0\n4,0\n", "uniform"),
    ("0,0\n", "fewer than 3"),
])
def test_malformed_profiles_are_refused_with_the_line(tmp_path, text, match):
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    with pytest.raises(ProfileFormatError, match=match):
        load(bad)


def test_erd_without_endheader_is_refused(tmp_path):
    bad = tmp_path / "bad.erd"
    bad.write_text("ERD FILE\nDX,0.25\n1 2\n")
    with pytest.raises(ProfileFormatError, match="ENDHEADER"):
        load(bad)


def test_wheel_inputs_delay_and_derivatives():
    profile = load("default")
    speed, wheelbase = 55 * 0.44704, 6.2
    inputs = WheelInputs(profile, speed, wheelbase)
    t = np.linspace(1.0, 3.0, 40001)
    z = inputs(t)
    assert z.shape == (4, 4, t.size)
    delay = wheelbase / speed
    # rear-left follows front-left by the wheelbase
    np.testing.assert_allclose(inputs(t + delay)[0, 3], z[0, 0], atol=1e-9)
    dt = t[1] - t[0]
    for k in range(3):
        np.testing.assert_allclose(np.gradient(z[k, 1], dt)[5:-5], z[k + 1, 1][5:-5],
                                   atol=1e-3 * np.abs(z[k + 1, 1]).max())
    with pytest.raises(ValueError, match="speed"):
        WheelInputs(profile, 0.0, wheelbase)


def test_profile_validation():
    with pytest.raises(ValueError, match="finite"):
        RoadProfile(np.arange(4.0), np.array([0, np.nan, 0, 0]), np.zeros(4))
