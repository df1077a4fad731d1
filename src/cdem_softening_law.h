/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: exponential-softening contact bond (doc/theory/softening_bond.md), kernel.
   Header-only, no LAMMPS types.  The adapter computes the geometry (opening,
   tangential displacement increment, frame rotation of the stored vectors)
   and calls update() once per bond and step.

   Law (k = n normal, s shear; <x> = max(x,0); all per contact, 2D per t):

   (1) Elastic limits  u_e^n = S_n/k_n,  u_e^s = S_s/k_s.  validate() requires
       k, S, u_f > 0 and finite, mu >= 0, u_f^n > u_e^n and u_f^s > u_e^s.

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
       If f(D_old) <= 0: nothing changes (elastic fast path; unloading and
       reloading run along the secant).  Else D_new in (D_old,1) solves
       f(D_new) = 0: f is strictly decreasing in L, bracketed by
         max(L_old, L^n(<u_n>), L^s(|u_s|)) <= L <= max(L^n(sqrt2 <u_n>), L^s(sqrt2 |u_s|)),
       solved by Newton with bisection fallback to |dL| <= 1e-14 L (closed
       form L^k(u) in pure modes).  The shrinking ellipses are similar iff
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
       II): status = BROKEN, broke = 1, forces 0 (the adapter deletes the
       bond; contact alone acts afterwards).  Under compression (u_n < 0) a
       bond is never declared broken (it keeps sliding at mu |F_n|); it breaks
       on the first step it is no longer compressed while 1-D < dtol.

   (6) started_softening = 1 on the step D first exceeds 0 (INTACT ->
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
       dissipated = work - stored.  In continuous time the dissipation rate is
         D k_s |w| |dp/dt| (friction) + 0.5 dD/dt k_s (|us|^2 - |w|^2) (damage),
       both >= 0 (damage grows only while |p| grows, i.e. p.w > 0).
   (8) mode_mix = atan2(|p|/u_s*, <u_n>/u_n*) in degrees (0 = I, 90 = II;
       p = us without compression).
------------------------------------------------------------------------- */
#ifndef CDEM_SOFTENING_LAW_H
#define CDEM_SOFTENING_LAW_H

#include "cdem_vec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace cdem {

struct SofteningBondParams {    // per contact, already scaled (2D: per thickness t applied by adapter)
  double kn, ks;                // N/m normal / shear stiffness
  double Sn, Ss;                // N normal / shear strength
  double ufn, ufs;              // m softening parameters (u_f), must be > u_e = S/k
  double mu;                    // friction coefficient (compression-shear)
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

struct SofteningOutcome {
  double fn;                    // normal force, tension + (on j: -fn n, on i: +fn n)
  double fs[3];                 // shear force on j (on i: -fs)
  int started_softening;        // 1 on the step damage first became > 0
  int broke;                    // 1 on the step the bond counts as broken
  double mode_mix;              // degrees, atan2(|us|/u_s*, <un>/u_n*)
  double dissipated;            // work - stored elastic energy (J)
};

/* ---------------- pure-mode law in terms of L = -ln(1-D) ---------------- */

// L^k(u): 0 for u <= ue
inline double pure_mode_L(double ue, double uf, double u)
{
  if (!(u > ue)) return 0.0;
  return (u - ue) / (uf - ue) + std::log(u / ue);
}
inline double pure_mode_damage(double ue, double uf, double u) { return -std::expm1(-pure_mode_L(ue, uf, u)); }

// u*(L): inverse of pure_mode_L (>= ue; +inf for L = +inf)
inline double pure_mode_ustar_L(double ue, double uf, double L)
{
  if (!(L > 0.0)) return ue;
  if (!(L < std::numeric_limits<double>::infinity())) return L;
  const double r = (uf - ue) / ue;    // rho - 1 > 0
  double x = std::max(L / (1.0 + r), L - std::log1p(L * r));    // below the root
  for (int it = 0; it < 100; ++it) {
    const double xr = x * r;
    const double dx = -(x + std::log1p(xr) - L) / (1.0 + r / (1.0 + xr));
    x += dx;
    if (!(std::fabs(dx) > 1e-15 * x)) break;
  }
  return ue + x * (uf - ue);
}
// u*(D): displacement at which pure mode k has damage D (D >= 1 -> +inf)
inline double pure_mode_ustar(double ue, double uf, double D)
{
  return pure_mode_ustar_L(ue, uf, D < 1.0 ? -std::log1p(-D) : std::numeric_limits<double>::infinity());
}
// du*/dL
inline double pure_mode_dustar_dL(double ue, double uf, double us) { return 1.0 / (1.0 / (uf - ue) + 1.0 / us); }

/* ---------------- parameters and state ---------------- */

inline std::string validate(const SofteningBondParams &p)
{
  char buf[200];
  const struct { const char *name; double v; } pos[] = {
      {"kn", p.kn}, {"ks", p.ks}, {"Sn", p.Sn}, {"Ss", p.Ss}, {"ufn", p.ufn}, {"ufs", p.ufs}};
  for (const auto &q : pos)
    if (!(q.v > 0.0) || !std::isfinite(q.v)) {
      std::snprintf(buf, sizeof buf, "%s = %g must be positive and finite", q.name, q.v);
      return buf;
    }
  if (!(p.mu >= 0.0) || !std::isfinite(p.mu)) {
    std::snprintf(buf, sizeof buf, "mu = %g must be >= 0 and finite", p.mu);
    return buf;
  }
  if (!(p.ufn > p.Sn / p.kn)) {
    std::snprintf(buf, sizeof buf, "ufn = %g must exceed u_e^n = Sn/kn = %g", p.ufn, p.Sn / p.kn);
    return buf;
  }
  if (!(p.ufs > p.Ss / p.ks)) {
    std::snprintf(buf, sizeof buf, "ufs = %g must exceed u_e^s = Ss/ks = %g", p.ufs, p.Ss / p.ks);
    return buf;
  }
  return "";
}
// breaking tolerance: kMinFreeFraction < dtol < 1
inline std::string validate_dtol(double dtol)
{
  if (dtol > kMinFreeFraction && dtol < 1.0) return "";
  char buf[120];
  std::snprintf(buf, sizeof buf, "dtol = %g must lie in (%g, 1)", dtol, kMinFreeFraction);
  return buf;
}

inline void init_state(const SofteningBondParams &p, SofteningBondState &s)
{
  s.un_prev = 0.0;
  zero(s.us);
  zero(s.ff);
  s.D = 0.0;
  s.omD = 1.0;
  s.ustar_n = p.Sn / p.kn;
  s.ustar_s = p.Ss / p.ks;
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
   sets un_s, us_s to u_n*(L), u_s*(L). */
inline double softening_solve_L(const SofteningBondParams &p, double a, double b, double L_old,
                                double &un_s, double &us_s)
{
  const double uen = p.Sn / p.kn, ues = p.Ss / p.ks;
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

inline double stored_energy(const SofteningBondParams &p, const SofteningBondState &s, double un)
{
  if (s.status == SOFT_BROKEN) return 0.0;
  const double knp = un > 0.0 ? s.omD * p.kn : p.kn;
  return 0.5 * knp * un * un + 0.5 * s.omD * p.ks * dot(s.us, s.us) + 0.5 * s.D * dot(s.ff, s.ff) / p.ks;
}

// forces of rule (4) from a stored state (0 once broken); used by update() and the adapter's single()
inline double softening_normal_force(const SofteningBondParams &p, const SofteningBondState &s, double un)
{
  if (s.status == SOFT_BROKEN) return 0.0;
  return un > 0.0 ? s.omD * p.kn * un : p.kn * un;
}
// fs = -(1-D) ks us + D ff  (on j)
inline void softening_shear_force(const SofteningBondParams &p, const SofteningBondState &s, double *fs)
{
  zero(fs);
  if (s.status == SOFT_BROKEN) return;
  axpy(s.D, s.ff, fs);
  axpy(-s.omD * p.ks, s.us, fs);
}

inline SofteningOutcome update(const SofteningBondParams &p, SofteningBondState &s,
                               const SofteningBondIncrement &inc, double dtol)
{
  SofteningOutcome out{};
  if (s.status == SOFT_BROKEN) {    // should have been deleted: inert
    out.dissipated = s.work;
    return out;
  }
  // forces at the start of the step (us, ff already rotated by the adapter)
  const double fn_old = softening_normal_force(p, s, s.un_prev);
  double fs_old[3];
  softening_shear_force(p, s, fs_old);

  const double un = inc.un;
  axpy(1.0, inc.dus, s.us);

  // frictional element: elastic trial, radial return onto mu <-fn> (fn = kn un in compression)
  const double cap = p.mu * std::max(-p.kn * un, 0.0);
  axpy(-p.ks, inc.dus, s.ff);
  const double ffa = norm(s.ff);
  if (cap == 0.0) zero(s.ff);
  else if (ffa > cap) scale(cap / ffa, s.ff);
  // slip p = us + ff/ks drives the damage (p = us when not compressed)
  double slip[3];
  copy(s.us, slip);
  if (cap > 0.0) axpy(1.0 / p.ks, s.ff, slip);
  const double pa = norm(slip);

  // damage: elastic fast path unless the loading function is violated
  if (s.omD > kMinFreeFraction && softening_loading(s, un, pa) > 0.0) {
    const double L_old = -std::log(s.omD);
    double un_s, us_s;
    const double L = softening_solve_L(p, std::max(un, 0.0), pa, L_old, un_s, us_s);
    if (L > L_old) {
      s.omD = std::max(std::exp(-L), kMinFreeFraction);
      s.D = -std::expm1(-L);
      s.ustar_n = un_s;
      s.ustar_s = us_s;
      if (s.status == SOFT_INTACT) {
        s.status = SOFT_SOFTENING;
        out.started_softening = 1;
      }
    }
  }

  // forces
  out.fn = softening_normal_force(p, s, un);
  softening_shear_force(p, s, out.fs);

  const double qn = std::max(un, 0.0) / s.ustar_n, qs = pa / s.ustar_s;
  out.mode_mix = std::atan2(qs, qn) * (45.0 / std::atan(1.0));

  const double wn = s.un_prev * un < 0.0 ? 0.5 * (fn_old * (0.0 - s.un_prev) + out.fn * un)
                                         : 0.5 * (fn_old + out.fn) * (un - s.un_prev);
  s.work += wn - 0.5 * ((fs_old[0] + out.fs[0]) * inc.dus[0] + (fs_old[1] + out.fs[1]) * inc.dus[1] +
                        (fs_old[2] + out.fs[2]) * inc.dus[2]);
  s.un_prev = un;

  if (s.omD < dtol && un >= 0.0) {
    s.status = SOFT_BROKEN;
    out.broke = 1;
    out.fn = 0.0;
    zero(out.fs);
    zero(s.ff);
  }
  out.dissipated = s.work - stored_energy(p, s, un);
  return out;
}

}    // namespace cdem
#endif
