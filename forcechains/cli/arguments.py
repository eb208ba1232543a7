"""Argument types the subcommand parsers share."""

from __future__ import annotations

import argparse
import math


def positive_numbers(text: str) -> tuple[float, ...]:
    """Parse a comma-separated list of positive finite numbers."""
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive numbers, got {text!r}")
    return values


def number_between(text: str, low: float, high: float, unit: str = "") -> float:
    """Parse a number in [low, high] (`unit`, e.g. " degrees", for the message)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(f"must be between {low:g} and {high:g}{unit}, got {text}")
    return value
