"""Exceptions raised by passwmr, all under one base class."""


class PasswmrError(Exception):
    """Base class of every error passwmr raises on purpose."""


class InvalidInputError(PasswmrError, ValueError):
    """The input was wrong: the message names the column, the robot index and the value."""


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
