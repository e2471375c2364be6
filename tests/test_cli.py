"""The command line: info and the open-loop experiment's JSON and plots."""

import json

import numpy as np
import pytest

from roadsim import cli
from roadsim.commands import protocol
from roadsim.commands import sweep as sweep_command


def test_info_lists_plugin_and_models(capsys):
    assert cli.main(["info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["plugin_built_for_mujoco"] == info["mujoco"]
    assert "single_actuator" in info["bundled_models"]


def test_open_loop_step_json_and_plots(tmp_path):
    out = tmp_path / "open_loop.json"
    assert cli.main(["experiment", "open-loop-step", "--json", str(out), "--plot-dir", str(tmp_path),
                     "--quiet"]) == 0
    result = json.loads(out.read_text())
    assert [c["current_mA"] for c in result["cases"]] == [10.0, -10.0, 25.0, -25.0, 50.0, -50.0]
    for case in result["cases"]:
        assert abs(case["steady_velocity_m_s"] / case["predicted_velocity_m_s"] - 1) < 0.02
    nf = result["natural_frequency_hz"]
    assert abs(nf["measured"] / nf["predicted"] - 1) < 0.03
    for png in ("open_loop_velocity.png", "open_loop_pressures.png", "blocked_ringing.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_line_frf_json(tmp_path):
    out = tmp_path / "frf.json"
    assert cli.main(["experiment", "line-frf", "--json", str(out), "--plot-dir", str(tmp_path)]) == 0
    result = json.loads(out.read_text())
    poles = {(p["Dn"], p["mode"]): p for p in result["dissipative_poles"]}
    assert set(poles) == {(dn, m) for dn in (0.01, 0.05, 0.1) for m in (1, 2, 3)}
    # dissipation slows and damps the modes, the more the larger D_n
    assert poles[(0.1, 1)]["omega_ratio"] < poles[(0.01, 1)]["omega_ratio"] < 1
    assert poles[(0.1, 1)]["zeta"] > poles[(0.01, 1)]["zeta"] > 0
    keys = {"causality", "modes", "max_mag_error_db", "max_phase_error_deg", "band_normalized"}
    assert all(keys <= set(c) for c in result["cases"])
    assert (tmp_path / "line_frf_element_11.png").stat().st_size > 1000


def test_open_loop_step_with_lines_reports_ripple(tmp_path):
    out = tmp_path / "ol.json"
    assert cli.main(["experiment", "open-loop-step", "--lines", "full", "close_coupled", "--json",
                     str(out), "--plot-dir", str(tmp_path), "--quiet"]) == 0
    result = json.loads(out.read_text())
    layouts = [c["lines"] for c in result["ripple_cases"]]
    assert layouts == ["full", "close_coupled"]
    for c in result["ripple_cases"]:
        for key in ("supply_ripple_hz", "return_ripple_hz", "supply_ripple_amplitude_pa",
                    "return_ripple_amplitude_pa"):
            assert c[key] > 0
    assert (tmp_path / "line_ripple.png").stat().st_size > 1000


def _parsers(parser):
    """``parser`` and every subcommand's parser below it."""
    import argparse

    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                yield from _parsers(child)


def test_every_option_has_help_with_its_default_and_every_command_an_example():
    parser = cli.build_parser()
    for p in _parsers(parser):
        for action in p._actions:
            if action.option_strings and action.help != "==SUPPRESS==":
                assert action.help, f"{p.prog} {action.option_strings[0]} has no help"
        if p is not parser and not any(a.__class__.__name__ == "_SubParsersAction" for a in p._actions):
            assert p.description and "example" in (p.epilog or ""), p.prog
    text = cli.build_parser()._subparsers._group_actions[0].choices["train"].format_help()
    assert "(default 8)" in text and "(default sac)" in text


def test_version_and_one_line_errors_with_exit_status_2(capsys):
    import pytest

    import roadsim

    with pytest.raises(SystemExit) as stop:
        cli.main(["--version"])
    assert stop.value.code == 0 and roadsim.__version__ in capsys.readouterr().out
    with pytest.raises(SystemExit) as stop:
        cli.main(["train", "--base", "lqr", "--timesteps", "1", "--out", "x"])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and len(err.strip().splitlines()) == 1 and "lqr" in err
    assert cli.main(["road", "info", "/nonexistent/road.csv"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "/nonexistent/road.csv" in err


def test_road_settings_out_of_range_are_one_line_naming_the_option(capsys):
    # refused before any simulation: the message names the option as typed and its value
    for option, value in (("--speed-mph", "-5"), ("--road-seconds", "0"), ("--plant-bulk-modulus", "-1.5")):
        assert cli.main(["experiment", "road", "--controller", "nlc", option, value]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f"{option} = {value};" in err and value in err, err


def test_train_seeds_refuses_a_bad_utd_in_one_line_before_the_sweep(tmp_path, monkeypatch, capsys):
    def sweep(*args, **kwargs):
        raise AssertionError("the sweep started before the learner settings were checked")

    monkeypatch.setattr(sweep_command, "run_cases", sweep)
    argv = ["train", "--base", "pid_dp", "--timesteps", "100", "--out", str(tmp_path), "--seeds", "0", "1", "--serial"]
    assert cli.main(argv + ["--utd", "0.3"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "utd = 0.3" in err and "nearest: 0.25 or 0.375" in err, err


def test_output_paths_are_refused_in_one_line_before_any_simulation(tmp_path, monkeypatch, capsys):
    from roadsim.experiments import road

    def simulate(*args, **kwargs):
        raise AssertionError("simulated before the output paths were checked")

    monkeypatch.setattr(road, "evaluate", simulate)
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    # a file as the plot folder; JSON and video under a file (unwritable even for root); a folder as the JSON
    for option, path in (("--plot-dir", a_file), ("--json", a_file / "run.json"), ("--video", a_file / "run.mp4"),
                         ("--json", tmp_path)):
        assert cli.main(["experiment", "road", "--controller", "nlc", option, str(path)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and option in err and str(path) in err, err
    assert cli.main(["drive", "prepare", "default", "--speed-mph", "35", "--out", str(a_file / "road.drv")]) == 2
    assert "--out" in capsys.readouterr().err
    # drive info checks --json before it reads the file (here one that does not exist)
    assert cli.main(["drive", "info", str(tmp_path / "absent.drv"), "--json", str(a_file / "info.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--json" in err and "absent" not in err


def test_json_holds_null_with_the_reason_where_a_number_is_not_finite(tmp_path):
    path = tmp_path / "r.json"
    protocol.write_json({"x": float("nan"), "runs": [{"y": float("inf")}], "psd": [1.0, float("-inf")], "ok": 2.0},
                        path)

    def refuse(constant):
        raise AssertionError(f"{constant} in the JSON")

    r = json.loads(path.read_text(), parse_constant=refuse)
    assert r["x"] is None and "nan" in r["x_reason"]
    assert r["runs"][0]["y"] is None and "inf" in r["runs"][0]["y_reason"]
    assert r["psd"] == [1.0, None] and "[1]" in r["psd_reason"] and r["ok"] == 2.0


def test_a_run_that_failed_is_one_line_and_exit_status_1_after_its_json(tmp_path, monkeypatch, capsys):
    from roadsim.experiments import REGISTRY
    from roadsim.experiments.protocol import Result

    def table(result):
        raise RuntimeError("the table failed")

    module = REGISTRY["line-frf"]
    monkeypatch.setattr(module, "run", lambda settings, progress: Result({"value": 1.5}))
    monkeypatch.setattr(module, "table", table)
    path = tmp_path / "r.json"
    assert cli.main(["experiment", "line-frf", "--json", str(path)]) == cli.EXIT_RUN_FAILED == 1
    err = capsys.readouterr().err
    assert err == "roadsim experiment line-frf: run failed: the table failed\n", err
    # the JSON was written before the table
    assert json.loads(path.read_text()) == {"value": 1.5}
    with pytest.raises(RuntimeError, match="the table failed"):
        cli.main(["experiment", "line-frf", "--debug"])


@pytest.mark.parametrize("error", [RuntimeError("the rig diverged at t = 0.1000 s"),
                                   np.linalg.LinAlgError("Singular matrix")])
def test_a_run_that_failed_says_so_in_its_json_and_exits_1(tmp_path, monkeypatch, capsys, error):
    from roadsim.experiments import REGISTRY

    def run(settings, progress):
        raise error

    monkeypatch.setattr(REGISTRY["line-frf"], "run", run)
    path = tmp_path / "r.json"
    assert cli.main(["experiment", "line-frf", "--json", str(path)]) == 1
    assert capsys.readouterr().err == f"roadsim experiment line-frf: run failed: {error}\n"
    record = json.loads(path.read_text())
    assert record == {"run_failed": f"{type(error).__name__}: {error}", "settings": {}}  # line-frf has no options


def test_a_plugin_built_for_another_mujoco_is_bad_input_not_a_failed_run(monkeypatch, capsys):
    from roadsim.hydraulics import _build_info, plugin

    monkeypatch.setattr(_build_info, "MUJOCO_VERSION", "3.9.9")
    monkeypatch.setattr(plugin, "load_plugin", plugin.load_plugin.__wrapped__)
    assert cli.main(["info"]) == cli.EXIT_BAD_INPUT == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "built for MuJoCo 3.9.9" in err and "run failed" not in err, err


def test_vehicle_list_and_info_of_a_bundled_and_a_file_vehicle(tmp_path, capsys):
    """``vehicle info``'s wheel loads carry the vehicle's whole weight (sprung and unsprung,
    g = 9.81 m/s^2 as the vehicle model's), for a bundled vehicle and for its file copied."""
    import shutil

    from roadsim.assets import catalog

    main = cli.main
    assert main(["vehicle", "list", "--json", str(tmp_path / "list.json")]) == 0
    assert set(json.loads((tmp_path / "list.json").read_text())) == {"bus", "car", "truck3"}
    copy = tmp_path / "my_truck.toml"
    shutil.copy(catalog.VEHICLES["truck3"].source, copy)
    for name in ("truck3", str(copy)):
        out = tmp_path / "info.json"
        assert main(["vehicle", "info", name, "--json", str(out)]) == 0
        info = json.loads(out.read_text())
        body = info["parameters"]["body"]["mass_kg"]
        axles = sum(a["mass_kg"] for a in info["parameters"]["axles"])
        assert sum(info["static_wheel_load_n"].values()) == pytest.approx((body + axles) * 9.81, rel=1e-9)
        assert list(info["static_wheel_load_n"]) == ["FL", "FR", "ML", "MR", "RL", "RR"]
        assert len(info["modes"]) == 3 + 2 * 3  # bounce, pitch, roll and each beam axle's hop and tramp
    capsys.readouterr()
    assert main(["vehicle", "info", str(tmp_path / "missing.toml")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_bad_paths_and_arguments_are_one_line_naming_the_problem_and_the_whole_command(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "keep.json").write_text("{}")
    (tmp_path / "road_dir").mkdir()
    (tmp_path / "drive_dir.drv").mkdir()
    (tmp_path / "binary.toml").write_bytes(bytes(range(128, 256)))
    for argv, line in (
            (["experiment", "road", "--controller", "nlc", "--road", "road_dir"],
             "roadsim experiment road: road profile road_dir is a directory; allowed: a profile file"),
            (["experiment", "road", "--controller", "nlc", "--road", "drive_dir.drv"],
             "roadsim experiment road: drive file drive_dir.drv is a directory; allowed: an RPC III file"),
            (["experiment", "road", "--controller", "nlc", "--json", "keep.json/x.json"],
             "roadsim experiment road: --json = 'keep.json/x.json': its folder 'keep.json' is a file; allowed: a "
             "path in a folder"),
            (["sweep", "spool-sweep", "--serial", "--out", "keep.json/sweep"],
             "roadsim sweep: --out = 'keep.json/sweep': its folder 'keep.json' is a file; allowed: a path in a folder"),
            (["sweep", "binary.toml", "--serial"],
             "roadsim sweep: spec 'binary.toml': not UTF-8 text at byte 0; allowed: a TOML file"),
    ):
        assert cli.main(argv) == 2, argv
        assert capsys.readouterr().err == line + "\n"
    with pytest.raises(SystemExit) as refused:
        cli.main(["drive", "prepare", "default", "--speed-mph", "35", "--out", "x.drv", "--bogus"])
    assert refused.value.code == 2
    assert capsys.readouterr().err.startswith("roadsim drive prepare: unrecognized arguments: --bogus")


def test_a_video_that_is_not_mp4_is_refused_naming_the_option(capsys):
    assert cli.main(["experiment", "road", "--controller", "nlc", "--video", "out/v.avi"]) == 2
    assert capsys.readouterr().err == ("roadsim experiment road: --video = 'out/v.avi'; allowed: an .mp4 path "
                                       "(the video is H.264 in MP4)\n")
