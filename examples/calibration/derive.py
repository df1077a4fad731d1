#!/usr/bin/python3
"""Derived calibration quantities of a run folder, added to its results.txt (by hand; the
drivers call cdem.post.derive themselves after the run):

    derive.py compression|tension|brazilian|bending OUTDIR
    derive.py --deck DECK OUTDIR        the kind of one of the project's decks

See tools/cdem/post/derive.py for the quantities of each kind.
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))

from cdem.errors import InputError, cli_error, install_warning_format  # noqa: E402
from cdem.post.derive import deck_kind, derive  # noqa: E402


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != (3 if argv[:1] == ["--deck"] else 2):
        return cli_error("derive.py", "usage: derive.py compression|tension|brazilian|"
                                      "bending OUTDIR")
    install_warning_format("derive.py")
    kind = argv[0]
    if len(argv) == 3 and argv[0] == "--deck":
        kind, argv = deck_kind(argv[1]), argv[1:]
        if kind is None:
            return cli_error("derive.py", "%s: not one of the project's decks" % argv[0])
    try:
        derive(kind, argv[1], log=lambda msg: print("derive.py: " + msg))
    except (InputError, OSError, KeyError, ValueError) as e:
        # nothing is written: the calibration sees the quantities missing
        return cli_error("derive.py", e if isinstance(e, InputError) else
                         "%s: %s" % (type(e).__name__, e))
    return 0


if __name__ == "__main__":
    sys.exit(main())
