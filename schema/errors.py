"""Errors that reach the user as one clear line: where, and what is wrong."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Problem:
    """One problem found while validating input: a place (file, row or line, field) and a message."""

    where: str
    message: str

    def __str__(self) -> str:
        return f"{self.where}: {self.message}" if self.where else self.message


class WayframeError(Exception):
    """A user-facing error. The CLI prints `str(error)` on one line and exits non-zero."""


class FrameError(WayframeError, ValueError):
    """A string that is not one of the 18 valid action frames."""


class BIOError(WayframeError, ValueError):
    """A tag sequence that is not well-formed IOB2."""


class ValidationError(WayframeError):
    """Input with one or more problems; carries every problem, not just the first."""

    def __init__(self, problems: list[Problem] | tuple[Problem, ...], summary: str = "") -> None:
        self.problems: tuple[Problem, ...] = tuple(problems)
        first = str(self.problems[0]) if self.problems else "invalid input"
        more = f" (and {len(self.problems) - 1} more problem(s))" if len(self.problems) > 1 else ""
        super().__init__(f"{summary}{': ' if summary else ''}{first}{more}")


class WriteError(WayframeError, OSError):
    """A write that failed (a full disk, a read-only folder) reported as one line naming the file;
    still an OSError for callers that handle those."""
