"""docs/commands.md, the command reference, is what the parser renders now."""

import argparse
import pathlib

from roadsim.cli import build_parser, commands_markdown

REFERENCE = pathlib.Path(__file__).resolve().parents[1] / "docs" / "commands.md"


def test_commands_md_is_what_the_parser_renders_now():
    assert REFERENCE.read_text() == commands_markdown(), (
        "docs/commands.md differs from what the parser renders now: regenerate it with `make docs`")


def _commands(parser):
    """Every command and group parser below ``parser``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                yield child
                yield from _commands(child)


def test_the_reference_has_every_command_and_option_in_lines_of_at_most_300_characters():
    text = commands_markdown()
    assert max(len(line) for line in text.splitlines()) <= 300
    for parser in _commands(build_parser()):
        heading = f"# {parser.prog}\n"
        assert heading in text, parser.prog
        section = text.split(heading, 1)[1].split("\n#", 1)[0]
        assert parser.description.strip().splitlines()[0][:40] in section, parser.prog
        for action in parser._actions:
            if action.option_strings and not isinstance(action, argparse._HelpAction):
                assert f"- `{action.option_strings[0]}" in section, (parser.prog, action.option_strings[0])
