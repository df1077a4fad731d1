"""Pure analysis functions for concrete-dem results (no file I/O, no plots).

SI units throughout (m, N, Pa, J, s) unless a docstring says otherwise.
Conventions: tension positive; beams lie with the bottom (notched) face
down, the crack grows in +y; compression tests report positive compressive
stress/strain magnitudes (functions flip the sign if the data are negative).

Formulas and the choices made where the study is silent are documented in
``doc/tools/postprocessing.md``; the docstrings below give the essentials.
"""

import math

import numpy as np
from scipy import optimize, stats
from scipy.spatial import cKDTree

from ..errors import InputError

#: Standard gravity (m/s^2), used for the RILEM self-weight correction.
G_ACC = 9.81

# ----------------------------------------------------------------------------
# input checks (raise InputError naming the bad value)
# ----------------------------------------------------------------------------

#: a force sample is refused as a spike when |F_i| exceeds SPIKE_FACTOR times the
#: larger of the median |F| of its SPIKE_WINDOW neighbours on each side and
#: SPIKE_FLOOR times the 90th percentile of |F| over the whole curve
SPIKE_FACTOR = 100.0
SPIKE_WINDOW = 5
SPIKE_FLOOR = 0.01


def _where(i, step=None):
    """'row i (step s)' for messages; rows are counted from 1 among the data rows."""
    txt = "data row %d" % (i + 1)
    if step is not None and len(step) > i:
        txt += " (step %s)" % np.asarray(step)[i]
    return txt


def check_finite(values, step=None, source="curve", column="force"):
    """Refuse a column with inf or nan: InputError naming the first bad row/step."""
    v = np.asarray(values, dtype=float)
    bad = np.nonzero(~np.isfinite(v))[0]
    if bad.size:
        i = int(bad[0])
        more = " (and %d more rows)" % (bad.size - 1) if bad.size > 1 else ""
        raise InputError("%s: non-finite %s %r at %s%s" % (
            source, column, float(v[i]), _where(i, step), more))
    return v


def find_spikes(values, factor=SPIKE_FACTOR, window=SPIKE_WINDOW, floor=SPIKE_FLOOR):
    """Indices of isolated spikes: |F_i| > factor * max(m_i, floor * F90), m_i the
    median |F| of the up to ``window`` samples on each side of i (i excluded),
    F90 the 90th percentile of |F| over all samples.  Needs >= 3 samples."""
    a = np.abs(np.asarray(values, dtype=float))
    n = a.size
    if n < 3:
        return np.zeros(0, dtype=np.int64)
    f90 = float(np.percentile(a, 90))
    out = []
    for i in range(n):
        nb = np.concatenate([a[max(0, i - window):i], a[i + 1:i + 1 + window]])
        ref = max(float(np.median(nb)), floor * f90)
        if ref > 0 and a[i] > factor * ref:
            out.append(i)
    return np.array(out, dtype=np.int64)


def check_force_curve(force, step=None, source="curve", column="force", sign=True,
                      factor=SPIKE_FACTOR, window=SPIKE_WINDOW):
    """Validate a load history before its peak is taken (InputError otherwise).

    * at least one data row;
    * every sample finite (no inf, nan);
    * no spike: see :func:`find_spikes` (|F_i| > 100 x the median of its
      neighbours, with a floor of 1 % of the 90th percentile of |F|);
    * with ``sign``: the curve is not dominated by negative values
      (-min F > max F): the tools expect the force positive in the loading
      sense; a flipped sign would give a peak of about 0.
    Returns the force as a float array.
    """
    F = np.asarray(force, dtype=float)
    if F.size == 0:
        raise InputError("%s: no data rows (empty or header-only curve)" % source)
    check_finite(F, step, source, column)
    spikes = find_spikes(F, factor, window)
    if spikes.size:
        i = int(spikes[0])
        raise InputError(
            "%s: %s spike %.6g at %s: more than %g x the median |%s| of its %d "
            "neighbours on each side (a corrupted sample? refusing to take it as the peak)"
            % (source, column, F[i], _where(i, step), factor, column, window))
    if sign:
        fmax, fmin = float(np.max(F)), float(np.min(F))
        if -fmin > fmax:
            i = int(np.argmin(F))
            raise InputError(
                "%s: %s is mostly negative (min %.6g at %s, max %.6g): the sign "
                "convention is + in the loading sense; flip the sign of the %s column "
                "(or of the deck's force variable)" % (source, column, fmin, _where(i, step),
                                                        fmax, column))
    return F


def check_beam_geometry(D=None, a0=None, b=None, S=None, L=None, rho=None, source="geometry"):
    """Refuse impossible beam geometry: D <= 0, b <= 0, S <= 0, L <= 0, a0 < 0,
    a0 >= D, rho < 0 or any non-finite value (None = not given, not checked)."""
    vals = {"D": D, "a0": a0, "b": b, "S": S, "L": L, "rho": rho}
    for k, v in vals.items():
        if v is not None and not math.isfinite(float(v)):
            raise InputError("%s: %s = %r is not a finite number" % (source, k, v))
    for k in ("D", "b", "S", "L"):
        if vals[k] is not None and float(vals[k]) <= 0:
            raise InputError("%s: %s = %g must be > 0" % (source, k, float(vals[k])))
    if a0 is not None and float(a0) < 0:
        raise InputError("%s: notch depth a0 = %g must be >= 0" % (source, float(a0)))
    if a0 is not None and D is not None and float(a0) >= float(D):
        raise InputError("%s: notch depth a0 = %g must be smaller than the depth D = %g "
                         "(no ligament left)" % (source, float(a0), float(D)))
    if rho is not None and float(rho) < 0:
        raise InputError("%s: density rho = %g must be >= 0" % (source, float(rho)))


def _check_positive_data(name, values):
    """Fit inputs: finite and > 0 (InputError naming the first bad entry)."""
    v = np.asarray(values, dtype=float)
    bad = np.nonzero(~(np.isfinite(v) & (v > 0)))[0]
    if bad.size:
        i = int(bad[0])
        raise InputError("%s[%d] = %r: must be a finite number > 0" % (name, i, float(v.flat[i])))
    return v

# ----------------------------------------------------------------------------
# beam peak load and nominal strength
# ----------------------------------------------------------------------------


def beam_mass(rho, b, D, L):
    """Beam mass m = rho b D L (kg); the notch volume is neglected (RILEM)."""
    return rho * b * D * L


def self_weight_correction(S, L, mass, g=G_ACC):
    """RILEM size-effect self-weight term (2S - L)/(2S) m g (N)."""
    return (2.0 * S - L) / (2.0 * S) * mass * g


def peak(values):
    """(index, value) of the maximum of ``values``."""
    values = np.asarray(values, dtype=float)
    if values.size == 0 or np.all(np.isnan(values)):
        raise InputError("no force values to take the peak of (empty or all NaN)")
    i = int(np.nanargmax(values))
    return i, float(values[i])


def corrected_peak_load(P0, S, L, D, b, rho, gravity=False, g=G_ACC):
    """RILEM peak load P_max = P0 + (2S - L)/(2S) m g, m = rho b D L.

    ``P0`` is the measured (platen) peak force for thickness ``b``.  When the
    run had gravity (``gravity=True``) the self weight is already in the
    platen force and P0 is returned unchanged (else it would count twice).
    Returns (P_max, correction).
    """
    if gravity:
        return float(P0), 0.0
    corr = self_weight_correction(S, L, beam_mass(rho, b, D, L), g)
    return float(P0 + corr), float(corr)


def nominal_strength(P, S, b, D, a0):
    """sigma_N = 3 P S / (2 b (D - a0)^2)  (Pa) -- ligament-based, doc/theory/specimens_measurement.md#measurements.

    InputError for D <= 0, b <= 0, S <= 0 or a0 outside [0, D)."""
    check_beam_geometry(D=D, a0=a0, b=b, S=S)
    return 3.0 * P * S / (2.0 * b * (D - a0) ** 2)


def splitting_strength(F, D, t):
    """Brazilian splitting strength 2 F / (pi D t) (Pa)."""
    return 2.0 * F / (math.pi * D * t)


def stress_strain_from_curve(disp, force, length, area):
    """strain = disp/length, stress = force/area (area = width x thickness)."""
    return np.asarray(disp, float) / length, np.asarray(force, float) / area


# ----------------------------------------------------------------------------
# moduli
# ----------------------------------------------------------------------------


def _orient(strain, stress):
    """Make the dominant stress sign positive (compression tests)."""
    strain = np.asarray(strain, float)
    stress = np.asarray(stress, float)
    if np.nanmax(stress) < -np.nanmin(stress):
        return -strain, -stress, -1.0
    return strain, stress, 1.0


def _first_crossing(y, level, stop=None):
    """Fractional index where ``y`` first reaches ``level`` (rising), or None."""
    y = np.asarray(y, float)[:stop]
    hit = np.nonzero(y >= level)[0]
    if hit.size == 0:
        return None
    i = int(hit[0])
    if i == 0:
        return 0.0
    y0, y1 = y[i - 1], y[i]
    return i - 1 + (level - y0) / (y1 - y0) if y1 != y0 else float(i)


def _at(arr, t):
    """Linear interpolation of ``arr`` at fractional index ``t``."""
    arr = np.asarray(arr, float)
    i = int(math.floor(t))
    if i >= len(arr) - 1:
        return float(arr[-1])
    f = t - i
    return float(arr[i] * (1 - f) + arr[i + 1] * f)


def chord_modulus(strain, stress, eps1=5e-5, frac2=0.4):
    """Chord modulus between strain ``eps1`` and ``frac2`` x peak stress.

    E_c = (sigma_2 - sigma_1) / (eps_2 - eps_1) with sigma_1 the stress at
    eps_1 = 5e-5 and sigma_2 = 0.4 peak, eps_2 its strain (ASTM C469 form,
    doc/theory/specimens_measurement.md#calibration-specimens).  Both points are the first crossings on the pre-peak branch,
    linearly interpolated between samples.  Returns a dict with ``E``,
    ``eps1``, ``sig1``, ``eps2``, ``sig2``, ``peak``, ``eps_peak``, ``t1``,
    ``t2`` (fractional sample indices of the two points).
    """
    e, s, _ = _orient(strain, stress)
    ipk = int(np.nanargmax(s))
    t1 = _first_crossing(e, eps1, ipk + 1)
    if t1 is None:
        raise ValueError("strain never reaches eps1 = %g before the peak" % eps1)
    sig2 = frac2 * s[ipk]
    t2 = _first_crossing(s, sig2, ipk + 1)
    sig1 = _at(s, t1)
    eps2 = _at(e, t2)
    if eps2 <= eps1:
        raise ValueError("40 %% of peak reached before strain %g" % eps1)
    return {"E": (sig2 - sig1) / (eps2 - eps1), "eps1": eps1, "sig1": sig1,
            "eps2": eps2, "sig2": sig2, "peak": float(s[ipk]),
            "eps_peak": float(e[ipk]), "t1": t1, "t2": t2}


def poisson_ratio(axial_strain, lateral_strain, stress, eps1=5e-5, frac2=0.4):
    """Chord Poisson's ratio over the same two points as :func:`chord_modulus`.

    nu = -(eps_lat(2) - eps_lat(1)) / (eps_ax(2) - eps_ax(1)); the lateral
    strain is taken with the sign of the data as given (compression test:
    axial shortening positive, lateral expansion negative -> nu > 0; the
    function flips axial and lateral together if the stress is negative).
    """
    e, s, sign = _orient(axial_strain, stress)
    lat = sign * np.asarray(lateral_strain, float)
    cm = chord_modulus(e, s, eps1, frac2)
    l1, l2 = _at(lat, cm["t1"]), _at(lat, cm["t2"])
    return -(l2 - l1) / (cm["eps2"] - cm["eps1"])


# ----------------------------------------------------------------------------
# LEFM function of the three-point-bend beam (Guinea et al. 1998)
# ----------------------------------------------------------------------------


def _p_inf(a):
    return 1.989 - a * (1 - a) * (0.448 - 0.458 * (1 - a) + 1.226 * (1 - a) ** 2)


def _p_4(a):
    return 1.900 - a * (-0.089 + 0.603 * (1 - a) - 0.441 * (1 - a) ** 2
                        + 1.223 * (1 - a) ** 3)


def k_tpb(alpha, span_ratio=3.0):
    """Dimensionless SIF k_beta(alpha) of a three-point-bend beam.

    Guinea, G.V., Pastor, J.Y., Planas, J., Elices, M. (1998) "Stress
    intensity factor, compliance and CMOD for a general three-point-bend
    beam", Int. J. Fracture 89, 103-116:

        K_I = sigma_N0 sqrt(D) k_beta(alpha),  sigma_N0 = 3 P S / (2 b D^2),
        k_beta(alpha) = sqrt(alpha) p_beta(alpha) / ((1 + 2 alpha)(1 - alpha)^1.5),
        p_beta = p_inf + (4/beta) (p_4 - p_inf),   beta = S/D,
        p_inf = 1.989 - alpha(1-alpha)[0.448 - 0.458(1-alpha) + 1.226(1-alpha)^2],
        p_4   = 1.900 - alpha[-0.089 + 0.603(1-alpha) - 0.441(1-alpha)^2
                              + 1.223(1-alpha)^3].

    Works for complex ``alpha`` (used for the complex-step derivative).
    """
    a = alpha
    pb = _p_inf(a) + 4.0 / span_ratio * (_p_4(a) - _p_inf(a))
    return np.sqrt(a) * pb / ((1 + 2 * a) * (1 - a) ** 1.5)


def g_tpb(alpha, span_ratio=3.0, alpha0=None):
    """LEFM energy-release function g(alpha) for sigma_N of doc/theory/specimens_measurement.md#measurements.

    G = sigma_N^2 D g(alpha) / E with sigma_N = 3 P S / (2 b (D - a0)^2)
    fixed by the *notch* depth a0 = alpha0 D (a load measure, independent of
    the current crack length alpha D).  Since sigma_N0 = sigma_N (1-alpha0)^2,

        g(alpha) = (1 - alpha0)^4 k_beta(alpha)^2,

    ``alpha0`` defaults to ``alpha`` (g evaluated at the notch).  Plane
    stress: E, not E/(1-nu^2) (doc/theory/specimens_measurement.md#analyses).  The normalisation constant cancels
    in g/g', so c_f and D0 do not depend on it; G_f and K_IC do.
    """
    if alpha0 is None:
        alpha0 = np.real(alpha)
    return (1.0 - alpha0) ** 4 * k_tpb(alpha, span_ratio) ** 2


def dg_tpb(alpha, span_ratio=3.0, alpha0=None, h=1e-20):
    """g'(alpha) = dg/dalpha at fixed sigma_N (alpha0 fixed); complex step."""
    alpha = np.asarray(alpha, dtype=float)
    if alpha0 is None:
        alpha0 = alpha
    return np.imag(g_tpb(alpha + 1j * h, span_ratio, alpha0)) / h


# ----------------------------------------------------------------------------
# size-effect laws
# ----------------------------------------------------------------------------


def size_effect_law(D, Bft, D0):
    """Bazant: sigma_N = B f_t / sqrt(1 + D / D0)."""
    return Bft / np.sqrt(1.0 + np.asarray(D, float) / D0)


def size_effect_fit(D, sigma_N, E=None, alpha0=0.2, span_ratio=3.0, ft=None):
    """Bazant size-effect regression and the derived fracture parameters.

    Linear regression (scipy.stats.linregress) of Y = 1/sigma_N^2 on X = D:
    Y = A X + C.  B f_t = 1/sqrt(C), D0 = C/A.  With E (Pa):
    G_f = g(alpha0)/(A E), c_f = g(alpha0) C/(g'(alpha0) A), K_IC =
    sqrt(E G_f); with f_t also: l_ch = E G_f / f_t^2.  Brittleness number per
    size beta = D/D0 = g(alpha0) D / (g'(alpha0) c_f) (Bazant; doc/theory/specimens_measurement.md#analyses prints
    g and g' the other way round, see the doc page).  g from :func:`g_tpb`.
    Units: D in m, sigma_N in Pa -> G_f N/m, c_f m, K_IC Pa m^0.5.
    """
    D = _check_positive_data("D", D)
    sig = _check_positive_data("sigma_N", sigma_N)
    if D.size < 2:
        raise ValueError("size-effect fit needs at least two sizes")
    X, Y = D, 1.0 / sig ** 2
    if np.unique(X).size < 2:
        raise ValueError("size-effect fit needs at least two different sizes")
    reg = stats.linregress(X, Y)
    A, C = float(reg.slope), float(reg.intercept)
    out = {"A": A, "C": C, "rvalue": float(reg.rvalue),
           "stderr_A": float(reg.stderr),
           "stderr_C": float(getattr(reg, "intercept_stderr", np.nan)),
           "alpha0": alpha0, "span_ratio": span_ratio,
           "D": D.tolist(), "sigma_N": sig.tolist(),
           "valid": A > 0 and C > 0}
    out["Bft"] = 1.0 / math.sqrt(C) if C > 0 else float("nan")
    out["D0"] = C / A if (A > 0 and C > 0) else float("nan")
    g0 = float(g_tpb(alpha0, span_ratio, alpha0))
    dg0 = float(dg_tpb(alpha0, span_ratio, alpha0))
    out["g0"], out["dg0"] = g0, dg0
    out["cf"] = g0 * C / (dg0 * A) if out["valid"] else float("nan")
    # brittleness number beta = D/D0 = g(alpha0) D / (g'(alpha0) c_f) (Bazant); the
    # spec's printed g'(alpha0) D / (g(alpha0) c_f) has g and g' swapped (it would
    # give (g'/g)^2 D/D0, inconsistent with its own D0 = C/A and c_f).
    out["beta"] = (g0 * D / (dg0 * out["cf"])).tolist() if out["valid"] else None
    out["E"], out["ft"] = E, ft
    for k in ("Gf", "KIC", "lch"):
        out[k] = None
    if E is not None and A > 0:
        out["Gf"] = g0 / (A * E)
        out["KIC"] = math.sqrt(E * out["Gf"])
        if ft:
            out["lch"] = E * out["Gf"] / ft ** 2
    return out


def aggregate_size_law(a0, d_max, Bft, n):
    """sigma_N = B f_t / sqrt(1 + 2 a0 / (n d_max))."""
    return Bft / np.sqrt(1.0 + 2.0 * np.asarray(a0, float) / (n * np.asarray(d_max, float)))


def aggregate_size_fit(a0, d_max, sigma_N):
    """Aggregate size-effect law (doc/theory/specimens_measurement.md#analyses): X = a0/d_max, Y = 1/sigma_N^2.

    Y = A X + C -> B f_t = 1/sqrt(C), n = 2C/A (D0 = n d_max D / (2 a0)).
    ``a0`` scalar or array (same beam size, so usually a scalar).
    """
    d = _check_positive_data("d_max", d_max)
    _check_positive_data("a0", np.atleast_1d(a0))
    _check_positive_data("sigma_N", sigma_N)
    if d.size < 2 or np.unique(d).size < 2:
        raise InputError("aggregate size fit needs at least two different d_max")
    X = np.broadcast_to(np.asarray(a0, float), d.shape) / d
    Y = 1.0 / np.asarray(sigma_N, float) ** 2
    reg = stats.linregress(X, Y)
    A, C = float(reg.slope), float(reg.intercept)
    return {"A": A, "C": C, "rvalue": float(reg.rvalue),
            "Bft": 1.0 / math.sqrt(C) if C > 0 else float("nan"),
            "n": 2.0 * C / A if A != 0 else float("nan"),
            "X": X.tolist(), "sigma_N": np.asarray(sigma_N, float).tolist(),
            "d_max": d.tolist(), "valid": A > 0 and C > 0}


def brazilian_size_law(d_max, Bft, d0):
    """sigma_N = B f_t / sqrt(1 + d0 / d_max)."""
    return Bft / np.sqrt(1.0 + d0 / np.asarray(d_max, float))


def brazilian_size_fit(d_max, sigma_N):
    """Least-squares fit of sigma_N = B f_t / sqrt(1 + d0/d_max).

    Relative residuals (sigma_fit - sigma)/sigma minimised with
    scipy.optimize.least_squares (trust-region reflective, d0 >= 0, B f_t >
    0), started from the linearisation 1/sigma^2 = 1/(Bft)^2 (1 + d0/d_max).
    """
    d = _check_positive_data("d_max", d_max)
    s = _check_positive_data("sigma_N", sigma_N)
    if d.size < 2 or np.unique(d).size < 2:
        raise InputError("Brazilian size fit needs at least two different d_max")
    reg = stats.linregress(1.0 / d, 1.0 / s ** 2)
    C, A = reg.intercept, reg.slope
    B0 = 1.0 / math.sqrt(C) if C > 0 else float(np.max(s))
    d00 = A / C if (A > 0 and C > 0) else float(np.median(d))

    def res(p):
        return brazilian_size_law(d, p[0], p[1]) / s - 1.0
    sol = optimize.least_squares(res, [B0, d00], bounds=([0, 0], [np.inf, np.inf]),
                                 x_scale=[B0, max(d00, 1e-6)])
    return {"Bft": float(sol.x[0]), "d0": float(sol.x[1]),
            "rms_rel": float(np.sqrt(np.mean(sol.fun ** 2))),
            "success": bool(sol.success), "d_max": d.tolist(), "sigma_N": s.tolist()}


# ----------------------------------------------------------------------------
# Brazilian disc: Hondros solution
# ----------------------------------------------------------------------------


def hondros(rho, F, R, thickness, alpha):
    """Hondros stresses along the *loaded* diameter (doc/theory/specimens_measurement.md#analyses), tension +.

    Load F spread over an arc 2 alpha (alpha = half-angle, rad), disc radius
    R, thickness l, rho = r/R:
        sigma_xx = F/(pi R l alpha) [ (1-rho^2) sin 2a / (1 - 2 rho^2 cos 2a + rho^4)
                                      - atan((1+rho^2)/(1-rho^2) tan a) ]
        sigma_yy = -F/(pi R l alpha) [ same first term + atan(...) ]
    (sigma_xx across, sigma_yy along the loaded diameter.)  Returns
    (sigma_xx, sigma_yy).  The atan is evaluated with arctan2 so rho = 1 is
    finite.
    """
    rho = np.abs(np.asarray(rho, float))
    q = F / (math.pi * R * thickness * alpha)
    r2 = rho ** 2
    first = (1 - r2) * math.sin(2 * alpha) / (1 - 2 * r2 * math.cos(2 * alpha) + r2 ** 2)
    at = np.arctan2((1 + r2) * math.tan(alpha), (1 - r2))
    return q * (first - at), -q * (first + at)


def hondros_horizontal(rho, F, R, thickness, alpha):
    """Hondros stresses along the *horizontal* (unloaded) diameter, tension +.

        sigma_xx = F/(pi R l alpha) [ (1-rho^2) sin 2a / (1 + 2 rho^2 cos 2a + rho^4)
                                      - atan((1-rho^2)/(1+rho^2) tan a) ]
        sigma_yy = -F/(pi R l alpha) [ same first term + atan(...) ]
    Matches :func:`hondros` at the centre and the point-load (alpha -> 0)
    solution; both vanish at rho = 1 (free rim).  Returns (sigma_xx, sigma_yy).
    """
    rho = np.abs(np.asarray(rho, float))
    q = F / (math.pi * R * thickness * alpha)
    r2 = rho ** 2
    first = (1 - r2) * math.sin(2 * alpha) / (1 + 2 * r2 * math.cos(2 * alpha) + r2 ** 2)
    at = np.arctan((1 - r2) / (1 + r2) * math.tan(alpha))
    return q * (first - at), -q * (first + at)


# ----------------------------------------------------------------------------
# load stages and crack events
# ----------------------------------------------------------------------------

PRE_STAGES = (0.4, 0.6, 0.8)
POST_STAGES = (0.8, 0.6, 0.4, 0.36)


def stage_label(branch, frac):
    if branch == "peak":
        return "peak"
    return "%s%d" % (branch, int(round(frac * 100)))


def load_stages(force, step=None, time=None, pre=PRE_STAGES, post=POST_STAGES,
                smooth=1):
    """Load stages of a force history.

    pre-peak stage f: first sample (before the peak) with F >= f P_max;
    peak: sample of P_max; post-peak stage f: first sample after the peak with
    F <= f P_max.  ``smooth`` > 1 applies a centred moving average of that
    many samples (scipy.ndimage.uniform_filter1d) before the search, against
    dynamic noise; the reported force is the raw one at the chosen sample.
    Returns a list of dicts (label, branch, fraction, index, step, time,
    force) in loading order; stages not reached are included with index None.
    """
    F = np.asarray(force, float)
    Fs = F
    if smooth and smooth > 1:
        from scipy.ndimage import uniform_filter1d
        Fs = uniform_filter1d(F, int(smooth), mode="nearest")
    ipk = int(np.nanargmax(Fs))
    Pm = Fs[ipk]
    stages = []

    def rec(branch, frac, idx):
        d = {"label": stage_label(branch, frac), "branch": branch, "fraction": frac,
             "index": idx, "step": None, "time": None, "force": None}
        if idx is not None:
            d["force"] = float(F[idx])
            if step is not None:
                d["step"] = int(np.asarray(step)[idx])
            if time is not None:
                d["time"] = float(np.asarray(time)[idx])
        stages.append(d)

    for f in sorted(pre):
        hit = np.nonzero(Fs[:ipk + 1] >= f * Pm)[0]
        rec("pre", f, int(hit[0]) if hit.size else None)
    rec("peak", 1.0, ipk)
    for f in sorted(post, reverse=True):
        hit = np.nonzero(Fs[ipk:] <= f * Pm)[0]
        rec("post", f, ipk + int(hit[0]) if hit.size else None)
    return stages


EVENT_MODES = {1: "tension failure", 2: "shear failure", 3: "softening started",
               4: "softening bond broken"}


def classify_energy(energy, n_classes=4, edges=None):
    """AE-like energy classes of crack events.

    Classes 1..n are log-spaced in released energy: by default ``n_classes``
    equal bins of log10(E) between the smallest and the largest positive
    energy (edges = numpy.geomspace(E_min, E_max, n+1)); explicit ``edges``
    (J, increasing) override.  Events with E <= 0 (e.g. 'softening started'
    records that release nothing yet) get class 0.  Returns (classes, edges).
    """
    E = np.asarray(energy, float)
    cls = np.zeros(E.shape, dtype=np.int64)
    pos = E > 0
    if edges is None:
        if not np.any(pos):
            return cls, np.array([])
        lo, hi = E[pos].min(), E[pos].max()
        if hi <= lo:
            hi = lo * 10.0
        edges = np.geomspace(lo, hi, n_classes + 1)
    edges = np.asarray(edges, float)
    inner = edges[1:-1]
    cls[pos] = np.digitize(E[pos], inner) + 1
    return cls, edges


def events_until(events, t):
    """Mask of events with time <= t (events dict with a ``time`` column)."""
    return np.asarray(events["time"], float) <= t


# ----------------------------------------------------------------------------
# bonds: FPZ, crack path, bonds in tension
# ----------------------------------------------------------------------------


def bond_states(bonds):
    """(crack, softening) masks of a bond snapshot.

    crack: status == 2 (broken) or D >= 1; softening: 0 < D < 1 and not crack.
    Status 1 with D == 0 (a residual parallel bond) is neither.
    """
    st = np.asarray(bonds["status"]) if "status" in bonds else None
    D = np.asarray(bonds["D"], float) if "D" in bonds else np.zeros(len(bonds["x"]))
    crack = D >= 1.0
    if st is not None:
        crack = crack | (st == 2)
    soft = (D > 0) & (D < 1) & ~crack
    return crack, soft


def _contiguous_top(ys, start, max_gap):
    """Walk up the sorted values ``ys`` from ``start`` while gaps <= max_gap."""
    top = start
    for y in np.sort(ys):
        if y <= top:
            continue
        if y - top > max_gap:
            break
        top = y
    return top


def fpz_length(bonds, x_mid, half_width, y_notch_tip=None, max_gap=None):
    """FPZ length along the ligament from one bond snapshot.

    Rule (doc/theory/specimens_measurement.md#measurements leaves the details open):
    1. band: bonds with |x - x_mid| <= half_width;
    2. crack bonds (broken or D >= 1) and softening bonds (0 < D < 1), see
       :func:`bond_states`;
    3. crack tip y_tip: starting from the notch tip (``y_notch_tip``; if None,
       the lowest crack bond, or without any the lowest softening bond), go up
       through the crack bonds of the band, sorted by y, as long as each next
       one is within ``max_gap`` of the previous -> y_tip = last one reached;
    4. FPZ end: from y_tip go up the same way through the softening bonds of
       the band lying above y_tip -> y_end;
    5. L_FPZ = y_end - y_tip (0 if no softening bond within max_gap above the
       tip).  Isolated softening or broken bonds elsewhere (e.g. under the
       loading platen) are ignored by the contiguity rule.
    ``max_gap`` defaults to half_width / 4.  Returns a dict with L_fpz,
    y_tip, y_end, n_crack, n_soft (in the band).
    """
    if max_gap is None:
        max_gap = 0.25 * half_width
    x = np.asarray(bonds["x"], float)
    y = np.asarray(bonds["y"], float)
    crack, soft = bond_states(bonds)
    band = np.abs(x - x_mid) <= half_width
    yc, ys = y[band & crack], y[band & soft]
    if y_notch_tip is not None:
        start = float(y_notch_tip)
    elif yc.size:
        start = float(yc.min())
    elif ys.size:
        start = float(ys.min())
    else:
        return {"L_fpz": 0.0, "y_tip": None, "y_end": None, "n_crack": 0, "n_soft": 0}
    y_tip = _contiguous_top(yc, start, max_gap) if yc.size else start
    above = ys[ys > y_tip]
    y_end = _contiguous_top(above, y_tip, max_gap) if above.size else y_tip
    return {"L_fpz": float(y_end - y_tip), "y_tip": float(y_tip), "y_end": float(y_end),
            "n_crack": int(yc.size), "n_soft": int(ys.size)}


def fpz_from_events(x, y, time, t_peak, x_mid, y_notch_tip, half_width, max_gap):
    """Process-zone length at the peak from the failure events (the acoustic-emission
    analogue): the events up to ``t_peak`` within ``half_width`` of ``x_mid`` are walked
    up from the notch tip, sorted by y, as long as each next one is within ``max_gap`` of
    the previous (:func:`_contiguous_top`); L = y_top - y_notch_tip.  Isolated events
    elsewhere (e.g. under the platen) are ignored.  Returns a dict with L_fpz, y_top,
    n_events (events in the band up to the peak)."""
    x, y, t = (np.asarray(v, float) for v in (x, y, time))
    sel = (t <= t_peak) & (np.abs(x - x_mid) <= half_width) & (y >= y_notch_tip - max_gap)
    ys = y[sel]
    if not ys.size:
        return {"L_fpz": 0.0, "y_top": float(y_notch_tip), "n_events": 0}
    top = _contiguous_top(ys, float(y_notch_tip), max_gap)
    return {"L_fpz": float(top - y_notch_tip), "y_top": float(top), "n_events": int(ys.size)}


def crack_path(x, y, bin_width, y_range=None):
    """Crack path from broken-bond (or event) positions.

    Returns (y_centres, x_median, count) per horizontal slice of height
    ``bin_width``; slices without points are dropped.
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.size == 0:
        return np.array([]), np.array([]), np.array([], dtype=int)
    lo, hi = y_range if y_range is not None else (y.min(), y.max() + 1e-12)
    edges = np.arange(lo, hi + bin_width, bin_width)
    idx = np.digitize(y, edges) - 1
    yc, xm, cnt = [], [], []
    for k in range(len(edges) - 1):
        sel = idx == k
        if np.any(sel):
            yc.append(0.5 * (edges[k] + edges[k + 1]))
            xm.append(float(np.median(x[sel])))
            cnt.append(int(sel.sum()))
    return np.array(yc), np.array(xm), np.array(cnt)


def tension_bonds(bonds, fractions=(0.1, 0.2, 0.3)):
    """Bonds in tension above fractions of the largest tensile bond force.

    Only unbroken bonds count; fn > 0 is tension.  Returns (fn_max, {f: mask})
    with mask = fn > f fn_max.
    """
    fn = np.asarray(bonds["fn"], float)
    alive = np.ones(fn.shape, bool)
    if "status" in bonds:
        alive = np.asarray(bonds["status"]) != 2
    ten = fn[alive & (fn > 0)]
    fmax = float(ten.max()) if ten.size else 0.0
    return fmax, {f: alive & (fn > f * fmax) & (fn > 0) for f in fractions}


# ----------------------------------------------------------------------------
# particle stress, measurement circles, ligament profile, strain rate
# ----------------------------------------------------------------------------


def particle_volume(radius, thickness=1.0, dim=2):
    """pi r^2 t (2D disc of model thickness t) or 4/3 pi r^3 (3D)."""
    r = np.asarray(radius, float)
    return math.pi * r ** 2 * thickness if dim == 2 else 4.0 / 3.0 * math.pi * r ** 3


def particle_stress(S, radius, thickness=1.0, dim=2):
    """Per-particle stress from ``compute stress/atom`` output.

    LAMMPS writes S = -(per-atom pressure) x volume, i.e. stress x volume with
    tension positive (sum over atoms of S_xx+S_yy+S_zz = -3PV).  The particle
    stress is S / V_p, V_p = pi r^2 t.  ``S`` is an array or a tuple of arrays.
    """
    V = particle_volume(radius, thickness, dim)
    if isinstance(S, (tuple, list)):
        return tuple(np.asarray(s, float) / V for s in S)
    return np.asarray(S, float) / V


def disk_overlap_area(d, r1, r2):
    """Area of the intersection of two discs with centre distance d."""
    d = np.asarray(d, float)
    r1 = np.broadcast_to(np.asarray(r1, float), d.shape)
    r2 = np.broadcast_to(np.asarray(r2, float), d.shape)
    out = np.zeros(d.shape)
    rmin = np.minimum(r1, r2)
    inside = d <= np.abs(r1 - r2)
    out[inside] = math.pi * rmin[inside] ** 2
    part = (~inside) & (d < r1 + r2)
    if np.any(part):
        dd, a, b = d[part], r1[part], r2[part]
        c1 = np.clip((dd ** 2 + a ** 2 - b ** 2) / (2 * dd * a), -1, 1)
        c2 = np.clip((dd ** 2 + b ** 2 - a ** 2) / (2 * dd * b), -1, 1)
        k = np.sqrt(np.clip((-dd + a + b) * (dd + a - b) * (dd - a + b) * (dd + a + b), 0, None))
        out[part] = a ** 2 * np.arccos(c1) + b ** 2 * np.arccos(c2) - 0.5 * k
    return out


def circle_stress(x, y, radius, S, centres, rc, thickness=1.0, method="corrected"):
    """Average stress in measurement circles (2D), doc/theory/specimens_measurement.md#stress-in-a-measurement-circle.

    ``S``: dict with 'xx', 'yy', 'xy' per-atom stress x volume arrays (LAMMPS
    units, see :func:`particle_stress`).  For circle m of radius rc (volume
    V_m = pi rc^2 t), P = particles whose centres lie inside, V_p = pi r^2 t:

    * ``'corrected'`` (default, doc/theory/specimens_measurement.md#stress-in-a-measurement-circle):
      sigma = (1 - n)/sum_P V_p sum_P S_p, with the porosity n of the circle
      computed exactly from the disc-circle intersection areas of all
      particles (cut ones included): 1 - n = sum_all |disc ∩ circle| t / V_m.
      This is sum_P S_p / V_m times the edge correction (1-n) V_m / sum_P V_p.
    * ``'plain'``: sum_P S_p / V_m (no edge correction; what LAMMPS chunk
      averaging of stress/atom over a region gives).
    * ``'solid'``: sum_P S_p / sum_P V_p (average stress in the solid phase;
      larger than the continuum stress by 1/(1-n)).

    Returns a dict of arrays: xx, yy, xy, porosity, count.
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    r = np.asarray(radius, float)
    centres = np.atleast_2d(np.asarray(centres, float))
    tree = cKDTree(np.column_stack([x, y]))
    rmax = float(r.max()) if r.size else 0.0
    Vm = math.pi * rc ** 2 * thickness
    Vp = math.pi * r ** 2 * thickness
    res = {k: np.full(len(centres), np.nan) for k in ("xx", "yy", "xy", "porosity")}
    res["count"] = np.zeros(len(centres), dtype=np.int64)
    for m, (cx, cy) in enumerate(centres):
        cand = np.asarray(tree.query_ball_point((cx, cy), rc + rmax), dtype=np.int64)
        if cand.size == 0:
            continue
        d = np.hypot(x[cand] - cx, y[cand] - cy)
        ins = cand[d <= rc]
        solid = float(disk_overlap_area(d, r[cand], rc).sum()) * thickness
        res["porosity"][m] = 1.0 - solid / Vm
        res["count"][m] = ins.size
        if ins.size == 0:
            continue
        sumV = float(Vp[ins].sum())
        if method == "corrected":
            fac = (solid / Vm) / sumV
        elif method == "plain":
            fac = 1.0 / Vm
        elif method == "solid":
            fac = 1.0 / sumV
        else:
            raise ValueError("method must be corrected, plain or solid")
        for k in ("xx", "yy", "xy"):
            if k in S and S[k] is not None:
                res[k][m] = fac * float(np.asarray(S[k], float)[ins].sum())
    return res


def ligament_profile(x, y, radius, S, x_mid, y_lo, y_hi, rc, spacing=None,
                     thickness=1.0, method="corrected"):
    """Normal-stress profile sigma_xx(y) on the ligament.

    Measurement circles of radius ``rc`` centred at (x_mid, y_k), y_k from
    y_lo + rc to y_hi - rc every ``spacing`` (default rc, i.e. circles
    overlapping by half).  Returns (y_k, result dict of :func:`circle_stress`).
    """
    spacing = rc if spacing is None else spacing
    yk = np.arange(y_lo + rc, y_hi - rc + 1e-12 * abs(y_hi - y_lo), spacing)
    cen = np.column_stack([np.full(yk.shape, x_mid), yk])
    return yk, circle_stress(x, y, radius, S, cen, rc, thickness, method)


def fracture_zone_from_profile(y, sigma, y_tip):
    """Fracture-zone length read from a normal-stress profile (brittle bond).

    Distance from the traction-free crack tip ``y_tip`` to the position of
    the largest tensile normal stress above it (the stress rises through the
    softening zone and falls in the elastic region ahead of it).
    Returns (length, y_peak); (0, None) if no profile point lies above y_tip.
    """
    y = np.asarray(y, float)
    s = np.asarray(sigma, float)
    sel = (y >= y_tip) & np.isfinite(s)
    if not np.any(sel):
        return 0.0, None
    i = np.argmax(np.where(sel, s, -np.inf))
    return float(y[i] - y_tip), float(y[i])


def velocity_gradient(pos, vel, centre=None, radius=None):
    """Least-squares velocity gradient L (v = v0 + L (x - x_c)) in a circle.

    ``pos``, ``vel``: (N, d) arrays.  With ``centre`` and ``radius`` only the
    particles whose centres lie inside are used.  Solved with
    numpy.linalg.lstsq.  Returns dict L (d x d), strain_rate = sym(L), spin =
    skew(L), v0, count.
    """
    pos = np.atleast_2d(np.asarray(pos, float))
    vel = np.atleast_2d(np.asarray(vel, float))
    if centre is not None and radius is not None:
        sel = np.linalg.norm(pos - np.asarray(centre, float), axis=1) <= radius
        pos, vel = pos[sel], vel[sel]
    dim = pos.shape[1]
    if pos.shape[0] < dim + 1:
        raise ValueError("need at least %d particles for the velocity gradient" % (dim + 1))
    xc = pos.mean(axis=0) if centre is None else np.asarray(centre, float)
    M = np.column_stack([np.ones(len(pos)), pos - xc])
    coef, *_ = np.linalg.lstsq(M, vel, rcond=None)
    L = coef[1:].T
    return {"L": L, "strain_rate": 0.5 * (L + L.T), "spin": 0.5 * (L - L.T),
            "v0": coef[0], "count": int(len(pos))}
