/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: modified parallel bond kernel (doc/theory/parallel_bond.md#classic-parallel-bond, doc/theory/parallel_bond.md#modified-parallel-bond).
   Header-only, no LAMMPS types.

   Kernel interface (the same shape as cdem_softening_law.h; doc/theory/README.md):
     ParallelBondParams   per bond type, as given to bond_coeff (angles in rad);
                          p.validate() -> ParamError (cdem_vec.h): ok(), or
                          param, value, rule; message() "<param> = <value><unit> <rule>"
     ParallelBondSection  per bond: make_section(p, Ri, Rj, thickness, dim)
                          (Rb, L, A, I, J, kn, ks)
     ParallelBondState    per-bond history (fn, fs, mb, mt, status), 9 doubles;
                          init_state(p, g, s) (all zero, PB_INTACT)
     ParallelBondIncrement kinematic input of one step (un, dus, dthb, dtht)
     update(p, g, s, inc, moments) -> ParallelBondOutcome, once per bond and step:
       broke             a failure THIS step (tension, or shear: the bond may
                         stay as a residual, see removed)
       mode              FailMode of that failure: FAIL_TENSION, FAIL_SHEAR, else FAIL_NONE
       removed           the adapter deletes the bond now (tension failure, shear
                         failure while open, residual bond opened: removed
                         without broke)
       started_softening always false (no softening in this law)
       energy_released   J, elastic energy released this step by a failure or a
                         removal (see "Stored elastic energy"), 0 otherwise
       mode_mix          degrees, 0 for a tension failure, 90 for a shear failure,
                         0 when nothing failed
       fn, fs            forces on j at the end of the step (copies of s.fn, s.fs;
                         0 once removed); the moments stay in s (mb, mt)
       sigma_max, tau_max, tau_c   Pa, the stresses of the strength check
     utilization(p, g, s)  max(sigma_max / sigma_t, tau_max / tau_c) of the stored
                         state of an intact bond (1 at failure), 0 otherwise
     Style option: moments (bool).  The adapter computes the geometry, moves
     the stored vectors fs, mb into the new bond frame (BondBPMEvolving::carry,
     cdem::tangent_rotation) before calling update().

   Conventions: n = unit vector i -> j; fn > 0 is tension; force on j is
   -fn n + fs, on i +fn n - fs; moments on j are mb + mt n, on i the
   negatives.  fs, mb, dus, dthb lie in the tangent plane (2D: dus in plane,
   dthb and mb along the out-of-plane axis).

   Section (make_section):  L = Ri + Rj,  Rb = lambda min(Ri, Rj)
     2D (thickness t): A = 2 Rb t,  I = (2/3) t Rb^3,  J = 0 (no twist)
     3D:               A = pi Rb^2, I = pi Rb^4 / 4,  J = pi Rb^4 / 2
     kn = Eb / L,  ks = kn / kappa_b      (stiffness per unit area, Pa/m)

   Intact bond (status PB_INTACT), each step:
     fn  = kn A un                 (total, un = r - r0: no drift)
     fs += -ks A dus
     mb += -kn I dthb              (only if moments)
     mt += -ks J dtht              (only if moments and 3D, J > 0)
     sigma_max = fn/A + beta |mb| Rb / I
     tau_max   = |fs|/A + beta |mt| Rb / J   (twist term 3D only)
     sigma_n   = -fn/A             (compression positive, no moment term)
     tau_c = C + sigma_n tan(phi)  if sigma_n < C (a-1)/tan(phi), else a C;
             phi = 0: tau_c = C;  clamped at tau_c >= 0 in tension
             (so the line itself cuts tension off at C/tan(phi)).
   Failure checks, in this order, ">=" fails:
     sigma_max >= sigma_t: TENSION, bond removed, all forces zero.
     tau_max >= tau_c:     SHEAR, mb = mt = 0, bond becomes PB_RESIDUAL with
                           fn = min(fn, 0) and |fs| <= tan(phi_r) (-fn)
                           (direction kept).  If the bond is open (un > 0)
                           it carries nothing: removed at once (mode SHEAR).
   Residual bond (status PB_RESIDUAL), frictional only, no moments:
     un > 0: removed, broke = false, energy_released = its stored energy;
     else    fn = kn A un,  fs += -ks A dus,  |fs| <= tan(phi_r) (-fn).
     Output: sigma_max = fn/A, tau_max = |fs|/A, tau_c = tan(phi_r) sigma_n.
   Stored elastic energy:
     U = fn^2/(2 kn A) + |fs|^2/(2 ks A) + |mb|^2/(2 kn I) + mt^2/(2 ks J)
   Outcome.energy_released = U(loaded this step) - U(after) for a failure or
   removal this step, 0 otherwise (residual frictional slip is not counted).
   moments = false: no bending/twisting work at all; mb = mt = 0 and the
   beta terms vanish (scene without rotational resistance).
------------------------------------------------------------------------- */
#ifndef CDEM_PARALLEL_LAW_H
#define CDEM_PARALLEL_LAW_H

#include "cdem_vec.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace cdem {

struct ParallelBondParams {
  double Eb;         // Pa effective bond modulus (>0)
  double kappa_b;    // normal/shear stiffness ratio (>0)
  double lambda;     // radius multiplier (>0)
  double beta;       // moment contribution factor in [0,1]
  double sigma_t;    // Pa tensile strength (>0)
  double C;          // Pa cohesion (>0)
  double phi;        // rad friction angle of the strength envelope, [0, pi/2)
  double a;          // cap multiplier >= 1
  double phi_r;      // rad residual friction angle, [0, pi/2)
  ParamError validate() const;    // the first invalid value, in the order above
  // tan(phi), tan(phi_r), computed once per value of the angle (not per bond-step)
  double tan_phi() const { return tan_phi_.of(phi); }
  double tan_phi_r() const { return tan_phi_r_.of(phi_r); }
  struct TanCache {
    mutable double angle = -1.0, value = 0.0;    // -1: nothing cached (angles are >= 0)
    double of(double x) const
    {
      if (x != angle) {
        value = std::tan(x);
        angle = x;
      }
      return value;
    }
  };
  TanCache tan_phi_, tan_phi_r_;
};

struct ParallelBondSection { double Rb, L, A, I, J, kn, ks; int dim; };    // kn, ks in Pa/m

enum ParallelStatus { PB_INTACT = 0, PB_RESIDUAL = 1, PB_BROKEN = 2 };

struct ParallelBondState {
  double fn;        // normal force, tension positive (N)
  double fs[3];     // shear force on j (N), tangent plane
  double mb[3];     // bending moment on j (N m), tangent plane
  double mt;        // twisting moment on j about n (N m), 3D only
  double status;    // ParallelStatus as double
  static constexpr int size = 9;
};

struct ParallelBondIncrement {
  double un;         // total normal opening r - r0 (m), tension +
  double dus[3];     // shear displacement increment of j rel. i this step
  double dthb[3];    // (omega_j - omega_i) dt, tangent-plane part
  double dtht;       // (omega_j - omega_i) dt about n, 3D only
};

// Same field names as SofteningBondOutcome; see "Kernel interface" above.
struct ParallelBondOutcome {
  bool broke;                 // a failure THIS step (mode says which)
  int mode;                   // FailMode: FAIL_TENSION, FAIL_SHEAR, FAIL_NONE
  bool removed;               // delete the bond now
  bool started_softening;     // always false here
  double energy_released;     // J, elastic energy released this step
  double mode_mix;            // degrees: 0 tension failure, 90 shear failure
  double fn;                  // N, normal force at the end of the step, tension +
  double fs[3];               // N, shear force on j at the end of the step
  double sigma_max, tau_max, tau_c;    // Pa
};

namespace detail {
constexpr double pi = 3.14159265358979323846;
inline bool positive(double x) { return std::isfinite(x) && x > 0.0; }
// angle in [0, 90) degrees; 1e-9 deg slack so that 90*pi/180 is rejected however it rounds
inline bool angle_ok(double rad) { const double d = rad * 180.0 / pi; return d >= 0.0 && d < 90.0 - 1e-9; }
inline void clear(ParallelBondState &s) { s.fn = 0.0; zero(s.fs); zero(s.mb); s.mt = 0.0; }
// scale v back to magnitude limit (limit <= 0: zero), direction kept
inline void cap(double *v, double limit)
{
  const double m = norm(v);
  if (limit <= 0.0) zero(v);
  else if (m > limit) scale(limit / m, v);
}
}    // namespace detail

inline ParamError ParallelBondParams::validate() const
{
  const double deg = 180.0 / detail::pi;
  if (!detail::positive(Eb)) return param_error("Eb", Eb, " Pa", "must be > 0");
  if (!detail::positive(kappa_b)) return param_error("kappa_b", kappa_b, "", "must be > 0");
  if (!detail::positive(lambda)) return param_error("lambda", lambda, "", "must be > 0");
  if (!(beta >= 0.0 && beta <= 1.0)) return param_error("beta", beta, "", "must be in [0, 1]");
  if (!detail::positive(sigma_t)) return param_error("sigma_t", sigma_t, " Pa", "must be > 0");
  if (!detail::positive(C)) return param_error("C", C, " Pa", "must be > 0");
  if (!detail::angle_ok(phi)) return param_error("phi", phi * deg, " deg", "must be in [0, 90) deg");
  if (!(std::isfinite(a) && a >= 1.0)) return param_error("a", a, "", "must be >= 1");
  if (!detail::angle_ok(phi_r)) return param_error("phi_r", phi_r * deg, " deg", "must be in [0, 90) deg");
  return ParamError();
}

inline ParallelBondSection make_section(const ParallelBondParams &p, double Ri, double Rj,
                                        double thickness, int dim)
{
  // (every field set by name, no value-initialisation; the two divisions independent of
  // each other: this runs once per bond and step)
  ParallelBondSection g;
  g.dim = dim;
  g.L = Ri + Rj;
  g.Rb = p.lambda * std::min(Ri, Rj);
  const double r2 = g.Rb * g.Rb;
  if (dim == 2) {
    g.A = 2.0 * g.Rb * thickness;
    g.I = (2.0 / 3.0) * thickness * r2 * g.Rb;
    g.J = 0.0;
  } else {
    g.A = detail::pi * r2;
    g.I = detail::pi * r2 * r2 / 4.0;
    g.J = detail::pi * r2 * r2 / 2.0;
  }
  g.kn = p.Eb / g.L;
  g.ks = p.Eb / (g.L * p.kappa_b);
  return g;
}

// a new bond: unloaded, intact
inline void init_state(const ParallelBondParams &, const ParallelBondSection &, ParallelBondState &s)
{
  detail::clear(s);
  s.status = PB_INTACT;
}

inline double stored_energy(const ParallelBondSection &g, const ParallelBondState &s, bool moments)
{
  double u = s.fn * s.fn / (2.0 * g.kn * g.A) + dot(s.fs, s.fs) / (2.0 * g.ks * g.A);
  if (moments && g.I > 0.0) u += dot(s.mb, s.mb) / (2.0 * g.kn * g.I);
  if (moments && g.J > 0.0) u += s.mt * s.mt / (2.0 * g.ks * g.J);
  return u;
}

inline double shear_strength(const ParallelBondParams &p, double sigma_n)
{
  if (p.phi == 0.0) return p.C;
  const double tp = p.tan_phi();
  if (sigma_n >= p.C * (p.a - 1.0) / tp) return p.a * p.C;
  return std::max(0.0, p.C + sigma_n * tp);
}

namespace detail {
// the stresses of the strength check of an intact bond's state (header: sigma_max,
// tau_max, tau_c); moments / twist: whether the bending / twisting terms count
inline void check_stresses(const ParallelBondParams &p, const ParallelBondSection &g,
                           const ParallelBondState &s, bool moments, bool twist,
                           ParallelBondOutcome &out)
{
  const double sigma_axial = s.fn / g.A;
  out.sigma_max = sigma_axial + (moments ? p.beta * norm(s.mb) * g.Rb / g.I : 0.0);
  out.tau_max = norm(s.fs) / g.A + (twist ? p.beta * std::fabs(s.mt) * g.Rb / g.J : 0.0);
  out.tau_c = shear_strength(p, -sigma_axial);
}
}    // namespace detail

// how near an intact bond is to its strength, from its stored state: the larger of
// sigma_max / sigma_t and tau_max / tau_c (the stresses of the strength check), so 1 at
// failure; 0 for a residual or broken bond (no strength left to reach).  Read by compute
// bond/local (b8) for the loading rate that follows the specimen (rate servo).  (Without
// moments the stored mb and mt are zero, so their terms vanish by themselves.)
inline double utilization(const ParallelBondParams &p, const ParallelBondSection &g,
                          const ParallelBondState &s)
{
  if (static_cast<int>(s.status) != PB_INTACT) return 0.0;
  ParallelBondOutcome c{};
  detail::check_stresses(p, g, s, g.I > 0.0, g.J > 0.0, c);
  const double us = c.tau_c > 0.0 ? c.tau_max / c.tau_c : (c.tau_max > 0.0 ? 1.0 : 0.0);
  return std::max(c.sigma_max / p.sigma_t, us);
}

namespace detail {
// the step's elastic update, strength check and state change (outcome without forces)
inline void parallel_step(const ParallelBondParams &p, const ParallelBondSection &g,
                          ParallelBondState &s, const ParallelBondIncrement &inc, bool moments,
                          ParallelBondOutcome &out)
{
  const int status = static_cast<int>(s.status);

  if (status == PB_BROKEN) {    // should not be called; keep it inert
    clear(s);
    out.removed = true;
    return;
  }

  if (status == PB_RESIDUAL) {
    if (inc.un > 0.0) {    // opened: nothing carried in tension
      out.energy_released = stored_energy(g, s, moments);
      clear(s);
      s.status = PB_BROKEN;
      out.removed = true;
      return;
    }
    s.fn = g.kn * g.A * inc.un;
    axpy(-g.ks * g.A, inc.dus, s.fs);
    const double tan_r = p.tan_phi_r();
    cap(s.fs, tan_r * (-s.fn));
    zero(s.mb);
    s.mt = 0.0;
    out.sigma_max = s.fn / g.A;
    out.tau_max = norm(s.fs) / g.A;
    out.tau_c = tan_r * (-s.fn / g.A);
    return;
  }

  // ---- intact: elastic update
  const bool twist = moments && g.dim == 3 && g.J > 0.0;
  s.fn = g.kn * g.A * inc.un;
  axpy(-g.ks * g.A, inc.dus, s.fs);
  if (moments) axpy(-g.kn * g.I, inc.dthb, s.mb);
  else zero(s.mb);
  if (twist) s.mt += -g.ks * g.J * inc.dtht;
  else s.mt = 0.0;

  // ---- strength check
  check_stresses(p, g, s, moments, twist, out);

  if (out.sigma_max >= p.sigma_t) {
    out.broke = true;
    out.mode = FAIL_TENSION;
    out.mode_mix = 0.0;
    out.removed = true;
    out.energy_released = stored_energy(g, s, moments);
    clear(s);
    s.status = PB_BROKEN;
  } else if (out.tau_max >= out.tau_c) {
    out.broke = true;
    out.mode = FAIL_SHEAR;
    out.mode_mix = 90.0;
    const double before = stored_energy(g, s, moments);
    if (inc.un > 0.0) {    // open residual carries nothing: gone now
      out.removed = true;
      clear(s);
      s.status = PB_BROKEN;
    } else {
      zero(s.mb);
      s.mt = 0.0;
      cap(s.fs, p.tan_phi_r() * (-s.fn));
      s.status = PB_RESIDUAL;
    }
    out.energy_released = before - stored_energy(g, s, moments);
  }
}
}    // namespace detail

inline ParallelBondOutcome update(const ParallelBondParams &p, const ParallelBondSection &g,
                                  ParallelBondState &s, const ParallelBondIncrement &inc,
                                  bool moments)
{
  // (each field set by name: a value-initialised out{} compiled to a string store, 2 % of
  // the 3D bond's step)
  ParallelBondOutcome out;
  out.broke = out.removed = out.started_softening = false;
  out.mode = FAIL_NONE;
  out.energy_released = out.mode_mix = 0.0;
  out.sigma_max = out.tau_max = out.tau_c = 0.0;
  detail::parallel_step(p, g, s, inc, moments, out);
  out.fn = s.fn;    // the state is cleared once removed: 0
  copy(s.fs, out.fs);
  return out;
}

}    // namespace cdem
#endif
