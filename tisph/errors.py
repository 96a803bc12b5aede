"""The library's bad-input error."""


class BadInput(ValueError):
    """An invalid value (an option, a parameter, a path) named in a one-line message; the command
    line prints it as ``error: ...`` and exits with status 2 (:mod:`tisph.apps._errors`)."""
