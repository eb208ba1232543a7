"""The README is the door to the documentation site, not the site itself (issue 24)."""

from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"
LIMIT = 150


def test_readme_is_short():
    lines = README.read_text().splitlines()
    assert len(lines) < LIMIT, f"README.md has {len(lines)} lines; keep it under {LIMIT} and move the rest to docs/"
