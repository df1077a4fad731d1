"""Running the project's LAMMPS: find lmp, run a deck (under mpirun), follow it.

Every driver, test helper and benchmark runs LAMMPS through this module:

* :func:`find_lmp` -- ``$CDEM_LMP``, else ``CDEM_LMP:FILEPATH`` of
  ``build/CMakeCache.txt`` (tools/build.sh writes it); :class:`LmpNotFoundError`
  otherwise;
* :func:`lmp_command` -- ``[mpirun -np N <mpirun args>] <lmp> [-in deck] [-log F]
  [-screen F] [-var name value ...] [args]``;
* :func:`run` -- run a command (output into a file or captured), echo the
  ``progress:`` lines the decks print into their log while it runs, stop it on a
  timeout or Ctrl-C; returns a :class:`RunResult`;
* :func:`run_deck` -- both, in an output folder, with command.txt / stdout.txt /
  log.lammps there.

The shell scripts use the command line: ``PYTHONPATH=tools /usr/bin/python3 -m cdem.run
--find-lmp`` prints the lmp path, ``... -m cdem.run [--np N] [--log F] [--stdout F]
[--progress PREFIX] DECK -- <lmp arguments>`` runs a deck (exit code: lmp's).
"""
import argparse
import os
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from typing import List, Optional

from .errors import LmpNotFoundError, RunError

__all__ = ["ROOT", "MPI_ENV", "OVERSUBSCRIBE", "RunError", "RunTimeout", "RunResult",
           "LmpNotFoundError", "find_lmp", "mpi_env", "lmp_command", "run", "run_deck",
           "last_progress", "format_var", "quote", "main"]

#: the repository (tools/cdem/run.py -> ../..)
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: Open MPI refuses to run as root (containers, CI) without these
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
#: more ranks than cores (the test suite on small machines)
OVERSUBSCRIBE = ("--oversubscribe",)


class RunTimeout(RunError):
    """The run took longer than its timeout and was killed."""


def find_lmp(build_dir=None):
    """Path of the project's lmp: $CDEM_LMP, else build/CMakeCache.txt's CDEM_LMP.
    ``build_dir``: read that build folder's cache only (tools/build.sh)."""
    if build_dir is None:
        env = os.environ.get("CDEM_LMP")
        if env:
            return env
        build_dir = os.path.join(ROOT, "build")
    cache = os.path.join(build_dir, "CMakeCache.txt")
    try:
        with open(cache) as fh:
            for line in fh:
                if line.startswith("CDEM_LMP:FILEPATH="):
                    return line.split("=", 1)[1].strip()
    except OSError:
        pass
    raise LmpNotFoundError("no lmp: CDEM_LMP is not set and %s names none "
                           "(run bash tools/build.sh, or set CDEM_LMP)" % cache)


def mpi_env(extra=None):
    """os.environ + :data:`MPI_ENV` (+ ``extra``, values as strings)."""
    env = dict(os.environ, **MPI_ENV)
    env.update({k: str(v) for k, v in (extra or {}).items()})
    return env


def format_var(v):
    """A -var value: bools as 1/0, floats with 12 significant digits."""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return "%.12g" % v
    return str(v)


def lmp_command(deck=None, *, lmp=None, np=1, variables=None, log=None, screen=None,
                pre=(), args=(), mpirun="mpirun", mpirun_args=(), always_mpirun=True):
    """The argument list of one LAMMPS run.

    ``lmp`` (default :func:`find_lmp`) and ``mpirun`` may hold options
    ("/opt/lmp -sf omp"); ``mpirun`` None or "" runs lmp directly, as does
    ``np == 1`` with ``always_mpirun=False``.  ``pre`` go before ``-in`` (e.g.
    -nocite), ``args`` after the ``-var`` pairs of ``variables``."""
    cmd = []
    if mpirun and (always_mpirun or int(np) > 1):
        cmd += shlex.split(mpirun) + ["-np", str(int(np))] + list(mpirun_args)
    cmd += shlex.split(lmp or find_lmp()) + list(pre)
    if deck is not None:
        cmd += ["-in", deck]
    if log is not None:
        cmd += ["-log", log]
    if screen is not None:
        cmd += ["-screen", screen]
    for k, v in (variables or {}).items():
        cmd += ["-var", k, format_var(v)]
    return cmd + list(args)


def quote(cmd):
    """A command as one shell-quoted line."""
    return " ".join(shlex.quote(c) for c in cmd)


@dataclass
class RunResult:
    """What :func:`run` returns."""
    cmd: List[str]
    returncode: int
    wall_s: float
    cwd: Optional[str] = None
    output: Optional[str] = None          # stdout + stderr when captured
    stdout_path: Optional[str] = None     # where they went otherwise
    log_path: Optional[str] = None
    progress: List[str] = field(default_factory=list)   # progress lines seen

    @property
    def ok(self):
        return self.returncode == 0

    def tail(self, n=3000):
        """The last ``n`` characters of the run's output."""
        if self.output is not None:
            return self.output[-n:]
        if self.stdout_path and os.path.exists(self.stdout_path):
            with open(self.stdout_path, errors="replace") as fh:
                return fh.read()[-n:]
        return ""

    def check(self, what="LAMMPS"):
        """RunError (with the end of the output) unless the run succeeded; self."""
        if not self.ok:
            raise RunError("%s failed (%d) in %s:\n%s" % (what, self.returncode,
                                                           self.cwd or ".", self.tail()))
        return self


def last_progress(log):
    """The last ``progress:`` line of a log file (without the prefix), or None."""
    try:
        with open(log, "rb") as fh:
            fh.seek(0, 2)
            n = fh.tell()
            fh.seek(max(0, n - 20000))
            lines = fh.read().decode(errors="replace").splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        if line.startswith("progress:"):
            return line[len("progress: "):]
    return None


def run(cmd, *, cwd=None, stdout=None, capture=False, env=None, timeout=None, log=None,
        progress=None, every=10.0):
    """Run ``cmd``: its output into the file ``stdout`` (or captured with ``capture``, or
    inherited); with ``log`` and ``progress`` (a callable), ``progress(line)`` for each new
    ``progress:`` line of the log, checked every ``every`` seconds.  ``env``: extra
    variables over :func:`mpi_env`.  RunTimeout after ``timeout`` s (the run is killed);
    the exit code is in the result (see :meth:`RunResult.check`)."""
    full_env = mpi_env(env)
    t0 = time.time()
    res = RunResult(list(cmd), -1, 0.0, cwd=cwd, log_path=log,
                    stdout_path=os.path.abspath(stdout) if stdout else None)
    if capture:
        try:
            p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=full_env,
                               timeout=timeout)
        except subprocess.TimeoutExpired:
            raise RunTimeout("%s: timed out after %s s" % (cwd or ".", timeout)) from None
        res.returncode, res.output = p.returncode, p.stdout + p.stderr
        res.wall_s = time.time() - t0
        return res
    fh = open(stdout, "w") if stdout else None
    try:
        p = subprocess.Popen(cmd, cwd=cwd, env=full_env, stdout=fh,
                             stderr=subprocess.STDOUT if fh else None)
        try:
            while True:
                wait = every if (log and progress) else None
                if timeout is not None:
                    left = timeout - (time.time() - t0)
                    if left <= 0:
                        raise RunTimeout("%s: timed out after %s s" % (cwd or ".", timeout))
                    wait = left if wait is None else min(wait, left)
                try:
                    p.wait(timeout=wait)
                    break
                except subprocess.TimeoutExpired:
                    pass
                line = last_progress(log) if (log and progress) else None
                if line and (not res.progress or line != res.progress[-1]):
                    res.progress.append(line)
                    progress(line)
        except BaseException:        # timeout, Ctrl-C: do not leave the ranks running
            p.kill()
            p.wait()
            raise
    finally:
        if fh:
            fh.close()
    res.returncode = p.returncode
    res.wall_s = time.time() - t0
    return res


def run_deck(deck, workdir, *, np=1, variables=None, lmp=None, log="log.lammps",
             screen="none", stdout="stdout.txt", command_file="command.txt", args=(),
             pre=(), mpirun="mpirun", mpirun_args=(), always_mpirun=True, env=None,
             timeout=None, progress=None, every=10.0, cwd=None):
    """Run ``deck`` with output files in ``workdir`` (created): ``log`` (log.lammps),
    ``stdout`` (stdout.txt, None: inherited), ``command_file`` (the command, quoted;
    None: not written).  Relative names are in ``workdir``; so is the working directory
    unless ``cwd`` is given.  Returns the :class:`RunResult` (not checked)."""
    os.makedirs(workdir, exist_ok=True)

    def inside(name):
        return name if name is None or os.path.isabs(name) else os.path.join(workdir, name)
    log_path = inside(log) if log and log != "none" else None
    cmd = lmp_command(deck, lmp=lmp, np=np, variables=variables, log=log_path or log,
                      screen=screen, pre=pre, args=args, mpirun=mpirun,
                      mpirun_args=mpirun_args, always_mpirun=always_mpirun)
    if command_file:
        with open(inside(command_file), "w") as fh:
            fh.write(quote(cmd) + "\n")
    return run(cmd, cwd=cwd or workdir, stdout=inside(stdout) if stdout else None, env=env,
               timeout=timeout, log=log_path, progress=progress, every=every)


# ----------------------------------------------------------------------------- CLI
def main(argv=None):
    p = argparse.ArgumentParser(
        prog="python3 -m cdem.run",
        description="Find the project's lmp, or run a deck under mpirun and echo its "
                    "progress lines.  Arguments after -- go to lmp (e.g. -var name value).")
    p.add_argument("deck", nargs="?", help="LAMMPS input deck")
    p.add_argument("--find-lmp", action="store_true", help="print the lmp path and exit")
    p.add_argument("--build-dir", help="with --find-lmp: read this build folder's cache")
    p.add_argument("--np", type=int, default=1, help="MPI ranks (default 1, under mpirun)")
    p.add_argument("--log", default="log.lammps", help="LAMMPS log (default log.lammps)")
    p.add_argument("--stdout", help="file for lmp's stdout/stderr (default: inherited)")
    p.add_argument("--command-file", help="write the command (quoted) into this file")
    p.add_argument("--progress", metavar="PREFIX",
                   help="echo the command and the log's progress lines with this prefix")
    p.add_argument("--every", type=float, default=10.0, help="progress poll interval (s)")
    a, rest = p.parse_known_args(argv)
    if rest[:1] == ["--"]:
        rest = rest[1:]
    try:
        if a.find_lmp:
            print(find_lmp(a.build_dir))
            return 0
        if not a.deck:
            p.error("give a deck (or --find-lmp)")
        cmd = lmp_command(a.deck, np=a.np, log=a.log, screen="none" if a.stdout else None,
                          args=rest)
    except RunError as e:
        print("cdem.run: error: %s" % e, file=sys.stderr)
        return 1
    if a.command_file:
        with open(a.command_file, "w") as fh:
            fh.write(quote(cmd) + "\n")
    echo = None
    if a.progress is not None:
        print(a.progress + " ".join(cmd), flush=True)
        echo = lambda line: print(a.progress + line, flush=True)  # noqa: E731
    try:
        res = run(cmd, stdout=a.stdout, log=a.log, progress=echo, every=a.every)
    except KeyboardInterrupt:
        return 130
    return res.returncode


if __name__ == "__main__":
    sys.exit(main())
