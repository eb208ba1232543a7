"""The parser the CLI reference (docs/cli.md) is generated from: `forcechains.cli.build_parser`, made RST-safe.

sphinx-argparse reads descriptions and help strings as reStructuredText,
while ours are plain text for a terminal (``RawDescriptionHelpFormatter``):
an indented block of example commands, a ``|sigma3|``. This walks the real
parser (every subcommand, every option, nothing added or dropped) and only
changes how that text is marked up: each indented block becomes a literal
block, ``|`` and a ``*`` outside backquotes are escaped.
"""

from __future__ import annotations

import argparse
import re

from forcechains.cli import build_parser

_BACKQUOTED = re.compile(r"(`[^`]*`)")


def _inline(text: str) -> str:
    """Escape what RST would read as markup in running text, leaving backquoted parts as they are."""
    parts = _BACKQUOTED.split(text)
    return "".join(part if part.startswith("`") else part.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*")
                   for part in parts)


def rst_text(text: str | None) -> str | None:
    """`text` with its indented blocks as literal blocks and its running text escaped."""
    if not text:
        return text
    lines, in_block = [], False
    for line in text.splitlines():
        indented = bool(line.strip()) and line[:1] in (" ", "\t")
        if indented and not in_block:
            if lines and lines[-1].strip():
                lines.append("")
            lines += ["::", ""]
            in_block = True
        elif line.strip() and not indented and in_block:
            if lines[-1].strip():
                lines.append("")
            in_block = False
        lines.append(line if in_block else _inline(line))
    return "\n".join(lines)


def _clean(parser: argparse.ArgumentParser) -> None:
    parser.description = rst_text(parser.description)
    parser.epilog = rst_text(parser.epilog)
    for action in parser._actions:
        if isinstance(action.help, str) and action.help is not argparse.SUPPRESS:
            action.help = _inline(action.help)
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                choice.help = _inline(choice.help) if choice.help else choice.help
            for subparser in dict.fromkeys(action.choices.values()):
                _clean(subparser)


def parser() -> argparse.ArgumentParser:
    """`forcechains.cli.build_parser`, its texts marked up for RST."""
    built = build_parser()
    _clean(built)
    return built
