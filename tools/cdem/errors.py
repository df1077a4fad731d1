"""Exceptions and warnings of the concrete-dem tools.

Library code (analysis, lammps_io, calibrate, ...) raises :class:`InputError`
for input it refuses (a bad value in a file, an option or a configuration),
with a message that names the bad value and where it is.  Only the
command-line layer (the ``main`` functions of ``tools/postprocess`` and
``tools/calibrate``) turns it into ``<tool>: error: <message>`` on stderr and
exit code 2 (:func:`cli_error`).

:class:`InputError` derives from ValueError, so existing ``except
ValueError`` code keeps working.  Recoverable problems (e.g. the last
snapshot of a dump still being written) are reported with
``warnings.warn(..., InputWarning)`` and skipped.
"""

import sys
import warnings

__all__ = ["InputError", "InputWarning", "cli_error", "install_warning_format"]

#: exit code of the tools for refused input
EXIT_INPUT = 2


class InputError(ValueError):
    """Input refused by a concrete-dem tool; the message names the bad value."""


class InputWarning(UserWarning):
    """Input partly skipped (e.g. an incomplete last dump snapshot)."""


def cli_error(prog, err, stream=None):
    """Print ``<prog>: error: <err>`` and return the exit code for refused input."""
    print("%s: error: %s" % (prog, err), file=stream or sys.stderr, flush=True)
    return EXIT_INPUT


def install_warning_format(prog):
    """Show warnings as ``<prog>: warning: <message>`` (no file/line noise), each
    distinct message once."""
    def fmt(message, category, filename, lineno, line=None):
        return "%s: warning: %s\n" % (prog, message)
    warnings.formatwarning = fmt
    warnings.simplefilter("default", InputWarning)
