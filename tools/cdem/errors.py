"""Exceptions and warnings of the concrete-dem tools.

Library code (cdem.generate, cdem.post, cdem.calibrate, cdem.run, ...) raises
:class:`InputError` for input it refuses (a bad value in a file, an option or a
configuration), with a message that names the bad value and where it is, and
:class:`RunError` when a simulation cannot be run or fails; it never calls
``sys.exit``.  Only the command-line layer (``tools/generate``,
``tools/postprocess``, ``tools/calibrate``, ``tools/run_beam.py``,
``examples/calibration/derive.py``) turns them into ``<tool>: error: <message>``
on stderr and exit code 2 for refused input (:func:`cli_error`).

:class:`InputError` derives from ValueError, so existing ``except
ValueError`` code keeps working.  Recoverable problems (e.g. the last
snapshot of a dump still being written) are reported with
``warnings.warn(..., InputWarning)`` and skipped.
"""

import sys
import warnings

__all__ = ["CdemError", "InputError", "InputWarning", "RunError", "LmpNotFoundError",
           "cli_error", "install_warning_format"]

#: exit code of the tools for refused input
EXIT_INPUT = 2


class CdemError(Exception):
    """Base of the concrete-dem tools' exceptions."""


class InputError(CdemError, ValueError):
    """Input refused by a concrete-dem tool; the message names the bad value."""


class RunError(CdemError, RuntimeError):
    """A LAMMPS run could not be started or failed (exit code, missing output)."""


class LmpNotFoundError(RunError):
    """The project's lmp is neither in $CDEM_LMP nor in build/CMakeCache.txt."""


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
