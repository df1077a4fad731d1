/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: modified parallel bond kernel (doc/theory/parallel_bond.md#classic-parallel-bond, doc/theory/parallel_bond.md#modified-parallel-bond).
   Header-only, no LAMMPS types.  The LAMMPS adapter computes the geometry,
   rotates the stored vectors with the bond frame (cdem::rotate_with_frame)
   and calls update() once per bond and step.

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
                           it carries nothing: removed at once (failed SHEAR).
   Residual bond (status PB_RESIDUAL), frictional only, no moments:
     un > 0: removed, failed = 0, energy = its stored energy;
     else    fn = kn A un,  fs += -ks A dus,  |fs| <= tan(phi_r) (-fn).
     Output: sigma_max = fn/A, tau_max = |fs|/A, tau_c = tan(phi_r) sigma_n.
   Stored elastic energy:
     U = fn^2/(2 kn A) + |fs|^2/(2 ks A) + |mb|^2/(2 kn I) + mt^2/(2 ks J)
   Outcome.energy = U(loaded this step) - U(after) for a failure or removal
   this step, 0 otherwise (residual frictional slip is not counted).
   moments = false: no bending/twisting work at all; mb = mt = 0 and the
   beta terms vanish (scene without rotational resistance).
------------------------------------------------------------------------- */
#ifndef CDEM_PARALLEL_LAW_H
#define CDEM_PARALLEL_LAW_H

#include "cdem_vec.h"

#include <algorithm>
#include <cmath>
#include <sstream>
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
};

struct ParallelBondSection { double Rb, L, A, I, J, kn, ks; int dim; };    // kn, ks in Pa/m

enum ParallelStatus { PB_INTACT = 0, PB_RESIDUAL = 1, PB_BROKEN = 2 };
enum FailMode { FAIL_NONE = 0, FAIL_TENSION = 1, FAIL_SHEAR = 2 };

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

struct ParallelBondOutcome {
  int failed;        // FailMode of a failure THIS step
  int removed;       // 1: delete the bond now
  double energy;     // elastic energy released this step (J)
  double sigma_max, tau_max, tau_c;    // Pa
};

namespace detail {
constexpr double pi = 3.14159265358979323846;
inline std::string bad(const char *name, double v, const char *unit, const char *rule)
{
  std::ostringstream os;
  os << name << " = " << v << unit << " is invalid: must be " << rule;
  return os.str();
}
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

inline std::string validate(const ParallelBondParams &p)
{
  using detail::bad;
  const double deg = 180.0 / detail::pi;
  if (!detail::positive(p.Eb)) return bad("Eb", p.Eb, " Pa", "> 0");
  if (!detail::positive(p.kappa_b)) return bad("kappa_b", p.kappa_b, "", "> 0");
  if (!detail::positive(p.lambda)) return bad("lambda", p.lambda, "", "> 0");
  if (!(p.beta >= 0.0 && p.beta <= 1.0)) return bad("beta", p.beta, "", "in [0, 1]");
  if (!detail::positive(p.sigma_t)) return bad("sigma_t", p.sigma_t, " Pa", "> 0");
  if (!detail::positive(p.C)) return bad("C", p.C, " Pa", "> 0");
  if (!detail::angle_ok(p.phi)) return bad("phi", p.phi * deg, " deg", "in [0, 90) deg");
  if (!(std::isfinite(p.a) && p.a >= 1.0)) return bad("a", p.a, "", ">= 1");
  if (!detail::angle_ok(p.phi_r)) return bad("phi_r", p.phi_r * deg, " deg", "in [0, 90) deg");
  return "";
}

inline ParallelBondSection make_section(const ParallelBondParams &p, double Ri, double Rj,
                                        double thickness, int dim)
{
  ParallelBondSection g{};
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
  g.ks = g.kn / p.kappa_b;
  return g;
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
  const double tp = std::tan(p.phi);
  if (sigma_n >= p.C * (p.a - 1.0) / tp) return p.a * p.C;
  return std::max(0.0, p.C + sigma_n * tp);
}

inline ParallelBondOutcome update(const ParallelBondParams &p, const ParallelBondSection &g,
                                  ParallelBondState &s, const ParallelBondIncrement &inc,
                                  bool moments)
{
  ParallelBondOutcome out{FAIL_NONE, 0, 0.0, 0.0, 0.0, 0.0};
  const int status = static_cast<int>(s.status);
  const double tan_r = std::tan(p.phi_r);

  if (status == PB_BROKEN) {    // should not be called; keep it inert
    detail::clear(s);
    out.removed = 1;
    return out;
  }

  if (status == PB_RESIDUAL) {
    if (inc.un > 0.0) {    // opened: nothing carried in tension
      out.energy = stored_energy(g, s, moments);
      detail::clear(s);
      s.status = PB_BROKEN;
      out.removed = 1;
      return out;
    }
    s.fn = g.kn * g.A * inc.un;
    axpy(-g.ks * g.A, inc.dus, s.fs);
    detail::cap(s.fs, tan_r * (-s.fn));
    zero(s.mb);
    s.mt = 0.0;
    out.sigma_max = s.fn / g.A;
    out.tau_max = norm(s.fs) / g.A;
    out.tau_c = tan_r * (-s.fn / g.A);
    return out;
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
  const double sigma_axial = s.fn / g.A;
  out.sigma_max = sigma_axial + (moments ? p.beta * norm(s.mb) * g.Rb / g.I : 0.0);
  out.tau_max = norm(s.fs) / g.A + (twist ? p.beta * std::fabs(s.mt) * g.Rb / g.J : 0.0);
  out.tau_c = shear_strength(p, -sigma_axial);

  if (out.sigma_max >= p.sigma_t) {
    out.failed = FAIL_TENSION;
    out.removed = 1;
    out.energy = stored_energy(g, s, moments);
    detail::clear(s);
    s.status = PB_BROKEN;
  } else if (out.tau_max >= out.tau_c) {
    out.failed = FAIL_SHEAR;
    const double before = stored_energy(g, s, moments);
    if (inc.un > 0.0) {    // open residual carries nothing: gone now
      out.removed = 1;
      detail::clear(s);
      s.status = PB_BROKEN;
    } else {
      zero(s.mb);
      s.mt = 0.0;
      detail::cap(s.fs, tan_r * (-s.fn));
      s.status = PB_RESIDUAL;
    }
    out.energy = before - stored_energy(g, s, moments);
  }
  return out;
}

}    // namespace cdem
#endif
