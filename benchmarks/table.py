"""The rows of the benchmark table, their comparison with the previous commit's, and the Markdown.

A `Row` is one measurement: numeric samples (a median is shown, with the range of the samples),
or a text (which modules got imported, a fixed reference). Against the previous numbers
(``benchmarks/baseline.json``, a row per key) the change is the ratio this / previous, and a row
is a regression when it got worse by more than the noise threshold of its unit (`NOISE`, twice
that where either run has a single sample) and the samples of the two runs do not overlap: both
must hold, so that neither one slow sample nor a drift inside the noise raises the marker. A text
row regresses when it met its target before and does not now.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from statistics import median

NOISE = {"s": 0.25, "B": 0.10, "B/particle": 0.10, "x": 0.25, "M particles/s": 0.25}
"""Relative change beyond which a row may be a regression, by unit (benchmarks/README.md: how they were chosen)."""
REGRESSION = "**regression**"


@dataclass
class Row:
    """One measurement of the table.

    Attributes
    ----------
    key : str
        Stable name, the row's key in the baseline.
    label : str
        The measurement column.
    unit : str
        ``"s"``, ``"B"`` (shown in MB), ``"B/particle"``, ``"x"`` (a ratio), ``"M particles/s"``; empty for a
        text row.
    samples : list of float
        The measured values (one per fresh process, or per call).
    better : str
        ``"lower"`` or ``"higher"``.
    target : float or None
        Met when the median is below it (``better="lower"``) or at least it (``"higher"``).
    text : str or None
        The value of a text row.
    target_text : str
        A text row's wanted value (met when equal); empty: none.
    """

    key: str
    label: str
    unit: str = ""
    samples: list[float] = field(default_factory=list)
    better: str = "lower"
    target: float | None = None
    text: str | None = None
    target_text: str = ""

    @property
    def value(self) -> float:
        """The median of the samples."""
        return median(self.samples)

    def met(self) -> bool | None:
        """Whether the target is met; None without a target."""
        if self.text is not None:
            return self.text == self.target_text if self.target_text else None
        if self.target is None:
            return None
        return self.value < self.target if self.better == "lower" else self.value >= self.target

    def to_json(self) -> dict:
        """What the baseline keeps of the row."""
        if self.text is not None:
            return {"text": self.text, "met": self.met()}
        return {"value": self.value, "low": min(self.samples), "high": max(self.samples), "runs": len(self.samples),
                "unit": self.unit}

    def change(self, previous: dict | None) -> str:
        """The change against the previous run's `to_json` (with `REGRESSION` when it is one); empty without one."""
        if previous is None:
            return ""
        if self.text is not None:
            if previous.get("text") == self.text:
                return "same"
            return f"was: {previous.get('text')}" + (f" {REGRESSION}" if previous.get("met") and not self.met() else "")
        ratio = self.value / previous["value"] if previous["value"] else float("inf")
        worse = ratio if self.better == "lower" else 1 / ratio
        noise = NOISE[self.unit] * (2 if min(len(self.samples), previous["runs"]) == 1 else 1)
        apart = min(self.samples) > previous["high"] if self.better == "lower" else max(self.samples) < previous["low"]
        return f"{ratio:.2f}x" + (f" {REGRESSION}" if worse > 1 + noise and apart else "")


def number(value: float, unit: str, bare: bool = False) -> str:
    """`value` in `unit` for the table (bytes in MB), `bare`: without the unit."""
    if unit == "B":
        text, unit = f"{value / 1e6:.0f}", " MB"
    elif unit == "s":
        text, unit = f"{value:.3g}" if value < 100 else f"{value:.0f}", " s"
    elif unit == "x":
        text = f"{value:.3g}"
    elif unit == "M particles/s":
        text, unit = f"{value:.3g}", f" {unit}"
    else:
        text, unit = f"{value:.0f}", f" {unit}"
    return text if bare else text + unit


def shown(row: Row | dict, unit: str) -> str:
    """A row's value (a `Row` or a baseline entry), with the range of its samples when there were several."""
    data = row.to_json() if isinstance(row, Row) else row
    if "text" in data:
        return data["text"]
    text = number(data["value"], unit)
    if data["runs"] == 1:
        return text
    return f"{text} ({number(data['low'], unit, True)}-{number(data['high'], unit, True)}, n={data['runs']})"


def target(row: Row) -> str:
    """The target column."""
    if row.text is not None:
        return row.target_text
    if row.target is None:
        return ""
    return ("< " if row.better == "lower" else ">= ") + number(row.target, row.unit)


def markdown(sections: list[tuple[str, list[Row]]], previous: dict[str, dict]) -> list[str]:
    """The table's lines: measurement, this commit, previous, change, target, met?; a bold line heads each section."""
    lines = ["| measurement | this commit | previous | change | target | met? |", "|---|---|---|---|---|---|"]
    for title, rows in sections:
        lines.append(f"| **{title}** | | | | | |")
        for row in rows:
            before = previous.get(row.key)
            met = {True: "yes", False: "**no**", None: ""}[row.met()]
            lines.append(f"| {row.label} | {shown(row, row.unit)} | {'' if before is None else shown(before, row.unit)} "
                         f"| {row.change(before)} | {target(row)} | {met} |")
    return lines


def load_baseline(path: Path) -> dict:
    """The baseline file's content; an empty one when there is none."""
    return json.loads(path.read_text()) if path.exists() else {"rows": {}}


def save_baseline(path: Path, rows: list[Row], about: dict[str, str]) -> None:
    """Write `rows` (and `about`: commit, date, machine, load) as the next commit's baseline."""
    path.write_text(json.dumps({**about, "rows": {row.key: row.to_json() for row in rows}}, indent=1) + "\n")
