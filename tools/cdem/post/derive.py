"""Derived calibration quantities from a run's curve.txt / meta.txt, added to results.txt
(name value, SI).  Called by the drivers after the run (tools/calibrate,
examples/calibration/run_all.sh, validation/reproduce.py, tools/run_beam.py, the tests),
by hand ``examples/calibration/derive.py KIND OUTDIR``:

    compression   peak_force, strength = peak/(W b), E, poisson (chord, gauge strains),
                  E_platen (platen travel), strain_at_peak
    tension       the same (strength in tension), disp_at_peak (plates)
    brazilian     peak_force, strength = 2 F / (pi D b)
    bending       peak_force

peak_force = the largest curve.txt sample (force averaged over nout steps), N for the
specimen thickness b -- the same number as tools/postprocess curve's P0_max.

Chord modulus (doc/theory/specimens_measurement.md#calibration-specimens): between strain
5e-5 and 40 % of the peak stress on the pre-peak branch (cdem.post.analysis.chord_modulus);
stress = force / (W b).
"""
import math
import os
import warnings

from . import analysis, lammps_io
from ..errors import InputError, InputWarning
from ..run import ROOT

# ---- the results.txt keys the calibration decks write (numeric ones; tools/calibrate
# checks a configuration's target keys "<deck name>.<key>" against DECK_RESULTS)

#: written by the print at the end of examples/common/uniaxial.lmp (+ stop_reason, text)
UNIAXIAL_KEYS = ("peak_force_check", "disp_peak", "step_peak", "final_force", "final_disp",
                 "steps", "wall_s", "natoms", "nprocs", "n_tension", "n_shear",
                 "n_softening_started", "n_softening_broken", "energy_released",
                 "qs_warnings_ke", "qs_warnings_balance", "dt", "vplaten")
#: written by examples/common/tpb_results.lmp (+ stop_reason, text)
TPB_KEYS = ("peak_force_check", "disp_peak", "cmod_peak", "step_peak", "final_force",
            "final_disp", "steps", "wall_s", "natoms", "nprocs", "n_tension", "n_shear",
            "n_softening_started", "n_softening_broken", "energy_released",
            "qs_warnings_ke", "qs_warnings_balance", "dt", "vplaten",
            "eta_stiffness", "eta_offset", "eta_fit_checks")
#: text (non-numeric) keys of both prints: never a calibration target
TEXT_KEYS = ("stop_reason",)
#: added by this script, per kind (a key is left out when it cannot be computed)
DERIVED_KEYS = {
    "compression": ("peak_force", "strength", "disp_at_peak", "E", "strain_at_peak",
                    "poisson", "E_platen"),
    "tension": ("peak_force", "strength", "disp_at_peak", "E", "strain_at_peak",
                "poisson", "E_platen"),
    "brazilian": ("peak_force", "strength"),
    "bending": ("peak_force",),
}
#: deck file -> (kind of derive.py call, numeric results.txt keys)
DECK_RESULTS = {
    "in.compression": ("compression", UNIAXIAL_KEYS + DERIVED_KEYS["compression"]),
    "in.compression3d": ("compression", UNIAXIAL_KEYS + DERIVED_KEYS["compression"]),
    "in.tension": ("tension", UNIAXIAL_KEYS + DERIVED_KEYS["tension"]),
    "in.brazilian": ("brazilian", UNIAXIAL_KEYS + DERIVED_KEYS["brazilian"]),
    "in.prism_bending": ("bending", TPB_KEYS + DERIVED_KEYS["bending"]),
    "in.notched40": ("bending", TPB_KEYS + DERIVED_KEYS["bending"]),
}
#: the folders of the project's decks that get derived quantities
CALIBRATION_DIR = os.path.join(ROOT, "examples", "calibration")
BEAM_DECK = os.path.join(ROOT, "examples", "beam", "in.beam")


def deck_kind(deck):
    """The kind of derivation of one of the project's decks (examples/calibration/in.*:
    DECK_RESULTS; examples/beam/in.beam: bending), else None."""
    path = os.path.realpath(deck)
    if os.path.dirname(path) == os.path.realpath(CALIBRATION_DIR):
        entry = DECK_RESULTS.get(os.path.basename(path))
        return entry[0] if entry else None
    return "bending" if path == os.path.realpath(BEAM_DECK) else None


def derive_deck(deck, outdir, log=None):
    """:func:`derive` for the kind of ``deck`` (deck_kind); None for other decks."""
    kind = deck_kind(deck)
    return derive(kind, outdir, log) if kind else None


def _log(log, msg):
    if log:
        log(msg)


def derive(kind, outdir, log=None):
    """The derived quantities of ``kind`` (DERIVED_KEYS) from OUTDIR/curve.txt and meta.txt,
    written into OUTDIR/results.txt (replacing earlier derived lines, so a second call
    changes nothing); returns them.  InputError (nothing written) on a bad curve or
    without results.txt (the run has not finished)."""
    if kind not in DERIVED_KEYS:
        raise InputError("unknown kind %r: use %s" % (kind, ", ".join(DERIVED_KEYS)))
    if not os.path.exists(os.path.join(outdir, "results.txt")):
        # a run paused at a checkpoint (-var wall_limit) or stopped: nothing to add to
        raise InputError("%s: no results.txt: the run has not finished" % outdir)
    meta = lammps_io.read_keyvalue(os.path.join(outdir, "meta.txt"))
    curve_path = os.path.join(outdir, "curve.txt")
    c = lammps_io.read_columns(curve_path)
    if "force" not in c:
        raise InputError("%s: no force column (columns: %s)" % (curve_path, " ".join(c.columns)))
    # refuse non-finite samples, spikes and a flipped sign (+ = loading sense) rather
    # than calibrate on a wrong peak
    analysis.check_force_curve(c["force"], c.get("step"), curve_path)
    out = {}
    ipk, P = analysis.peak(c["force"])
    out["peak_force"] = P
    if kind in ("compression", "tension"):
        out["strength"] = P / (float(meta["W"]) * float(meta["b"]))
        out["disp_at_peak"] = float(c["disp"][ipk])
    if kind == "brazilian":
        out["strength"] = analysis.splitting_strength(P, float(meta["W"]), float(meta["b"]))
    if kind in ("compression", "tension"):
        H, W, b, Lg = (float(meta[k]) for k in ("H", "W", "b", "L_gauge"))
        sign = 1.0 if kind == "compression" else -1.0   # gauge = shortening
        stress = c["force"] / (W * b)
        eps = sign * c["gauge"] / Lg
        lat = -sign * c["lat"] / W          # lateral strain, same sign convention as eps
        try:
            cm = analysis.chord_modulus(eps, stress)
            out["E"] = cm["E"]
            out["strain_at_peak"] = cm["eps_peak"]
            out["poisson"] = analysis.poisson_ratio(eps, lat, stress)
        except ValueError as e:
            _log(log, str(e))
        try:
            out["E_platen"] = analysis.chord_modulus(c["disp"] / H, stress)["E"]
        except ValueError as e:
            _log(log, "(platen) %s" % e)
    for k in [k for k, v in out.items() if not math.isfinite(v)]:
        warnings.warn("%s = %r is not finite: not written" % (k, out.pop(k)), InputWarning)
    path = os.path.join(outdir, "results.txt")
    old, keys = [], set(DERIVED_KEYS[kind])
    if os.path.exists(path):
        with open(path) as fh:
            old = [ln for ln in fh if (ln.split() or [""])[0] not in keys]
    with open(path, "w") as fh:
        fh.writelines(old)
        for k, v in out.items():
            fh.write("%s %.10g\n" % (k, v))
    for k, v in out.items():
        _log(log, "%s %.6g" % (k, v))
    return out
