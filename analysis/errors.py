"""The one exception type for bad input, shared by every reader and check."""

from __future__ import annotations


class InputError(ValueError):
    """Input that cannot be analysed: a missing column, a NaN, an unknown id...

    The message names the file (or the array), the row and the problem, so
    that the command line can print it as it is and exit with status 2.
    """
