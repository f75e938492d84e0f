"""Exceptions raised for user mistakes.

Every exception here subclasses a built-in (``ValueError``) so that callers can
catch it without importing gustwing; the command line turns it into one
``error:`` line and exit code 2.
"""

from __future__ import annotations

__all__ = ["GustwingError", "ModelError", "CausalityError", "InputError"]


#: What ``str.splitlines`` breaks lines at, written as escapes instead.
_LINE_BREAKS = str.maketrans({c: repr(c)[1:-1] for c in "\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"})


class GustwingError(ValueError):
    """Base class of every user-facing error of gustwing.

    Parameters
    ----------
    message : str
        What is wrong: the element, bond, key or parameter at fault, what was
        expected and what was found.
    source : str, optional
        The file (or model name) the mistake is in; prefixed to the message.
    """

    def __init__(self, message: str, source: str | None = None) -> None:
        # one line whatever a model file's names or strings hold (a key "a\nb")
        message = str(message).translate(_LINE_BREAKS)
        source = None if source is None else str(source).translate(_LINE_BREAKS)
        self.source = source
        self.detail = message
        super().__init__(f"{source}: {message}" if source else message)

    def with_source(self, source: str) -> GustwingError:
        """Return a copy of this error that names ``source`` (a file)."""
        if self.source:
            return self
        err = type(self)(self.detail, source)
        return err


class ModelError(GustwingError):
    """A model is malformed: unknown kind, bad value, dangling bond, ..."""


class CausalityError(ModelError):
    """Causality cannot be assigned, or the model needs what is not supported."""


class InputError(GustwingError):
    """An input signal specification or a command-line argument is malformed."""
