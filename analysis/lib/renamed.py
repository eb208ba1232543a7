"""Old keyword names of public functions, kept as aliases of the new ones (one name per thing)."""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import TypeVar

Function = TypeVar("Function", bound=Callable)


def renamed(**old_to_new: str) -> Callable[[Function], Function]:
    """A decorator: each old keyword (``old="new"``) is passed on as the new one, with a DeprecationWarning.

    Both at once is a TypeError naming the two. Positional calls are not touched.
    """
    def decorate(function: Function) -> Function:
        @functools.wraps(function)
        def with_old_names(*args, **kwargs):
            for old, new in old_to_new.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{function.__name__}() got {old!r} and {new!r}: {old!r} is the old name of "
                                        f"{new!r}, give one")
                    warnings.warn(f"{function.__name__}(): {old!r} is now called {new!r}", DeprecationWarning,
                                  stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            return function(*args, **kwargs)

        return with_old_names

    return decorate
