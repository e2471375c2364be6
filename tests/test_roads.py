"""Roads: IRI against its analytic value, ISO 8608 synthesis, the bundled road, loaders,
and the wheel time signals."""

import json
import pathlib

import numpy as np
import pytest
from scipy import signal

from roadsim import cli
from roadsim.roads import iri, iso8608
from roadsim.roads.road_profile import ProfileFormatError, RoadProfile, WheelInputs, load

SHARED_PROFILE = (pathlib.Path(__file__).resolve().parents[1].parent / "shared" / "data" / "profiles"
                  / "sroubek_sorel_profile_1.txt")


def test_iri_of_a_sinusoid_matches_the_golden_car_gain():
    lam, a, dx = 10.0, 0.005, 0.025
    x = np.arange(0.0, 400.0, dx)
    numeric = iri.iri(a * np.sin(2 * np.pi * x / lam), dx)
    analytic = 1000 * (2 / np.pi) * iri.response(1 / lam)[0] * np.sinc(0.25 / lam) * 2 * np.pi * a / lam
    assert analytic == pytest.approx(2.516, abs=0.002)
    assert numeric == pytest.approx(analytic, rel=0.005)


@pytest.mark.parametrize("dx,lam,k", [(0.1, 1.0137, 3), (0.02, 0.5137, 13), (0.05, 0.7137, 5)])
def test_iri_base_is_the_standards_nint(dx, lam, k):
    """The moving average spans NINT(0.25 / dx) intervals, halves away from zero (0.25 / 0.1
    = 2.5 -> 3, 12.5 -> 13): the IRI of a sine is the Golden Car's gain times the slope's
    amplitude after that base's difference, times sinc(dx / lam) for the input held over
    each step, times 2/pi for the mean of |sin|."""
    a = 0.002
    x = np.arange(0.0, 20000 * dx, dx)
    numeric = iri.iri(a * np.sin(2 * np.pi * x / lam), dx)

    def analytic(base):
        slope = 2 * a * np.sin(np.pi * base / lam) / base
        return 1000 * (2 / np.pi) * iri.response(1 / lam)[0] * slope * np.sinc(dx / lam)

    assert iri.base_samples(dx) == k
    assert numeric == pytest.approx(analytic(k * dx), rel=0.01)
    assert abs(numeric / analytic((k - 1) * dx) - 1) > 0.03  # Python's round(2.5) = 2 would miss


def test_iri_equals_the_per_sample_state_transition():
    from scipy import linalg

    rng = np.random.default_rng(4)
    dx = 0.1
    z = np.cumsum(rng.normal(size=20000)) * 1e-4
    a, b, c = iri.golden_car()
    st = linalg.expm(a * dx / (80 / 3.6))
    pr = np.linalg.solve(a, (st - np.eye(4)) @ b)
    y0 = (z[110] - z[0]) / 11.0  # slope over the first 11 m
    state, total = np.array([y0, 0, y0, 0]), 0.0
    for u in (z[3:] - z[:-3]) / 0.3:  # Sayers' loop, base 0.3 m
        state = st @ state + pr * u
        total += abs(c @ state)
    assert iri.iri(z, dx) == pytest.approx(1000 * total / (z.size - 3), rel=1e-12)


def test_segment_iris_average_to_the_whole_profile(tmp_path):
    out = tmp_path / "road.json"
    assert cli.main(["road", "info", "default", "--segment-m", "100", "--json", str(out)]) == 0
    info = json.loads(out.read_text())
    segments = info["segments"]
    assert [s["start_m"] for s in segments] == pytest.approx([0, 100, 200, 300, 400])
    assert segments[-1]["end_m"] == pytest.approx(499.8)  # the last step ends 2 spacings short (base 3)
    for side in ("left", "right"):
        lengths = np.array([s["end_m"] - s["start_m"] for s in segments])
        values = np.array([s[f"iri_{side}_m_per_km"] for s in segments])
        assert np.sum(lengths * values) / lengths.sum() == pytest.approx(info[f"iri_{side}_m_per_km"], rel=1e-12)
        assert np.ptp(values) > 0.1  # the segments differ: not one number repeated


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
    from roadsim.roads import default_road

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
    ("0,0\n1,x\n2,0\n", ":2: not a number"),
    ("0,0\n1,0,0\n2,0\n", ":2: 3 columns after 2"),
    ("0,0\n1,0\n3,0\n4,0\n", ":3: distance 3 is 2 after 1 where the rows are 1 apart \\(a missing"),  # the gap's line
    ("0,0\n0.1,0\n0.2,0\n0.303,0\n0.4,0\n", ":4: distance 0.303 is 0.103 after 0.2 where the rows are 0.1"),  # 3 %
    ("0,0\n0.1,0\n0.2,0\n0.3,0\n0.4,0\n0.5,0\n0.6,0\n0.7,0\n0.8,0\n0.9,0\n1.0,0\n1.103,0\n",
     ":12: distance 1.103 is 0.103 after 1"),  # a step off at the end: named there, not where its drift shows
    ("0;0,5\n0,1;0,6\n0,2;0,7\n", ":1: decimal commas in '0;0,5'; allowed: decimal points"),
    ("0,0\n", "fewer than 3"),
    ("d,z\n# note\n\n0,0\n0.1,nan\n0.2,0\n", ":5: \\[0.1, nan\\] is not finite"),
    ("0,0\n0.1,0\n0.2,inf\n", ":3: .* is not finite"),
    ("0,0\n0.1,0\n0.1,0\n0.2,0\n", ":3: distance 0.1 repeats 0.1"),
    ("0,0\n0.2,0\n0.1,0\n0.3,0\n", ":3: distance 0.1 decreases from 0.2"),
    ("0,x\n0.1,0\n0.2,0\n", ":1: not a number in '0,x' \\(a header line has no numeric field"),
    ("distance,1.5\n0,0\n0.1,0\n", ":1: not a number"),
    ("d,l,r,extra\n0,0,0,0\n0.1,0,0,0\n0.2,0,0,0\n", ":2: expected 2 or 3 columns \\(distance, left\\[, right\\]\\), found 4"),
])
def test_malformed_profiles_are_refused_with_the_line(tmp_path, text, match):
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    with pytest.raises(ProfileFormatError, match=f"bad.csv{match}" if match.startswith(":") else match):
        load(bad)


@pytest.mark.parametrize("raw,match", [(b"0,0\n0.1,\x00\x01\n", "binary file \\(NUL byte at offset 8\\)"),
                                       (b"0,0\n0.1,\xff\n0.2,0\n", "not UTF-8 text \\(byte 0xff at offset 8\\)")])
def test_binary_profiles_are_one_line_errors(tmp_path, capsys, raw, match):
    bad = tmp_path / "bad.csv"
    bad.write_bytes(raw)
    with pytest.raises(ProfileFormatError, match=match):
        load(bad)
    assert cli.main(["road", "info", str(bad)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def _scaled_shared_profile(tmp_path, distance=1.0, elevation=1.0):
    if not SHARED_PROFILE.is_file():
        pytest.skip(f"{SHARED_PROFILE} (shared/ beside the checkout) is not here")
    data = np.loadtxt(SHARED_PROFILE)
    path = tmp_path / "scaled.txt"
    np.savetxt(path, np.column_stack([data[:, 0] * distance, data[:, 1] * elevation]), fmt="%.6f")
    return path


def test_units_are_suggested_for_implausible_profiles(tmp_path, capsys):
    metres = load(SHARED_PROFILE) if SHARED_PROFILE.is_file() else pytest.skip("shared/ is not here")
    mm = _scaled_shared_profile(tmp_path, elevation=1000.0)  # 583 137 'm': above Everest
    with pytest.raises(ProfileFormatError, match=r"\|elevation\| 5\.83.e\+05 .* in mm\? pass elevation_unit='mm'"):
        load(mm)
    assert cli.main(["road", "info", str(mm)]) == 2
    assert "--elevation-unit mm" in capsys.readouterr().err
    np.testing.assert_allclose(load(mm, elevation_unit="mm").left, metres.left, atol=1e-9)
    spacing_mm = _scaled_shared_profile(tmp_path, distance=1000.0)  # 0.25 m written as 250
    with pytest.raises(ProfileFormatError, match=r"spacing 250 m .* in mm\? pass distance_unit='mm'"):
        load(spacing_mm)
    assert load(spacing_mm, distance_unit="mm").spacing == pytest.approx(0.25)
    # the bundled road in mm relative to zero: altitude plausible, its IRI (2.7 m/km) is not
    road = load("default")
    flat_mm = tmp_path / "flat_mm.csv"
    RoadProfile(road.x, road.left * 1000, road.right * 1000).to_csv(flat_mm)
    with pytest.raises(ProfileFormatError, match=r"99th-percentile slope 1[0-9]\.. .* in mm\?"):
        load(flat_mm)
    with pytest.raises(ValueError, match="elevation_unit = 'furlong'; allowed: mm, cm, m, in, ft"):
        load(flat_mm, elevation_unit="furlong")


def test_short_profile_refused_with_both_lengths():
    from roadsim.assets.vehicles import TRANSIT_BUS
    from roadsim.roads.road_profile import require_length

    short = RoadProfile(np.arange(0.0, 5.0, 0.1), np.zeros(50), np.zeros(50), name="short")
    needed = TRANSIT_BUS.wheelbase + 0.5 * 15.6464
    with pytest.raises(ValueError, match=rf"4\.900 m long, shorter than the {needed:.3f} m that the wheelbase"):
        require_length(short, needed, "the wheelbase and the 0.5 s settling skip at 35 mph")
    require_length(load("default"), needed, "the wheelbase")


@pytest.mark.parametrize("text,match", [
    ("ERD FILE\nDX,0.25\n1 2\n", "no ENDHEADER"),
    ("ERD FILE\nDX,-0.25\nENDHEADER\n1 2\n1 2\n1 2\n", "DX = -0.25 must be a finite spacing > 0"),
    ("ERD FILE\nDX,nan\nENDHEADER\n1 2\n1 2\n1 2\n", "DX = nan must be"),
    ("ERD FILE\nDX,0.25\nYUNITS,MM\nENDHEADER\n1 2\nnan 2\n1 2\n", "bad.erd:6: \\[nan, 2.0\\] is not finite"),
])
def test_bad_erd_files_are_refused_in_one_line(tmp_path, text, match):
    bad = tmp_path / "bad.erd"
    bad.write_text(text)
    with pytest.raises(ProfileFormatError, match=match):
        load(bad)


def test_wheel_inputs_delay_and_derivatives():
    profile = load("default")
    speed, wheelbase = 55 * 0.44704, 6.2
    inputs = WheelInputs(profile, speed, {"FL": 0.0, "FR": 0.0, "RR": wheelbase, "RL": wheelbase})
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
        WheelInputs(profile, 0.0, {"FL": 0.0})
    with pytest.raises(ValueError, match="wheel names ending in L or R"):
        WheelInputs(profile, speed, {"FX": 0.0})


def test_each_axle_meets_the_road_its_distance_behind_the_front_axle():
    """The truck's wheels (FL FR ML MR RL RR): the middle and rear wheels see the front
    wheels' road on their side their axle's distance later, at 35 mph."""
    from roadsim.assets.catalog import VEHICLES
    from roadsim.assets.vehicles import from_file

    truck = from_file(VEHICLES["truck3"])
    speed = 35 * 0.44704
    inputs = WheelInputs(load("default"), speed, truck.lags())
    assert inputs.wheels == ("FL", "FR", "ML", "MR", "RL", "RR")
    x = {a.name: a.x for a in VEHICLES["truck3"].axles}
    t = np.linspace(1.0, 2.0, 101)
    for axle, (left, right) in (("middle", (2, 3)), ("rear", (4, 5))):
        delay = (x["front"] - x[axle]) / speed
        np.testing.assert_allclose(inputs(t + delay)[0, [left, right]], inputs(t)[0, [0, 1]], atol=1e-12)


def test_wheel_inputs_fitted_window_by_window_are_the_whole_splines_to_rounding():
    """A 2.5 km ISO 8608 class C road at 0.1 m (25,001 samples) in windows of 4096 samples
    (seven, each fitted with 128 more either side) against the whole track splines at 35
    mph under a bus, at 1 kHz: z to z''' agree to 1e-12 of each one's peak, at the window ends too,
    and so do the bounds, which hold for the values they bound. A road of up to 4096 + 128
    samples is one window: the whole spline, bit for bit."""
    x, left, right = iso8608.synthesize(2500.0, 0.1, iso8608.class_psd("C"), seed=3, track_width=2.1, harmonics=400)
    profile, speed, lags = RoadProfile(x, left, right), 35 * 0.44704, {"FL": 0.0, "FR": 0.0, "RR": 6.2, "RL": 6.2}
    whole, windows = WheelInputs(profile, speed, lags), WheelInputs(profile, speed, lags, window=4096)
    t = np.arange(int(whole.duration * 1000)) / 1000  # 16 mm apart: every knot span
    for a, b in ((whole(t), windows(t)), (whole.bound(t), windows.bound(t))):
        assert np.all(np.abs(a - b) <= 1e-12 * np.abs(a).max(axis=2, keepdims=True))
    assert np.all(np.abs(windows(t)) <= windows.bound(t))
    short = RoadProfile(x[:4096 + 128], left[:4096 + 128], right[:4096 + 128])
    t = t[t < WheelInputs(short, speed, lags).duration]
    for f in ("__call__", "bound"):
        assert np.array_equal(getattr(WheelInputs(short, speed, lags), f)(t),
                              getattr(WheelInputs(short, speed, lags, window=4096), f)(t))


def test_profile_validation():
    with pytest.raises(ValueError, match="finite"):
        RoadProfile(np.arange(4.0), np.array([0, np.nan, 0, 0]), np.zeros(4))


def test_the_road_experiment_reads_a_profile_file_in_its_units(tmp_path):
    """The shared profile written in mm is refused in m (naming the unit) and read with
    --elevation-unit mm to the same elevations as the file in m."""
    if not SHARED_PROFILE.is_file():
        pytest.skip(f"{SHARED_PROFILE} (shared/ beside the checkout) is not here")
    from roadsim.experiments import road

    metres = load(SHARED_PROFILE)
    in_mm = tmp_path / "profile_mm.txt"
    np.savetxt(in_mm, np.column_stack([metres.x, 1e3 * metres.left]), fmt="%.6f")
    with pytest.raises(ValueError, match="elevation-unit mm"):
        load(in_mm)
    profile = road.Settings(controller="nlc", road=str(in_mm), elevation_unit="mm").played_road().source
    np.testing.assert_allclose(profile.left, metres.left, rtol=0, atol=1e-9)
    bundled = road.Settings(controller="nlc").played_road()
    assert (bundled.name, bundled.bundled) == ("default", True)  # the bundled road keeps its name


def test_the_road_experiment_plays_a_drive_file_as_written(tmp_path):
    """``--road X.drv`` plays the RPC III drive itself (not prepared again): at the file's
    samples the played displacement is the file's (the drive's spline interpolates them)."""
    from roadsim.assets.vehicles import TRANSIT_BUS
    from roadsim.roads import drive, time_history
    from roadsim.roads.road_profile import MPH
    from roadsim.experiments import road

    prepared, _ = drive.prepare(load("default"), 35 * MPH, TRANSIT_BUS.lags())
    path = tmp_path / "bundled_35mph.drv"
    time_history.write(path, prepared.history())
    stored = time_history.read(path)
    played = road.Settings(controller="nlc", road=str(path)).played_road().source
    assert isinstance(played, drive.Drive)
    t = np.arange(stored.points) / stored.rate_hz
    np.testing.assert_allclose(played(t)[0].T, stored.data, rtol=0, atol=1e-12)


def test_a_drive_files_channels_play_by_name_in_any_order_under_its_own_name(tmp_path, capsys):
    """The same drive in the order LF RF LR RR and FL FR RL RR gives the same per-post errors
    (by position the rear posts would swap); the run is named by the file and its duration,
    not by a speed; a file with an unknown channel is refused in one line."""
    from roadsim.assets.vehicles import TRANSIT_BUS
    from roadsim.roads import drive, time_history
    from roadsim.roads.road_profile import MPH

    prepared, _ = drive.prepare(load("default"), 35 * MPH, TRANSIT_BUS.lags())
    history = prepared.history()
    columns = [history.data[:, drive.WHEELS.index(w)] for w in ("FL", "FR", "RL", "RR")]
    errors = []
    for names in (("LF", "RF", "LR", "RR"), ("FL", "FR", "RL", "RR")):
        path = tmp_path / f"{names[0]}_order.drv"
        time_history.write(path, time_history.TimeHistory(np.column_stack(columns), history.rate_hz, names,
                                                          ("m",) * 4))
        out = tmp_path / f"{names[0]}.json"
        assert cli.main(["experiment", "road", "--controller", "nlc", "--road", str(path), "--road-seconds", "2",
                         "--quiet", "--json", str(out)]) == 0
        record = json.loads(out.read_text())
        errors.append(record["euclidean_position_error_mm"])
        assert record["drive"]["file"] == {"name": path.stem, "duration_s": history.duration_s}
        table = capsys.readouterr().out
        assert f"nlc playing the drive file {path.stem} ({history.duration_s:.1f} s)" in table and "mph" not in table
    assert errors[0] == errors[1]
    assert errors[0]["RR"] != errors[0]["RL"]  # the posts differ, so a swap would show
    path = tmp_path / "unknown.drv"
    time_history.write(path, time_history.TimeHistory(np.column_stack(columns), history.rate_hz,
                                                      ("LF", "RF", "LR", "Z4"), ("m",) * 4))
    assert cli.main(["experiment", "road", "--controller", "nlc", "--road", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "channels LF, RF, LR, Z4 for FL FR RR RL: no channel for RR; unknown Z4" in err
    out = tmp_path / "mapped.json"  # a map names it
    assert cli.main(["experiment", "road", "--controller", "nlc", "--road", str(path), "--channel-map", "RR=Z4",
                     "--road-seconds", "2", "--quiet", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["euclidean_position_error_mm"] == errors[0]


def test_iri_needs_one_slope_across_the_base():
    # dx = 0.1 m: base k = 3 intervals; k + 1 samples give one slope u_0 = (y[3] - y[0]) / 0.3 m
    z = np.array([0.0, 0.0, 0.0, 0.003])
    slope = iri.rectified_slope(z, 0.1)
    assert slope.size == 1
    # the car starts at rest on the lead-in slope (y(0.3 m) - y(0)) / 0.3 m, the one input: it stays there
    assert slope[0] == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match=r"profile of 3 samples; allowed: at least 4, one slope across the 250 mm "
                                         r"moving-average base \(3 intervals at 0.1 m\)"):
        iri.rectified_slope(z[:3], 0.1)
    start, end, _ = iri.iri_segments(load("default").left, 0.1, 100.0)
    assert end[-1] == pytest.approx(499.8)  # the last step ends at (N - k) dx = 4998 x 0.1 m


def test_a_trailing_delimiter_on_every_line_is_dropped_and_an_empty_field_named(tmp_path):
    road = load("default")
    road.to_csv(tmp_path / "road.csv")
    lines = (tmp_path / "road.csv").read_text().splitlines()
    (tmp_path / "excel.csv").write_text("".join(line + ",\n" for line in lines))  # Excel's 0,1,
    again = load(tmp_path / "excel.csv")
    np.testing.assert_array_equal(again.left, road.left)
    np.testing.assert_array_equal(again.right, road.right)
    (tmp_path / "gap.csv").write_text("0,0\n0.1,,0\n0.2,0\n")
    with pytest.raises(ProfileFormatError, match=r"gap\.csv:2: an empty field in '0\.1,,0'"):
        load(tmp_path / "gap.csv")
