"""The CLI page is generated from the real parser: every subcommand and option, only its text marked up (issue 24)."""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path

from forcechains.cli import SUBCOMMANDS, build_parser

MODULE = Path(__file__).resolve().parents[2] / "docs" / "_ext" / "cli_reference.py"


def _cli_reference():
    spec = importlib.util.spec_from_file_location("cli_reference", MODULE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _options(parser: argparse.ArgumentParser) -> dict[str, set[str]]:
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {name: {s for a in sub._actions for s in (a.option_strings or [a.dest])}
            for name, sub in subparsers.choices.items()}


def test_the_page_has_every_subcommand_and_option():
    page, real = _options(_cli_reference().parser()), _options(build_parser())
    assert page == real
    assert set(page) == {module.NAME for module in SUBCOMMANDS}


def test_every_option_has_help():
    for name, sub in next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)).choices.items():
        missing = [a.option_strings[0] for a in sub._actions if a.option_strings and not a.help]
        assert not missing, f"forcechains {name}: options without help: {missing}"


def test_indented_examples_become_literal_blocks():
    text = _cli_reference().rst_text("Run it so:\n    forcechains analyze RUN\n        [--workers 2]\nThen |sigma3| *.")
    assert text == "Run it so:\n\n::\n\n    forcechains analyze RUN\n        [--workers 2]\n\nThen \\|sigma3\\| \\*."
