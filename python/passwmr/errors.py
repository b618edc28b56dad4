"""Exceptions raised by passwmr, all under one base class."""


class PasswmrError(Exception):
    """Base class of every error passwmr raises on purpose."""


class InvalidInputError(PasswmrError, ValueError):
    """The input was wrong: the message names the column, the robot index and the value."""
