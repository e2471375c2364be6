"""The ``roadsim`` command (``build_parser`` and ``main``; ``DESCRIPTION`` is its help).

Every command is declared in its module of ``roadsim.commands`` (``REGISTRY``): its
options are the fields of its settings dataclass, so this module only builds the parser
from the registry, runs the command chosen and renders the command reference
(``commands_markdown``, docs/commands.md).

Conventions: ``--version``; every option has a help text with its default; every
subcommand a description and an example; bad input is one line on stderr and exit status
2, a run that failed one line saying so and exit status 1, a rig that could not follow
its drive one line and exit status 3 (``--allow-faults``: 0) (``--debug``: the traceback
instead of a failure's line), Ctrl-C (SIGINT) or SIGTERM one line saying what was
written and exit status 130 or 143; progress bars are tqdm's on stderr (``--quiet``:
none). Every line names the whole command ("roadsim drive prepare: ...")."""

from __future__ import annotations

import argparse
import signal
import sys
import time

from roadsim.commands import REGISTRY, reference
from roadsim.commands.protocol import (
    RUN_FAILURES,
    Command,
    Common,
    NotFollowed,
    Parser,
    Stopped,
    Terminated,
    add_settings,
    epilog,
    interrupted_status,
    written_since,
)
from roadsim.experiments.protocol import EXIT_BAD_INPUT, EXIT_END_STOP, EXIT_RUN_FAILED

DESCRIPTION = """An electrohydraulic four-post road simulator in MuJoCo: the thesis's experiments,
road runs, residual RL training and evaluation. 'roadsim COMMAND -h' describes each.

example: roadsim experiment tables --json results/ch5_tables.json --plot-dir results
"""


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command of ``REGISTRY``: a group's subcommands under it (their
    choice in ``args.<group>``, the top level's in ``args.command``), a command's options
    its settings' (``add_settings``) and ``Common``'s, the command itself ``args.func``
    its path ("drive prepare") ``args.command_path`` and its parser ``args.command_parser``
    (whose errors name the whole command)."""
    import roadsim

    parser = Parser(prog="roadsim", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"roadsim {roadsim.__version__}")
    common = argparse.ArgumentParser(add_help=False)
    add_settings(common, Common)
    parsers, subcommands = {"": parser}, {}
    for path, entry in REGISTRY.items():
        group, _, name = path.rpartition(" ")
        if group not in subcommands:
            subcommands[group] = parsers[group].add_subparsers(
                dest=group.rpartition(" ")[2] or "command", required=True,
                metavar=REGISTRY[group].metavar if group else "COMMAND", parser_class=Parser)
        parsers[path] = subcommands[group].add_parser(name, help=entry.help,
                                                      description=entry.description or entry.help,
                                                      epilog=epilog(entry.examples), parents=[common])
        if isinstance(entry, Command):
            add_settings(parsers[path], entry.settings)
            parsers[path].set_defaults(func=entry, command_path=path, command_parser=parsers[path])
    return parser


def commands_markdown() -> str:
    """docs/commands.md: the reference of every command, rendered from ``build_parser``
    (``roadsim.commands.reference``; ``make docs`` writes it)."""
    return reference.markdown(build_parser())


def _fail(args, error: Exception) -> int:
    """One line on stderr (``--debug``: the traceback instead): a ``RUN_FAILURES`` error as
    "run failed" with ``EXIT_RUN_FAILED``, anything else as bad input with
    ``EXIT_BAD_INPUT``."""
    if args.debug:
        raise error
    if isinstance(error, RUN_FAILURES):
        print(f"roadsim {args.command_path}: run failed: {error}", file=sys.stderr)
        return EXIT_RUN_FAILED
    print(f"roadsim {args.command_path}: {error}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _terminate(signum, frame):
    """SIGTERM's handler: stops the command as Ctrl-C does (``Terminated``)."""
    raise Terminated


def main(argv: list[str] | None = None) -> int:
    """Runs the command of ``argv``; an error is one line on stderr (``--debug``: the
    traceback), with exit status ``EXIT_BAD_INPUT`` (2) for bad input (ValueError,
    ImportError; a file: OSError), ``EXIT_RUN_FAILED`` (1) for a run that failed
    (RuntimeError, the line saying "run failed") and ``EXIT_END_STOP`` (3) for a rig that
    could not follow its drive (``NotFollowed``, after the outputs are written). Ctrl-C
    and SIGTERM (its handler installed here, for the command's run) are one line naming
    the seconds run and the outputs written so far, with exit status 130 or 143
    (``interrupted_status``)."""
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # refused by the command's own parser, so the line names the whole command
        getattr(args, "command_parser", parser).error(f"unrecognized arguments: {' '.join(unknown)}")
    started, started_wall = time.monotonic(), time.time()
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.func(args)
    except KeyboardInterrupt as e:
        if args.debug:
            raise
        written = written_since(args.func.settings, args, started_wall)
        print(f"roadsim {args.command_path}: interrupted after {time.monotonic() - started:.0f} s; "
              + (f"results so far in {', '.join(written)}" if written else "no results written"), file=sys.stderr)
        return interrupted_status(e)
    except NotFollowed as e:
        print(f"roadsim {args.command_path}: {e}", file=sys.stderr)
        return EXIT_END_STOP
    except Stopped as e:
        print(f"roadsim {args.command_path}: {e}", file=sys.stderr)
        return e.status
    except (ValueError, OSError, ImportError, RuntimeError) as e:
        return _fail(args, e)
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
