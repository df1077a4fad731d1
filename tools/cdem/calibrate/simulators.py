"""Simulators that run LAMMPS decks (through cdem.run) and read their results.txt."""
import itertools
import os
import threading
from concurrent.futures import ThreadPoolExecutor

from .. import run as lmprun
from ..errors import InputError
from ..post import derive
from .model import SimulationError, Simulator, read_results


class DeckSimulator(Simulator):
    """Run a LAMMPS deck once per call in its own scratch folder.

    Command: ``<mpirun> -np <np> <mpirun_args> <lmp> -in <deck> -log log.lammps
    -screen none -var <name> <value> ... -var <outdir_var> <rundir>``, run with
    the scratch folder ``<workdir>/<name>_NNNN`` as working directory.  Every
    entry of ``params`` and of ``vars`` (fixed deck variables) becomes a
    ``-var``; ``var_map`` renames parameters to the deck's variable names, and
    ``pass_params`` (list) restricts which parameters are passed.  After the
    run ``results.txt`` (``name value`` lines, SI units) is read from the
    scratch folder; its quantities are returned, prefixed with ``<name>.`` if
    ``prefix`` is true.  ``mpirun=None`` or ``''`` runs ``<lmp>`` directly.
    """

    def __init__(self, deck, lmp="lmp", np=2, mpirun="mpirun", mpirun_args=(),
                 vars=None, workdir="calibration_runs", name=None, results="results.txt",
                 outdir_var="outdir", var_map=None, pass_params=None, prefix=True,
                 timeout=None, env=None, screen=False, keep=True):
        self.deck = os.path.abspath(deck)
        self.lmp = lmp
        self.np = int(np)
        self.mpirun = mpirun
        self.mpirun_args = list(mpirun_args)
        self.vars = dict(vars or {})
        self.workdir = os.path.abspath(workdir)
        self.name = name or os.path.splitext(os.path.basename(deck))[0]
        self.results = results
        self.outdir_var = outdir_var
        self.var_map = dict(var_map or {})
        self.pass_params = None if pass_params is None else list(pass_params)
        self.prefix = prefix
        self.timeout = timeout
        self.env = env
        self.screen = screen
        self.keep = keep
        self._counter = itertools.count(1)
        self._lock = threading.Lock()

    def _rundir(self):
        with self._lock:
            while True:
                n = next(self._counter)
                d = os.path.join(self.workdir, "%s_%04d" % (self.name, n))
                if not os.path.exists(d):
                    os.makedirs(d)
                    return d

    def variables(self, params):
        out = dict(self.vars)
        for k, v in params.items():
            if self.pass_params is not None and k not in self.pass_params:
                continue
            out[self.var_map.get(k, k)] = v
        return out

    def command(self, params, rundir):
        v = self.variables(params)
        if self.outdir_var:
            v[self.outdir_var] = rundir
        return lmprun.lmp_command(self.deck, lmp=self.lmp, np=self.np, variables=v,
                                  log="log.lammps", screen=None if self.screen else "none",
                                  mpirun=self.mpirun, mpirun_args=self.mpirun_args)

    def describe(self, params):
        return lmprun.quote(self.command(params, os.path.join(self.workdir, self.name + "_NNNN")))

    def __call__(self, params):
        rundir = self._rundir()
        cmd = self.command(params, rundir)
        with open(os.path.join(rundir, "command.txt"), "w") as fh:
            fh.write(lmprun.quote(cmd) + "\n")
        try:
            res = lmprun.run(cmd, cwd=rundir, stdout=os.path.join(rundir, "stdout.txt"),
                             env=self.env, timeout=self.timeout)
        except lmprun.RunTimeout:
            raise SimulationError("%s: timed out after %s s" % (rundir, self.timeout)) from None
        res_path = os.path.join(rundir, self.results)
        if res.returncode != 0:
            raise SimulationError("%s: exit code %d (see stdout.txt, log.lammps)"
                                  % (rundir, res.returncode))
        if not os.path.exists(res_path):
            raise SimulationError("%s: no %s written" % (rundir, self.results))
        try:        # the derived quantities of the project's calibration decks
            derive.derive_deck(self.deck, rundir)
        except (InputError, OSError, KeyError, ValueError) as e:
            # the calibration sees the quantities missing
            print("[calibrate] %s: no derived quantities (%s)" % (rundir, e), flush=True)
        out = read_results(res_path)
        out["_wall_s"] = res.wall_s
        if self.prefix:
            return {"%s.%s" % (self.name, k): v for k, v in out.items()}
        return out


class MultiSimulator(Simulator):
    """Several simulators (e.g. one deck per test) called in turn; results merged."""

    def __init__(self, sims, jobs=1):
        self.sims = list(sims)
        self.jobs = int(jobs)

    def __call__(self, params):
        out = {}
        if self.jobs > 1 and len(self.sims) > 1:
            with ThreadPoolExecutor(self.jobs) as ex:
                for r in ex.map(lambda s: s(params), self.sims):
                    out.update(r)
        else:
            for s in self.sims:
                out.update(s(params))
        return out

    def describe(self, params):
        return "\n".join(s.describe(params) for s in self.sims)
