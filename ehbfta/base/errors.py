"""The one exception type a command turns into a one-line message and exit code 2."""


class UserError(Exception):
    """Bad input or an unusable environment: the message is one line for the user."""
