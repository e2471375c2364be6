"""Sweeps: one target (``targets.TARGETS``: any ``roadsim experiment``, ``evaluate``,
``train``) over a grid or a seeded random sample of its settings, each case a Ray task
(``roadsim sweep SPEC``).

A spec is a TOML file (bundled ones in ``sweeps/``, ``bundled()``)::

    name = "spool-frequency"                # the output folder's default name
    description = "..."
    target = "road"
    [settings]                              # every case (the target's defaults for the rest)
    speed_mph = 35.0
    [grid]                                  # the product of these lists; [[grid]]: a union of products
    controller = "all"                      # "all": every entry of the key's registry (``REGISTRIES``)
    spool_frequency = [66.0, 132.0]
    [random]                                # optional: `cases` draws from `seed`, each grid point with each draw
    cases = 8
    seed = 0
    road_seed = {integers = [0, 999]}       # or {uniform = [lo, hi]}, {log_uniform = [lo, hi]}, {choice = [...]}
    [[plot]]                                # summary plots: a metric against a setting
    x = "spool_frequency"
    y = "euclidean_position_error_mm.RR"    # a key of the table's metric columns
    y_label = "Euclidean plate error, RR [mm]"
    series = "controller"                   # one line each; mean and min-max band over the other cases
    log_x = true

A case is the target's full settings (defaults filled in); its key is ``case_hash``, a
hash of the target and those settings. Results go to the output folder as each case ends:
``cases/<hash>.json`` (target, settings, hash, metrics, the full record, wall time) and
``table.parquet``, one row per finished case in the spec's order: ``case`` (its index),
``hash``, ``setting.<name>`` for every setting, ``metric.<key>`` for every number, string
or flag of the record (nested keys joined by "."; lists of records by their index, lists of
numbers such as spectra and curves only in the JSON), ``wall_s``. A sweep run again into
the same folder computes only the cases it lacks, so a killed one loses nothing it
finished. The metrics are the same bit for bit in a sweep as from ``run_case`` alone, in
one process or on Ray (the key names of ``TIMING`` are wall-clock time, not physics).

Ray (``pip install 'roadsim[distributed]'``) is imported only when a sweep runs on it:
``ray.init()`` on this machine's cores, or ``address`` for a cluster; each case is a task
of one CPU running the installed ``roadsim`` (its compiled plugin included), so a cluster's
workers need the same package: see docs/sweeps.md.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import pathlib
import time
import tomllib
from dataclasses import dataclass

import numpy as np

from roadsim.controllers import kinds
from roadsim.experiments.targets import TARGETS, Target
from roadsim.files import write_whole

SPEC_DIR = pathlib.Path(__file__).resolve().parent / "sweeps"
TIMING = ("realtime_factor", "wall_s")
"""Record keys that measure wall time: left out where sweeps are compared bit for bit."""
INSTALL = "pip install 'roadsim[distributed]'"
DISTRIBUTIONS = ("integers", "uniform", "log_uniform", "choice")

REGISTRIES = {"controller": kinds.NAMES, "base": kinds.NAMES}
"""Grid keys whose values a spec may give as "all": every entry of that registry (the
controller kinds, ``controllers.kinds``), so that no spec lists them again."""


def bundled() -> dict[str, pathlib.Path]:
    """Name -> path of the bundled specs."""
    return {p.stem: p for p in sorted(SPEC_DIR.glob("*.toml"))}


def case_hash(target: str, settings: dict) -> str:
    """16 hex digits of the SHA-256 of the target and the full settings (canonical JSON)."""
    text = json.dumps({"target": target, "settings": settings}, sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Case:
    """One run: its index in the spec, the target's full settings (JSON values), its key."""

    index: int
    settings: dict
    hash: str


@dataclass(frozen=True)
class Spec:
    """A validated sweep spec (``load``, ``from_dict``)."""

    name: str
    description: str
    target: Target
    cases: tuple[Case, ...]
    plots: tuple[dict, ...]
    text: str

    @classmethod
    def from_dict(cls, data: dict, text: str = "") -> "Spec":
        """The spec of a parsed TOML table; ValueError naming the first bad entry."""
        data = dict(data)
        unknown = set(data) - {"name", "description", "target", "settings", "grid", "random", "plot"}
        if unknown:
            raise ValueError(f"spec key {sorted(unknown)[0]!r}; allowed: name, description, target, settings, "
                             "grid, random, plot")
        name = data.get("name")
        if not (isinstance(name, str) and name and name.replace("-", "").replace("_", "").isalnum()):
            raise ValueError(f"name = {name!r}; allowed: letters, digits, '-' and '_'")
        target = TARGETS.get(data.get("target"))
        if target is None:
            raise ValueError(f"target = {data.get('target')!r}; allowed: {', '.join(TARGETS)}")
        fixed = _table(data, "settings")
        grids = data.get("grid", {})
        grids = [grids] if isinstance(grids, dict) else grids
        if not (isinstance(grids, list) and all(isinstance(g, dict) for g in grids)):
            raise ValueError("grid: a table of lists, or [[grid]] tables")
        points = []
        for grid in grids:
            grid = {name_: list(REGISTRIES[name_]) if values == "all" and name_ in REGISTRIES else values
                    for name_, values in grid.items()}
            for name_, values in grid.items():
                if name_ in fixed:
                    raise ValueError(f"{name_!r} in both [settings] = {fixed[name_]!r} and [grid] = {values!r}; "
                                     "allowed: one of them")
                if not (isinstance(values, list) and values):
                    allowed = f"; or 'all' ({', '.join(REGISTRIES[name_])})" if name_ in REGISTRIES else ""
                    raise ValueError(f"grid.{name_} = {values!r}; allowed: a non-empty list{allowed}")
            points += [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())]
        draws = _draws(_table(data, "random")) if "random" in data else [{}]
        cases, seen = [], set()
        for point in points or [{}]:
            for draw in draws:
                values = {**fixed, **point, **draw}
                settings = dataclasses.asdict(target.settings(values))
                settings = json.loads(json.dumps(settings))  # tuples as lists: what the JSON holds
                key = case_hash(target.name, settings)
                if key not in seen:  # the same settings twice are one case
                    seen.add(key)
                    cases.append(Case(len(cases), settings, key))
        plots = data.get("plot", [])
        plots = tuple([plots] if isinstance(plots, dict) else plots)
        for k, p in enumerate(plots):
            fields = {f.name for f in dataclasses.fields(target.settings_type)}
            if not isinstance(p, dict) or p.get("x") not in fields or not isinstance(p.get("y"), str):
                raise ValueError(f"plot[{k}] = {p!r}; allowed: x a setting ({', '.join(sorted(fields))}), y a metric")
            if p.get("series") is not None and p["series"] not in fields:
                raise ValueError(f"plot[{k}].series = {p['series']!r}; allowed: {', '.join(sorted(fields))}")
        return cls(name, str(data.get("description", "")), target, tuple(cases), plots, text)

    @classmethod
    def load(cls, spec: str) -> "Spec":
        """A bundled spec by name, or a TOML file."""
        path = bundled().get(spec, pathlib.Path(spec))
        if not path.is_file():
            raise ValueError(f"spec {spec!r}; allowed: a TOML file or a bundled spec ({', '.join(bundled())})")
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as e:
            raise ValueError(f"spec {spec!r}: not UTF-8 text at byte {e.start}; allowed: a TOML file") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"spec {spec!r}: {e}") from None
        return cls.from_dict(data, text)


def _table(data: dict, key: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ValueError(f"{key} = {value!r}; allowed: a table")
    return value


def _draws(random: dict) -> list[dict]:
    """``random.cases`` draws of the named settings from ``random.seed`` (settings in name
    order within a draw, so the same seed gives the same cases)."""
    n, seed = random.get("cases"), random.get("seed", 0)
    if not (isinstance(n, int) and n > 0) or not isinstance(seed, int):
        raise ValueError(f"random.cases = {n!r}, random.seed = {seed!r}; allowed: an integer > 0 and an integer")
    laws = {k: v for k, v in random.items() if k not in ("cases", "seed")}
    for name, law in laws.items():
        if not (isinstance(law, dict) and len(law) == 1 and next(iter(law)) in DISTRIBUTIONS
                and isinstance(next(iter(law.values())), list)):
            raise ValueError(f"random.{name} = {law!r}; allowed: {{{' | '.join(DISTRIBUTIONS)} = [...]}}")
        kind, args = next(iter(law.items()))
        if kind != "choice" and not (len(args) == 2 and args[0] <= args[1] and (kind != "log_uniform" or args[0] > 0)):
            raise ValueError(f"random.{name}.{kind} = {args!r}; allowed: [low, high], low <= high"
                             + (", low > 0" if kind == "log_uniform" else ""))
    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(n):
        draw = {}
        for name in sorted(laws):
            kind, args = next(iter(laws[name].items()))
            if kind == "integers":
                draw[name] = int(rng.integers(args[0], args[1], endpoint=True))
            elif kind == "uniform":
                draw[name] = float(rng.uniform(args[0], args[1]))
            elif kind == "log_uniform":
                draw[name] = float(np.exp(rng.uniform(np.log(args[0]), np.log(args[1]))))
            else:
                draw[name] = args[int(rng.integers(len(args)))]
        draws.append(draw)
    return draws


def flatten(record: dict, prefix: str = "") -> dict:
    """The record's numbers, strings, flags and None under dotted keys (lists of records
    by index; lists of numbers left out)."""
    out = {}
    for key, value in record.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, list):
            if value and all(isinstance(v, dict) for v in value):
                for k, v in enumerate(value):
                    out.update(flatten(v, f"{name}.{k}."))
        else:
            out[name] = value
    return out


def run_case(target: str, settings: dict, folder) -> dict:
    """Runs one case, alone or as a Ray task (the same function): its JSON record with the
    target, settings, hash, flattened metrics, full record and wall time [s]. ``folder``
    is where a target writes files (training runs)."""
    kind = TARGETS[target]
    key = case_hash(target, settings)
    folder = pathlib.Path(folder) / key
    start = time.perf_counter()
    record = kind.run(kind.settings(settings), folder)
    wall = time.perf_counter() - start
    out = {"hash": key, "target": target, "settings": settings, "metrics": flatten(record), "record": record,
           "wall_s": wall}
    json.dumps(out, allow_nan=False)
    return out


class Results:
    """A sweep's output folder: the finished cases' JSON and the table of them.

    A folder holding another spec's results (its ``spec.toml`` differs) is refused unless
    ``overwrite``; a case file that cannot be read back whole (truncated, not JSON, another
    case's) is taken as not done, and named in ``damaged`` ("PATH: why"), so it runs again."""

    def __init__(self, spec: Spec, out, overwrite: bool = False):
        self.spec, self.out = spec, pathlib.Path(out)
        stored = self.out / "spec.toml"
        if spec.text and stored.is_file() and stored.read_bytes() != spec.text.encode() and not overwrite:
            raise ValueError(f"out = {str(self.out)!r} holds another spec's results ({stored} differs); allowed: "
                             "a new folder, the same spec, or --overwrite")
        self.cases_dir = self.out / "cases"
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        if spec.text:
            write_whole(stored, spec.text.encode())
        self.records, self.damaged = {}, []
        for case in spec.cases:
            path = self.cases_dir / f"{case.hash}.json"
            if path.is_file():
                try:
                    record = json.loads(path.read_text())
                    if not (isinstance(record, dict) and record.get("hash") == case.hash and "metrics" in record):
                        raise ValueError("not this case's record")
                except (ValueError, UnicodeDecodeError) as e:
                    self.damaged.append(f"{path}: {type(e).__name__}: {e}")
                    continue
                self.records[case.hash] = record

    @property
    def table_path(self) -> pathlib.Path:
        return self.out / "table.parquet"

    def pending(self) -> list[Case]:
        return [c for c in self.spec.cases if c.hash not in self.records]

    def add(self, record: dict) -> None:
        """Keeps a finished case: its JSON, then the table rewritten with it."""
        write_whole(self.cases_dir / f"{record['hash']}.json",
                    json.dumps(record, indent=1, allow_nan=False).encode())
        self.records[record["hash"]] = record
        self.write_table()

    def rows(self) -> list[dict]:
        """The table's rows, in the spec's order."""
        rows = []
        for case in self.spec.cases:
            record = self.records.get(case.hash)
            if record is not None:
                rows.append({"case": case.index, "hash": case.hash,
                             **{f"setting.{k}": v for k, v in record["settings"].items()},
                             **{f"metric.{k}": v for k, v in record["metrics"].items()},
                             "wall_s": record["wall_s"]})
        return rows

    def write_table(self) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        rows = self.rows()
        # every case's columns, first seen first: a six-post case adds ML and MR to a bus's
        # (pyarrow takes the columns of the first row only)
        columns = list(dict.fromkeys(k for row in rows for k in row))
        sink = pa.BufferOutputStream()
        pq.write_table(pa.Table.from_pylist([{k: row.get(k) for k in columns} for row in rows]), sink)
        write_whole(self.table_path, sink.getvalue().to_pybytes())


LOOPBACK_SWITCH = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
"""Ray's switch (``ray._private.ray_constants.ENABLE_RAY_CLUSTER``, meant for laptops) that
makes a cluster started here take the loopback address as its node address; Ray's servers
(GCS, raylet, workers, agents) then listen on 127.0.0.1 only (tests/test_sweep.py lists
them). Ray has no authentication: a cluster on the machine's network address would run
code for anyone who reaches its ports (Ray's security guide)."""


def init_ray(address: str | None):
    """``ray.init`` of the cluster at ``address``, or of one started on this machine that
    listens on loopback only (``LOOPBACK_SWITCH``, set before Ray reads it and, where Ray was
    imported before, on its constant); RuntimeError if that cluster took another address."""
    import os

    if address is None:
        os.environ[LOOPBACK_SWITCH] = "0"  # for the processes the cluster starts
    import ray
    from ray._private import ray_constants

    if address is None:
        ray_constants.ENABLE_RAY_CLUSTER = False  # where ray was imported before the switch was set
    ray.init(address=address, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
    node = ray.util.get_node_ip_address()
    if address is None and node not in ("127.0.0.1", "::1"):
        ray.shutdown()
        raise RuntimeError(f"the local Ray cluster took the address {node}, not loopback; refused (give --address "
                           "for a cluster of your own)")


def check_installed(serial: bool) -> None:
    """ImportError with the install command if Ray (unless ``serial``) or pyarrow is missing."""
    import importlib.util

    for module in ("pyarrow",) + (() if serial else ("ray",)):
        if importlib.util.find_spec(module) is None:
            raise ImportError(f"roadsim sweep needs {module}: {INSTALL}")


def run(spec: Spec, out, *, address: str | None = None, serial: bool = False, progress: bool = True,
        overwrite: bool = False) -> Results:
    """Runs the spec's cases that ``out`` lacks, on Ray (``address``: a cluster's; None:
    local) or, ``serial``, one after the other in this process; each result is kept as it
    arrives. Returns the results."""
    from tqdm import tqdm

    check_installed(serial)
    results = Results(spec, out, overwrite)
    todo = results.pending()
    bar = tqdm(total=len(spec.cases), initial=len(spec.cases) - len(todo), desc=f"sweep {spec.name}", unit="case",
               disable=not progress)
    with bar:
        if serial:
            for case in todo:
                results.add(run_case(spec.target.name, case.settings, results.cases_dir))
                bar.update()
        elif todo:
            import ray

            init_ray(address)
            try:
                task = ray.remote(num_cpus=1, max_retries=0)(run_case)
                pending = [task.remote(spec.target.name, c.settings, str(results.cases_dir.resolve())) for c in todo]
                while pending:
                    done, pending = ray.wait(pending, num_returns=1)
                    results.add(ray.get(done[0]))
                    bar.update()
            finally:
                ray.shutdown()
    if results.records:
        results.write_table()
    return results


def _human(value) -> str:
    """A setting's value in a legend: a controller by its name (``controllers.kinds.label``)."""
    if isinstance(value, float):
        return f"{value:g}"
    return kinds.label(str(value))


def plots(results: Results) -> list[pathlib.Path]:
    """The spec's summary plots (PNG and SVG in the output folder): each ``[[plot]]``'s
    metric against its setting, a line per ``series`` value through the mean over the other
    cases (e.g. road seeds) with their min-max band. Returns the PNG paths."""
    from roadsim import plotting

    plt = plotting.pyplot()
    spec, rows = results.spec, results.rows()
    fields = {f.name: f for f in dataclasses.fields(spec.target.settings_type)}
    written = []
    for p in spec.plots:
        x_key, y_key, series = f"setting.{p['x']}", f"metric.{p['y']}", p.get("series")
        usable = [r for r in rows if isinstance(r.get(y_key), (int, float)) and r.get(x_key) is not None]
        if not usable:
            continue
        fig, ax = plt.subplots(figsize=(7, 4))
        groups = {}
        for r in usable:
            groups.setdefault(r.get(f"setting.{series}") if series else None, []).append(r)
        categorical = any(isinstance(r[x_key], str) for r in usable)
        x_values = list(dict.fromkeys(r[x_key] for r in usable))
        for label, group in groups.items():
            xs = sorted(dict.fromkeys(r[x_key] for r in group), key=x_values.index if categorical else float)
            ys = [[r[y_key] for r in group if r[x_key] == x] for x in xs]
            mean, lo, hi = ([f(v) for v in ys] for f in (np.mean, np.min, np.max))
            pos = [x_values.index(x) for x in xs] if categorical else xs
            line, = ax.plot(pos, mean, "o-", ms=4, label=_human(label) if series else None)
            if any(len(v) > 1 for v in ys):
                ax.fill_between(pos, lo, hi, color=line.get_color(), alpha=0.2)
        if categorical:
            ax.set_xticks(range(len(x_values)), x_values, rotation=20, ha="right", fontsize=8)
        elif p.get("log_x"):
            ax.set_xscale("log")
        if p.get("log_y"):
            ax.set_yscale("log")
        ax.set(xlabel=fields[p["x"]].metadata["help"].split(" (")[0], ylabel=p.get("y_label", p["y"]),
               title=p.get("title", spec.description.splitlines()[0] if spec.description else spec.name))
        path = results.out / f"{spec.name}_{p['y'].replace('.', '_')}_vs_{p['x']}.png"
        plotting.save(fig, path, [ax])
        written.append(path)
    return written
