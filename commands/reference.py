"""The command reference (docs/commands.md): every command's description, usage, options
(with their defaults and help) and examples as Markdown, rendered from the parser
(``markdown``), so it says what ``roadsim COMMAND -h`` says. ``roadsim.cli.commands_markdown``
renders it from ``build_parser``; ``make docs`` writes the file, and a test fails when
the file differs from what is rendered now.

Rendered at a fixed width (``WIDTH``), not the terminal's, so that the file is the same
wherever it is made. Help texts are escaped for Markdown (``bundled:<name>`` would be an
HTML tag); descriptions are written as Markdown-compatible text already (code in double
backquotes, "*" bullets, indented blocks), and only their long lines are wrapped.
"""

from __future__ import annotations

import argparse
import re
import textwrap

WIDTH = 100
"""Characters a line is wrapped at (usage lines too); a word or an option's usage longer
than that stays whole."""

NOTE = ("<!-- Generated from the parser by `make docs` (roadsim.cli.commands_markdown): edit the commands'\n"
        "settings (roadsim.commands), not this file. -->")


def _wrapped(text: str, indent: str = "") -> list[str]:
    """``text`` in lines of at most ``WIDTH`` characters (the later ones indented by
    ``indent``), breaking only at spaces."""
    return textwrap.wrap(text, WIDTH, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)


def _escaped(text: str) -> str:
    """Plain text as Markdown: backslash, emphasis and HTML characters escaped."""
    return re.sub(r"([\\*<])", r"\\\1", text)


def _anchor(title: str) -> str:
    """The link target of a heading (GitHub's: lower case, spaces as "-")."""
    return "#" + re.sub(r"[^a-z0-9 -]", "", title.lower()).replace(" ", "-")


def _subcommands(parser: argparse.ArgumentParser):
    """(help, parser) of each subcommand of ``parser``, in order."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                yield choice.help, action.choices[choice.dest]


def _contents(parser: argparse.ArgumentParser, depth: int = 0) -> list[str]:
    """A nested list linking every command's section, with its help."""
    lines = []
    for help_text, sub in _subcommands(parser):
        indent = "  " * depth
        lines += _wrapped(f"{indent}- [{sub.prog}]({_anchor(sub.prog)}): {_escaped(help_text)}", indent + "  ")
        lines += _contents(sub, depth + 1)
    return lines


def _usage(parser: argparse.ArgumentParser) -> list[str]:
    """``parser``'s usage as its help writes it, in a text block; a line argparse leaves
    longer than ``WIDTH`` (an option of many choices, taking several) broken at its spaces."""
    formatter = argparse.HelpFormatter(parser.prog, width=WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    lines = []
    for line in formatter.format_help().strip().splitlines():
        lines += _wrapped(line, " " * (len(line) - len(line.lstrip()) + 2)) if len(line) > WIDTH else [line]
    return ["```text", *lines, "```"]


def _options(parser: argparse.ArgumentParser) -> list[str]:
    """A list item per argument (``-h`` and subcommands aside), the positional ones first
    as in the help: its usage, whether it is required, its help (with its default)."""
    formatter = argparse.HelpFormatter(parser.prog, width=WIDTH)
    arguments = [a for a in parser._actions
                 if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction, argparse._VersionAction))]
    lines = []
    for action in sorted(arguments, key=lambda a: bool(a.option_strings)):
        required = " (required)" if action.required and action.option_strings else ""
        item = f"- `{formatter._format_action_invocation(action)}`{required}: {_escaped(formatter._expand_help(action))}"
        lines += _wrapped(item, "  ")
    return lines


def _examples(parser: argparse.ArgumentParser) -> list[str]:
    """The examples of the help's epilog ("example(s):" and indented command lines)."""
    title, *commands = parser.epilog.splitlines()
    return [title.capitalize(), "", "```sh", *(line.strip() for line in commands), "```"]


def _section(parser: argparse.ArgumentParser, depth: int) -> list[str]:
    """``parser``'s section (heading level ``depth``), then its subcommands' one level
    below."""
    lines = ["", f"{'#' * depth} {parser.prog}", ""]
    for line in parser.description.strip("\n").splitlines():
        lines += [line] if len(line) <= WIDTH or line.startswith(" ") else _wrapped(line)
    lines += ["", *_usage(parser)]
    if options := _options(parser):
        lines += ["", *options]
    lines += ["", *_examples(parser)]
    for _, sub in _subcommands(parser):
        lines += _section(sub, depth + 1)
    return lines


def markdown(parser: argparse.ArgumentParser) -> str:
    """The reference of ``parser`` and every command under it: its description and usage,
    a list of the commands, then a section per command (description, usage, options,
    examples), a group's subcommands in sections below its own."""
    lines = [f"# {parser.prog} commands", "", *NOTE.splitlines(), "", *parser.description.strip("\n").splitlines(), "",
             *_usage(parser), "", *_contents(parser)]
    for _, sub in _subcommands(parser):
        lines += _section(sub, 2)
    return "\n".join(lines) + "\n"
