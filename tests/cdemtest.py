"""Helpers for the LAMMPS-level tests: run our lmp on a deck, read its output.

Environment (set by ctest, see tests/CMakeLists.txt):
  CDEM_LMP   path of the project's lmp
  CDEM_ROOT  repository root
"""
import atexit
import os
import shutil
import sys
import tempfile
import unittest

import numpy as np

ROOT = os.environ.get("CDEM_ROOT", os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))
if os.path.join(ROOT, "tools") not in sys.path:
    sys.path.insert(0, os.path.join(ROOT, "tools"))
from cdem import run as lmprun  # noqa: E402

try:
    LMP = lmprun.find_lmp()
except lmprun.LmpNotFoundError:
    LMP = "lmp"
MPIRUN = shutil.which("mpirun") or "mpirun"


class LammpsError(RuntimeError):
    pass


# the first lines of every 2D test deck (SI units, bonded disks, bonds stored per atom pair)
DECK_2D = """units si
dimension 2
boundary f f p
newton on off
atom_style bpm/sphere
atom_modify map array
"""


def scratch_dir(prefix):
    """A scratch folder shared by the tests of one process (specimens made once), under
    CDEM_TEST_TMP or the system's; removed when the process ends unless CDEM_KEEP is set."""
    d = tempfile.mkdtemp(prefix=prefix, dir=os.environ.get("CDEM_TEST_TMP", tempfile.gettempdir()))
    if not os.environ.get("CDEM_KEEP"):
        atexit.register(shutil.rmtree, d, True)
    return d


def run(deck, workdir, np_=1, variables=None, expect_error=False, timeout=600):
    """Write `deck` (a string) into workdir/in.test and run it. Returns the log text.
    With expect_error, returns the text of the LAMMPS error instead and fails if none."""
    os.makedirs(workdir, exist_ok=True)
    path = os.path.join(workdir, "in.test")
    with open(path, "w") as f:
        f.write(deck)
    cmd = lmprun.lmp_command("in.test", lmp=LMP, np=np_, pre=["-nocite"], log="log.lammps",
                             variables={k: str(v) for k, v in (variables or {}).items()},
                             mpirun=MPIRUN, mpirun_args=lmprun.OVERSUBSCRIBE,
                             always_mpirun=False)
    p = lmprun.run(cmd, cwd=workdir, capture=True, timeout=timeout)
    out = p.output
    if expect_error:
        if p.returncode == 0 and "ERROR" not in out:
            raise AssertionError("expected a LAMMPS error, run succeeded:\n" + out[-2000:])
        lines = [l for l in out.splitlines() if "ERROR" in l]
        return "\n".join(lines) if lines else out
    if p.returncode != 0 or "ERROR" in out:
        raise LammpsError("lmp failed (%d):\n%s" % (p.returncode, out[-4000:]))
    return out


def read_table(path):
    """Whitespace table with a '# name ...' header line (fix print with title)."""
    with open(path) as f:
        header = f.readline().lstrip("#").split()
    data = np.loadtxt(path, comments="#", ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def read_dump_local(path):
    """All snapshots of a LAMMPS dump local, concatenated: dict of column arrays."""
    cols, rows = None, []
    with open(path) as f:
        lines = f.read().splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: NUMBER OF"):
            n = int(lines[i + 1])
            i += 2
            while not lines[i].startswith("ITEM: ENTRIES") and not lines[i].startswith("ITEM: ATOMS"):
                i += 1
            cols = lines[i].split()[2:]
            rows += [list(map(float, l.split())) for l in lines[i + 1:i + 1 + n]]
            i += 1 + n
        else:
            i += 1
    if cols is None:
        return {}
    arr = np.array(rows).reshape(-1, len(cols))
    return {c: arr[:, k] for k, c in enumerate(cols)}


class LammpsTestCase(unittest.TestCase):
    """Gives each test a scratch folder under the build tree (kept on failure)."""

    def setUp(self):
        base = os.environ.get("CDEM_TEST_TMP", tempfile.gettempdir())
        self.work = tempfile.mkdtemp(prefix="cdem_%s_" % self._testMethodName, dir=base)

    def tearDown(self):
        outcome = getattr(self, "_outcome", None)
        ok = True
        if outcome is not None and hasattr(outcome, "result"):
            res = outcome.result
            ok = not any(t is self for t, _ in res.errors + res.failures)
        if ok:
            shutil.rmtree(self.work, ignore_errors=True)


def thermo_rows(log, ncols):
    """Rows of `ncols` numbers from the thermo output in a log text."""
    rows = []
    for line in log.splitlines():
        p = line.split()
        if len(p) != ncols:
            continue
        try:
            rows.append([float(x) for x in p])
        except ValueError:
            continue
    return np.array(rows)
