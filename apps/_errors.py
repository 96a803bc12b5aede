"""The command line's exit statuses and its argument parser, shared by the scenes' command line
(:mod:`tisph.apps._cli`, :mod:`tisph.apps._execute`) and the tools (bad input raises
:class:`tisph.errors.BadInput`)."""

import argparse

from tisph.errors import BadInput

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 1
EXIT_OUTPUT = 3  # an output could not be written (a full disk, a path that is not writable)
EXIT_INTERRUPTED = 130


class OneLineParser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump): a bad argument raises BadInput (exit status 2)."""

    def error(self, message):
        raise BadInput(message)
