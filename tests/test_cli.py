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
