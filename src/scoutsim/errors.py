"""Exceptions raised for bad user input, so faces (CLI, server) can report them cleanly."""


class ScoutError(Exception):
    """A problem with user input or saved data; the message is meant for the user."""


class TemplateError(ScoutError):
    """A template failed validation; the message names the offending field."""


class WorkspaceError(ScoutError):
    """A workspace operation was refused (bad name, missing entry, existing entry)."""
