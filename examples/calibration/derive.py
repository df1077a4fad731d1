#!/usr/bin/python3
"""Derived calibration quantities from a deck's curve.txt / meta.txt, appended to
results.txt (name value, SI).  Called by the calibration decks at their end:

    derive.py compression OUTDIR   peak_force, strength = peak/(W b), E, poisson (chord,
                                   gauge strains), E_platen (platen travel), strain_at_peak
    derive.py tension OUTDIR       the same (strength in tension), disp_at_peak (plates)
    derive.py brazilian OUTDIR     peak_force, strength = 2 F / (pi D b)
    derive.py bending OUTDIR       peak_force

peak_force = the largest curve.txt sample (force averaged over nout steps), N for the
specimen thickness b -- the same number as tools/postprocess curve's P0_max.

Chord modulus (doc/theory/specimens_measurement.md#calibration-specimens): between strain 5e-5 and 40 % of the peak stress on the
pre-peak branch (tools/cdem/analysis.chord_modulus); stress = force / (W b).
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))

import math  # noqa: E402

from cdem import analysis, lammps_io  # noqa: E402
from cdem.errors import InputError, cli_error  # noqa: E402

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
            "qs_warnings_ke", "qs_warnings_balance", "dt", "vplaten")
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
    "in.tension": ("tension", UNIAXIAL_KEYS + DERIVED_KEYS["tension"]),
    "in.brazilian": ("brazilian", UNIAXIAL_KEYS + DERIVED_KEYS["brazilian"]),
    "in.prism_bending": ("bending", TPB_KEYS + DERIVED_KEYS["bending"]),
    "in.notched40": ("bending", TPB_KEYS + DERIVED_KEYS["bending"]),
}


def main(kind, outdir):
    if kind not in DERIVED_KEYS:
        raise InputError("unknown kind %r: use %s" % (kind, ", ".join(DERIVED_KEYS)))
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
            print("derive.py: %s" % e)
        try:
            out["E_platen"] = analysis.chord_modulus(c["disp"] / H, stress)["E"]
        except ValueError as e:
            print("derive.py (platen): %s" % e)
    for k in [k for k, v in out.items() if not math.isfinite(v)]:
        print("derive.py: %s = %r is not finite: not written" % (k, out.pop(k)), file=sys.stderr)
    with open(os.path.join(outdir, "results.txt"), "a") as fh:
        for k, v in out.items():
            fh.write("%s %.10g\n" % (k, v))
    for k, v in out.items():
        print("derive.py: %s %.6g" % (k, v))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(cli_error("derive.py", "usage: derive.py compression|tension|brazilian|"
                                        "bending OUTDIR"))
    try:
        main(sys.argv[1], sys.argv[2])
    except (InputError, OSError, KeyError, ValueError) as e:
        # nothing is appended: the calibration sees the quantities missing
        sys.exit(cli_error("derive.py", e if isinstance(e, InputError) else
                           "%s: %s" % (type(e).__name__, e)))
