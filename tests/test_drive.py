"""Drive preparation and the rig's limits (roads/drive.py)."""

import numpy as np
import pytest

from roadsim.roads import drive
from roadsim.roads.road_profile import RoadProfile
from roadsim.hydraulics.parameters import ROAD_SIMULATOR_ACTUATOR


def two_axles(wheelbase: float) -> dict[str, float]:
    """The wheel lags of a two-axle vehicle in the bus's wheel order [m]."""
    return {"FL": 0.0, "FR": 0.0, "RR": wheelbase, "RL": wheelbase}


def test_highpass_removes_grade_and_passes_short_wavelengths_with_the_filter_gain():
    x = np.arange(0.0, 2000.0, 0.1)
    cutoff = 100.0
    graded = drive.highpass(RoadProfile(x, 583.0 + 0.002 * x, 583.0 - 0.001 * x), cutoff)
    assert np.max(np.abs(graded.left)) < 1e-9 and np.max(np.abs(graded.right)) < 1e-9  # offset and grade gone
    wave = 0.004 * np.sin(2 * np.pi * x / (cutoff / 4))  # four times the cut-off wavenumber
    out = drive.highpass(RoadProfile(x, 583.0 + 0.002 * x + wave, wave), cutoff)
    gain = 1.0 / (1.0 + (1.0 / 4.0) ** 4)  # |H|^2 of the 2nd-order Butterworth pair, 1 / (1 + (n_c / n)^4)
    middle = (x > 200.0) & (x < 1800.0)
    for track in (out.left, out.right):
        assert np.max(np.abs(track - gain * wave)[middle]) < 2e-6  # 0.05 % of the wave


def test_velocity_limit_is_the_no_load_flow_at_full_opening_over_the_area():
    a = ROAD_SIMULATOR_ACTUATOR
    x_v = min(a.valve.gain * a.valve.current_max, a.valve.travel)
    flow = a.valve.kv[0] * x_v * np.sqrt((a.supply_pressure - a.return_pressure) / 2)  # Eq 3.39, p_L = 0
    limits = drive.RigLimits.of()
    assert limits.velocity_mps == pytest.approx(flow / a.area_bottom, rel=1e-12)
    assert limits.stroke_m == pytest.approx(0.9 * 0.108, rel=1e-12)  # Table E-1, 21.6 cm, 10 % margin


def _bump_drive(amplitude, post=2, at=1.5, rate=1000.0):
    t = np.arange(0.0, 3.0, 1.0 / rate)
    d = np.zeros((t.size, 4))
    d[:, post] = amplitude * np.exp(-0.5 * ((t - at) / 0.2) ** 2)
    return drive.Drive.from_samples(d, rate, name="bump")


def test_a_drive_beyond_the_stroke_is_refused_naming_post_and_time_and_scaled_on_request():
    too_far = _bump_drive(0.12)
    with pytest.raises(drive.DriveLimitError, match=r"stroke limit at post RR, t = 1\.500 s: \|displacement\| 0\.12 m"):
        drive.check(too_far, drive.RigLimits.of())
    fitted, report = drive.check(too_far, drive.RigLimits.of(), scale_to_fit=True)
    assert report["scale"] == pytest.approx(0.0972 / 0.12, rel=1e-9)
    assert np.max(np.abs(fitted(np.linspace(1.4, 1.6, 201))[0])) == pytest.approx(0.0972, rel=1e-9)


def test_a_drive_from_samples_has_the_derivatives_of_the_sampled_motion():
    rate, f = 1000.0, 3.0
    t = np.arange(0.0, 2.0, 1.0 / rate)
    w = 2 * np.pi * f
    d = drive.Drive.from_samples(np.tile(0.01 * np.sin(w * t)[:, None], (1, 4)), rate)
    tt = np.linspace(0.5, 1.5, 101)
    z = d(tt)
    exact = 0.01 * np.stack([np.sin(w * tt), w * np.cos(w * tt), -w**2 * np.sin(w * tt), -w**3 * np.cos(w * tt)])
    for k in range(4):
        assert np.max(np.abs(z[k, 0] - exact[k])) < 1e-6 * w**k


def test_the_taper_starts_and_ends_at_rest_and_leaves_the_middle():
    raw = _bump_drive(0.05, post=0, at=1.5)
    constant = drive.Drive.from_samples(np.full((3000, 4), 0.02), 1000.0)
    tapered = drive.tapered(constant, 0.5)
    ends = tapered(np.array([0.0, constant.duration]))
    assert np.all(ends == 0.0)  # z and its three derivatives
    assert np.allclose(tapered(np.array([1.0, 2.0]))[0], 0.02)
    t = np.linspace(0.05, 0.45, 41)
    h = 1e-5  # z' is the derivative of z, through the window's product rule
    numeric = (tapered(t + h)[0] - tapered(t - h)[0]) / (2 * h)
    assert np.allclose(tapered(t)[1], numeric, rtol=1e-6, atol=1e-9)
    assert np.array_equal(drive.tapered(raw, 0.5)(np.array([1.5])), raw(np.array([1.5])))


def test_a_profile_too_short_for_the_wheelbase_and_the_fades_is_refused_with_both_lengths():
    x = np.arange(0.0, 8.0, 0.1)
    profile = RoadProfile(x, 0.001 * np.sin(x), 0.001 * np.cos(x), name="short")
    speed = 15.6464  # 35 mph
    need = 6.2 + 2 * drive.TAPER_S * speed
    with pytest.raises(ValueError, match=rf"road short: 7\.900 m long, shorter than the {need:.3f} m that the wheelbase"):
        drive.prepare(profile, speed, two_axles(6.2))


def test_a_drive_written_at_the_file_rate_plays_back_as_prepared():
    from roadsim.roads.road_profile import load

    prepared, _ = drive.prepare(load("default"), 15.6464, two_axles(6.2))
    again = drive.Drive.from_history(prepared.history())
    t = np.linspace(1.0, 20.0, 2001)
    z, z_again = prepared(t), again(t)
    assert np.max(np.abs(z_again[0] - z[0])) < 1e-6 * np.max(np.abs(z[0]))
    assert np.max(np.abs(z_again[2] - z[2])) < 1e-2 * np.max(np.abs(z[2]))  # acceleration to 1 %


def test_a_file_rate_below_ten_samples_per_cutoff_period_is_refused(capsys):
    from roadsim import cli

    # the argued bound: linear interpolation of a sine at 10 points per period errs by 1 - cos(pi / 10)
    t = np.linspace(0.0, 1.0 / drive.CUTOFF_HZ, 10001)
    for phase in np.linspace(0.0, np.pi / 5, 9):
        tk = np.arange(11) / (drive.POINTS_PER_CUTOFF_PERIOD * drive.CUTOFF_HZ)
        wave = lambda s: np.sin(2 * np.pi * drive.CUTOFF_HZ * s + phase)  # noqa: E731
        err = np.max(np.abs(np.interp(t, tk, wave(tk)) - wave(t)))
        assert err <= 1 - np.cos(np.pi / 10) + 1e-9
    assert err == pytest.approx(1 - np.cos(np.pi / 10), rel=1e-3)  # phase pi / 5: a peak mid-interval
    constant = drive.Drive.from_samples(np.full((3000, 4), 0.02), 1000.0)
    assert constant.history(300.0).points == 900
    with pytest.raises(ValueError, match=r"rate_hz = 299\.9; allowed: a finite number >= 300 and <= 1000000 \[Hz\]"):
        constant.history(299.9)
    for rate in ("10", "0.001"):
        assert cli.main(["drive", "prepare", "default", "--speed-mph", "35", "--out", "x.drv", "--rate-hz", rate]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--rate-hz = {rate}; allowed: a finite number >= 300 and <= 1000000 [Hz]" in err


@pytest.mark.parametrize("argv", [
    ["drive", "prepare", "default", "--out", "x.drv", "--speed-mph"],
    ["experiment", "road", "--controller", "nlc", "--speed-mph"],
    ["experiment", "tables", "--speeds", "35"],
    ["replicate", "--controller", "nlc_valve", "--speed-mph"],
])
def test_a_speed_outside_the_plausible_range_is_refused_before_any_work(capsys, argv):
    from roadsim import cli
    from roadsim.roads.road_profile import MPH, load

    for speed in (0.01, 150.5):
        assert cli.main(argv + [str(speed)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"= {speed:g}; allowed: a finite number >= 1 and <= 150 [mph]" in err
    with pytest.raises(ValueError, match=r"speed = 0\.0\d*; allowed: a finite number >= 1 and <= 150 \[mph\]"):
        drive.prepare(load("default"), 0.01 * MPH, two_axles(6.2))


def test_the_highpass_passes_half_the_amplitude_at_its_cutoff_wavelength():
    # forward and backward: |H|^2 = 1 / (1 + (n_c / n)^4) = 1/2 at n = n_c (-6 dB, not -3 dB)
    x = np.arange(0.0, 5000.0, 0.1)
    wave = 0.01 * np.sin(2 * np.pi * x / drive.DEFAULT_HIGHPASS_WAVELENGTH_M)
    kept = drive.highpass(RoadProfile(x, wave, wave, name="sine"), drive.DEFAULT_HIGHPASS_WAVELENGTH_M).left
    middle = slice(x.size // 4, 3 * x.size // 4)
    assert np.max(np.abs(kept[middle])) / 0.01 == pytest.approx(0.5, abs=2e-3)


@pytest.mark.parametrize("road_class, mph", [("C", 35), ("E", 80)])
def test_peaks_found_through_the_bound_are_those_of_every_point_bit_for_bit(road_class, mph):
    # a synthesized road, the second beyond the rig's limits (scaled to fit by its peaks)
    from roadsim.envs import episode
    from roadsim.roads import spec
    from roadsim.roads.road_profile import MPH

    speed = mph * MPH
    prepared, report = episode.prepared(spec.iso8608_profile(road_class, 3, 8.0 + 2.5 * speed), speed,
                                        tuple(two_axles(6.0).items()),
                                        drive.RigLimits.of())
    assert (report["scale"] < 1.0) == (road_class == "E")
    every_point = drive.Drive(prepared._signals, prepared.duration, prepared.name, prepared.scale)  # no bound
    assert every_point.bound(np.zeros(1)) is None
    assert drive.peaks(prepared) == drive.peaks(every_point)
    t = np.arange(int(prepared.duration * drive.CHECK_RATE_HZ)) / drive.CHECK_RATE_HZ
    z, bound = np.abs(prepared(t, 3)), prepared.bound(t, 3)
    assert np.all(bound >= z) and np.all(np.isinf(bound[:, :, t < drive.TAPER_S]))
    assert np.median(bound[:, :, (t > 1) & (t < 1.5)] / z[:, :, (t > 1) & (t < 1.5)]) < 2  # a bound that prunes


def test_peaks_of_a_sampled_drive_found_through_its_bound_are_those_of_every_point_bit_for_bit():
    # the replication's drives: a random drive (its identification) and a smooth one beyond
    # the rig's limits (scaled to fit by its peaks), faded in and out
    from roadsim.controllers.replication import excitation

    rate, limits = 1000.0, drive.RigLimits.of()
    random = 0.02 * excitation(6000, rate, (0.5, 30.0), 4, seed=3)
    t = np.arange(6000) / rate
    smooth = np.outer(0.2 * np.sin(2 * np.pi * 1.3 * t), [1.0, -0.5, 0.8, 0.3])
    for samples, scaled in ((random, False), (smooth, True)):
        tapered = drive.tapered(drive.Drive.from_samples(samples, rate))
        every_point = drive.Drive(tapered._signals, tapered.duration, tapered.name, tapered.scale)  # no bound
        assert tapered.bound(np.zeros(1)) is not None and every_point.bound(np.zeros(1)) is None
        assert drive.peaks(tapered) == drive.peaks(every_point)
        assert (drive.check(tapered, limits, True)[1]["scale"] < 1.0) == scaled
        assert drive.check(tapered, limits, True)[1] == drive.check(every_point, limits, True)[1]
        t5 = np.arange(int(tapered.duration * drive.CHECK_RATE_HZ)) / drive.CHECK_RATE_HZ
        middle = (t5 > 1) & (t5 < 5)
        z, bound = np.abs(tapered(t5[middle], 3)), tapered.bound(t5[middle], 3)
        assert np.all(bound >= z) and np.median(bound / z) < 2  # a bound that prunes


def test_the_wheel_inputs_bound_holds_where_a_derivative_is_only_rounding():
    # a flat road at 1000 m elevation: every derivative coefficient is zero, but the direct
    # evaluation's derivatives are the rounding of differenced 1000 m coefficients
    from roadsim.roads.road_profile import WheelInputs

    x = np.arange(0.0, 200.0, 0.1)
    flat = WheelInputs(RoadProfile(x, np.full(x.size, 1000.0), np.full(x.size, 1000.0)), 20.0, two_axles(6.0))
    t = np.linspace(0.0, 9.0, 5001)
    assert np.all(np.abs(flat(t, 3)) <= flat.bound(t, 3))


SHARED_PROFILE = (__import__("pathlib").Path(__file__).resolve().parents[1].parent / "shared" / "data" / "profiles"
                  / "sroubek_sorel_profile_1.txt")


def _acceleration_ratio(report, limits) -> float:
    return max(report["peaks"]["acceleration"][w]["value"] / a for w, a in zip(drive.WHEELS, limits.acceleration_mps2))


@pytest.mark.skipif(not SHARED_PROFILE.is_file(), reason="the shared measured profile is not here")
@pytest.mark.parametrize("drive_format", ["int16", "float32"])
def test_a_drive_prepared_near_the_limit_replays_without_refusal(tmp_path, drive_format):
    """The shared profile at 35 mph (high-pass 50 m, so that the drive scaled up keeps to the
    stroke), its peak acceleration as played from the file at 99.5 % of the limit: the file
    replays (``experiment road --road``) with the peaks its check found, bit for bit. Scaled to
    99.5 % before the file's rounding instead, int16 is beyond the limit as played, refused, and
    scaled to fit on request."""
    from roadsim.assets.vehicles import TRANSIT_BUS
    from roadsim.experiments import road
    from roadsim.roads import time_history
    from roadsim.roads.road_profile import MPH, load

    limits = drive.RigLimits.of()

    def played(d):
        return drive.as_played(d.history(), ".drv", drive_format, d.name)

    prepared, report = drive.prepare(load(str(SHARED_PROFILE)), 35 * MPH, TRANSIT_BUS.lags(), 50.0,
                                     limits=limits, played=played)
    near, report = drive.check(prepared.scaled(0.995 / _acceleration_ratio(report, limits)), limits, played=played)
    assert _acceleration_ratio(report, limits) == pytest.approx(0.995, rel=1e-3)  # float32 rounds anew
    path = tmp_path / f"near_{drive_format}.drv"
    time_history.write(path, near.history(), data_type=time_history.FORMATS[drive_format])
    replay = road.Settings(controller="nlc", road=str(path)).setup().report
    assert replay["peaks"] == report["peaks"] and replay["scale"] == 1.0

    _, continuous = drive.check(prepared, limits)
    beyond = prepared.scaled(0.995 / _acceleration_ratio(continuous, limits))
    if drive_format == "int16":  # the rounding's noise, re-fitted, raises the peak beyond the limit
        with pytest.raises(drive.DriveLimitError, match=r"as played from int16 \.drv at 1000 Hz' exceeds the rig's "
                                                        r"acceleration limit"):
            drive.check(beyond, limits, played=played)
    fitted, report = drive.check(beyond, limits, scale_to_fit=True, played=played)
    assert _acceleration_ratio(report, limits) <= 1.0 and report["scale"] <= 1.0
    time_history.write(path, fitted.history(), data_type=time_history.FORMATS[drive_format])
    assert road.Settings(controller="nlc", road=str(path)).setup().report["peaks"] == report["peaks"]


def test_a_drive_fitted_window_by_window_is_the_whole_spline_to_rounding():
    """A 30 s drive at 1 kHz in windows of 4096 samples (eight of them, each fitted with
    128 more either side) against the one spline of all 30,000 samples: z, z', z'' and
    z''' agree to 1e-12 of each one's peak, at the window edges too (measured: bit for bit,
    the ends' influence rounded away within the margin)."""
    from roadsim.roads import spec
    from roadsim.roads.road_profile import MPH

    speed = 35 * MPH
    prepared, _ = drive.prepare(spec.iso8608_profile("C", 5, 6.0 + 30.5 * speed), speed, two_axles(6.0))
    samples = prepared.samples(1000.0)
    whole = drive.Drive.from_samples(samples, 1000.0)
    windows = drive.Drive.from_rows(lambda a, b: samples[a:b], samples.shape[0], 1000.0, window=4096)
    t = np.arange(int(whole.duration * drive.CHECK_RATE_HZ)) / drive.CHECK_RATE_HZ
    a, b = whole(t), windows(t)
    assert np.all(np.abs(a - b) <= 1e-12 * np.abs(a).max(axis=2, keepdims=True))


def test_drive_prepare_shows_its_progress_unless_quiet(tmp_path, capsys):
    """The check's and the write's progress bars on stderr; --quiet: none, the same file."""
    from roadsim import cli

    for quiet in ([], ["--quiet"]):
        out = tmp_path / f"road{len(quiet)}.drv"
        assert cli.main(["drive", "prepare", "default", "--speed-mph", "35", "--out", str(out)] + quiet) == 0
        err = capsys.readouterr().err
        assert ("check: 100%" in err and "write: 100%" in err) if not quiet else err == ""
    assert (tmp_path / "road0.drv").read_bytes() == (tmp_path / "road1.drv").read_bytes()


def test_a_drive_written_block_by_block_is_its_history_written(tmp_path, monkeypatch):
    from roadsim.roads import time_history

    d = _bump_drive(0.01)
    time_history.write(tmp_path / "whole.drv", d.history())
    monkeypatch.setattr(time_history, "ROWS_PER_BLOCK", time_history.PTS_PER_GROUP)
    assert d.write(tmp_path / "blocks.drv") == d.history().points
    assert (tmp_path / "blocks.drv").read_bytes() == (tmp_path / "whole.drv").read_bytes()


def test_the_played_stretch_is_the_wheelbase_and_the_seconds_to_the_next_sample():
    profile = RoadProfile(np.arange(1001) * 0.1, np.zeros(1001), np.zeros(1001))
    stretch = drive.played_stretch(profile, 2.0, 10.0, 6.0)  # 6 m + 20 m
    assert stretch.x[-1] == pytest.approx(26.0) and stretch.x.size == 261
    assert drive.played_stretch(profile, 2.0, 10.0, 6.05).x[-1] == pytest.approx(26.1)  # the next sample beyond
    assert drive.played_stretch(profile, 20.0, 10.0, 6.0) is profile  # no shorter: the whole road


def test_a_drive_prepared_for_the_car_is_delayed_by_its_wheelbase_and_checked_at_its_loads(tmp_path):
    """``drive prepare --vehicle car``: the rear posts play the front posts' road one
    wheelbase later (2.776 m against the bus's 6.2 m), and the lighter car leaves the posts
    more acceleration (their limit is the force capacity less the static load, Eq 3.45)."""
    import json

    from roadsim import cli
    from roadsim.assets.vehicles import PASSENGER_CAR, TRANSIT_BUS
    from roadsim.roads import time_history

    limits = {}
    for vehicle, params in (("bus", TRANSIT_BUS), ("car", PASSENGER_CAR)):
        out = tmp_path / f"{vehicle}.csv"
        assert cli.main(["drive", "prepare", "default", "--speed-mph", "35", "--vehicle", vehicle, "--out", str(out),
                         "--json", str(tmp_path / f"{vehicle}.json")]) == 0
        report = json.loads((tmp_path / f"{vehicle}.json").read_text())
        assert report["vehicle"] == vehicle
        limits[vehicle] = report["limits"]["acceleration_mps2"]["RR"]
        history = time_history.read(out)
        lag = int(round(params.wheelbase / (35 * 0.44704) * history.rate_hz))
        front, rear = history.data[:, history.names.index("FL")], history.data[:, history.names.index("RL")]
        a, b = int(history.rate_hz), len(front) - lag - int(history.rate_hz)  # away from the fades
        assert np.corrcoef(front[a:b], rear[a + lag:b + lag])[0, 1] > 0.99  # the rear wheel meets it lag later
    assert limits["car"] > 5 * limits["bus"]
