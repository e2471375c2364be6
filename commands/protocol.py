"""What a command of ``roadsim`` is, and the pieces every command uses.

A command is a ``Command``: its help (its line in its parent's list), description and
examples (its ``-h``), its settings and ``run(settings) -> int`` (the exit status). Its
settings are a frozen dataclass whose fields, made with ``roadsim.settings.option``, are
its options, declared once: the parser is generated from them (``add_settings``), the
parsed options are made into them again (``settings_from``), and the command reference
is rendered from that parser (``reference``). A field whose type is a settings dataclass
stands for that dataclass's fields, so a command's settings hold the settings of what
it runs (``TrainSettings``, an experiment's ``Settings``: what a sweep or a library call
takes alone) beside the command's own options (``--json``, ``--quiet``). The commands'
own settings dataclasses are keyword-only, so that their fields are declared in the
order ``-h`` lists the options, required or not. A ``Group`` is a command with
subcommands (``roadsim drive ACTION``).

Running a command (``Command.__call__``, from ``roadsim.cli.main``): its settings are made
from the parsed options (a bad one refused by the settings' own checks, in one line
naming it), the output paths they name are tried (``check_outputs``), then ``run``
runs. A run reports what went wrong by raising: ValueError, OSError or ImportError for
bad input, ``RUN_FAILURES`` for a run that failed, ``NotFollowed`` for a rig that could
not follow its drive (after the outputs are written), ``RunFailed`` for a run the rig
could not integrate (after the outputs are written), ``KeyboardInterrupt`` for Ctrl-C
(``Terminated`` for SIGTERM); ``roadsim.cli.main`` prints the one line and returns the
exit status, so every command says it the same way.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import types
import typing
from dataclasses import dataclass
from typing import Callable

import numpy as np

from roadsim.experiments.protocol import EXIT_BAD_INPUT, EXIT_END_STOP, EXIT_INTERRUPTED, EXIT_TERMINATED, json_ready
from roadsim.settings import argparse_keywords, check_range, option, options, output_paths


@dataclass(frozen=True)
class Command:
    """One command: ``roadsim <path>``.

    Attributes:
      help: its line in its parent's list of commands.
      settings: its options (a settings dataclass, ``add_settings``).
      run: settings -> exit status.
      examples: command lines its help shows.
      description: its help's text (default ``help``).
    """

    help: str
    settings: type
    run: Callable[[object], int]
    examples: tuple[str, ...]
    description: str = ""

    def __call__(self, args: argparse.Namespace) -> int:
        """Runs the command on the parsed options ``args``: its settings made of them, its
        output paths tried, then ``run``."""
        settings = settings_from(args, self.settings)
        check_outputs(**output_paths(settings))
        return self.run(settings)


@dataclass(frozen=True)
class Group:
    """A command with subcommands: ``roadsim <path> <metavar> ...``; ``help``,
    ``examples`` and ``description`` as ``Command``'s, ``metavar`` the subcommand's
    placeholder in the usage."""

    help: str
    examples: tuple[str, ...]
    description: str = ""
    metavar: str = "ACTION"


@dataclass(frozen=True)
class Common:
    """The options of every command and group."""

    debug: bool = option(False, "a traceback instead of the one-line error")


def json_option(what: str = "the results"):
    """``--json PATH``: write ``what`` as JSON (the path tried before the run)."""
    return option(None, f"write {what} as JSON", output=True, metavar="PATH")


def plot_dir_option():
    """``--plot-dir DIR``: write the plots there (the folder tried before the run)."""
    return option(None, "write the plots here (150 dpi PNG and SVG)", output=True, metavar="DIR")


def quiet_option():
    """``--quiet``: no progress bar."""
    return option(False, "no progress bar")


def allow_faults_option(ends_early: bool = False):
    """``--allow-faults`` of a command whose runs report faults (``ends_early``: runs that
    end early, ``ended_early``): exit 0 where ``require_followed`` would refuse."""
    what = "ended early (the rig could not follow)" if ends_early else "touched an end stop"
    return option(False, f"exit 0 even when a run {what} (else exit status {EXIT_END_STOP}, after the JSON is written)")


class Parser(argparse.ArgumentParser):
    """argparse's parser with descriptions as written, whose usage errors are one line on
    stderr (exit status 2)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {message} (see {self.prog} --help)\n")


def epilog(examples: tuple[str, ...]) -> str:
    """The help's closing lines: the examples."""
    return "example" + ("s" if len(examples) > 1 else "") + ":\n" + "\n".join("  " + line for line in examples)


def _option_type(annotation) -> dict:
    """argparse keywords for a settings field's annotation: X | None an X; bool a flag,
    tuple[X, ...] one or more X."""
    if typing.get_origin(annotation) in (types.UnionType, typing.Union):
        annotation = next(a for a in typing.get_args(annotation) if a is not type(None))
    if annotation is bool:
        return {"action": "store_true"}
    if typing.get_origin(annotation) is tuple:
        return {"nargs": "+", "type": typing.get_args(annotation)[0]}
    return {"type": annotation}


def _shown(value) -> str:
    """A value as the command line writes it."""
    if isinstance(value, (tuple, list)):
        return " ".join(_shown(v) for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _flag(name: str) -> str:
    """The option of the field ``name``: ``--<name>`` with "_" as "-"."""
    return "--" + name.replace("_", "-")


def add_settings(parser: argparse.ArgumentParser, settings_type) -> None:
    """An argument per option of ``settings_type`` (``roadsim.settings.options``):
    ``--<field>`` with "_" as "-", or ``<field>`` where positional (optional where it has
    a default); its type from the annotation, its help with the default appended (unless
    None or False), the field's other metadata as argparse keywords; a field without
    default is a required option. An option another excludes is parsed with default None,
    so ``settings_from`` tells given from not (its help shows its field's default)."""
    fields = options(settings_type)
    excluded = {f.metadata["excludes"] for f, _ in fields if f.metadata.get("excludes")}
    for f, annotation in fields:
        help_text, positional = f.metadata["help"], f.metadata["positional"]
        kwargs = _option_type(annotation)
        if f.default is dataclasses.MISSING:
            if not positional:
                kwargs["required"] = True
        else:
            kwargs["default"] = None if f.name in excluded else f.default
            if positional:
                kwargs["nargs"] = "?"
            if f.default is not None and f.default is not False:
                help_text += f" (default {_shown(f.default)})"
        parser.add_argument(f.name if positional else _flag(f.name), help=help_text.replace("%", "%%"), **kwargs,
                            **argparse_keywords(f))


def settings_from(args: argparse.Namespace, settings_type):
    """The ``settings_type`` instance of the parsed options ``args`` (lists as tuples, a
    nested settings dataclass made of its own options); an option the parser left None
    takes its field's default (an excluded option not given). Raises ValueError naming
    the option (``--speed-mph``) where a value lies outside its field's range
    (``roadsim.settings.check_range``), before any settings are made, naming both where
    an option and the one it excludes were both given, and naming the option where the
    settings' own checks refuse a field ("field = ..." becomes "--field = ...")."""
    for f, annotation in options(settings_type):
        check_range(f, annotation, getattr(args, f.name), _flag(f.name))
        excluded = f.metadata.get("excludes")
        if excluded and getattr(args, f.name) and getattr(args, excluded) is not None:
            raise ValueError(f"{_flag(excluded)} = {_shown(getattr(args, excluded))} with {_flag(f.name)} "
                             f"{_shown(getattr(args, f.name))}; allowed: one of them")
    hints = typing.get_type_hints(settings_type)
    values = {}
    for f in dataclasses.fields(settings_type):
        if dataclasses.is_dataclass(hints[f.name]):
            values[f.name] = settings_from(args, hints[f.name])
            continue
        value = getattr(args, f.name)
        if value is None and f.default is not dataclasses.MISSING:
            value = f.default
        values[f.name] = tuple(value) if isinstance(value, list) else value
    try:
        return settings_type(**values)
    except ValueError as e:  # the settings' own checks name a field: name it as the option is typed
        field, sep, rest = str(e).partition(" = ")
        if sep and field in {f.name for f, _ in options(settings_type)}:
            raise ValueError(f"{_flag(field)} = {rest}") from None
        raise


FOLDER_OPTIONS = ("plot_dir",)
"""Output options that name a folder; every other output option names a file."""


def check_outputs(**paths) -> None:
    """``check_output`` of every output path given (``option=path``; None: not asked for),
    a folder where the option is one of ``FOLDER_OPTIONS``. Run before any long work."""
    for name, path in paths.items():
        if path:
            check_output(_flag(name), path, name in FOLDER_OPTIONS)


def check_output(option: str, path, folder: bool = False) -> None:
    """Raises ValueError (one line naming ``option``) unless ``path`` can be written, tried
    for real: a file's folder is made and the file opened for appending (removed again if
    it was not there); a ``folder`` is made and a temporary file written in it. A path
    under an existing file is refused naming that file."""
    import tempfile

    target = pathlib.Path(path)
    if folder and target.exists() and not target.is_dir():
        raise ValueError(f"{option} = {str(path)!r}: a file, not a folder; allowed: a folder")
    if not folder and target.is_dir():
        raise ValueError(f"{option} = {str(path)!r}: a folder; allowed: a file path")
    above = next((p for p in target.parents if p.exists()), None)
    if above is not None and not above.is_dir():
        raise ValueError(f"{option} = {str(path)!r}: its folder {str(above)!r} is a file; allowed: a path in a folder")
    try:
        (target if folder else target.parent).mkdir(parents=True, exist_ok=True)
        if folder:
            with tempfile.TemporaryFile(dir=target):
                pass
        else:
            existed = target.exists()
            with open(target, "a"):
                pass
            if not existed:
                target.unlink()
    except OSError as e:
        raise ValueError(f"{option} = {str(path)!r}: cannot be written ({e.strerror}); allowed: a writable "
                         + ("folder" if folder else "file path")) from None


def write_json(result, path) -> None:
    """Writes ``result`` as JSON to ``path`` (nothing without a path), whole or not at all
    (``files.write_whole``), a NaN or infinity as null with the reason beside it
    (``json_ready``)."""
    from roadsim.files import write_whole

    if path:
        out = pathlib.Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        write_whole(out, json.dumps(json_ready(result), indent=2, allow_nan=False).encode())
        print(f"wrote {path}")


RUN_FAILURES = (RuntimeError, np.linalg.LinAlgError)
"""A run that failed (the rig diverged, an integration or a solver failed): not bad input
(``LinAlgError`` is a ``ValueError``, so it is named first)."""


class RunFailed(RuntimeError):
    """A run the rig could not integrate: a post carries an ``integration_failure`` or
    ``diverged`` fault bit (``runs.road_evaluation.failed_posts``). Raised after the
    command's outputs are written; a ``RUN_FAILURES`` error, exit status 1."""


def run_failure(record) -> str | None:
    """What failed in ``record`` (nested dicts and lists holding runs' ``faults``): "the
    rig's integration failed (RUN: POST BITS; ...)" where a post carries a run-failure
    fault bit (``failed_posts``), else None."""
    from roadsim.runs.road_evaluation import failed_posts

    posts = failed_posts(record)
    return f"the rig's integration failed ({'; '.join(posts)})" if posts else None


def marked_failed(result: dict, record=None) -> dict:
    """``result`` as its JSON is written: with ``run_failed`` (``run_failure``) where a run
    of ``record`` (default: ``result`` itself) could not be integrated, else as it is."""
    failure = run_failure(result if record is None else record)
    return {**result, "run_failed": failure} if failure else result


def require_integrated(record) -> None:
    """Raises ``RunFailed`` (``run_failure``) where a run of ``record`` could not be
    integrated: before ``require_followed``, as a failed run is exit status 1, not 3."""
    failure = run_failure(record)
    if failure:
        raise RunFailed(failure)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread by the handler ``roadsim.cli.main`` installs, so
    a command stops as on Ctrl-C (its ``finally`` blocks run; files are written whole)."""


def interrupted_status(error: KeyboardInterrupt) -> int:
    """The exit status of a command stopped by ``error``: ``EXIT_TERMINATED`` for
    ``Terminated`` (SIGTERM), else ``EXIT_INTERRUPTED`` (Ctrl-C)."""
    return EXIT_TERMINATED if isinstance(error, Terminated) else EXIT_INTERRUPTED


def written_since(settings_type, args: argparse.Namespace, since: float) -> list[str]:
    """The output paths of ``args`` (``settings_type``'s ``output`` options) written at or
    after ``since`` (``time.time()``): a file modified since, a folder holding one."""
    found = []
    for f, _ in options(settings_type):
        path = getattr(args, f.name, None)
        if not (f.metadata.get("output") and path and pathlib.Path(path).exists()):
            continue
        target = pathlib.Path(path)
        files = target.rglob("*") if target.is_dir() else (target,)
        if any(p.is_file() and p.stat().st_mtime >= since for p in files):
            found.append(str(path))
    return found


class Stopped(Exception):
    """A command whose run ended short of what it was asked (``Result.message``, e.g. a
    replication that did not converge), after its outputs are written: one line and its
    ``status``."""

    def __init__(self, message: str, status: int):
        super().__init__(message)
        self.status = status


class NotFollowed(Exception):
    """The rig could not follow the drive: a run touched an end stop or ended early. Raised
    after the command's outputs are written; exit status ``EXIT_END_STOP``."""


def require_followed(record, ended=(), allow_faults: bool = False) -> None:
    """Raises ``NotFollowed`` naming the runs and posts of ``record`` that touched an end
    stop (``end_stop_posts``) and the runs that ended early (``ended``: "RUN: how" strings
    of a module's ``ended_early``), unless there are none or ``allow_faults``."""
    from roadsim.runs.road_evaluation import end_stop_posts

    found = [f"end-stop contact ({'; '.join(contacts)})"] if (contacts := end_stop_posts(record)) else []
    found += [f"ended early ({'; '.join(ended)})"] if ended else []
    if found and not allow_faults:
        raise NotFollowed(f"{', '.join(found)}: the rig could not follow the drive; --allow-faults to exit 0")
