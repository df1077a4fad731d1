"""The Levenberg-Marquardt driver (scipy least_squares, method lm) over simulations."""
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.optimize import least_squares

from ..errors import InputError
from .model import evaluate_expressions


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
