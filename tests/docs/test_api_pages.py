"""Every public name has a page in the API reference (issue 24).

The pages are the autosummary lists of ``docs/api/*.md``: each entry under a
``.. currentmodule:: M`` is the generated page of ``M.entry``. Read from the
sources, so no build is needed.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import analysis
import analysis.io
import forcechains

API = Path(__file__).resolve().parents[2] / "docs" / "api"


def documented_names(folder: Path = API) -> set[str]:
    """The fully qualified names listed by the autosummary directives of `folder`'s pages."""
    names: set[str] = set()
    for page in sorted([*folder.glob("*.md"), *folder.glob("*.rst")]):
        module, in_list = None, False
        for line in page.read_text().splitlines():
            stripped = line.strip()
            if match := re.match(r"\.\. (?:current)?module:: (\S+)", stripped):
                module, in_list = match.group(1), False
            elif stripped.startswith(".. autosummary::"):
                in_list = True
            elif in_list and line.startswith("   ") and stripped and not stripped.startswith(":"):
                entry = stripped.lstrip("~")
                names.add(entry if module is None or entry.startswith(f"{module}.") else f"{module}.{entry}")
            elif in_list and stripped and not line.startswith(" "):
                in_list = False
    return names


PUBLIC = [f"forcechains.{name}" for name in forcechains.__all__] + [f"analysis.{name}" for name in analysis.__all__] \
    + [f"analysis.io.{name}" for name in analysis.io.__all__]


def test_the_reader_finds_the_lists():
    names = documented_names()
    assert "forcechains.find_force_chains" in names and "analysis.read_run" in names


@pytest.mark.parametrize("name", PUBLIC)
def test_public_name_has_a_page(name):
    assert name in documented_names(), (
        f"{name} is public (__all__) but has no page in the API reference: add it to an autosummary list "
        f"of docs/api/")


def test_a_missing_name_is_found(tmp_path):
    (tmp_path / "page.md").write_text("```{eval-rst}\n.. currentmodule:: analysis\n\n.. autosummary::\n"
                                      "   :toctree: generated\n\n   read_csv\n```\n\nText.\n")
    assert documented_names(tmp_path) == {"analysis.read_csv"}
