"""Result arrays that cannot be changed by accident: both result types (`ForceChains`, `ChainTracks`) hand them out so."""

from __future__ import annotations

from typing import TypeVar

import numpy as np

Value = TypeVar("Value", np.ndarray, dict)


def read_only(value: Value) -> Value:
    """Non-writeable views of `value` (an array, or a dict of arrays): the arrays they view stay writeable.

    A caller's array handed into a result (a snapshot's ids, say) is not frozen
    behind the caller's back; writing into the result's view raises
    ``ValueError: assignment destination is read-only``.
    """
    if isinstance(value, dict):
        return {name: read_only(array) for name, array in value.items()}
    view = value.view()
    view.flags.writeable = False
    return view
