"""Errors the user can act on. The CLI prints their message as one line and exits with 2."""

from __future__ import annotations

from collections.abc import Callable


class RobustAscentError(Exception):
    """Base of the errors that mean 'your input is wrong', never a bug."""

    def _render_traceback_(self) -> list[str]:
        """IPython shows this instead of a traceback: the one line the command prints."""
        return [f"{type(self).__name__}: {self}"]


class ConfigError(RobustAscentError):
    """A configuration file or value is invalid; the message names the field and the fix."""


class DesignError(RobustAscentError):
    """A design vector x = [t1, tf, theta1] (eq. 16) is impossible for the pitch program."""


class ExecutionError(RobustAscentError):
    """A worker failed while running a batch; the message names the failure (exit status 1)."""


class ArgumentError(ConfigError):
    """A study's argument is out of range. The message starts with the argument's name, and
    names any other argument it mentions as ``{name}``; the library words them as the
    arguments (``samples 1: must be within ...``), the command line as its flags
    (``worded(flag)``: ``--samples 1: ...``)."""

    def __init__(self, argument: str, rest: str, others: tuple[str, ...] = ()) -> None:
        self.argument = argument
        self.rest = rest
        self.others = others
        super().__init__(self.worded(lambda name: name))

    def __reduce__(self) -> tuple[type, tuple[str, str, tuple[str, ...]]]:
        return type(self), (self.argument, self.rest, self.others)  # pickles across processes

    def worded(self, word: Callable[[str], str]) -> str:
        """The message with each argument named by ``word(name)``."""
        rest = self.rest
        for name in self.others:
            rest = rest.replace("{" + name + "}", word(name))
        return word(self.argument) + ("" if rest.startswith(":") else " ") + rest
