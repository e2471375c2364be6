"""``roadsim replicate`` end to end on 3 s of the bundled road: the JSON of the issue, the
error falling over the iterations, the drive file, a file target equal to the on-road
one, and a drive beyond the rig's limits stopping the iteration with exit status 1."""

import json
import pathlib

import numpy as np
import pytest

from roadsim import cli
from roadsim.runs import replication as responses
from roadsim.roads import time_history
from roadsim.roads.road_profile import load

SHORT = ["--target-seconds", "3", "--identification-s", "8", "--frf-resolution-hz", "1", "--band-hz", "1", "30",
         "--quiet"]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("replicate")
    code = cli.main(["replicate", "--controller", "nlc_valve", "--iterations", "2", *SHORT,
                     "--json", str(out / "r.json"), "--plot-dir", str(out), "--drive-out", str(out / "drive.drv")])
    return code, json.loads((out / "r.json").read_text()), out


def test_short_replication_end_to_end(short_run):
    code, result, out = short_run
    assert code == (0 if result["converged_iteration"] is not None else 4)  # 4: not converged (--iterations 2)
    assert set(result) >= {"iterations", "converged_iteration", "frf", "iso2631"}
    assert [h["iteration"] for h in result["iterations"]] == [0, 1, 2]
    channels = [f"spindle_accel_{w}" for w in ("FL", "FR", "RR", "RL")]
    for h in result["iterations"]:
        assert list(h["rms_error_pct"]) == channels and list(h["damage_ratio"]) == channels
        faults = h["faults"]  # the valve-aware NLC follows these drives without touching a limit
        assert list(faults) == ["FL", "FR", "RR", "RL"]
        assert all(f["end_stop_s"] == 0 and f["cavitation_s"] == 0 and not f["fault_bits"] for f in faults.values())
    worst = [max(h["rms_error_pct"].values()) for h in result["iterations"]]
    assert worst[2] < worst[1] < worst[0]  # each correction brings the rig closer to the road
    assert 0 < result["frf"]["coherence_min"] <= 1
    assert result["frf"]["regularization"] == "tikhonov" and result["frf"]["threshold"] == 0.05
    for side in ("target", "rig"):
        assert result["iso2631"][side]["z_Wk_rms_mps2"] > 0
    drive = time_history.read(out / "drive.drv")
    assert drive.data.shape == (3000, 4) and drive.rate_hz == 1000.0
    assert 0 < np.max(np.abs(drive.data)) < 0.0972  # within the usable stroke
    for png in ("replicate_nlc_valve_time.png", "replicate_nlc_valve_psd.png", "replicate_nlc_valve_convergence.png"):
        assert (out / png).stat().st_size > 1000


def test_a_file_target_replicates_as_the_road_it_holds(short_run, tmp_path):
    """The on-road target written as CSV and given as FILE: the first iteration's errors
    match the on-road run's to the CSV's 17 digits."""
    _, onroad, _ = short_run
    names, _ = responses.channel_names("spindle_accel")
    history, _ = responses.road_target(load("default"), 35.0, names, seconds=3.0)
    time_history.write(tmp_path / "target.csv", history)
    out = tmp_path / "file.json"
    assert cli.main(["replicate", "--controller", "nlc_valve", "--target", str(tmp_path / "target.csv"),
                     "--iterations", "0", *SHORT, "--json", str(out)]) == 4  # no correction: not converged
    result = json.loads(out.read_text())
    assert result["iterations"][0]["rms_error_pct"] == pytest.approx(onroad["iterations"][0]["rms_error_pct"],
                                                                     rel=1e-9)
    assert result["iso2631"]["target"] is None and "target_reason" in result["iso2631"]


def test_a_drive_beyond_the_rigs_limits_stops_with_exit_status_1(tmp_path, capsys):
    names, units = responses.channel_names("spindle_accel")
    history, _ = responses.road_target(load("default"), 35.0, names, seconds=3.0)
    loud = time_history.TimeHistory(history.data * 100.0, history.rate_hz, history.names, history.units)
    time_history.write(tmp_path / "loud.csv", loud)
    out = tmp_path / "loud.json"
    assert cli.main(["replicate", "--controller", "pid_dp", "--target", str(tmp_path / "loud.csv"), *SHORT,
                     "--json", str(out)]) == 1
    result = json.loads(out.read_text())
    assert result["failed"] and result["iterations"] == [] and "exceeds the rig's" in result["stop"]
    assert result["iso2631"]["rig"] is None and result["drive_peak_m"] is None
    assert "STOPPED" in capsys.readouterr().out


def test_bad_options_are_one_line_errors(tmp_path, capsys):
    assert cli.main(["replicate", "--controller", "nlc", "--target", "onroad:iso8608:Q:1"]) == 2
    assert cli.main(["replicate", "--controller", "nlc", "--drive-out", str(tmp_path / "drive.txt")]) == 2
    (tmp_path / "file").write_text("")
    assert cli.main(["replicate", "--controller", "nlc", "--plot-dir", str(tmp_path / "file")]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 3 and "iso8608" in errors[0] and ".rsp" in errors[1] and "not a folder" in errors[2], errors


def test_a_file_targets_units_are_converted_to_the_channels_or_refused(tmp_path, capsys):
    names, _ = responses.channel_names("spindle_accel")
    t = np.arange(50) / 1000.0
    in_g = np.column_stack([0.1 * np.sin(2 * np.pi * (k + 1) * t) for k in range(4)])
    time_history.write(tmp_path / "g.csv", time_history.TimeHistory(in_g, 1000.0, names, ("g",) * 4))
    target = responses.file_target(tmp_path / "g.csv", names)
    assert target.units == ("m/s^2",) * 4
    np.testing.assert_array_equal(target.data, in_g * 9.80665)  # standard gravity, exact by definition
    time_history.write(tmp_path / "psi.csv", time_history.TimeHistory(in_g, 1000.0, names, ("g", "psi", "g", "g")))
    with pytest.raises(ValueError, match=r"channel spindle_accel_FR is in 'psi'; allowed: m/s\^2, g"):
        responses.file_target(tmp_path / "psi.csv", names)
    assert cli.main(["replicate", "--controller", "nlc_valve", "--target", str(tmp_path / "psi.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "spindle_accel_FR" in err and "psi" in err


@pytest.mark.parametrize("options,match", [
    (["--target-seconds", "0.9"], "--target-seconds = 0.9; allowed: > 1 s"),
    (["--frf-resolution-hz", "300", "--identification-s", "8", "--band-hz", "300", "350"],
     "--frf-resolution-hz = 300; allowed: a finite number > 0 and <= 125 [Hz]"),
    (["--frf-resolution-hz", "2"], "--frf-resolution-hz = 2; allowed: <= the band's low edge 0.5 Hz"),
])
def test_options_are_refused_before_any_run(monkeypatch, capsys, options, match):
    def simulate(*args, **kwargs):
        raise AssertionError("ran before the options were checked")

    monkeypatch.setattr(responses, "road_target", simulate)
    assert cli.main(["replicate", "--controller", "nlc_valve", *options]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err, err


def test_a_target_channel_without_content_in_the_band_is_refused_before_any_rig_run(tmp_path, monkeypatch, capsys):
    def rig(*args, **kwargs):
        raise AssertionError("the rig was built before the target was checked")

    monkeypatch.setattr(responses, "RigPlant", rig)
    names, _ = responses.channel_names("spindle_accel")
    t = np.arange(3000) / 1000.0
    # FR silent: nothing in the band (any signal leaves some: the filter's stop band is finite)
    data = np.column_stack([np.sin(2 * np.pi * 5.0 * t), np.zeros_like(t), np.sin(2 * np.pi * 7.0 * t),
                            np.sin(2 * np.pi * 9.0 * t)])
    time_history.write(tmp_path / "flat.csv", time_history.TimeHistory(data, 1000.0, names, ("m/s^2",) * 4))
    assert cli.main(["replicate", "--controller", "nlc_valve", "--target", str(tmp_path / "flat.csv"), *SHORT]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "target channel 'spindle_accel_FR' has no content in 1-30 Hz" in err, err


def test_a_target_made_by_another_vehicle_is_replicated_through_the_model_error(tmp_path):
    """The target made by the bus with 20 % more sprung mass (a vehicle file of the test's):
    the heavier body moves the spindles' response (by about 1 % rms on this road: the
    spindles follow the tires and axles more than the body), and the drive iteration on
    the nominal bus still brings its error down."""
    import re

    from roadsim.assets import catalog
    from roadsim.roads.road_profile import load as load_profile

    text = pathlib.Path(catalog.VEHICLES["bus"].source).read_text()
    mass = float(re.search(r"^mass_kg = ([0-9.e+]+)", text, re.M).group(1))
    heavy = tmp_path / "bus_plus20.toml"
    heavy.write_text(re.sub(r"^mass_kg = [0-9.e+]+", f"mass_kg = {1.2 * mass!r}", text, count=1, flags=re.M)
                     .replace('name = "bus"', 'name = "bus_plus20"', 1))
    names, _ = responses.channel_names("spindle_accel")
    nominal, _ = responses.road_target(load_profile("default"), 35.0, names, seconds=3.0)
    other, _ = responses.road_target(load_profile("default"), 35.0, names, seconds=3.0,
                                     vehicle=catalog.vehicle_model(str(heavy)))
    moved = np.sqrt(np.mean((other.data - nominal.data) ** 2, axis=0) / np.mean(nominal.data ** 2, axis=0))
    assert np.all(moved > 0.003), moved
    out = tmp_path / "heavy.json"
    code = cli.main(["replicate", "--controller", "nlc_valve", "--target-vehicle", str(heavy), "--iterations", "2",
                     *SHORT, "--json", str(out)])
    result = json.loads(out.read_text())
    assert (result["vehicle"], result["target_vehicle"]) == ("bus", "bus_plus20")
    assert code == (0 if result["converged_iteration"] is not None else 4)
    worst = [max(h["rms_error_pct"].values()) for h in result["iterations"]]
    assert worst[2] < worst[1] < worst[0]


@pytest.mark.parametrize("delta_t", ["1e300", "1e-300", "0.1"])
def test_a_target_file_at_a_rate_the_band_cannot_use_is_refused_naming_delta_t(tmp_path, capsys, delta_t):
    """A target's rate must lie above twice the band's upper edge (30 Hz by default) and
    at most 1 MHz: DELTA_T = 1e300 and 1e-300 (corrupt headers) and 0.1 s (10 Hz) are one
    line each, exit 2 (they gave SciPy's and NumPy's messages, or a replication of noise)."""
    t = np.arange(3000) / 1000.0
    names = tuple(f"spindle_accel_{w}" for w in ("FL", "FR", "RR", "RL"))
    path = tmp_path / "target.rsp"
    time_history.write(path, time_history.TimeHistory(np.column_stack([np.sin(2 * np.pi * 5 * t)] * 4), 1000.0,
                                                      names, ("m/s^2",) * 4))
    path.write_bytes(path.read_bytes().replace(repr(1e-3).encode().ljust(96, b"\0"),
                                               delta_t.encode().ljust(96, b"\0"), 1))
    assert cli.main(["replicate", "--controller", "nlc", "--target", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1 / DELTA_T); allowed: above 60 Hz" in err


def test_a_replication_that_does_not_converge_exits_4_naming_its_worst_channel(tmp_path, capsys):
    """No correction (--iterations 0): the first drive's error, well above 5 % on a road the
    rig's own dynamics shape, is not met; exit status 4 after the JSON, one line naming the
    channel, its error and the option that bounds it."""
    out = tmp_path / "r.json"
    assert cli.main(["replicate", "--controller", "nlc", "--iterations", "0", *SHORT, "--json", str(out)]) == 4
    result = json.loads(out.read_text())
    worst, error = max(result["iterations"][0]["rms_error_pct"].items(), key=lambda item: item[1])
    assert error > 5.0 and result["converged_iteration"] is None
    line = capsys.readouterr().err
    assert line == (f"roadsim replicate: not converged after 0 iterations (--iterations): worst {worst} rms error "
                    f"{error:.3g} % > 5 % (--rms-error-pct)\n")
    assert result["not_converged"] == line.removeprefix("roadsim replicate: ").strip()


def test_measurement_noise_is_seeded_band_limited_and_of_the_asked_rms():
    from scipy import signal

    from roadsim.experiments.replicate import measurement_noise

    rate = responses.RATE_HZ
    t = np.arange(int(20 * rate)) / rate
    data = np.column_stack([np.sin(2 * np.pi * 3 * t), 10 * np.sin(2 * np.pi * 7 * t)])
    noise = measurement_noise(data, rate, (1.0, 30.0), 5.0, seed=3)
    np.testing.assert_allclose(np.sqrt(np.mean(noise ** 2, axis=0)), 0.05 * np.sqrt(np.mean(data ** 2, axis=0)),
                               rtol=1e-12)
    assert np.array_equal(noise, measurement_noise(data, rate, (1.0, 30.0), 5.0, seed=3))
    assert not np.array_equal(noise, measurement_noise(data, rate, (1.0, 30.0), 5.0, seed=4))
    f, psd = signal.welch(noise[:, 0], rate, nperseg=4096)
    inside, outside = psd[(f > 2) & (f < 25)].mean(), psd[f > 60].mean()
    assert outside < 1e-4 * inside  # the band's edges at 4th order forward and backward: 80 dB per decade


def test_a_reused_frf_replays_the_identifying_runs_iterations(tmp_path, monkeypatch):
    """--frf-out, then --frf with the same settings: the same drives and errors, and no
    identification drive played (the rig runs one run fewer)."""
    common = ["replicate", "--controller", "nlc_valve", "--iterations", "1", *SHORT]
    assert cli.main([*common, "--json", str(tmp_path / "a.json"), "--frf-out", str(tmp_path / "h.npz"),
                     "--drive-out", str(tmp_path / "a.csv")]) in (0, 4)
    played = []
    call = responses.RigPlant.__call__
    monkeypatch.setattr(responses.RigPlant, "__call__", lambda self, x: played.append(len(x)) or call(self, x))
    assert cli.main([*common, "--json", str(tmp_path / "b.json"), "--frf", str(tmp_path / "h.npz"),
                     "--drive-out", str(tmp_path / "b.csv")]) in (0, 4)
    a, b = (json.loads((tmp_path / f"{k}.json").read_text()) for k in "ab")
    assert b["iterations"] == a["iterations"]
    np.testing.assert_array_equal(time_history.read(tmp_path / "b.csv").data, time_history.read(tmp_path / "a.csv").data)
    assert played == [3000, 3000]  # the target's 3 s twice: iterations 0 and 1, no 8 s random drive
    assert b["frf"]["read_from"] == str(tmp_path / "h.npz") and a["frf"]["read_from"] is None
    for key in ("identified_by", "excitation_peak_m", "faults", "coherence_min"):
        assert b["frf"][key] == a["frf"][key]


@pytest.mark.parametrize("options,match", [
    (["--channels", "sprung_accel"], "outputs spindle_accel_FL spindle_accel_FR spindle_accel_RR spindle_accel_RL; "
                                     "this run's: bounce_accel pitch_accel roll_accel"),
    (["--frf-resolution-hz", "0.5"], "501 lines 0-500 Hz by 1 Hz; this run's: 1001 lines by 0.5 Hz"),
    (["--band-hz", "1", "40"], "identified in 1-30 Hz; this run's band 1-40 Hz (--band-hz) is not within it"),
])
def test_a_reused_frf_that_does_not_fit_is_refused_before_any_run(tmp_path_factory, monkeypatch, capsys, options,
                                                                  match):
    """The file of a SHORT run (1 Hz lines, 1-30 Hz, the spindles) under other settings
    (given after SHORT's: argparse keeps the last)."""
    path = tmp_path_factory.getbasetemp() / "fits.npz"
    if not path.exists():
        assert cli.main(["replicate", "--controller", "nlc_valve", "--iterations", "0", *SHORT,
                         "--frf-out", str(path)]) == 4
    capsys.readouterr()

    def simulate(*args, **kwargs):
        raise AssertionError("ran before the FRF file was checked")

    monkeypatch.setattr(responses, "road_target", simulate)
    assert cli.main(["replicate", "--controller", "nlc_valve", *SHORT, *options, "--frf", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"FRF file {path}: {match}" in err, err


@pytest.mark.parametrize("rate_hz", [1000.0, 2000.0])
def test_a_window_of_a_long_file_is_the_target(tmp_path, rate_hz):
    """A 10 s ramp (each channel's value is its time [s], plus the channel's index): the
    window from 2.5 s for 4 s starts with 2.5, ends with 6.499 and holds 4000 samples at
    1 kHz (a 2 kHz file resampled first; a ramp goes through its linear-phase FIR as it
    is, but at the file's ends)."""
    names, _ = responses.channel_names("spindle_accel")
    t = np.arange(int(10 * rate_hz)) / rate_hz
    ramp = t[:, None] + np.arange(4)
    time_history.write(tmp_path / "ramp.csv", time_history.TimeHistory(ramp, rate_hz, names, ("m/s^2",) * 4))
    window = responses.file_target(tmp_path / "ramp.csv", names, start_s=2.5, seconds=4.0)
    expected = 2.5 + np.arange(4000)[:, None] / 1000.0 + np.arange(4)
    np.testing.assert_allclose(window.data, expected, rtol=0, atol=1e-9 if rate_hz == 1000.0 else 1e-4)
    assert responses.file_target(tmp_path / "ramp.csv", names, start_s=9.0).points == 1000  # to the end
    with pytest.raises(ValueError, match=r"--target-start-s = 8: the window 8 s \+ --target-seconds 4 s is beyond "
                                         rf"target {tmp_path / 'ramp.csv'}'s 10 s"):
        responses.file_target(tmp_path / "ramp.csv", names, start_s=8.0, seconds=4.0)


def test_a_window_beyond_the_file_or_of_an_on_road_target_is_refused(tmp_path, capsys):
    names, _ = responses.channel_names("spindle_accel")
    t = np.arange(5000) / 1000.0
    data = np.column_stack([np.sin(2 * np.pi * (k + 3) * t) for k in range(4)])
    time_history.write(tmp_path / "five.csv", time_history.TimeHistory(data, 1000.0, names, ("m/s^2",) * 4))
    assert cli.main(["replicate", "--controller", "nlc_valve", "--target", str(tmp_path / "five.csv"),
                     "--target-start-s", "3", "--target-seconds", "3", "--quiet"]) == 2
    assert cli.main(["replicate", "--controller", "nlc_valve", "--target-start-s", "3"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 2, errors
    assert "--target-start-s = 3: the window 3 s + --target-seconds 3 s is beyond target" in errors[0]
    assert "five.csv's 5 s" in errors[0]
    assert "--target-start-s = 3; allowed: 0 with an on-road target" in errors[1]


def test_more_responses_than_posts_and_a_coherence_floor(tmp_path):
    """The spindles and the body's bounce, pitch and roll (7 responses, 4 posts): the
    least-squares inverse keeps 4 singular values per line (at Tikhonov's 0.05 here) and
    the errors fall; a coherence floor above the identification's lowest coherence leaves
    lines out, one at it none."""
    common = ["replicate", "--controller", "nlc_valve", "--channels", "spindle_accel", "sprung_accel",
              "--iterations", "2", *SHORT]
    assert cli.main([*common, "--json", str(tmp_path / "r.json"), "--frf-out", str(tmp_path / "h.npz")]) in (0, 4)
    result = json.loads((tmp_path / "r.json").read_text())
    assert len(result["channels"]) == 7 and result["frf"]["singular_values"] == 4
    assert 1 <= result["frf"]["singular_values_kept"]["min"] <= result["frf"]["singular_values_kept"]["max"] <= 4
    worst = [max(h["rms_error_pct"].values()) for h in result["iterations"]]
    assert worst[2] < worst[0]
    floor = result["frf"]["coherence_min"]
    for c, excluded in ((floor, False), (min(1.0, floor + 0.1), True)):
        out = tmp_path / f"c{c}.json"
        assert cli.main([*common, "--json", str(out), "--frf", str(tmp_path / "h.npz"),
                         "--coherence-min", repr(c)]) in (0, 4)
        frf_ = json.loads(out.read_text())["frf"]
        assert (frf_["excluded_lines"] > 0) == excluded and frf_["coherence_exclusion"] == c
        assert frf_["excluded_lines"] <= frf_["lines"] == 30  # 1-30 Hz by 1 Hz
