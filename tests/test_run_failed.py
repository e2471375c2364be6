"""A run the rig could not integrate is a failed run: exit status 1 after the JSON is
written, which says so (``run_failed``), before an end stop's status 3."""

import json
import subprocess
import sys

FAILING = ["--plant-bulk-modulus", "10", "--plant-flow-coefficient", "10", "--plant-supply-pressure", "10",
           "--spool-frequency", "5000"]
"""Plant changes inside their ranges under which the integration of a road run fails: 11
times the model's stiffness, flow gain and supply pressure with a 5 kHz spool."""


def test_a_road_run_whose_integration_failed_exits_1_after_its_json(tmp_path):
    out = tmp_path / "road.json"
    run = subprocess.run([sys.executable, "-m", "roadsim.cli", "experiment", "road", "--controller", "nlc", *FAILING,
                          "--road-seconds", "1", "--quiet", "--json", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 1, run.stderr
    line, = run.stderr.splitlines()
    assert line.startswith("roadsim experiment road: run failed: the rig's integration failed (run: ")
    result = json.loads(out.read_text())
    failed = [w for w, f in result["faults"].items() if "integration_failure" in f["fault_bits"]]
    assert failed and all(f"run: {w} integration_failure" in line for w in failed)
    assert result["run_failed"] in line
    # the run also touched an end stop: the failed integration's status 1 comes first
    assert any(f["end_stop_s"] > 0 for f in result["faults"].values())
