"""Driver configurations (JSON): loading, checking everything before the first run,
and running their phases (tools/calibrate)."""
import ast
import difflib
import glob
import json
import math
import os
import re

from ..errors import InputError
from .. import run as lmprun
from ..post import derive
from .lattice import hexagonal_lattice_stiffness
from .lm import calibrate
from .model import _SAFE, Parameter, Target, evaluate_expressions, load_targets_csv
from .simulators import DeckSimulator, MultiSimulator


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

    The calibration decks declare them in ``DECK_RESULTS`` of cdem.post.derive
    (examples/calibration/in.*: deck file name -> (kind, keys))."""
    if derive.deck_kind(deck) is None or os.path.basename(deck) not in derive.DECK_RESULTS:
        return None
    return set(derive.DECK_RESULTS[os.path.basename(deck)][1])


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
        try:        # $CDEM_LMP unset: the project's build
            lmp = lmprun.find_lmp()
        except lmprun.LmpNotFoundError:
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
