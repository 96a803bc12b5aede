"""The command line's exit statuses, its bad-input error and its argument parser, shared by the
scenes, the tools and the window."""

import argparse

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 1
EXIT_OUTPUT = 3  # an output could not be written (a full disk, a path that is not writable)
EXIT_INTERRUPTED = 130


class BadInput(ValueError):
    """Raised for any invalid command-line value; becomes a one-line error and exit status 2."""


class OneLineParser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump): a bad argument raises BadInput (exit status 2)."""

    def error(self, message):
        raise BadInput(message)
