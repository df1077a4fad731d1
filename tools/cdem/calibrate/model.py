"""Parameters (with their transformation to the optimiser's coordinates), targets,
results.txt, expressions, and the Simulator interface."""
import csv
import math
import threading

from ..errors import InputError
from ..post.lammps_io import read_keyvalue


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
