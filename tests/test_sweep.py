"""roadsim sweep: specs, case keys, restart, and a case's numbers alone, in a serial sweep
and on a local Ray, bit for bit."""

import json

import pytest

from roadsim.cli import main
from roadsim.experiments import road, robustness, spool_sweep, sweep
from roadsim.controllers.kinds import NAMES as CONTROLLERS

ROAD = {"name": "t", "target": "road", "settings": {"road": "iso8608:B", "road_seconds": 1.0},
        "grid": {"controller": ["nlc", "pid_dp"], "road_seed": [3]},
        "plot": [{"x": "road_seed", "y": "euclidean_position_error_mm.RR", "series": "controller"}]}


def _physics(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k.rsplit(".", 1)[-1] not in sweep.TIMING}


def _alone(settings: dict) -> dict:
    """The case's metrics from the experiment run alone, without the sweep."""
    result = road.run(road.Settings(**settings), progress=False)
    return _physics(sweep.flatten(json.loads(json.dumps(result))))


@pytest.fixture(scope="module")
def alone():
    spec = sweep.Spec.from_dict(ROAD)
    return {c.hash: _alone({k: v for k, v in c.settings.items()}) for c in spec.cases}


def test_grid_union_product_and_defaults():
    spec = sweep.Spec.from_dict({"name": "u", "target": "road", "settings": {"speed_mph": 55},
                                 "grid": [{"controller": ["nlc", "pid_dp"], "spool_frequency": [66, 132]},
                                          {"controller": ["nlc"], "spool_frequency": [66]}]})
    assert len(spec.cases) == 4  # the second grid's point is already a case of the first
    assert [c.index for c in spec.cases] == [0, 1, 2, 3]
    first = spec.cases[0].settings
    assert first["speed_mph"] == 55.0 and isinstance(first["speed_mph"], float)
    assert first["road"] == "default" and first["plant_bulk_modulus"] == 0.0
    assert len({c.hash for c in spec.cases}) == 4
    assert spec.cases[0].hash == sweep.case_hash("road", first)


def test_all_in_a_grid_is_every_controller_kind_the_plugin_knows():
    from roadsim.hydraulics import schema

    spec = sweep.Spec.from_dict({"name": "a", "target": "road", "grid": {"controller": "all"}})
    plugin = set(schema.SERVOACTUATOR_ATTRIBUTES["controller"].words) - {"none"}
    assert sorted(c.settings["controller"] for c in spec.cases) == sorted(plugin)


def test_random_sample_is_seeded():
    data = {"name": "r", "target": "road", "settings": {"controller": "nlc"},
            "random": {"cases": 5, "seed": 7, "road_seed": {"integers": [0, 99]},
                       "plant_bulk_modulus": {"uniform": [-0.4, 0.4]}}}
    a, b = sweep.Spec.from_dict(data), sweep.Spec.from_dict(data)
    assert [c.hash for c in a.cases] == [c.hash for c in b.cases]
    assert len(a.cases) == 5 and all(-0.4 <= c.settings["plant_bulk_modulus"] <= 0.4 for c in a.cases)
    other = sweep.Spec.from_dict({**data, "random": {**data["random"], "seed": 8}})
    assert {c.hash for c in other.cases}.isdisjoint(c.hash for c in a.cases)


@pytest.mark.parametrize("change, message", [
    ({"target": "nope"}, "target = 'nope'; allowed: open-loop-step"),
    ({"grid": {"spool_hz": [66.0]}}, "setting 'spool_hz' of target 'road'; allowed: controller"),
    ({"grid": {"controller": ["lqr"]}}, "controller = 'lqr'; allowed: pid_dp, nlc, nlc_valve"),
    ({"grid": {"controller": ["nlc"], "speed_mph": ["fast"]}}, "speed_mph = 'fast'; allowed: a finite number"),
    ({"grid": {"controller": []}}, "grid.controller = []; allowed: a non-empty list"),
    ({"grid": {"road_seed": [1]}}, "target 'road' needs setting 'controller'"),
    ({"grid": {"controller": ["nlc"], "road": ["default"]}},
     "'road' in both [settings] = 'iso8608:B' and [grid] = ['default']; allowed: one of them"),
])
def test_bad_specs_name_the_entry(change, message):
    with pytest.raises(ValueError, match="^" + message.replace("[", r"\[").replace("]", r"\]")):
        sweep.Spec.from_dict({**ROAD, **change})


def test_cli_bad_spec_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\ntarget = "road"\n[grid]\ncontroller = ["nlc"]\nspool = [66.0]\n')
    assert main(["sweep", str(path), "--serial"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("roadsim sweep: setting 'spool' of target 'road'; allowed:") and "\n" not in err
    with pytest.raises(ValueError):
        main(["sweep", str(path), "--serial", "--debug"])


def test_bundled_specs_are_todays_experiments(capsys):
    assert main(["sweep", "--list"]) == 0
    listed = capsys.readouterr().out
    assert {"spool-sweep", "robustness", "spool-iso8608-b"} <= {line.split()[0] for line in listed.splitlines()}
    spool = sweep.Spec.load("spool-sweep")
    default = spool_sweep.Settings()
    # the same runs as `experiment spool-sweep`, in its order
    assert [(c.settings["spool_frequency"], c.settings["controller"]) for c in spool.cases] == [
        (f, k) for f in default.frequencies for k in CONTROLLERS]
    assert all(c.settings["speed_mph"] == default.speed_mph and c.settings["road"] == default.road for c in spool.cases)
    cases = [robustness.Settings(**c.settings).cases()[0] for c in sweep.Spec.load("robustness").cases]
    assert sorted(cases) == sorted(robustness.CASES)
    assert len(sweep.Spec.load("spool-iso8608-b").cases) == 48


def test_robustness_one_case_is_that_case_of_the_study():
    study = robustness.run(robustness.Settings(t_end=0.5), progress=False)["cases"]
    one = robustness.run(robustness.Settings(t_end=0.5, plant_friction=1.0), progress=False)["cases"]
    assert one == [c for c in study if c["case"] == "plant friction +100%"]


def test_serial_sweep_restarts_where_it_stopped(tmp_path, alone):
    spec = sweep.Spec.from_dict(ROAD)
    out = tmp_path / "sweep"
    full = sweep.run(spec, out, serial=True, progress=False)
    assert sweep.plots(full) and all(p.with_suffix(".svg").is_file() for p in sweep.plots(full))
    for c in spec.cases:  # alone and in the sweep, bit for bit
        assert _physics(full.records[c.hash]["metrics"]) == alone[c.hash]
    table = full.rows()
    kept, lost = (out / "cases" / f"{c.hash}.json" for c in spec.cases)
    lost.unlink()  # as if killed before the second case ended
    stamp = kept.stat().st_mtime_ns
    again = sweep.run(spec, out, serial=True, progress=False)
    assert kept.stat().st_mtime_ns == stamp and lost.is_file()
    assert [_physics(r) for r in again.rows()] == [_physics(r) for r in table]
    import pyarrow.parquet as pq

    assert [_physics(r) for r in pq.read_table(again.table_path).to_pylist()] == [_physics(r) for r in table]


def test_a_damaged_case_file_is_named_and_run_again(tmp_path, alone):
    spec = sweep.Spec.from_dict(ROAD)
    out = tmp_path / "sweep"
    sweep.run(spec, out, serial=True, progress=False)
    damaged = out / "cases" / f"{spec.cases[0].hash}.json"
    damaged.write_text(damaged.read_text()[:100])  # as a full disk or a kill mid-write by another tool leaves it
    results = sweep.Results(spec, out)
    assert len(results.damaged) == 1 and results.damaged[0].startswith(f"{damaged}: JSONDecodeError")
    assert [c.hash for c in results.pending()] == [spec.cases[0].hash]
    again = sweep.run(spec, out, serial=True, progress=False)
    assert _physics(again.records[spec.cases[0].hash]["metrics"]) == alone[spec.cases[0].hash]
    assert json.loads(damaged.read_text())["hash"] == spec.cases[0].hash


def test_another_spec_into_a_results_folder_is_refused_unless_overwrite(tmp_path):
    first = sweep.Spec.from_dict(ROAD, text="first")
    other = sweep.Spec.from_dict({**ROAD, "grid": {"controller": ["nlc"], "road_seed": [4]}}, text="other")
    sweep.Results(first, tmp_path)
    with pytest.raises(ValueError, match="holds another spec's results .*--overwrite"):
        sweep.Results(other, tmp_path)
    sweep.Results(first, tmp_path)  # the same spec again: a resume
    assert sweep.Results(other, tmp_path, overwrite=True).spec is other
    assert (tmp_path / "spec.toml").read_text() == "other"


def test_ray_sweep_is_bit_identical_to_cases_alone(tmp_path, alone):
    pytest.importorskip("ray")
    spec = sweep.Spec.from_dict(ROAD)
    results = sweep.run(spec, tmp_path / "ray", progress=False)
    assert len(results.records) == len(spec.cases)
    for c in spec.cases:
        assert _physics(results.records[c.hash]["metrics"]) == alone[c.hash]


def _listening(ray_dir: str) -> list[tuple[str, int, str]]:
    """(address, port, process) of every TCP socket listening in a process of the Ray
    package at ``ray_dir`` (its servers and workers; /proc, Linux); an IPv4-mapped IPv6
    address as its IPv4 address."""
    import ipaddress
    import os
    import pathlib

    listening = {}
    for table, family in (("/proc/net/tcp", 4), ("/proc/net/tcp6", 6)):
        for line in pathlib.Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A":  # TCP_LISTEN
                hexaddr, port = fields[1].split(":")
                raw = bytes.fromhex(hexaddr)
                raw = b"".join(raw[k:k + 4][::-1] for k in range(0, len(raw), 4))  # host-order words
                address = ipaddress.ip_address(raw)
                listening[fields[9]] = (getattr(address, "ipv4_mapped", None) or address, int(port, 16))
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmdline = pathlib.Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            if ray_dir not in cmdline and not cmdline.startswith("ray::"):
                continue
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("socket:[") and target[8:-1] in listening:
                    found.append((*listening[target[8:-1]], cmdline.split()[0]))
        except OSError:  # a process that ended meanwhile
            continue
    return found


def test_a_local_cluster_listens_on_loopback_only():
    ray = pytest.importorskip("ray")
    import pathlib

    sweep.init_ray(None)
    try:
        sockets = _listening(str(pathlib.Path(ray.__file__).parent))
    finally:
        ray.shutdown()
    assert len(sockets) >= 3  # the GCS, the raylet and a worker at least
    assert [s for s in sockets if not s[0].is_loopback] == []


def test_a_vehicle_axis_keeps_every_case_s_posts_in_the_table(tmp_path):
    """``vehicle`` as a sweep axis: the bus's four posts and the truck's six each come back
    under their own names, in the records and in the table (the truck's ML and MR columns
    too, empty for the bus), each case as its road run alone."""
    import pyarrow.parquet as pq

    from roadsim.experiments import road

    settings = {"controller": "nlc_valve", "road_seconds": 1.2}
    spec = sweep.Spec.from_dict({"name": "vehicles", "target": "road", "settings": settings,
                                 "grid": {"vehicle": ["bus", "truck3"]}})
    results = sweep.run(spec, tmp_path / "sweep", serial=True, progress=False)
    table = pq.read_table(results.table_path).to_pylist()
    column = "metric.euclidean_position_error_mm."
    assert [sorted(k[len(column):] for k, v in row.items() if k.startswith(column) and v is not None)
            for row in table] == [sorted(("FL", "FR", "RR", "RL")), sorted(("FL", "FR", "ML", "MR", "RL", "RR"))]
    alone = road.run(road.Settings(vehicle="truck3", **settings), progress=False)
    assert results.records[spec.cases[1].hash]["record"]["euclidean_position_error_mm"] == \
        alone["euclidean_position_error_mm"]
