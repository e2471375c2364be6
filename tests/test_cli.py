"""The command line: info and the open-loop experiment's JSON and plots."""

import json

from roadsim import cli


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
