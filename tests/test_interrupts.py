"""Ctrl-C (SIGINT) and SIGTERM stop a command in one line with exit status 130 or 143,
and what it wrote is whole."""

import json
import re
import signal
import subprocess
import sys
import time

import pytest

WAIT_S = 3.0
"""Seconds the command runs before the signal: past its imports, into the runs."""


@pytest.mark.parametrize("signum,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_tables_stopped_by_a_signal_is_one_line_and_no_partial_json(tmp_path, signum, status):
    out = tmp_path / "tables.json"
    process = subprocess.Popen([sys.executable, "-m", "roadsim.cli", "experiment", "tables", "--json", str(out),
                                "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(WAIT_S)
    assert process.poll() is None, "the command ended before the signal"
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == status, err
    line, = err.splitlines()
    assert re.fullmatch(r"roadsim experiment tables: interrupted after \d+ s; no results written", line), line
    assert not out.exists() or json.loads(out.read_text())
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file of files.write_whole left
