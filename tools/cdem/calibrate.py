"""Inverse calibration of micro-parameters by Levenberg-Marquardt (doc/theory/parameters.md#calibration-method).

The vector of micro-parameters x is adjusted so that simulated macroscopic
quantities (strength, modulus, Poisson's ratio, splitting strength, bending
force, ...) match targets.  Residuals are relative, r_i = w_i (sim_i -
target_i) / target_i, and are minimised with
``scipy.optimize.least_squares(method='lm')`` (MINPACK lmder: damped
Gauss-Newton).  The Jacobian is a forward finite difference in which each
column is one simulation run with one parameter changed by a relative step
(default 5 %), supplied to least_squares as a callable so the step is
controlled here (DEM results are noisy: MINPACK's default step ~1e-8 would
measure noise).

'lm' has no bounds; parameters are optimised in transformed coordinates u:

* ``scale='log'``: u = ln(p / p_start) (positive parameters), or, with
  bounds, ln p = ln lo + (ln hi - ln lo) / (1 + exp(-u)) (logistic);
* ``scale='linear'``: u = (p - p_start) / |p_start|, or, with bounds,
  p = lo + (hi - lo) / (1 + exp(-u)).

A :class:`Simulator` is any callable ``params dict -> dict of quantities``;
:class:`DeckSimulator` runs a LAMMPS deck through ``mpirun -np N <lmp> -in
<deck> -var name value ...`` in a fresh scratch folder and reads the
``results.txt`` (``name value`` lines) the deck writes.

Starting stiffnesses come from the elasticity of a regular 2D hexagonal
lattice (:func:`hexagonal_lattice_stiffness`).  Phases (mortar, aggregate
with ITZ tied to the mortar, ITZ of other concretes) are described in a JSON
driver configuration, see ``doc/tools/calibration.md`` and
``tools/cdem/calibration_default.json``.
"""

import ast
import csv
import difflib
import glob
import importlib.util
import itertools
import json
import math
import os
import re
import shlex
import subprocess
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.optimize import least_squares

from .errors import InputError
from .lammps_io import read_keyvalue

__all__ = ["hexagonal_lattice_stiffness", "lattice_elastic_constants", "Parameter",
           "Target", "Simulator", "FunctionSimulator", "DeckSimulator",
           "MultiSimulator", "calibrate", "load_targets_csv", "UNIT_FACTORS",
           "read_results", "evaluate_expressions", "load_config", "validate_config",
           "declared_results", "material_variables", "run_config"]

# ----------------------------------------------------------------------------
# starting values
# ----------------------------------------------------------------------------


def hexagonal_lattice_stiffness(E, nu, thickness=1.0):
    """Contact stiffnesses of a regular 2D hexagonal lattice with modulus E, nu.

    k_n = E t / (sqrt(3) (1 - nu)),  k_s = E t (1 - 3 nu) / (sqrt(3) (1 - nu^2))
    (doc/theory/parameters.md#calibration-method; plane stress, t = model thickness, 1 m by default so k in N/m
    per metre of thickness).  k_s < 0 for nu > 1/3: a hexagonal lattice
    cannot have a larger Poisson's ratio.  Returns (k_n, k_s, k_n/k_s).
    """
    if not -1.0 < nu < 1.0 / 3.0:
        raise InputError("hexagonal lattice needs -1 < nu < 1/3 (got %g)" % nu)
    kn = E * thickness / (math.sqrt(3.0) * (1.0 - nu))
    ks = E * thickness * (1.0 - 3.0 * nu) / (math.sqrt(3.0) * (1.0 - nu ** 2))
    return kn, ks, kn / ks


def lattice_elastic_constants(kn, ks, thickness=1.0):
    """Inverse of :func:`hexagonal_lattice_stiffness`: (E, nu).

    nu = (k_n - k_s) / (3 k_n + k_s),  E = sqrt(3) k_n (1 - nu) / t.
    """
    nu = (kn - ks) / (3.0 * kn + ks)
    return math.sqrt(3.0) * kn * (1.0 - nu) / thickness, nu


# ----------------------------------------------------------------------------
# parameters, targets
# ----------------------------------------------------------------------------


def _logistic(u):
    return 1.0 / (1.0 + math.exp(-u)) if u > -700 else 0.0


def _logit(f):
    return math.log(f / (1.0 - f))


class Parameter:
    """One optimised micro-parameter and its transformation to u space.

    ``step``: relative finite-difference step of the parameter (0.05 = 5 %)
    for log-scaled and linear parameters alike (for linear ones relative to
    |p_start| when p is 0).
    """

    def __init__(self, name, initial, lower=None, upper=None, scale="log", step=0.05):
        self.name = name
        self.initial = float(initial)
        self.lower = None if lower is None else float(lower)
        self.upper = None if upper is None else float(upper)
        self.scale = scale
        self.step = float(step)
        if scale not in ("log", "linear"):
            raise InputError("%s: scale must be log or linear" % name)
        if scale == "log" and self.initial <= 0:
            raise InputError("%s: a log-scaled parameter must be positive" % name)
        if (self.lower is None) != (self.upper is None):
            raise InputError("%s: give both bounds or none" % name)
        if self.bounded:
            if not self.lower < self.upper:
                raise InputError("%s: lower bound must be below upper bound" % name)
            if scale == "log" and self.lower <= 0:
                raise InputError("%s: log scale needs a positive lower bound" % name)
            if not self.lower < self.initial < self.upper:
                raise InputError("%s: initial %g outside (%g, %g)"
                                 % (name, self.initial, self.lower, self.upper))
        self.ref = abs(self.initial) if self.initial != 0 else 1.0

    @property
    def bounded(self):
        return self.lower is not None

    def _w(self, p):
        return math.log(p) if self.scale == "log" else p

    def _wb(self):
        return self._w(self.lower), self._w(self.upper)

    def to_internal(self, p):
        if self.bounded:
            lo, hi = self._wb()
            f = (self._w(p) - lo) / (hi - lo)
            f = min(max(f, 1e-12), 1 - 1e-12)
            return _logit(f)
        if self.scale == "log":
            return math.log(p / self.initial)
        return (p - self.initial) / self.ref

    def from_internal(self, u):
        if self.bounded:
            lo, hi = self._wb()
            w = lo + (hi - lo) * _logistic(u)
            p = math.exp(w) if self.scale == "log" else w
            return min(max(p, self.lower), self.upper)
        if self.scale == "log":
            return self.initial * math.exp(u)
        return self.initial + self.ref * u

    def internal_step(self, u):
        """u increment that changes the parameter by about ``step`` (relative)."""
        p = self.from_internal(u)
        if self.scale == "log":
            dw = math.log1p(self.step)           # change of ln p
        else:
            dw = self.step * (abs(p) if p != 0 else self.ref)
        if self.bounded:
            lo, hi = self._wb()
            s = _logistic(u)
            dwdu = (hi - lo) * s * (1 - s)
            h = dw / max(dwdu, 1e-300)
            # step towards the interior when close to a bound
            return -h if s > 0.5 else h
        return dw if self.scale == "log" else dw / self.ref

    def as_dict(self):
        return {"name": self.name, "initial": self.initial, "lower": self.lower,
                "upper": self.upper, "scale": self.scale, "step": self.step}


class Target:
    """A measured macroscopic value ``value`` of quantity ``key`` (SI units)."""

    def __init__(self, key, value, weight=1.0, sd=None, source=None):
        self.key = key
        self.value = float(value)
        self.weight = float(weight)
        self.sd = None if sd is None else float(sd)
        self.source = source
        if self.value == 0:
            raise InputError("target %s is zero: relative residual undefined" % key)

    def residual(self, sim):
        return self.weight * (sim - self.value) / self.value

    def as_dict(self):
        return {"key": self.key, "value": self.value, "weight": self.weight,
                "sd": self.sd, "source": self.source}


#: unit of calibration_targets.csv -> SI factor
UNIT_FACTORS = {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "N": 1.0, "kN": 1e3,
                "m": 1.0, "mm": 1e-3, "um": 1e-6, "-": 1.0, "": 1.0, "J": 1.0,
                "N/m": 1.0}


def load_targets_csv(path, column="lab_mean"):
    """calibration_targets.csv -> {(material, test, quantity): dict} in SI units.

    Columns: material,test,quantity,unit,lab_mean,lab_sd,study_model.
    Each dict has value (from ``column``), sd, unit factor and the raw row.
    """
    out = {}
    with open(path, newline="") as fh:
        rd = csv.DictReader(fh)
        need = ["material", "test", "quantity", "unit", column]
        lacking = [k for k in need if k not in (rd.fieldnames or [])]
        if lacking:
            raise InputError("%s: targets CSV lacks the column(s) %s (has: %s)" % (
                path, ", ".join(lacking), ", ".join(rd.fieldnames or []) or "nothing"))
        for i, row in enumerate(rd):
            f = UNIT_FACTORS.get((row["unit"] or "").strip())
            if f is None:
                raise InputError("%s: row %d: unknown unit %r" % (path, i + 2, row["unit"]))
            val = (row.get(column) or "").strip()
            sd = (row.get("lab_sd") or "").strip()
            try:
                v = float(val) * f if val else None
                e = float(sd) * f if sd else None
            except ValueError:
                raise InputError("%s: row %d: %s %r / lab_sd %r is not a number"
                                 % (path, i + 2, column, val, sd)) from None
            if v is not None and not math.isfinite(v):
                raise InputError("%s: row %d: %s %r is not finite" % (path, i + 2, column, val))
            out[(row["material"].strip(), row["test"].strip(), row["quantity"].strip())] = {
                "value": v, "sd": e, "factor": f, "row": row}
    return out


def read_results(path):
    """``results.txt`` written by a deck: ``name value`` lines -> {name: float}.

    Non-numeric values are dropped; ``#`` comments are allowed.
    """
    out = {}
    for k, v in read_keyvalue(path).items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            out[k] = float(v)
    return out


_SAFE = {k: getattr(math, k) for k in ("sqrt", "exp", "log", "log10", "pi", "sin", "cos",
                                        "tan", "atan", "pow")}
_SAFE.update({"min": min, "max": max, "abs": abs})


def evaluate_expressions(exprs, namespace):
    """Evaluate ``{name: expression}`` in order, each seeing the earlier ones.

    Expressions are Python arithmetic over the names in ``namespace`` and the
    math functions sqrt, exp, log, log10, pi, sin, cos, tan, atan, pow, min,
    max, abs (no builtins).  Numbers pass through.  Returns a new dict.
    """
    ns = dict(namespace)
    out = {}
    for name, ex in exprs.items():
        if isinstance(ex, str):
            try:
                val = eval(ex, {"__builtins__": {}}, dict(_SAFE, **ns))  # noqa: S307
            except NameError as e:
                raise InputError("%s = %r: %s (not a parameter, fixed or derived value "
                                 "in scope)" % (name, ex, e)) from None
            except (SyntaxError, TypeError, ValueError, ZeroDivisionError,
                    OverflowError) as e:
                raise InputError("%s = %r: cannot evaluate (%s: %s)"
                                 % (name, ex, type(e).__name__, e)) from None
        else:
            val = ex
        ns[name] = val
        out[name] = val
    return out


# ----------------------------------------------------------------------------
# simulators
# ----------------------------------------------------------------------------


class SimulationError(RuntimeError):
    pass


class Simulator:
    """Interface: ``sim(params) -> {quantity: value}`` (SI units).

    ``params`` holds every parameter (optimised, fixed and derived) by name.
    Implementations must be safe to call from several threads if the
    calibration is run with ``jobs > 1``.
    """

    def __call__(self, params):
        raise NotImplementedError

    def describe(self, params):
        """Human-readable description of what a call would do (dry run)."""
        return repr(self)


class FunctionSimulator(Simulator):
    """Wrap a Python function ``f(params) -> dict`` (analytic models, tests)."""

    def __init__(self, func, name=None):
        self.func = func
        self.name = name or getattr(func, "__name__", "function")
        self.calls = 0
        self._lock = threading.Lock()

    def __call__(self, params):
        with self._lock:
            self.calls += 1
        return dict(self.func(dict(params)))

    def describe(self, params):
        return "%s(%s)" % (self.name, ", ".join("%s=%.6g" % kv for kv in sorted(params.items())
                                                 if isinstance(kv[1], (int, float))))


def _fmt_var(v):
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return "%.12g" % v
    return str(v)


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
        cmd = []
        if self.mpirun:
            cmd += shlex.split(self.mpirun) + ["-np", str(self.np)] + self.mpirun_args
        cmd += shlex.split(self.lmp) + ["-in", self.deck, "-log", "log.lammps"]
        if not self.screen:
            cmd += ["-screen", "none"]
        for k, v in self.variables(params).items():
            cmd += ["-var", k, _fmt_var(v)]
        if self.outdir_var:
            cmd += ["-var", self.outdir_var, rundir]
        return cmd

    def describe(self, params):
        return " ".join(shlex.quote(c) for c in self.command(
            params, os.path.join(self.workdir, self.name + "_NNNN")))

    def __call__(self, params):
        rundir = self._rundir()
        cmd = self.command(params, rundir)
        with open(os.path.join(rundir, "command.txt"), "w") as fh:
            fh.write(" ".join(shlex.quote(c) for c in cmd) + "\n")
        env = dict(os.environ)
        if self.env:
            env.update({k: str(v) for k, v in self.env.items()})
        t0 = time.time()
        with open(os.path.join(rundir, "stdout.txt"), "w") as out:
            try:
                proc = subprocess.run(cmd, cwd=rundir, stdout=out, stderr=subprocess.STDOUT,
                                      timeout=self.timeout, env=env)
            except subprocess.TimeoutExpired:
                raise SimulationError("%s: timed out after %s s" % (rundir, self.timeout))
        res_path = os.path.join(rundir, self.results)
        if proc.returncode != 0:
            raise SimulationError("%s: exit code %d (see stdout.txt, log.lammps)"
                                  % (rundir, proc.returncode))
        if not os.path.exists(res_path):
            raise SimulationError("%s: no %s written" % (rundir, self.results))
        res = read_results(res_path)
        res["_wall_s"] = time.time() - t0
        if self.prefix:
            return {"%s.%s" % (self.name, k): v for k, v in res.items()}
        return res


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


# ----------------------------------------------------------------------------
# Levenberg-Marquardt driver
# ----------------------------------------------------------------------------


class _Stop(Exception):
    pass


class _Problem:
    def __init__(self, sim, parameters, targets, fixed, derived, max_evals, tol,
                 fail_residual, jobs, log_path, verbose):
        self.sim = sim
        self.parameters = list(parameters)
        self.targets = list(targets)
        self.fixed = dict(fixed or {})
        self.derived = dict(derived or {})
        self.max_evals = max_evals
        self.tol = tol
        self.fail_residual = fail_residual
        self.jobs = max(1, int(jobs))
        self.log_path = log_path
        self.verbose = verbose
        self.cache = {}
        self.history = []
        self.n_sims = 0
        self.best = None
        self.stop_reason = None
        self.failure = None
        self._lock = threading.Lock()
        self._warned = set()
        if log_path:
            d = os.path.dirname(os.path.abspath(log_path))
            os.makedirs(d, exist_ok=True)
            with open(log_path, "w") as fh:
                fh.write(",".join(["eval", "kind", "wall_s"] + [p.name for p in self.parameters]
                                  + [t.key for t in self.targets]
                                  + ["r_" + t.key for t in self.targets] + ["cost"]) + "\n")

    def params_of(self, u):
        p = {par.name: par.from_internal(float(ui)) for par, ui in zip(self.parameters, u)}
        ns = dict(self.fixed)
        ns.update(p)
        ns.update(evaluate_expressions(self.derived, ns))
        return p, ns

    def _key(self, u):
        return tuple(np.round(np.asarray(u, float), 12))

    def _simulate(self, u, kind):
        key = self._key(u)
        with self._lock:
            if key in self.cache:
                return self.cache[key]
            if self.max_evals is not None and self.n_sims >= self.max_evals:
                self.stop_reason = "simulation budget (%d) used up" % self.max_evals
                raise _Stop()
            self.n_sims += 1
            n = self.n_sims
        popt, full = self.params_of(u)
        t0 = time.time()
        err = None
        try:
            q = self.sim(full)
        except Exception as e:  # noqa: BLE001 - a failed run is a result too
            q, err = {}, "%s: %s" % (type(e).__name__, e)
        wall = time.time() - t0
        r = np.empty(len(self.targets))
        vals = []
        missing = []
        for i, t in enumerate(self.targets):
            v = q.get(t.key)
            try:
                v = None if v is None else float(v)
            except (TypeError, ValueError):
                v = float("nan")
            if v is None or not np.isfinite(v):
                r[i] = self.fail_residual * t.weight
                vals.append(float("nan"))
                if t.weight:
                    missing.append("%s (%s)" % (t.key, "missing" if v is None else "%r" % v))
                if err is None and t.weight and t.key not in self._warned:
                    self._warned.add(t.key)
                    print("[calibrate] warning: run %d returned %s for %r (has: %s)" % (
                        n, "no value" if v is None else repr(v), t.key,
                        ", ".join(sorted(q)) or "nothing"), flush=True)
            else:
                r[i] = t.residual(float(v))
                vals.append(float(v))
        cost = 0.5 * float(r @ r)
        rec = {"eval": n, "kind": kind, "params": popt, "values": dict(zip(
            [t.key for t in self.targets], vals)), "residuals": r.tolist(), "cost": cost,
            "wall_s": wall, "error": err, "u": list(map(float, u)), "missing": missing}
        with self._lock:
            self.cache[key] = r
            self.history.append(rec)
            if self.best is None or cost < self.best["cost"]:
                self.best = rec
            if self.log_path:
                with open(self.log_path, "a") as fh:
                    fh.write(",".join([str(n), kind, "%.3f" % wall]
                                      + ["%.10g" % popt[p.name] for p in self.parameters]
                                      + ["%.10g" % v for v in vals]
                                      + ["%.6g" % x for x in r] + ["%.6g" % cost]) + "\n")
        if self.verbose:
            print("[calibrate] eval %d (%s): %s -> max|r| = %.4g%s" % (
                n, kind, ", ".join("%s=%.5g" % (k, v) for k, v in popt.items()),
                float(np.max(np.abs(r))), " (%s)" % err if err else ""), flush=True)
        if n == 1 and missing:
            # the start point must give every weighted quantity: otherwise the Jacobian
            # of the missing ones is 0 and least_squares would report convergence
            self.failure = "run 1 (start point) gave no finite value for %s%s" % (
                ", ".join(missing), "; %s" % err if err else "")
            self.stop_reason = "failed: " + self.failure
            raise _Stop()
        return r

    def fun(self, u):
        r = self._simulate(u, "point")
        if self.tol is not None and np.max(np.abs(r)) <= self.tol:
            self.stop_reason = "all relative residuals <= %g" % self.tol
            raise _Stop()
        return r

    def jac(self, u):
        u = np.asarray(u, float)
        f0 = self._simulate(u, "point")
        steps = [par.internal_step(float(ui)) for par, ui in zip(self.parameters, u)]
        pts = []
        for j, h in enumerate(steps):
            uj = u.copy()
            uj[j] += h
            pts.append(uj)
        if self.jobs > 1:
            with ThreadPoolExecutor(self.jobs) as ex:
                cols = list(ex.map(lambda x: self._simulate(x, "jacobian"), pts))
        else:
            cols = [self._simulate(x, "jacobian") for x in pts]
        J = np.empty((len(f0), len(u)))
        for j, (fj, h) in enumerate(zip(cols, steps)):
            J[:, j] = (fj - f0) / h
        return J


def calibrate(simulator, parameters, targets, fixed=None, derived=None, max_evals=60,
              tol=None, ftol=1e-4, xtol=1e-4, fail_residual=10.0, jobs=1, log_path=None,
              verbose=False):
    """Levenberg-Marquardt calibration of ``parameters`` against ``targets``.

    simulator: callable params -> quantities; parameters: list of
    :class:`Parameter`; targets: list of :class:`Target` (keys of the
    simulator's result dict); fixed: constant parameters passed to every run;
    derived: ``{name: expression}`` evaluated after each update (e.g. ITZ as a
    fraction of mortar, see :func:`evaluate_expressions`).

    Stops when least_squares converges (ftol, xtol), when every relative
    residual is <= ``tol`` (if given), or after ``max_evals`` simulations
    (point evaluations plus Jacobian columns; each LM iteration costs one run
    per parameter for the Jacobian plus the trial points).  A failed or
    incomplete run gets residual ``fail_residual`` on the missing quantities.
    ``jobs`` > 1 runs the Jacobian columns concurrently (threads launching
    processes).  Returns a dict: params (best), values, residuals, cost,
    n_sims, message, success, history, parameters, targets.
    """
    if len(targets) < len(parameters):
        raise InputError("'lm' needs at least as many targets (%d) as parameters (%d)"
                         % (len(targets), len(parameters)))
    prob = _Problem(simulator, parameters, targets, fixed, derived, max_evals, tol,
                    fail_residual, jobs, log_path, verbose)
    u0 = np.array([p.to_internal(p.initial) for p in parameters])
    msg, success = None, False
    try:
        sol = least_squares(prob.fun, u0, jac=prob.jac, method="lm", ftol=ftol, xtol=xtol,
                            gtol=1e-10, max_nfev=max(10 * len(parameters) + 10,
                                                     (max_evals or 1000)))
        msg, success = sol.message, bool(sol.success)
    except _Stop:
        msg = prob.stop_reason
        success = prob.stop_reason is not None and prob.stop_reason.startswith("all")
    best = prob.best
    failure = prob.failure
    if failure is None and best["missing"]:
        failure = "the best run (%d) has no finite value for %s" % (
            best["eval"], ", ".join(best["missing"]))
    if failure is not None:
        # never "success" on quantities that were not simulated
        success = False
        msg = prob.stop_reason if prob.failure else "failed: %s (least_squares: %s)" % (
            failure, msg)
    _, full = prob.params_of(best["u"])
    return {"params": best["params"], "all_params": {k: v for k, v in full.items()
                                                     if isinstance(v, (int, float))},
            "values": best["values"],
            "residuals": dict(zip([t.key for t in targets], best["residuals"])),
            "cost": best["cost"], "n_sims": prob.n_sims, "message": msg,
            "success": success, "failure": failure, "history": prob.history,
            "parameters": [p.as_dict() for p in parameters],
            "targets": [t.as_dict() for t in targets]}


# ----------------------------------------------------------------------------
# JSON driver configuration
# ----------------------------------------------------------------------------


def _expand(s):
    return os.path.expandvars(os.path.expanduser(s)) if isinstance(s, str) else s


def load_config(path):
    """Read a driver configuration; returns (config dict, base folder).

    InputError if the file is missing, empty, not JSON or not a JSON object
    (the content is checked by :func:`validate_config`)."""
    try:
        with open(path) as fh:
            text = fh.read()
    except OSError as e:
        raise InputError("configuration %s: %s" % (path, e.strerror or e)) from None
    if not text.strip():
        raise InputError("configuration %s is empty" % path)
    try:
        cfg = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError("configuration %s is not valid JSON: %s (line %d, column %d)"
                         % (path, e.msg, e.lineno, e.colno)) from None
    if not isinstance(cfg, dict):
        raise InputError("configuration %s: expected a JSON object {...}, got a %s"
                         % (path, type(cfg).__name__))
    base = os.path.dirname(os.path.abspath(path))
    root = cfg.get("root", ".")
    if not isinstance(root, str):
        raise InputError("configuration %s: 'root' must be a path string, got %r" % (path, root))
    root = os.path.normpath(os.path.join(base, _expand(root)))
    return cfg, root


# ---- configuration check (before the first simulation) ----------------------

#: keys of a configuration (top level), a phase, a parameter, a deck and a target entry;
#: keys starting with "_" or "comment" are free (comments)
CONFIG_KEYS = {"description", "root", "lmp", "mpirun", "mpirun_args", "np", "outdir_var",
               "workdir", "targets_csv", "target_column", "max_evals", "tol", "jobs",
               "deck_jobs", "timeout", "resolution", "initial_state", "phases"}
PHASE_KEYS = {"name", "description", "start", "parameters", "fixed", "derived", "decks",
              "targets", "max_evals", "tol"}
PARAMETER_KEYS = {"name", "initial", "lower", "upper", "scale", "step"}
DECK_KEYS = {"name", "deck", "vars", "np", "mpirun", "mpirun_args", "results", "outdir_var",
             "var_map", "pass_params", "timeout"}
TARGET_KEYS = {"key", "value", "weight", "sd", "material", "test", "quantity"}
#: prefixes of the material variables of potentials/*.params (a name passed to a deck
#: with one of them must be defined there, else the deck silently ignores it)
MATERIAL_PREFIXES = ("pb_", "ct_", "sb_", "mat_")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _free_key(k):
    return isinstance(k, str) and (k.startswith("_") or k.lower().startswith("comment"))


def _hint(word, choices):
    m = difflib.get_close_matches(str(word), sorted(choices), n=1, cutoff=0.6)
    return " (did you mean %r?)" % m[0] if m else ""


def _check_keys(d, allowed, where, required=()):
    if not isinstance(d, dict):
        raise InputError("%s: expected an object {...}, got %r" % (where, d))
    for k in d:
        if k not in allowed and not _free_key(k):
            raise InputError("%s: unknown key %r%s; known keys: %s" % (
                where, k, _hint(k, allowed), ", ".join(sorted(allowed))))
    for k in required:
        if k not in d:
            raise InputError("%s: required key %r missing" % (where, k))


def _number(v, where, positive=False, nonneg=False, integer=False, allow_none=False):
    if v is None and allow_none:
        return
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError("%s = %r: must be a finite number" % (where, v))
    if integer and v != int(v):
        raise InputError("%s = %r: must be an integer" % (where, v))
    if positive and not v > 0:
        raise InputError("%s = %r: must be > 0" % (where, v))
    if nonneg and v < 0:
        raise InputError("%s = %r: must be >= 0" % (where, v))


def material_variables(root):
    """Names of the variables the decks know: every ``variable NAME`` of
    ``<root>/potentials/*.params`` and ``<root>/examples/common/*.lmp``; None if
    ``<root>/potentials`` holds no .params file (then names are not checked)."""
    files = sorted(glob.glob(os.path.join(root, "potentials", "*.params")))
    if not files:
        return None
    files += sorted(glob.glob(os.path.join(root, "examples", "common", "*.lmp")))
    names = set()
    pat = re.compile(r"^\s*variable\s+(\S+)")
    for f in files:
        with open(f, errors="replace") as fh:
            for line in fh:
                m = pat.match(line)
                if m:
                    names.add(m.group(1))
    return names


def declared_results(deck):
    """Numeric results.txt keys a deck declares, or None if it declares none.

    The calibration decks declare them in ``DECK_RESULTS`` of the ``derive.py`` next
    to them (examples/calibration/derive.py: deck file name -> (kind, keys))."""
    derive = os.path.join(os.path.dirname(os.path.abspath(deck)), "derive.py")
    if not os.path.exists(derive):
        return None
    try:
        spec = importlib.util.spec_from_file_location("_cdem_derive_%d" % abs(hash(derive)),
                                                      derive)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    except Exception as e:  # noqa: BLE001 - a broken derive.py is reported, not fatal
        print("[calibrate] warning: cannot read the declared results of %s (%s)"
              % (derive, e), flush=True)
        return None
    entry = getattr(mod, "DECK_RESULTS", {}).get(os.path.basename(deck))
    return None if entry is None else set(entry[1])


def _expr_names(ex, where):
    try:
        tree = ast.parse(ex, mode="eval")
    except SyntaxError as e:
        raise InputError("%s = %r: not an expression (%s)" % (where, ex, e.msg)) from None
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}


def validate_config(cfg, root, path="configuration", csv_table=None, csv_path=None):
    """Check a driver configuration before anything runs; InputError naming the
    first problem: unknown or missing keys (a misspelling gets a suggestion),
    phase/deck/parameter names, numbers (np, max_evals, tol, bounds, steps,
    weights >= 0 and finite, at least one weight > 0 per phase), deck files that
    do not exist, target keys that are not ``<deck name>.<quantity>`` of a deck
    of the phase or name a quantity the deck does not declare (see
    :func:`declared_results`), material-variable names (``pb_*``, ``ct_*``,
    ``sb_*``, ``mat_*``) not defined in ``potentials/*.params``, a ``material``
    without ``potentials/<material>.params``, expressions using names not in
    scope, ``start`` values ``target:<key>`` of no target, targets missing from
    the targets CSV."""
    _check_keys(cfg, CONFIG_KEYS, path, required=("phases",))
    phases = cfg["phases"]
    if not isinstance(phases, list) or not phases:
        raise InputError("%s: 'phases' must be a non-empty list" % path)
    for k, kw in (("np", dict(positive=True, integer=True)),
                  ("max_evals", dict(positive=True, integer=True)),
                  ("jobs", dict(positive=True, integer=True)),
                  ("deck_jobs", dict(positive=True, integer=True)),
                  ("tol", dict(positive=True, allow_none=True)),
                  ("timeout", dict(positive=True, allow_none=True))):
        if k in cfg:
            _number(cfg[k], "%s: %s" % (path, k), **kw)
    known_vars = material_variables(root)
    scope = set(_SAFE) | set(cfg.get("initial_state", {}) or {})
    seen_phases = set()
    for ip, ph in enumerate(phases):
        where = "%s: phases[%d]" % (path, ip)
        _check_keys(ph, PHASE_KEYS, where, required=("name", "parameters", "decks", "targets"))
        name = ph["name"]
        if not isinstance(name, str) or not _NAME.match(name):
            raise InputError("%s: name %r must be a word (letters, digits, _)" % (where, name))
        if name in seen_phases:
            raise InputError("%s: phase name %r used twice" % (where, name))
        seen_phases.add(name)
        where = "%s: phase %s" % (path, name)
        for k in ("start", "fixed", "derived"):
            if k in ph and not isinstance(ph[k], dict):
                raise InputError("%s: %r must be an object {name: value}" % (where, k))
        for k in ("parameters", "decks", "targets"):
            if not isinstance(ph[k], list) or not ph[k]:
                raise InputError("%s: %r must be a non-empty list" % (where, k))
        for k, kw in (("max_evals", dict(positive=True, integer=True)),
                      ("tol", dict(positive=True, allow_none=True))):
            if k in ph:
                _number(ph[k], "%s: %s" % (where, k), **kw)
        fixed = ph.get("fixed", {}) or {}
        derived = ph.get("derived", {}) or {}
        start = ph.get("start", {}) or {}
        # decks
        decks = {}
        for idk, d in enumerate(ph["decks"]):
            dw = "%s: decks[%d]" % (where, idk)
            _check_keys(d, DECK_KEYS, dw, required=("name", "deck"))
            if not isinstance(d["name"], str) or not _NAME.match(d["name"]):
                raise InputError("%s: name %r must be a word" % (dw, d["name"]))
            if d["name"] in decks:
                raise InputError("%s: deck name %r used twice" % (dw, d["name"]))
            dw = "%s: deck %s" % (where, d["name"])
            if not isinstance(d["deck"], str):
                raise InputError("%s: 'deck' must be a path, got %r" % (dw, d["deck"]))
            dpath = _resolve(root, d["deck"])
            if not os.path.isfile(dpath):
                raise InputError("%s: deck file %s not found (root %s)" % (dw, dpath, root))
            for k in ("np",):
                if k in d:
                    _number(d[k], "%s: %s" % (dw, k), positive=True, integer=True)
            if "timeout" in d:
                _number(d["timeout"], "%s: timeout" % dw, positive=True, allow_none=True)
            if "vars" in d and not isinstance(d["vars"], dict):
                raise InputError("%s: 'vars' must be an object {name: value}" % dw)
            decks[d["name"]] = (dpath, d)
        # names passed to the decks with a material-variable prefix must exist
        passed = {}
        passed.update({k: "fixed" for k in fixed})
        passed.update({k: "derived" for k in derived})
        for dn, (dpath, d) in decks.items():
            passed.update({k: "vars of deck %s" % dn for k in (d.get("vars") or {})})
            passed.update({v: "var_map of deck %s" % dn for v in (d.get("var_map") or {}).values()})
        for p in ph["parameters"]:
            if isinstance(p, dict) and "name" in p:
                passed[p["name"]] = "parameters"
        for k, src in passed.items():
            if not isinstance(k, str) or not _NAME.match(k):
                raise InputError("%s: %s: %r is not a valid variable name" % (where, src, k))
            if known_vars is not None and k.startswith(MATERIAL_PREFIXES) \
                    and k not in known_vars:
                raise InputError("%s: %s: %r is not a variable of potentials/*.params%s "
                                 "(the decks would ignore it)"
                                 % (where, src, k, _hint(k, known_vars)))
        mats = [v for v in [fixed.get("material")] + [(d.get("vars") or {}).get("material")
                                                       for _, d in decks.values()] if v]
        for m in mats:
            if known_vars is not None and not os.path.isfile(
                    os.path.join(root, "potentials", "%s.params" % m)):
                have = sorted(os.path.splitext(os.path.basename(f))[0] for f in
                              glob.glob(os.path.join(root, "potentials", "*.params")))
                raise InputError("%s: material %r has no potentials/%s.params%s; known: %s"
                                 % (where, m, m, _hint(m, have), ", ".join(have)))
        # targets
        tkeys = set()
        nweighted = 0
        for it, t in enumerate(ph["targets"]):
            tw = "%s: targets[%d]" % (where, it)
            _check_keys(t, TARGET_KEYS, tw, required=("key",))
            key = t["key"]
            if not isinstance(key, str) or "." not in key:
                raise InputError("%s: key %r must be '<deck name>.<quantity>' (decks: %s)"
                                 % (tw, key, ", ".join(decks)))
            tw = "%s: target %s" % (where, key)
            if key in tkeys:
                raise InputError("%s: target key used twice" % tw)
            tkeys.add(key)
            dn, q = key.split(".", 1)
            if dn not in decks:
                raise InputError("%s: no deck %r in this phase%s (decks: %s)"
                                 % (tw, dn, _hint(dn, decks), ", ".join(decks)))
            declared = declared_results(decks[dn][0])
            if declared is not None and q not in declared:
                raise InputError("%s: deck %s (%s) does not write %r to results.txt%s; "
                                 "it declares: %s" % (tw, dn, os.path.basename(decks[dn][0]),
                                                      q, _hint(q, declared),
                                                      ", ".join(sorted(declared))))
            w = t.get("weight", 1.0)
            _number(w, "%s: weight" % tw, nonneg=True)
            nweighted += w > 0
            if "value" in t:
                _number(t["value"], "%s: value" % tw)
                if t["value"] == 0:
                    raise InputError("%s: value 0 (relative residual undefined)" % tw)
            else:
                for k in ("material", "test", "quantity"):
                    if not isinstance(t.get(k), str):
                        raise InputError("%s: give 'value' or 'material', 'test' and "
                                         "'quantity' (a row of the targets CSV); %r missing"
                                         % (tw, k))
        if nweighted == 0:
            raise InputError("%s: every target has weight 0: nothing to calibrate" % where)
        _targets_of(ph, csv_table, csv_path)        # CSV rows exist and have values
        # parameters
        pnames = []
        for ipar, p in enumerate(ph["parameters"]):
            pw = "%s: parameters[%d]" % (where, ipar)
            _check_keys(p, PARAMETER_KEYS, pw, required=("name", "initial"))
            pw = "%s: parameter %s" % (where, p["name"])
            if p["name"] in pnames:
                raise InputError("%s: parameter given twice" % pw)
            pnames.append(p["name"])
            for k in ("lower", "upper"):
                _number(p.get(k), "%s: %s" % (pw, k), allow_none=True)
            if "step" in p:
                _number(p["step"], "%s: step" % pw, positive=True)
            if p.get("scale", "log") not in ("log", "linear"):
                raise InputError("%s: scale %r must be 'log' or 'linear'" % (pw, p["scale"]))
            if isinstance(p["initial"], str):
                st_scope = scope | set(fixed) | set(start) | {"kn_hex", "ks_hex", "kappa_hex"}
                for n in _expr_names(p["initial"], "%s: initial" % pw) - st_scope:
                    raise InputError("%s: initial %r uses %r, not in scope%s"
                                     % (pw, p["initial"], n, _hint(n, st_scope)))
            else:
                _number(p["initial"], "%s: initial" % pw)
                try:
                    Parameter(p["name"], p["initial"], p.get("lower"), p.get("upper"),
                              p.get("scale", "log"), p.get("step", 0.05))
                except ValueError as e:
                    raise InputError("%s: %s" % (where, e)) from None
        if len(tkeys) < len(pnames):
            raise InputError("%s: %d targets for %d parameters: 'lm' needs at least as many "
                             "targets as parameters" % (where, len(tkeys), len(pnames)))
        for k, v in start.items():
            if isinstance(v, str) and v.startswith("target:") and v[7:] not in tkeys:
                raise InputError("%s: start %s = %r: no such target%s (targets: %s)"
                                 % (where, k, v, _hint(v[7:], tkeys), ", ".join(sorted(tkeys))))
            elif isinstance(v, str) and not v.startswith("target:"):
                for n in _expr_names(v, "%s: start %s" % (where, k)) - (scope | set(fixed)
                                                                        | set(start)):
                    raise InputError("%s: start %s = %r uses %r, not in scope"
                                     % (where, k, v, n))
            elif not isinstance(v, str):
                _number(v, "%s: start %s" % (where, k))
        # derived expressions, in order
        dscope = scope | set(fixed) | set(pnames)
        for k, ex in derived.items():
            if isinstance(ex, str):
                for n in _expr_names(ex, "%s: derived %s" % (where, k)) - dscope:
                    raise InputError("%s: derived %s = %r uses %r, not a parameter, fixed or "
                                     "earlier derived value%s" % (where, k, ex, n,
                                                                  _hint(n, dscope)))
            elif not isinstance(ex, (int, float)) or isinstance(ex, bool):
                raise InputError("%s: derived %s = %r must be an expression or a number"
                                 % (where, k, ex))
            dscope.add(k)
        scope |= dscope - set(_SAFE)


def _resolve(root, p):
    p = _expand(p)
    return p if os.path.isabs(p) else os.path.normpath(os.path.join(root, p))


def _targets_of(phase, csv_table, csv_path):
    out = []
    for t in phase["targets"]:
        if "value" in t:
            out.append(Target(t["key"], t["value"], t.get("weight", 1.0), t.get("sd"),
                              "config"))
            continue
        if csv_table is None:
            raise InputError("target %s refers to the targets CSV, which was not found (%s)"
                             % (t["key"], csv_path))
        k = (t["material"], t["test"], t["quantity"])
        if k not in csv_table:
            raise InputError("target %s: no row %s in %s" % (t["key"], ",".join(k), csv_path))
        row = csv_table[k]
        if row["value"] is None:
            raise InputError("target %s: row %s has no value" % (t["key"], ",".join(k)))
        out.append(Target(t["key"], row["value"], t.get("weight", 1.0), row["sd"],
                          "%s: %s" % (os.path.basename(csv_path), ",".join(k))))
    return out


def _start_namespace(phase, state, targets_by_key):
    """Namespace for initial-value expressions: earlier results, fixed values,
    start E and nu and the hexagonal-lattice stiffnesses derived from them."""
    ns = dict(state)
    ns.update(phase.get("fixed", {}))
    st = phase.get("start", {})
    for k, v in st.items():
        if isinstance(v, str) and v.startswith("target:"):
            if v[len("target:"):] not in targets_by_key:
                raise InputError("phase %s: start %s = %r: no such target"
                                 % (phase.get("name"), k, v))
            v = targets_by_key[v[len("target:"):]].value
        elif isinstance(v, str):
            v = evaluate_expressions({k: v}, ns)[k]
        ns[k] = v
    if "E" in ns and "nu" in ns:
        kn, ks, kap = hexagonal_lattice_stiffness(ns["E"], ns["nu"], ns.get("thickness", 1.0))
        ns.update({"kn_hex": kn, "ks_hex": ks, "kappa_hex": kap})
    return ns


def _deck_vars(v, root):
    """Fixed deck variables of a config entry: "{root}" in a string value becomes the
    configuration's root folder (the decks run in scratch folders and need absolute paths
    of the repository and of the generated specimens); environment variables expand."""
    return {k: (_expand(x).replace("{root}", root) if isinstance(x, str) else x)
            for k, x in v.items()}


def build_phase(cfg, root, phase, state, lmp=None, np_=None, workdir=None, csv_table=None,
                csv_path=None):
    """(simulator, parameters, targets, fixed, derived, start namespace) of a phase."""
    targets = _targets_of(phase, csv_table, csv_path)
    tk = {t.key: t for t in targets}
    ns = _start_namespace(phase, state, tk)
    params = []
    for p in phase["parameters"]:
        init = p["initial"]
        if isinstance(init, str):
            init = evaluate_expressions({p["name"]: init}, ns)[p["name"]]
        params.append(Parameter(p["name"], init, p.get("lower"), p.get("upper"),
                                p.get("scale", "log"), p.get("step", 0.05)))
    fixed = dict(state)
    fixed.update(phase.get("fixed", {}))          # literal values (strings stay strings)
    derived = phase.get("derived", {})
    lmp = lmp or _expand(cfg.get("lmp", "lmp"))
    if not lmp or lmp.startswith("$"):
        lmp = "lmp"
    wd = workdir or _resolve(root, cfg.get("workdir", "calibration_runs"))
    sims = []
    for d in phase["decks"]:
        sims.append(DeckSimulator(
            _resolve(root, d["deck"]), lmp=lmp, np=np_ or d.get("np", cfg.get("np", 2)),
            mpirun=d.get("mpirun", cfg.get("mpirun", "mpirun")),
            mpirun_args=d.get("mpirun_args", cfg.get("mpirun_args", [])),
            vars=_deck_vars(d.get("vars", {}), root), workdir=os.path.join(wd, phase["name"]),
            name=d["name"], results=d.get("results", "results.txt"),
            outdir_var=d.get("outdir_var", cfg.get("outdir_var", "outdir")),
            var_map=d.get("var_map"), pass_params=d.get("pass_params"),
            timeout=d.get("timeout", cfg.get("timeout"))))
    sim = MultiSimulator(sims, jobs=cfg.get("deck_jobs", 1))
    return sim, params, targets, fixed, derived, ns


def run_config(path, phases=None, dry_run=False, lmp=None, np_=None, workdir=None,
               max_evals=None, jobs=None, verbose=True, out=print):
    """Run (or describe, ``dry_run``) the phases of a driver configuration.

    Calibrated values of each phase become fixed parameters of the later
    ones.  Writes ``<workdir>/calibrated.json`` (every phase: parameters,
    targets, residuals, number of runs, and the configuration's
    ``resolution`` record) and ``<workdir>/<phase>/evaluations.csv``.
    """
    cfg, root = load_config(path)
    csv_path = _resolve(root, os.environ.get("CDEM_TARGETS") or cfg.get(
        "targets_csv", "potentials/calibration_targets.csv"))
    csv_table = load_targets_csv(csv_path, cfg.get("target_column", "lab_mean")) \
        if os.path.exists(csv_path) else None
    # everything is checked before the first simulation (InputError otherwise)
    validate_config(cfg, root, path, csv_table, csv_path)
    wd = workdir or _resolve(root, cfg.get("workdir", "calibration_runs"))
    state = dict(cfg.get("initial_state", {}))
    results = {"config": os.path.abspath(path), "resolution": cfg.get("resolution"),
               "targets_csv": csv_path, "phases": []}
    prev_path = os.path.join(wd, "calibrated.json")
    if not dry_run and phases and os.path.exists(prev_path):
        # resume: take the results of phases already done
        with open(prev_path) as fh:
            prev = json.load(fh)
        for ph in prev.get("phases", []):
            if ph["name"] not in phases:
                state.update(ph.get("all_params", ph["params"]))
                results["phases"].append(ph)
    names = [ph["name"] for ph in cfg["phases"]]
    for want in phases or []:
        if want not in names:
            raise InputError("no phase %r (have %s)" % (want, ", ".join(names)))
    for phase in cfg["phases"]:
        if phases and phase["name"] not in phases:
            continue
        sim, params, targets, fixed, derived, ns = build_phase(
            cfg, root, phase, state, lmp, np_, wd, csv_table, csv_path)
        budget = max_evals or phase.get("max_evals", cfg.get("max_evals", 60))
        out("== phase %s: %s" % (phase["name"], phase.get("description", "")))
        out("   parameters (start, bounds, scale):")
        for p in params:
            out("     %-22s %-12.6g [%s, %s] %s, FD step %g %%" % (
                p.name, p.initial, p.lower, p.upper, p.scale, 100 * p.step))
        out("   targets (SI):")
        for t in targets:
            out("     %-34s %-12.6g weight %g  (%s)" % (t.key, t.value, t.weight, t.source))
        if "kn_hex" in ns:
            out("   hexagonal-lattice start: E = %.6g, nu = %.4g -> k_n = %.6g, k_s = %.6g, "
                "k_n/k_s = %.4g" % (ns["E"], ns["nu"], ns["kn_hex"], ns["ks_hex"],
                                    ns["kappa_hex"]))
        if derived:
            out("   derived: " + ", ".join("%s = %s" % kv for kv in derived.items()))
        out("   budget: %d runs of each deck (one LM iteration = 1 + %d runs)" % (
            budget, len(params)))
        pstart = {p.name: p.initial for p in params}
        full = dict(fixed)
        full.update(pstart)
        full.update(evaluate_expressions(derived, full))
        if dry_run:
            out("   first evaluation would run:")
            for line in sim.describe({k: v for k, v in full.items()
                                      if isinstance(v, (int, float, str))}).splitlines():
                out("     " + line)
            state.update({k: v for k, v in full.items() if k in pstart or k in derived
                          or k in phase.get("fixed", {})})
            continue
        res = calibrate(sim, params, targets, fixed, derived, max_evals=budget,
                        tol=phase.get("tol", cfg.get("tol")), jobs=jobs or cfg.get("jobs", 1),
                        log_path=os.path.join(wd, phase["name"], "evaluations.csv"),
                        verbose=verbose)
        res["name"] = phase["name"]
        res.pop("history", None)
        state.update(res["all_params"])     # numeric fixed, calibrated and derived values
        results["phases"].append(res)
        out("   -> %s after %d runs" % (res["message"], res["n_sims"]))
        for k, v in res["params"].items():
            out("     %-22s %.6g" % (k, v))
        for k, r in res["residuals"].items():
            out("     %-34s sim %.6g, relative residual %+.4f" % (k, res["values"][k], r))
        os.makedirs(wd, exist_ok=True)
        with open(prev_path, "w") as fh:
            json.dump(results, fh, indent=1)
        if res.get("failure"):
            out("   phase %s failed (%s): later phases not run" % (phase["name"], res["failure"]))
            break
    return results
