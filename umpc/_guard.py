"""The boundary of the public API: only :mod:`umpc.errors` types leave it.

Every public function and method of :mod:`umpc` is wrapped by :func:`public`: an argument
of the wrong type, shape or depth (``None`` for a path, a string for a count, a list nested
10,000 deep, a dict where a set is expected) is a :class:`~umpc.errors.BadInputError` naming
the call and what was wrong with it — never a raw ``TypeError``, ``ValueError``,
``AttributeError`` or ``RecursionError`` from deep inside numpy or pathlib. The original
exception stays attached (``__cause__``) for debugging.
"""

from __future__ import annotations

import contextvars
import functools
import inspect
from collections.abc import Callable
from typing import Any, TypeVar

from umpc_cli.errors import BadInputError, UmpcError

F = TypeVar("F", bound=Callable[..., Any])
#: Set by the command line (``umpc_cli.cli.app.main``): a command is one call of this API,
#: and an unexpected exception inside it stays what it is (``InternalError``, exit 3, as
#: before the commands went through the API), not a ``BadInputError`` about an argument.
PASS_THROUGH: contextvars.ContextVar[bool] = contextvars.ContextVar("umpc_guard_pass",
                                                                    default=False)
#: What a wrong argument raises in numpy, pathlib and attribute access.
ARGUMENT_ERRORS = (TypeError, ValueError, AttributeError, IndexError, KeyError, OverflowError)


def public(fn: F) -> F:
    """Wrap ``fn`` so that only :class:`UmpcError` subclasses escape it (unless
    :data:`PASS_THROUGH` is set: the command line's calls)."""
    name = f"umpc.{fn.__qualname__}"

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:  # noqa: ANN401
        try:
            return fn(*args, **kwargs)
        except UmpcError:
            raise
        except RecursionError:
            if PASS_THROUGH.get():
                raise
            raise BadInputError(f"{name}: an argument is nested too deeply") from None
        except ARGUMENT_ERRORS as exc:
            if PASS_THROUGH.get():
                raise
            try:
                why = str(exc)[:200]
            except RecursionError:
                why = "?"
            raise BadInputError(f"{name}: invalid argument ({type(exc).__name__}: {why})"
                                ) from exc

    return wrapper  # type: ignore[return-value]


def public_class(cls: type) -> type:
    """:func:`public` on every public method, class/static method, property and operator
    defined by ``cls`` (and ``__init__``, ``__call__``)."""
    for key, value in list(vars(cls).items()):
        if key.startswith("_") and key not in _DUNDERS:
            continue
        if isinstance(value, classmethod | staticmethod):
            setattr(cls, key, type(value)(public(value.__func__)))
        elif isinstance(value, property):
            setattr(cls, key, property(public(value.fget) if value.fget else None,
                                       value.fset, value.fdel, value.__doc__))
        elif inspect.isfunction(value):
            setattr(cls, key, public(value))
    return cls


_DUNDERS = frozenset({"__init__", "__call__", "__add__", "__radd__", "__sub__", "__mul__",
                      "__rmul__", "__and__", "__matmul__", "__rmatmul__", "__contains__"})
