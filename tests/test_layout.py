"""The package layout: library packages (``train`` too) import no experiment, and every experiment module
has the shape the command line runs (``roadsim.experiments.protocol``)."""

import ast
import dataclasses
import importlib
import pathlib
import pkgutil

import pytest

import roadsim
from roadsim import experiments
from roadsim.cli import build_parser

ROOT = pathlib.Path(roadsim.__file__).parent
LIBRARY = ("hydraulics", "controllers", "assets", "envs", "metrics", "train")


def _imported(path: pathlib.Path):
    """Every module name an ``import`` or ``from ... import`` in the file names, at any depth
    (lazy imports inside functions included)."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module
            yield from (f"{node.module}.{alias.name}" for alias in node.names)


@pytest.mark.parametrize("package", LIBRARY)
def test_library_packages_import_no_experiment(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    offending = {str(f.relative_to(ROOT)): name for f in files for name in _imported(f)
                 if name == "roadsim.experiments" or name.startswith("roadsim.experiments.")}
    assert not offending


def test_registry_covers_every_experiment_module():
    modules = {m.name for m in pkgutil.iter_modules(experiments.__path__)}
    registered = {module.__name__.rsplit(".", 1)[1] for module in experiments.REGISTRY.values()}
    assert registered == modules - set(experiments.SUPPORT)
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
