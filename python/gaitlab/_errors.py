"""Exceptions of gaitlab: the errors the ``gaitlab`` command reports, as Python classes.

The message of every exception is exactly what the command prints after ``gaitlab: error: ``;
``exit_code`` is the exit code the command would use (2: bad input, 3: no gait / the walker
fell).
"""

from __future__ import annotations


class GaitlabError(Exception):
    """Base class of the errors gaitlab raises.

    Attributes:
        exit_code: the exit code the ``gaitlab`` command would use for this error.
        kind: a short classification (``"spec"``, ``"parameter"``, ``"no_gait"``, ``"fell"``,
            ``"simulation"``, ``"no_gait_section"``, ``"io"``, ``"panic"``).
        reason: for :class:`NoGaitError`, why no gait was found (the inner message).
    """

    def __init__(
        self,
        message: str,
        *,
        exit_code: int = 1,
        reason: str | None = None,
        kind: str = "other",
    ) -> None:
        super().__init__(message)
        self.message = message
        self.exit_code = exit_code
        self.reason = reason
        self.kind = kind

    def __str__(self) -> str:
        return self.message


class SpecError(GaitlabError, ValueError):
    """Bad input other than a parameter value: unknown model, malformed ``vary``/``grid``/
    ``shard``, unknown method or search, a spec file that differs from the compiled one
    (exit code 2)."""


class ParameterError(GaitlabError, ValueError):
    """An unknown parameter, a value that is not a number or has the wrong unit, or values the
    spec's checks reject (negative masses, radii larger than the leg; exit code 2)."""


class NoGaitError(GaitlabError, RuntimeError):
    """No periodic gait was found or the walker fell (exit code 3). ``reason`` says why."""


class GaitlabIOError(GaitlabError, OSError):
    """A file could not be read or written (exit code 2)."""


__all__ = ["GaitlabError", "SpecError", "ParameterError", "NoGaitError", "GaitlabIOError"]
