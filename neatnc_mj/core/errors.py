"""The base of every error the command line reports as one line (exit status 2)."""

from __future__ import annotations


class NeatncError(Exception):
    """A bad request or a bad file: unknown names, impossible options, malformed or untrusted
    files. Its message names the problem and how to fix it."""


class UserError(NeatncError):
    """A problem with the user's input (an option, an output path): one line, exit status 2."""
