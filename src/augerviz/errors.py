"""The one exception type users see: a bad input, named, with the problem."""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad user input (a parameter, a file, a scenario). The message names the input and the
    problem in one line; the command line prints it and exits with code 2, no traceback."""
