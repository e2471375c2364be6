"""The package layout: the import graph of ``roadsim.*`` (built with ``ast`` from the
installed sources, lazy imports inside functions included) has no cycle, no layer imports
a higher one, no literal list of the controller kinds stands outside their registry, every
experiment module has the shape the command line runs (``roadsim.experiments.protocol``),
and every command's options are its registered settings' fields
(``roadsim.commands.protocol``)."""

import argparse
import ast
import dataclasses
import importlib
import pathlib
import pkgutil

import pytest

import roadsim
from roadsim import commands, experiments
from roadsim.cli import build_parser
from roadsim.commands import protocol
from roadsim.controllers import kinds
from roadsim.settings import options

ROOT = pathlib.Path(roadsim.__file__).parent

LAYERS = (
    ("settings", "files", "plotting", "hydraulics", "metrics"),
    ("controllers",),
    ("assets", "setups"),
    ("roads",),
    ("runs",),
    ("envs",),
    ("train",),
    ("experiments", "benchmarks"),
    ("commands", "cli", "__init__"),
)
"""The layers, lowest first (the brief's hydraulics -> controllers -> assets -> roads ->
runs -> envs -> train -> experiments -> cli, with the top-level modules placed where their
imports put them); a module may import its own layer and those below."""

LEVEL = {part: level for level, parts in enumerate(LAYERS) for part in parts}


def modules(root: pathlib.Path = ROOT) -> dict[str, pathlib.Path]:
    """Every module of the package under ``root`` by dotted name (a package by its
    ``__init__``)."""
    out = {}
    for path in root.rglob("*.py"):
        parts = path.relative_to(root).with_suffix("").parts
        name = ".".join(("roadsim",) + (parts[:-1] if parts[-1] == "__init__" else parts))
        out[name] = path
    return out


def imports(path: pathlib.Path, known) -> set[str]:
    """The modules of ``known`` that the file imports, at any depth (``from roadsim.x
    import y`` counts as ``roadsim.x.y`` where that is a module, else ``roadsim.x``)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{alias.name}" if f"{node.module}.{alias.name}" in known else node.module
                     for alias in node.names]
        else:
            continue
        found.update(name for name in names if name in known)
    return found


def graph(root: pathlib.Path = ROOT) -> dict[str, set[str]]:
    """module -> the package's modules it imports (itself and the ``roadsim`` package left
    out: every module's import runs ``roadsim/__init__`` first, an edge of no layer)."""
    known = modules(root)
    return {name: imports(path, known) - {name, "roadsim"} for name, path in known.items()}


def level(name: str) -> int:
    parts = name.split(".")
    return LEVEL["__init__" if len(parts) == 1 else parts[1]]


def cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``edges`` (its modules, the first repeated last), or None
    (depth-first search, three colours)."""
    colour, stack = {}, []

    def visit(node):
        colour[node] = "grey"
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if colour.get(nxt) == "grey":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in colour and (found := visit(nxt)):
                return found
        colour[node] = "black"
        stack.pop()
        return None

    for node in sorted(edges):
        if node not in colour and (found := visit(node)):
            return found
    return None


def upward(edges: dict[str, set[str]]) -> list[tuple[str, str]]:
    """The imports of a higher layer than the importer's."""
    return sorted((a, b) for a, bs in edges.items() for b in bs if level(b) > level(a))


def test_every_package_has_a_layer():
    assert {name.split(".")[1] for name in graph() if "." in name} <= set(LEVEL)


def test_the_import_graph_has_no_cycle():
    assert cycle(graph()) is None


def test_no_module_imports_a_higher_layer():
    assert upward(graph()) == []


def test_settings_module_is_the_bottom_layer():
    """``roadsim.settings`` (``option``) imports nothing of roadsim: every layer declares its
    options with it."""
    assert graph()["roadsim.settings"] == set()


def test_hydraulics_and_controllers_import_no_run_env_train_or_experiment():
    """The issue's own statement of the rule, apart from the layer table."""
    higher = ("roadsim.envs", "roadsim.runs", "roadsim.experiments", "roadsim.train")
    edges = graph()
    assert not {(a, b) for a, bs in edges.items() for b in bs
                if a.startswith(("roadsim.hydraulics", "roadsim.controllers")) and b.startswith(higher)}


def test_the_checks_find_an_injected_cycle_and_upward_import(tmp_path):
    """A copy of the package with ``roads.spec`` importing ``runs.road_evaluation`` (an
    upward import, and with the runs' import of roads a cycle): both checks fire."""
    import shutil

    copy = tmp_path / "roadsim"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    spec = copy / "roads" / "spec.py"
    spec.write_text(spec.read_text() + "\n\ndef _injected():\n    from roadsim.runs import road_evaluation\n")
    edges = graph(copy)
    assert ("roadsim.roads.spec", "roadsim.runs.road_evaluation") in upward(edges)
    assert cycle(edges) is not None


def _literal_kind_lists(path: pathlib.Path) -> list[int]:
    """Lines of the file where a literal tuple, list, set or dict (its keys or values)
    holds every controller kind's name."""
    every = set(kinds.NAMES)
    lines = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        groups = {ast.Tuple: lambda n: [n.elts], ast.List: lambda n: [n.elts], ast.Set: lambda n: [n.elts],
                  ast.Dict: lambda n: [n.keys, n.values]}.get(type(node), lambda n: [])(node)
        for elements in groups:
            words = {e.value for e in elements if isinstance(e, ast.Constant) and isinstance(e.value, str)}
            if every <= words:
                lines.append(node.lineno)
    return lines


def test_the_controller_kinds_are_listed_once():
    """Outside the registry and the plugin's schema it is checked against (generated from
    the C++ table, hydraulics/plugin/servo_actuator_schema.h)."""
    registry = ROOT / "controllers" / "kinds.py"
    sources = (registry, ROOT / "hydraulics" / "_schema.py")
    found = {str(path.relative_to(ROOT)): lines for path in sorted(ROOT.rglob("*.py"))
             if path not in sources and (lines := _literal_kind_lists(path))}
    assert found == {}
    assert _literal_kind_lists(registry) == []  # even there each kind is written once, as a Kind


def _lists(value):
    """Every list inside a TOML document's value."""
    if isinstance(value, dict):
        for v in value.values():
            yield from _lists(v)
    elif isinstance(value, list):
        yield value
        for v in value:
            yield from _lists(v)


def test_no_bundled_sweep_spec_lists_the_controller_kinds():
    """A spec's grid takes them as "all" (``experiments.sweep.REGISTRIES``)."""
    import tomllib

    specs = sorted((ROOT / "experiments" / "sweeps").glob("*.toml"))
    assert specs
    for path in specs:
        document = tomllib.loads(path.read_text())
        assert not [v for v in _lists(document) if set(kinds.NAMES) <= set(map(str, v))], path.name


def test_the_kind_list_check_finds_an_injected_list(tmp_path):
    path = tmp_path / "grid.py"
    path.write_text("GRID = {'controller': " + repr(list(reversed(kinds.NAMES))) + "}\n")
    assert _literal_kind_lists(path) == [1]


def test_registry_covers_every_experiment_module():
    names = {m.name for m in pkgutil.iter_modules(experiments.__path__)}
    registered = {module.__name__.rsplit(".", 1)[1] for module in experiments.REGISTRY.values()}
    assert registered == names - set(experiments.SUPPORT)
    assert set(experiments.REGISTRY) == {name.replace("_", "-") for name in registered}


@pytest.mark.parametrize("name", sorted(experiments.REGISTRY))
def test_experiment_module_has_settings_run_table(name):
    module = importlib.import_module(f"roadsim.experiments.{name.replace('-', '_')}")
    assert experiments.REGISTRY[name] is module
    assert dataclasses.is_dataclass(module.Settings)
    assert callable(module.run) and callable(module.table)
    assert module.__doc__ and module.__doc__.strip().splitlines()[0]
    for field in dataclasses.fields(module.Settings):
        assert field.metadata.get("help"), (name, field.name)


def test_every_experiment_is_a_command_with_its_settings_as_options():
    parser = build_parser()
    for name, module in experiments.REGISTRY.items():
        required = [f"--{f.name.replace('_', '-')}" for f in dataclasses.fields(module.Settings)
                    if f.default is dataclasses.MISSING]
        values = {"--case": "fig4.27", "--controller": "nlc", "--runs": "runs/sac"}
        args = parser.parse_args(["experiment", name, *[a for r in required for a in (r, values[r])]])
        assert args.func is not None and args.quiet is False and args.json is None
        for f in dataclasses.fields(module.Settings):
            if f.default is not dataclasses.MISSING:
                assert getattr(args, f.name) == f.default, (name, f.name)


def _subparsers(parser, path=""):
    """(command path, parser) of every command and group below ``parser``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield f"{path} {name}".strip(), child
                yield from _subparsers(child, f"{path} {name}".strip())


def test_every_commands_options_are_its_registered_settings_fields():
    # a command whose options are not all fields of its settings dataclass would be
    # wired by hand: every parser is a registered command or group, every option of it
    # a field of Common or of the command's settings, in their order, with a help text
    parsers = dict(_subparsers(build_parser()))
    assert list(parsers) == list(commands.REGISTRY)
    for path, parser in parsers.items():
        entry = commands.REGISTRY[path]
        assert isinstance(entry, (protocol.Command, protocol.Group)), path
        settings = [protocol.Common] + ([entry.settings] if isinstance(entry, protocol.Command) else [])
        for settings_type in settings:
            assert dataclasses.is_dataclass(settings_type) and settings_type.__dataclass_params__.frozen, path
        fields = [f for settings_type in settings for f, _ in options(settings_type)]
        groups = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        arguments = [a for a in parser._actions if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))]
        assert [a.dest for a in arguments] == [f.name for f in fields], path
        for argument, field in zip(arguments, fields):
            help_text = field.metadata["help"].replace("%", "%%")
            assert help_text and argument.help.startswith(help_text), (path, field.name)
        assert isinstance(entry, protocol.Group) == bool(groups), path
