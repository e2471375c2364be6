"""The package layout: library packages (``train`` too) import no experiment, nothing below the commands
imports them, every experiment module has the shape the command line runs (``roadsim.experiments.protocol``),
and every command's options are its registered settings' fields (``roadsim.commands.protocol``)."""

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
from roadsim.settings import options

ROOT = pathlib.Path(roadsim.__file__).parent
LIBRARY = ("hydraulics", "controllers", "assets", "envs", "metrics", "train")
BELOW_COMMANDS = LIBRARY + ("roads", "runs", "benchmarks", "experiments")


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


@pytest.mark.parametrize("package", BELOW_COMMANDS)
def test_nothing_below_the_commands_imports_them(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    offending = {str(f.relative_to(ROOT)): name for f in files for name in _imported(f)
                 if name.split(".")[:2] in (["roadsim", "commands"], ["roadsim", "cli"])}
    assert not offending


def test_settings_module_is_the_bottom_layer():
    assert not [name for name in _imported(ROOT / "settings.py") if name.startswith("roadsim")]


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
