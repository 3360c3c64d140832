"""Errors the user can fix: the command line prints them as one line and exits with status 2."""


class BadInput(Exception):
    """Input the user can fix (a bus spec, an option); the message says what was expected."""
