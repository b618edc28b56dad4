"""Exceptions raised by passwmr, all under one base class."""


class PasswmrError(Exception):
    """Base class of every error passwmr raises on purpose."""


class InvalidInputError(PasswmrError, ValueError):
    """The input was wrong: the message names the column, the robot index and the value.

    Code that must know what failed reads the attributes, never the message: `column` (the
    column or setting), `row` (the robot's index as the message's brackets give it: in the batch,
    the sweep's robot id, or the robot's place in its team; None for a setting), `value` and
    `reason`. The core's refusals set all four; refusals without one column leave them None.
    """

    def __init__(self, message: str, *, column: str | None = None, row: int | None = None,
                 value: object = None, reason: str | None = None) -> None:  # fmt: skip
        super().__init__(message)
        self.column, self.row, self.value, self.reason = column, row, value, reason


def value_text(value: object) -> str:
    """A refused value as the messages print it: shortest, without a trailing .0."""
    if isinstance(value, float):  # as the core prints them: -1, 0.5, NaN, inf
        text = "NaN" if value != value else repr(value)
        return text[:-2] if text.endswith(".0") else text
    return str(value)


class OutputTooLargeError(PasswmrError, MemoryError):
    """A run's output would not fit in the memory available; the message gives the estimate."""


class SweepLockedError(PasswmrError):
    """Another run holds the sweep directory; the message names its process and host."""


class DamagedFileError(PasswmrError):
    """A file of a sweep directory cannot be read or does not match what was written; the message
    names the file."""


def compact_numbers(text: str) -> str:
    """`text` with every number of more than 17 digits written shortest (the core prints 1e308 as
    its 309 digits, 1e-300 as 300 zeros and a 1)."""
    import re

    return re.sub(r"-?\d{18,}(?:\.\d*)?|-?\d+\.\d{18,}", lambda m: repr(float(m[0])), text)
