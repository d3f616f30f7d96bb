"""Renamed arguments and attributes that keep working for a while, with a
DeprecationWarning that names the new name.

It sits at the bottom layer (beside :mod:`femhotspot.errors`) so that any module may
use it; :mod:`femhotspot._compat` keeps the old module paths.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import TypeVar

F = TypeVar("F", bound=Callable)

__all__ = ["renamed_argument", "renamed_attribute"]


def renamed_argument(old: str, new: str) -> Callable[[F], F]:
    """Keep a renamed keyword argument working for a while: ``f(old=x)`` is ``f(new=x)``
    with a DeprecationWarning that names both.

    The grain's enthalpy in kelvin units, H / Cv, was called ``u``, the name the bulk
    uses for the particle velocity; it is ``theta`` now.  Positional calls never saw
    the name and are unaffected; the wrapper costs one dictionary test per call.
    """

    def decorate(f: F) -> F:
        @functools.wraps(f)
        def wrapper(*args, **kwargs):
            if kwargs and old in kwargs:
                if new in kwargs:
                    raise TypeError(f"{f.__qualname__}() got both {old!r} (the old name) "
                                    f"and {new!r}; pass {new!r} only")
                warnings.warn(f"{f.__qualname__}({old}=...) is deprecated: the argument "
                              f"is called {new!r} now", DeprecationWarning, stacklevel=2)
                kwargs[new] = kwargs.pop(old)
            return f(*args, **kwargs)

        return wrapper  # type: ignore[return-value]

    return decorate


def renamed_attribute(old: str, new: str, what: str) -> property:
    """A read-only property ``old`` that returns ``new`` with a DeprecationWarning."""

    def getter(self):
        warnings.warn(f"{type(self).__name__}.{old} is deprecated: it is called "
                      f"{new!r} now ({what})", DeprecationWarning, stacklevel=2)
        return getattr(self, new)

    return property(getter, doc=f"Deprecated name of :attr:`{new}`.")
