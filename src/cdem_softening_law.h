/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: exponential-softening contact bond (doc/theory/softening_bond.md), kernel.
   Header-only, no LAMMPS types.

   Kernel interface (the same shape as cdem_parallel_law.h; doc/theory/README.md):
     SofteningBondParams   per bond type, as given to bond_coeff: form
                           SOFT_STIFFNESS (kn ks Sn Ss per contact, 2D per unit
                           thickness) or SOFT_MODULUS (E kappa sigma_n sigma_s,
                           deformability method), then ufn ufs mu;
                           p.validate() -> ParamError (cdem_vec.h): ok(), or
                           param, value, rule; message() "<param> = <value><unit> <rule>".
                           The elastic limit u_e = S/k of the modulus form depends
                           on the radii: validate_section(p, g) checks it per bond.
     SofteningBondSection  per bond: make_section(p, Ri, Rj, thickness, dim)
                           (kn, ks in N/m, Sn, Ss in N, per contact)
     SofteningBondState    per-bond history, 13 doubles; init_state(p, g, s)
     SofteningBondIncrement kinematic input of one step (un, dus)
     update(p, g, s, inc, dtol[, flags]) -> SofteningBondOutcome, once per bond and step
     (flags: SOFT_OUT_EVENTS, mode_mix and energy_released on event steps only;
     SOFT_SOLVE_REFERENCE, the reference solver):
       broke             the bond broke THIS step (rule 5)
       mode              FailMode: FAIL_DAMAGE when broke, else FAIL_NONE
       removed           the adapter deletes the bond now (= broke)
       started_softening damage first became > 0 this step (rule 6)
       energy_released   J, energy dissipated by the bond so far, work - stored
                         (rule 7; on the breaking step all the work done on it)
       mode_mix          degrees, 0 = mode I, 90 = mode II (rule 8)
       fn, fs            forces on j at the end of the step (rule 4; 0 once broken)
     Style option: dtol (validate_dtol).  The adapter computes the opening and
     the shear increment, moves the stored vectors us, ff into the new bond
     frame (BondBPMEvolving::carry, cdem::tangent_rotation) before calling update().

   Section (make_section), r = min(Ri, Rj), L = Ri + Rj:
     SOFT_STIFFNESS: kn, ks, Sn, Ss as given, times t in 2D (per unit thickness)
     SOFT_MODULUS:   A_c = contact_area(r, t, dim) (2 r t or pi r^2),
                     kn = E A_c / L, ks = kn / kappa, Sn = sigma_n A_c, Ss = sigma_s A_c
   Below, k_n, k_s, S_n, S_s are the section's; u_f^n, u_f^s, mu the params'.

   Law (k = n normal, s shear; <x> = max(x,0); all per contact, 2D per t):

   (1) Elastic limits  u_e^n = S_n/k_n,  u_e^s = S_s/k_s.  validate() and
       validate_section() require k, S, u_f > 0 and finite, mu >= 0,
       u_f^n > u_e^n and u_f^s > u_e^s.

   (2) Pure-mode damage  D^k(u) = 0 for u <= u_e, else
         D^k(u) = 1 - (u_e/u) exp(-(u - u_e)/(u_f - u_e)),
       so F = (1-D) k u = S exp(-(u-u_e)/(u_f-u_e)) beyond the peak.
       Internally damage is carried as L = -ln(1-D) in [0, inf):
         L^k(u) = x + ln(1 + x (rho-1)),  x = (u-u_e)/(u_f-u_e), rho = u_f/u_e.
       Inverse u_k*(D): the u with D^k(u) = D, from Newton on
         h(x) = x + ln(1 + x(rho-1)) - L = 0    [<=> (1+x(rho-1)) e^x = 1/(1-D)];
       h is increasing and concave, so Newton started below the root
       (x0 = max(L/rho, L - ln(1+L(rho-1)))) climbs monotonically to it: no
       overshoot, no NaN, for rho -> 1+ (brittle) as for rho = 1000 (ductile).

   (3) Mixed mode (reconciles the study's D = max(D^n, D^s) with its ellipse):
       loading function, with u_n*, u_s* the pure-mode displacements at the
       current damage,
         f(D) = (<u_n>/u_n*(D))^2 + (|u_s|/u_s*(D))^2 - 1,
       |u_s| being the magnitude of the slip p of (4) (= |us| unless compressed).
       Since F_k = (1-D) k_k u_k and S_k,sof(D) = (1-D) k_k u_k*(D), f <= 0 is
       the ellipse (F_n/S_n,sof)^2 + (F_s/S_s,sof)^2 <= 1: at D = 0 the
       study's (F_n/S_n)^2 + (F_s/S_s)^2 = 1, in pure modes exactly (2).
       If f(D_old) <= 0: nothing changes (elastic fast path, no transcendental
       call; unloading and reloading run along the secant).  Else D_new in (D_old,1) solves
       f(D_new) = 0: f is strictly decreasing in L, bracketed by
         max(L_old, L^n(<u_n>), L^s(|u_s|)) <= L <= max(L^n(sqrt2 <u_n>), L^s(sqrt2 |u_s|)),
       solved on the ellipse (softening_solve_warm: Newton in z = ln t with
       u_n* = <u_n> sqrt(1+t^2), u_s* = |u_s| sqrt(1+1/t^2), warm-started from the
       cached u*, no nested inverse; closed form L^k(u) in pure modes); the same
       root to round-off as softening_solve_L_reference (Newton on L with
       bisection fallback to |dL| <= 1e-14 L), which is its fallback.  The shrinking ellipses are similar iff
       k_n u_f^n/S_n = k_s u_f^s/S_s (equal rho); nothing here assumes it.
       1-D is floored at kMinFreeFraction (1e-15) so that D < 1 in double.

   (4) Forces.  Normal (tension +; on j: -fn n, on i: +fn n):
         u_n > 0: fn = (1-D) k_n u_n;   u_n <= 0: fn = k_n u_n (no damage).
       Shear (us, fs, ff: of / on j relative to i; on i: -fs).  The bond is an
       undamaged fraction (1-D), elastic on the total shear displacement us,
       in parallel with a damaged fraction D that is a frictional element: a
       spring k_s with elastic displacement w in series with a Coulomb slider
       of slip p, us = w + p (the (1-D)/D split of damage-friction interface
       models, e.g. Alfano & Sacco 2006; unlike there, damage is driven by the
       slip p, not by us).  The state stores the element's force ff = -k_s w
       (kept, and rotated with the frame, also while D = 0, where it does not
       enter fs but sets p):
         trial   ff <- ff - k_s dus;    then  |ff| <= C = mu <-fn>
                 (radial return ff <- C ff/|ff| when exceeded; ff = 0 when
                 C = 0, i.e. fn >= 0 or mu = 0: then w = 0 and p = us);
         slip    p = us + ff/k_s        (the displacement in excess of the
                                          frictional stick part w);
         force   fs = -(1-D) k_s us + D ff  =  -(1-D) k_s p + ff.
       Damage is driven by p: the loading function (3) is evaluated with
       |p| in place of |u_s| (and <u_n>, = 0 in compression).  Hence
       (i)   before damage fs = -k_s us in every state (elastic stiffness k_s);
       (ii)  |fs| <= S'_s = mu <-fn> + S_s,sof(D),  S_s,sof(D) = (1-D) k_s u_s*(D)
             (|ff| <= C and |p| <= u_s*(D)), with equality while the slider
             slides and damage grows along one direction.  Under a constant compression N and monotonic
             shear from rest: |fs| = k_s |us| until |us| = u_e^s + mu N/k_s,
             i.e. peak S_s + mu N; then |p| = |us| - mu N/k_s and
             |fs| = mu N + S_s exp(-(|p| - u_e^s)/(u_f^s - u_e^s)) -> mu N, D < 1;
       (iii) with fn >= 0: ff = 0, p = us, fs = -(1-D) k_s us exactly as in
             pure mode II / tension-shear;
       (iv)  reversal: while the slider sticks p is frozen (no damage) and
             the stiffness is (1-D) k_s + D k_s = k_s; after |ff| reaches C the
             other way the slider slides back, p unloads along the secant,
             and damage grows again only once |p| exceeds u_s*(D).  A change
             of C with us frozen only shrinks ff (if C drops) or keeps it; a
             drop of C (down to 0 on release of the compression) moves p by
             the released |dff|/k_s along w and can raise D.

   (5) Broken when 1-D < dtol AND not in compression (u_n >= 0, i.e. no
       compressive normal force and hence no friction; u_n = 0 is pure mode
       II): status = BROKEN, broke = removed = true, mode = FAIL_DAMAGE,
       forces 0 (the adapter deletes the bond; contact alone acts afterwards).  Under compression (u_n < 0) a
       bond is never declared broken (it keeps sliding at mu |F_n|); it breaks
       on the first step it is no longer compressed while 1-D < dtol.

   (6) started_softening = true on the step D first exceeds 0 (INTACT ->
       SOFTENING).  A very brittle bond may start and break in the same step.

   (7) Work (trapezoidal), with F_old recomputed from the state at step start:
         work += W_n - 0.5 (fs_old + fs).dus,
         W_n = 0.5 (fn_old + fn) (u_n - u_n,prev), or, when the step crosses
         u_n = 0 (u_n,prev u_n < 0, fn = 0 there on both branches),
         W_n = 0.5 fn_old (0 - u_n,prev) + 0.5 fn u_n
       (the breaking step uses the forces just before deletion).
       stored = 0.5 k_n' u_n^2 + 0.5 (1-D) k_s |us|^2 + 0.5 D |ff|^2 / k_s
       (= 0.5 k_n' u_n^2 + 0.5 (1-D) k_s |us|^2 + 0.5 D k_s |w|^2),
       k_n' = (1-D) k_n in tension, k_n in compression (0 once broken);
       energy_released = work - stored.  In continuous time the dissipation rate is
         D k_s |w| |dp/dt| (friction) + 0.5 dD/dt k_s (|us|^2 - |w|^2) (damage),
       both >= 0 (damage grows only while |p| grows, i.e. p.w > 0).
   (8) mode_mix = atan2(|p|/u_s*, <u_n>/u_n*) in degrees (0 = I, 90 = II;
       p = us without compression).
------------------------------------------------------------------------- */
#ifndef CDEM_SOFTENING_LAW_H
#define CDEM_SOFTENING_LAW_H

#include "cdem_contact_law.h"
#include "cdem_vec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace cdem {

enum SofteningForm { SOFT_STIFFNESS = 0, SOFT_MODULUS = 1 };

struct SofteningBondParams {    // per bond type, as given to bond_coeff
  int form;                     // SofteningForm: what the next four values are
  double kn_or_E;               // STIFFNESS: kn (N/m per contact; 2D per unit thickness)   MODULUS: E (Pa)
  double ks_or_kappa;           // STIFFNESS: ks (N/m, ditto)                                MODULUS: kappa = kn/ks
  double Sn_or_sn;              // STIFFNESS: Sn (N, ditto)                                  MODULUS: sigma_n (Pa)
  double Ss_or_ss;              // STIFFNESS: Ss (N, ditto)                                  MODULUS: sigma_s (Pa)
  double ufn, ufs;              // m softening parameters (u_f), must be > u_e = S/k
  double mu;                    // friction coefficient (compression-shear)
  ParamError validate() const;  // STIFFNESS: everything; MODULUS: signs (u_e: validate_section)
};

struct SofteningBondSection {   // per contact (make_section)
  double kn, ks;                // N/m normal / shear stiffness
  double Sn, Ss;                // N normal / shear strength
};

enum SofteningStatus { SOFT_INTACT = 0, SOFT_SOFTENING = 1, SOFT_BROKEN = 2 };

// Smallest 1-D the kernel keeps (D < 1 stays representable). dtol must exceed it.
constexpr double kMinFreeFraction = 1e-15;

// Per-bond state; POD of doubles only, stored verbatim in LAMMPS bond history.
struct SofteningBondState {
  double un_prev;               // [0]    opening at previous step (m, tension +)
  double us[3];                 // [1-3]  total shear displacement of j rel. i (m), rotated by adapter
  double ff[3];                 // [4-6]  force of the frictional element (N), |ff| <= mu <-F_n>, rotated by adapter;
                                //        the shear force is -(1-D) ks us + D ff (softening_shear_force)
  double D;                     // [7]    damage in [0,1), irreversible
  double ustar_n, ustar_s;      // [8,9]  u_n*(D), u_s*(D) (= u_e at D = 0)
  double work;                  // [10]   work done on the bond so far (J), trapezoidal
  double status;                // [11]   SofteningStatus as double
  double omD;                   // [12]   1 - D, kept apart for precision as D -> 1
  static constexpr int size = 13;
};
static_assert(sizeof(SofteningBondState) == SofteningBondState::size * sizeof(double),
              "SofteningBondState must be 13 packed doubles");

struct SofteningBondIncrement {
  double un;                    // current opening r - r0 (m), tension +
  double dus[3];                // shear displacement increment of j rel. i this step
};

// Same field names as ParallelBondOutcome; see "Kernel interface" above.
struct SofteningBondOutcome {
  bool broke;                   // the bond counts as broken this step
  int mode;                     // FailMode: FAIL_DAMAGE when broke, else FAIL_NONE
  bool removed;                 // delete the bond now (= broke)
  bool started_softening;       // damage first became > 0 this step
  double energy_released;       // J, dissipated so far: work - stored elastic energy
  double mode_mix;              // degrees, atan2(|p|/u_s*, <un>/u_n*)
  double fn;                    // N, normal force, tension + (on j: -fn n, on i: +fn n)
  double fs[3];                 // N, shear force on j (on i: -fs)
};

/* ---------------- pure-mode law in terms of L = -ln(1-D) ---------------- */

// L^k(u): 0 for u <= ue
inline double pure_mode_L(double ue, double uf, double u)
{
  if (!(u > ue)) return 0.0;
  return (u - ue) / (uf - ue) + std::log(u / ue);
}
inline double pure_mode_damage(double ue, double uf, double u) { return -std::expm1(-pure_mode_L(ue, uf, u)); }

// u*(L): inverse of pure_mode_L (>= ue; +inf for L = +inf).  Newton on h(x) of rule (2).
// Cold start (no u_hint) from x0 below the root, until |dx| <= 1e-15 x.  u_hint > ue is
// a warm start: the u* of a smaller L (the state's cached u*), so that Newton starts
// below the root and climbs; a hint above the root (h > 0 there) is dropped for the
// cold start.  Warm, the loop also stops as soon as the error left after the step is
// below 1e-16 x (one log1p less than the cold criterion).
inline double pure_mode_ustar_L(double ue, double uf, double L, double u_hint = 0.0)
{
  if (!(L > 0.0)) return ue;
  if (!(L < std::numeric_limits<double>::infinity())) return L;
  const double d = uf - ue, r = d / ue;    // r = rho - 1 > 0
  double x = (u_hint - ue) / d;
  bool warm = x > 0.0 && x < std::numeric_limits<double>::infinity();
  if (!warm) x = std::max(L / (1.0 + r), L - std::log1p(L * r));    // below the root
  for (int it = 0; it < 100; ++it) {
    const double xr = x * r, opxr = 1.0 + xr;
    const double h = x + std::log1p(xr) - L;
    if (warm && it == 0 && h > 0.0) {    // hint above the root: cold start
      warm = false;
      x = std::max(L / (1.0 + r), L - std::log1p(L * r));
      continue;
    }
    const double dh = 1.0 + r / opxr;
    const double dx = -h / dh;
    x += dx;
    if (!(std::fabs(dx) > 1e-15 * x)) break;
    // warm: stop when the error left, <= c dx^2 with c = |h''|/(2 h') at the old
    // iterate (h concave, |h''| decreasing, iterates below the root), is < 1e-16 x
    if (warm && dx >= 0.0 && 0.5 * r * r / (opxr * (opxr + r)) * dx * dx <= 1e-16 * x) break;
  }
  return ue + x * d;
}
// u*(D): displacement at which pure mode k has damage D (D >= 1 -> +inf)
inline double pure_mode_ustar(double ue, double uf, double D)
{
  return pure_mode_ustar_L(ue, uf, D < 1.0 ? -std::log1p(-D) : std::numeric_limits<double>::infinity());
}
// du*/dL
inline double pure_mode_dustar_dL(double ue, double uf, double us) { return 1.0 / (1.0 / (uf - ue) + 1.0 / us); }

/* ---------------- parameters and state ---------------- */

namespace detail {
inline std::string fmt_g(const char *f, double v)
{
  char buf[120];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
// the checks of rule (1) on per-contact values (named as given: kn ... in the
// stiffness form of bond_coeff, of a section otherwise)
inline ParamError check_contact(double kn, double ks, double Sn, double Ss, double ufn, double ufs, double mu)
{
  const struct { const char *name; double v; } pos[] = {
      {"kn", kn}, {"ks", ks}, {"Sn", Sn}, {"Ss", Ss}, {"ufn", ufn}, {"ufs", ufs}};
  for (const auto &q : pos)
    if (!(q.v > 0.0) || !std::isfinite(q.v)) return param_error(q.name, q.v, "", "must be positive and finite");
  if (!(mu >= 0.0) || !std::isfinite(mu)) return param_error("mu", mu, "", "must be >= 0 and finite");
  if (!(ufn > Sn / kn)) return param_error("ufn", ufn, "", fmt_g("must exceed u_e^n = Sn/kn = %g", Sn / kn));
  if (!(ufs > Ss / ks)) return param_error("ufs", ufs, "", fmt_g("must exceed u_e^s = Ss/ks = %g", Ss / ks));
  return ParamError();
}
}    // namespace detail

inline ParamError SofteningBondParams::validate() const
{
  // per unit thickness: the elastic limits do not depend on t, all checked now
  if (form == SOFT_STIFFNESS)
    return detail::check_contact(kn_or_E, ks_or_kappa, Sn_or_sn, Ss_or_ss, ufn, ufs, mu);
  const struct { const char *name; double v; } all[] = {
      {"E", kn_or_E}, {"kappa", ks_or_kappa}, {"sigma_n", Sn_or_sn}, {"sigma_s", Ss_or_ss},
      {"ufn", ufn},   {"ufs", ufs},           {"mu", mu}};
  for (int k = 0; k < 7; k++)
    if (!(k == 6 ? all[k].v >= 0.0 : all[k].v > 0.0) || !std::isfinite(all[k].v))
      return param_error(all[k].name, all[k].v, "", k == 6 ? "must be >= 0" : "must be > 0");
  // u_e = sigma L / E depends on the particle radii: validate_section, per bond
  return ParamError();
}

inline SofteningBondSection make_section(const SofteningBondParams &p, double Ri, double Rj,
                                         double thickness, int dim)
{
  if (p.form == SOFT_STIFFNESS) {
    const double t = dim == 2 ? thickness : 1.0;
    return {p.kn_or_E * t, p.ks_or_kappa * t, p.Sn_or_sn * t, p.Ss_or_ss * t};
  }
  const double Ac = contact_area(std::min(Ri, Rj), thickness, dim);
  const double kn = p.kn_or_E * Ac / (Ri + Rj);
  return {kn, kn / p.ks_or_kappa, p.Sn_or_sn * Ac, p.Ss_or_ss * Ac};
}

// rule (1) on the values of one bond (what p.validate() cannot check in the modulus form)
inline ParamError validate_section(const SofteningBondParams &p, const SofteningBondSection &g)
{
  return detail::check_contact(g.kn, g.ks, g.Sn, g.Ss, p.ufn, p.ufs, p.mu);
}

// breaking tolerance: kMinFreeFraction < dtol < 1
inline ParamError validate_dtol(double dtol)
{
  if (dtol > kMinFreeFraction && dtol < 1.0) return ParamError();
  return param_error("dtol", dtol, "", detail::fmt_g("must lie in (%g, 1)", kMinFreeFraction));
}

inline void init_state(const SofteningBondParams &, const SofteningBondSection &g, SofteningBondState &s)
{
  s.un_prev = 0.0;
  zero(s.us);
  zero(s.ff);
  s.D = 0.0;
  s.omD = 1.0;
  s.ustar_n = g.Sn / g.kn;
  s.ustar_s = g.Ss / g.ks;
  s.work = 0.0;
  s.status = SOFT_INTACT;
}

// loading function f at the state's cached u*: > 0 means damage must grow
inline double softening_loading(const SofteningBondState &s, double un, double us_abs)
{
  const double a = std::max(un, 0.0) / s.ustar_n, b = us_abs / s.ustar_s;
  return a * a + b * b - 1.0;
}

/* Solve f(L) = 0 for L >= L_old (a = <un> , b = |us|, f(L_old) > 0). Returns L;
   sets un_s, us_s to u_n*(L), u_s*(L).  Reference solver (the original one): Newton
   on L with bisection fallback, each evaluation of f two cold inverses u*(L).  The
   kernel uses softening_solve_L below; the unit tests pin it against this one, and
   it is its fallback. */
inline double softening_solve_L_reference(const SofteningBondParams &p, const SofteningBondSection &g, double a,
                                double b, double L_old, double &un_s, double &us_s)
{
  const double uen = g.Sn / g.kn, ues = g.Ss / g.ks;
  const double Lmax = -std::log(kMinFreeFraction);
  double L;
  bool have = false;    // un_s, us_s already evaluated at L
  if (b == 0.0 || a == 0.0) {    // pure mode: closed form
    L = std::max(L_old, b == 0.0 ? pure_mode_L(uen, p.ufn, a) : pure_mode_L(ues, p.ufs, b));
  } else {
    const double r2 = std::sqrt(2.0);
    double lo = std::max({L_old, pure_mode_L(uen, p.ufn, a), pure_mode_L(ues, p.ufs, b)});
    double hi = std::max(pure_mode_L(uen, p.ufn, r2 * a), pure_mode_L(ues, p.ufs, r2 * b));
    L = lo;
    for (int it = 0; it < 200 && hi > lo && L < Lmax; ++it) {
      un_s = pure_mode_ustar_L(uen, p.ufn, L);
      us_s = pure_mode_ustar_L(ues, p.ufs, L);
      have = true;
      const double qa = a / un_s, qb = b / us_s, g = qa * qa + qb * qb - 1.0;
      if (g > 0.0) lo = L; else hi = L;
      if (g == 0.0) break;
      const double dg = -2.0 * (qa * qa / un_s * pure_mode_dustar_dL(uen, p.ufn, un_s) +
                                qb * qb / us_s * pure_mode_dustar_dL(ues, p.ufs, us_s));
      const double step = -g / dg;
      if (!(std::fabs(step) > 1e-14 * L)) break;    // converged: keep L (u* consistent with it)
      double Ln = L + step;
      if (!(Ln > lo && Ln < hi)) Ln = 0.5 * (lo + hi);    // safeguard, also catches NaN
      L = Ln;
      have = false;
    }
  }
  if (L > Lmax) { L = Lmax; have = false; }
  if (!have) {
    un_s = pure_mode_ustar_L(uen, p.ufn, L);
    us_s = pure_mode_ustar_L(ues, p.ufs, L);
  }
  return L;
}

namespace detail {
/* Mixed mode (a, b > 0): the root of f(L) = 0 found on the ellipse itself.  Every
   point of the ellipse (a/u_n*)^2 + (b/u_s*)^2 = 1 is
     u_n* = a sqrt(1 + t^2),  u_s* = b sqrt(1 + t^-2),   t in (0, inf),
   and the root is the point where both are the pure-mode inverses of ONE L:
     R(z) = L^n(u_n*) - L^s(u_s*) = (u_n* - u_e^n)/(u_f^n - u_e^n) - (u_s* - u_e^s)/(u_f^s - u_e^s) + z = 0,
   z = ln(u_n* u_e^s / (u_s* u_e^n)), i.e. t = e^z b u_e^n / (a u_e^s) (the two logs of
   L^n and L^s combine into z).  R'(z) = 1 + u_n* t^2 / ((u_f^n-u_e^n)(1+t^2))
   + u_s* / ((u_f^s-u_e^s)(1+t^2)) >= 1: R is strictly increasing, a single root, and the
   first residual brackets it, |z - z_root| <= |R(z0)|.  Newton (bisection fallback
   inside the bracket) costs at most one exp per iteration (none for |dz| <= 1e-3, where
   t e^dz is a Taylor polynomial) and no inverse; |R''| <= 2 (R' - 1),
   so the error left after a step dz is <= dz^2 and the loop stops once |dz| <= 1e-8
   (the last step is applied to t by its Taylor series).
   Start: the hints (un_h, us_h), the u* of the previous step, both of one L_old
   (warm start; u_e^n, u_e^s for a cold start): t0 = b un_h / (a us_h) keeps their
   ratio, and z0 = ln(un_h/u_e^n) - ln(us_h/u_e^s) = (us_h - u_e^s)/(u_f^s - u_e^s)
   - (un_h - u_e^n)/(u_f^n - u_e^n) since L^n(un_h) = L^s(us_h): no transcendental in
   the first iteration.  For similar ellipses (equal rho) t0 is the root.
   from_n: whether L^n(u_n*) or L^s(u_s*) gives L the more accurately (the mode whose
   L is the less sensitive to the error of z: as accurate as the reference solver).
   Returns false if it did not converge (the caller then uses the reference solver). */
inline bool solve_on_ellipse(double a, double b, double uen, double ues, double idn, double ids,
                             double un_h, double us_h, double &un_s, double &us_s, bool &from_n)
{
  const double iK = (b * uen) / (a * ues);    // t = e^z iK
  const double cn = uen * idn, cs = ues * ids;
  double t = (b * un_h) / (a * us_h);
  double z = (us_h * ids - cs) - (un_h * idn - cn);
  if (!std::isfinite(z) || !(t > 0.0) || !std::isfinite(t)) return false;
  double lo = -std::numeric_limits<double>::infinity(), hi = -lo;
  bool have_t = true;    // t is e^z iK (to round-off)
  for (int it = 0; it < 60; ++it) {
    if (!have_t) t = std::exp(z) * iK;
    have_t = false;
    const double w = 1.0 + t * t, iw = 1.0 / w, sq = std::sqrt(w);
    const double An = a * sq * idn, Bs = b * sq / t * ids;    // u_n*/(u_f^n-u_e^n), u_s*/(u_f^s-u_e^s)
    const double R = (An - cn) - (Bs - cs) + z;
    const double dR = 1.0 + An * (t * t * iw) + Bs * iw;
    if (!std::isfinite(R) || !std::isfinite(dR)) return false;
    if (it == 0) {    // R' >= 1
      if (R > 0.0) lo = z - R; else hi = z - R;
    }
    if (R > 0.0) hi = z; else if (R < 0.0) lo = z;
    const double dz = -R / dR;
    if (std::fabs(dz) <= 1e-8) {    // error left <= dz^2 <= 1e-16: apply dz to t, done
      const double tf = t + t * (dz + 0.5 * dz * dz), wf = 1.0 + tf * tf, sqf = std::sqrt(wf);
      un_s = a * sqf;
      us_s = b * sqf / tf;
      // L from the better conditioned mode: dL = (A+1) q dz in mode n, -(B+1)(1-q) dz
      // in mode s (q = t^2/(1+t^2), A, B as in R'); take the one of smaller weight
      const double q = tf * tf / wf, An_f = un_s * idn, Bs_f = us_s * ids;
      from_n = (An_f + 1.0) * q <= (Bs_f + 1.0) * (1.0 - q);
      return std::isfinite(un_s) && std::isfinite(us_s);
    }
    const double zn = z + dz;
    if (zn > lo && zn < hi) {
      z = zn;
      // small step: t e^dz by its Taylor polynomial (error < 2e-25 for |dz| <= 1e-3), no exp
      if (std::fabs(dz) <= 1e-3) {
        t *= 1.0 + dz * (1.0 + dz * (0.5 + dz * (1.0 / 6 + dz * (1.0 / 24 + dz * (1.0 / 120 + dz * (1.0 / 720))))));
        have_t = true;
      }
    } else {
      z = 0.5 * (lo + hi);
    }
  }
  return false;
}
}    // namespace detail

/* Warm solve of f(L) = 0 (a = <un>, b = |us|), from the state's cached u*: on entry
   un_s, us_s hold u_n*(L_old), u_s*(L_old) (the state's ustar_n, ustar_s), f(L_old) > 0.
   Returns true when the damage grows, with the new L and u_n*(L), u_s*(L) in un_s, us_s;
   false (un_s, us_s unchanged) when it does not.  The same root as
   softening_solve_L_reference to round-off (the unit tests pin it to 1e-12), without
   L_old (its log) and without nested inverses:
     pure mode (a = 0 or b = 0): closed form L = L^k(a or b), the own u* = a or b (the
       damage grows iff it exceeds the cached one), the other u* one inverse
       warm-started from the cached one;
     mixed: detail::solve_on_ellipse, then L = L^n(u_n*) or L^s(u_s*), whichever is
       the better conditioned (grows iff u_n* does, L^n being increasing); the reference
       solver if it does not converge.
   L is capped at -ln(kMinFreeFraction) (u* then the inverses of the cap), as there. */
inline bool softening_solve_warm(const SofteningBondParams &p, const SofteningBondSection &g, double a,
                                 double b, double &L, double &un_s, double &us_s)
{
  const double uen = g.Sn / g.kn, ues = g.Ss / g.ks;
  const double Lmax = -std::log(kMinFreeFraction);
  const double un_h = un_s >= uen ? un_s : uen, us_h = us_s >= ues ? us_s : ues;
  if (b == 0.0) {    // pure mode I
    if (!(a > un_h)) return false;
    L = pure_mode_L(uen, p.ufn, a);
    un_s = a;
    us_s = pure_mode_ustar_L(ues, p.ufs, L, us_h);
  } else if (a == 0.0) {    // pure mode II
    if (!(b > us_h)) return false;
    L = pure_mode_L(ues, p.ufs, b);
    us_s = b;
    un_s = pure_mode_ustar_L(uen, p.ufn, L, un_h);
  } else {
    const double idn = 1.0 / (p.ufn - uen), ids = 1.0 / (p.ufs - ues);
    double un, us;
    bool from_n;
    if (detail::solve_on_ellipse(a, b, uen, ues, idn, ids, un_h, us_h, un, us, from_n)) {
      if (!(un > un_h)) return false;
      L = from_n ? (un - uen) * idn + std::log(un / uen) : (us - ues) * ids + std::log(us / ues);
      un_s = un;
      us_s = us;
    } else {    // fallback: L_old from the cached u*
      const double L_old = pure_mode_L(uen, p.ufn, un_h);
      L = softening_solve_L_reference(p, g, a, b, L_old, un, us);
      if (!(L > L_old)) return false;
      un_s = un;
      us_s = us;
      return true;
    }
  }
  if (L > Lmax) {
    L = Lmax;
    un_s = pure_mode_ustar_L(uen, p.ufn, L);
    us_s = pure_mode_ustar_L(ues, p.ufs, L);
  }
  return true;
}

/* Cold solve, the interface of softening_solve_L_reference: the u* of L_old from cold
   inverses, then softening_solve_warm.  Returns L (L_old if no growth); sets un_s,
   us_s to u_n*(L), u_s*(L). */
inline double softening_solve_L(const SofteningBondParams &p, const SofteningBondSection &g, double a,
                                double b, double L_old, double &un_s, double &us_s)
{
  un_s = pure_mode_ustar_L(g.Sn / g.kn, p.ufn, L_old);
  us_s = pure_mode_ustar_L(g.Ss / g.ks, p.ufs, L_old);
  double L = L_old;
  softening_solve_warm(p, g, a, b, L, un_s, us_s);
  return L;
}

inline double stored_energy(const SofteningBondSection &g, const SofteningBondState &s, double un)
{
  if (s.status == SOFT_BROKEN) return 0.0;
  const double knp = un > 0.0 ? s.omD * g.kn : g.kn;
  return 0.5 * knp * un * un + 0.5 * s.omD * g.ks * dot(s.us, s.us) + 0.5 * s.D * dot(s.ff, s.ff) / g.ks;
}

// forces of rule (4) from a stored state (0 once broken); used by update() and the adapter's single()
inline double softening_normal_force(const SofteningBondSection &g, const SofteningBondState &s, double un)
{
  if (s.status == SOFT_BROKEN) return 0.0;
  return un > 0.0 ? s.omD * g.kn * un : g.kn * un;
}
// fs = -(1-D) ks us + D ff  (on j)
inline void softening_shear_force(const SofteningBondSection &g, const SofteningBondState &s, double *fs)
{
  zero(fs);
  if (s.status == SOFT_BROKEN) return;
  axpy(s.D, s.ff, fs);
  axpy(-s.omD * g.ks, s.us, fs);
}

// update() options (bit flags; default 0 = everything, the reference behaviour):
//   SOFT_OUT_EVENTS       mode_mix and energy_released only on the steps that report
//                         an event (started_softening or broke), 0 otherwise: what the
//                         adapter needs, without the atan2 and the stored energy of
//                         every other step.  State and forces are bitwise the same.
//   SOFT_SOLVE_REFERENCE  softening_solve_L_reference (cold, nested Newton) instead of
//                         the warm-started softening_solve_L: for the tests.
enum SofteningUpdateFlags { SOFT_OUT_EVENTS = 1, SOFT_SOLVE_REFERENCE = 2 };

inline SofteningBondOutcome update(const SofteningBondParams &p, const SofteningBondSection &g,
                                   SofteningBondState &s, const SofteningBondIncrement &inc, double dtol,
                                   int flags = 0)
{
  SofteningBondOutcome out{};
  out.mode = FAIL_NONE;
  if (s.status == SOFT_BROKEN) {    // should have been deleted: inert
    out.energy_released = s.work;
    return out;
  }
  // forces at the start of the step (us, ff already rotated by the adapter)
  const double fn_old = softening_normal_force(g, s, s.un_prev);
  double fs_old[3];
  softening_shear_force(g, s, fs_old);

  const double un = inc.un;
  axpy(1.0, inc.dus, s.us);

  // frictional element: elastic trial, radial return onto mu <-fn> (fn = kn un in compression)
  const double cap = p.mu * std::max(-g.kn * un, 0.0);
  if (cap == 0.0) {
    zero(s.ff);
  } else {
    axpy(-g.ks, inc.dus, s.ff);
    const double ffa = norm(s.ff);
    if (ffa > cap) scale(cap / ffa, s.ff);
  }
  // slip p = us + ff/ks drives the damage (p = us when not compressed)
  double slip[3];
  copy(s.us, slip);
  if (cap > 0.0) axpy(1.0 / g.ks, s.ff, slip);
  const double pa = norm(slip);

  // damage: elastic fast path unless the loading function is violated
  if (s.omD > kMinFreeFraction && softening_loading(s, un, pa) > 0.0) {
    double L = 0.0, un_s = s.ustar_n, us_s = s.ustar_s;
    bool grows;
    if (flags & SOFT_SOLVE_REFERENCE) {
      const double L_old = -std::log(s.omD);
      L = softening_solve_L_reference(p, g, std::max(un, 0.0), pa, L_old, un_s, us_s);
      grows = L > L_old;
    } else {    // warm start from the cached u* (those of L_old)
      grows = softening_solve_warm(p, g, std::max(un, 0.0), pa, L, un_s, us_s);
    }
    if (grows) {
      const double e = std::exp(-L);
      s.omD = std::max(e, kMinFreeFraction);
      // D >= 1/2: 1 - e is within an ulp of -expm1(-L), without the second transcendental
      s.D = e <= 0.5 ? 1.0 - e : -std::expm1(-L);
      s.ustar_n = un_s;
      s.ustar_s = us_s;
      if (s.status == SOFT_INTACT) {
        s.status = SOFT_SOFTENING;
        out.started_softening = true;
      }
    }
  }

  // forces
  out.fn = softening_normal_force(g, s, un);
  softening_shear_force(g, s, out.fs);

  const double wn = s.un_prev * un < 0.0 ? 0.5 * (fn_old * (0.0 - s.un_prev) + out.fn * un)
                                         : 0.5 * (fn_old + out.fn) * (un - s.un_prev);
  s.work += wn - 0.5 * ((fs_old[0] + out.fs[0]) * inc.dus[0] + (fs_old[1] + out.fs[1]) * inc.dus[1] +
                        (fs_old[2] + out.fs[2]) * inc.dus[2]);
  s.un_prev = un;

  if (s.omD < dtol && un >= 0.0) {
    s.status = SOFT_BROKEN;
    out.broke = true;
    out.removed = true;
    out.mode = FAIL_DAMAGE;
    out.fn = 0.0;
    zero(out.fs);
    zero(s.ff);
  }
  if (!(flags & SOFT_OUT_EVENTS) || out.started_softening || out.broke) {
    const double qn = std::max(un, 0.0) / s.ustar_n, qs = pa / s.ustar_s;
    out.mode_mix = std::atan2(qs, qn) * (45.0 / std::atan(1.0));
    out.energy_released = s.work - stored_energy(g, s, un);
  }
  return out;
}

}    // namespace cdem
#endif
