"""The command line's exit statuses and its bad-input error, shared by the runner and the window."""

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 1
EXIT_INTERRUPTED = 130


class BadInput(ValueError):
    """Raised for any invalid command-line value; becomes a one-line error and exit status 2."""
