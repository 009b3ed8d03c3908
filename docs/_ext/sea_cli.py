"""The ``sea-cli`` directive: the CLI reference, generated from the argparse parsers.

``.. sea-cli::`` walks ``sea_design.cli._parser()`` and writes one section per
command (``sea-design NAME``): its help, its usage line, its description and
every option with its help text, defaults expanded as ``--help`` shows them.
Help texts are plain text (they are written for a terminal, with ``|Z|`` and
``*``), so they are inserted as text, never parsed as reStructuredText.
"""

from __future__ import annotations

import argparse
from typing import Any

from docutils import nodes
from sphinx.util.docutils import SphinxDirective


def _help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if not action.help or action.help == argparse.SUPPRESS:
        return ""
    fmt = parser._get_formatter()
    return " ".join(fmt._expand_help(action).split())


def _invocation(action: argparse.Action) -> str:
    if action.option_strings:
        if action.nargs == 0:
            return ", ".join(action.option_strings)
        metavar = action.metavar or (
            "{" + ",".join(map(str, action.choices)) + "}"
            if action.choices
            else action.dest.upper()
        )
        if isinstance(metavar, tuple):
            metavar = " ".join(metavar)
        return ", ".join(f"{o} {metavar}" for o in action.option_strings)
    metavar = action.metavar or action.dest
    if action.choices and not action.metavar:
        metavar = "{" + ",".join(map(str, action.choices)) + "}"
    return str(metavar)


def _subparsers(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            for name, sub in action.choices.items():
                out.append((name, helps.get(name, ""), sub))
    return out


def command_names(parser: argparse.ArgumentParser | None = None) -> list[str]:
    """Every command path of the CLI, e.g. ``["sea-design gains", ...]`` (for tests)."""
    if parser is None:
        from sea_design.cli import _parser

        parser = _parser()
    names = []
    for _, _, sub in _subparsers(parser):
        names.append(sub.prog)
        names += command_names(sub)
    return names


class SeaCli(SphinxDirective):
    """Render the CLI reference of ``sea_design.cli._parser()``."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        from sea_design.cli import _parser

        return self._parser_nodes(_parser(), "", top=True)

    def _parser_nodes(
        self, parser: argparse.ArgumentParser, short_help: str, *, top: bool = False
    ) -> list[nodes.Node]:
        prog = parser.prog
        ident = nodes.make_id(prog)
        section = nodes.section(ids=[ident], names=[nodes.fully_normalize_name(prog)])
        section += nodes.title(text=prog)
        self.state.document.note_explicit_target(section)
        if short_help:
            section += nodes.paragraph(text=short_help[0].upper() + short_help[1:] + ".")
        section += nodes.literal_block(text=parser.format_usage().strip(), language="none")
        if parser.description:
            section += nodes.paragraph(text=" ".join(parser.description.split()))
        for group in parser._action_groups:
            actions = [
                a
                for a in group._group_actions
                if not isinstance(a, argparse._SubParsersAction) and a.help != argparse.SUPPRESS
            ]
            if not actions:
                continue
            section += nodes.rubric(text=group.title or "arguments")
            dl = nodes.definition_list(classes=["sea-cli-options"])
            for a in actions:
                item = nodes.definition_list_item()
                term = nodes.term()
                term += nodes.literal(text=_invocation(a))
                item += term
                definition = nodes.definition()
                definition += nodes.paragraph(text=_help(parser, a))
                item += definition
                dl += item
            section += dl
        for _, sub_help, sub in _subparsers(parser):
            section += self._parser_nodes(sub, sub_help)
        return [section]


def setup(app: Any) -> dict[str, Any]:
    app.add_directive("sea-cli", SeaCli)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
