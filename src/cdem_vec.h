/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: small 3-vector helpers, the bond-frame rotation and the two
   types shared by the kernel interface of both bond laws (ParamError,
   FailMode; see "Kernel interface" in cdem_parallel_law.h and
   cdem_softening_law.h, and doc/theory/README.md).
   No LAMMPS types: the kernels and their unit tests include only this.
------------------------------------------------------------------------- */
#ifndef CDEM_VEC_H
#define CDEM_VEC_H

#include <cmath>
#include <cstdio>
#include <string>

namespace cdem {

/* Verdict of a kernel's Params::validate() (and of the checks of a style
   option such as dtol): ok() when valid, else the parameter, its value as the
   user gave it (angles in degrees) and the rule it breaks.  message() is
     "<param> = <value><unit> <rule>"      (value printed as %g),
   e.g. "Eb = -1 Pa must be > 0", "ufn = 4e-07 must exceed u_e^n = Sn/kn = 5e-07";
   "" when valid.  The adapter prefixes the style and where:
     "Bond style bpm/parallel, bond type 2: " + message(). */
struct ParamError {
  std::string param;    // "" = valid
  double value = 0.0;
  std::string unit;     // printed right after the value: " Pa", " deg" or ""
  std::string rule;     // "must be > 0", "must exceed u_e^n = Sn/kn = 5e-07", ...
  bool ok() const { return param.empty(); }
  std::string message() const
  {
    if (ok()) return "";
    char v[64];
    std::snprintf(v, sizeof v, "%g", value);
    return param + " = " + v + unit + " " + rule;
  }
};
inline ParamError param_error(const char *param, double value, const char *unit, const std::string &rule)
{
  ParamError e;
  e.param = param;
  e.value = value;
  e.unit = unit;
  e.rule = rule;
  return e;
}

// How a bond failed on the step an Outcome reports (Outcome::mode)
enum FailMode {
  FAIL_NONE = 0,       // no failure this step
  FAIL_TENSION = 1,    // parallel bond: sigma_max >= sigma_t
  FAIL_SHEAR = 2,      // parallel bond: tau_max >= tau_c
  FAIL_DAMAGE = 3      // softening bond: 1 - D < dtol and not compressed
};

inline double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double norm(const double *a) { return std::sqrt(dot(a, a)); }
inline void cross(const double *a, const double *b, double *c)
{
  const double c0 = a[1] * b[2] - a[2] * b[1];
  const double c1 = a[2] * b[0] - a[0] * b[2];
  const double c2 = a[0] * b[1] - a[1] * b[0];
  c[0] = c0; c[1] = c1; c[2] = c2;
}
inline void axpy(double s, const double *x, double *y) { y[0] += s * x[0]; y[1] += s * x[1]; y[2] += s * x[2]; }
inline void scale(double s, double *x) { x[0] *= s; x[1] *= s; x[2] *= s; }
inline void copy(const double *a, double *b) { b[0] = a[0]; b[1] = a[1]; b[2] = a[2]; }
inline void zero(double *a) { a[0] = a[1] = a[2] = 0.0; }
// remove the component of v along the unit vector n
inline void project_out(const double *n, double *v) { axpy(-dot(n, v), n, v); }

/* atan2(s, c) / s for s >= 0 (s = |n_old x n_new|, c = n_old . n_new of unit vectors):
   the angle of a rotation over its sine.  A bond line turns by ~1e-7 rad per step, so
   the usual case is a series: asin(s)/s = 1 + s^2/6 + 3 s^4/40 + ..., truncated where
   the next term (5/112 s^6) is below 1e-19 (s < 1e-3): the same value as atan2 to
   round-off, without its cost.  1 for s = 0. */
inline double angle_over_sin(double s, double c)
{
  if (s < 1e-3 && c > 0.0) {
    const double s2 = s * s;
    return 1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0));
  }
  return std::atan2(s, c) / s;
}

/* The same from s^2 (no square root on the usual path, where the series needs only s^2). */
inline double angle_over_sin_sq(double s2, double c)
{
  if (s2 < 1e-6 && c > 0.0) return 1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0));
  const double s = std::sqrt(s2);
  return std::atan2(s, c) / s;
}

/* cos and sin of a rotation angle; Taylor series below 1e-3 rad (truncation errors
   t^6/720 and t^7/5040: < 2e-21), else the library functions. */
inline void cos_sin(double t, double &c, double &s)
{
  if (std::fabs(t) < 1e-3) {
    const double t2 = t * t;
    c = 1.0 - t2 * (0.5 - t2 * (1.0 / 24.0));
    s = t * (1.0 - t2 * (1.0 / 6.0 - t2 * (1.0 / 120.0)));
    return;
  }
  c = std::cos(t);
  s = std::sin(t);
}

/* Rotate v by the rotation of angle |w| about w/|w| (Rodrigues), w a rotation vector. */
inline void rotate(const double *w, double *v)
{
  const double th2 = dot(w, w);
  if (th2 == 0.0) return;
  const double th = std::sqrt(th2);
  const double c = std::cos(th), s = std::sin(th) / th, k = (1.0 - c) / th2;
  double wxv[3];
  cross(w, v, wxv);
  const double wv = dot(w, v);
  for (int d = 0; d < 3; d++) v[d] = c * v[d] + s * wxv[d] + k * wv * w[d];
}

/* Objective update of a vector carried in a bond frame (reference form).
   The adapters (BondBPMEvolving::kinematics / carry) use the equivalent
   closed form frame_rotation() below; this Rodrigues form is kept as the
   independent reference the unit tests check frame_rotation() against
   (tests/unit/test_contact_law.cpp).
   The frame's normal turns from n_old to n_new (unit vectors) and the frame
   spins by the angle `twist` about n_new (e.g. the normal component of the
   mean angular velocity of the two particles times dt).  v is rotated by
   the smallest rotation taking n_old to n_new, then by `twist` about n_new.
   A rigid-body rotation of a bonded pair thus carries its stored forces and
   moments with it exactly (no spurious stress, no loss of magnitude). */
inline void rotate_with_frame(const double *n_old, const double *n_new, double twist, double *v)
{
  double ax[3];
  cross(n_old, n_new, ax);
  const double s = norm(ax), c = dot(n_old, n_new);
  if (s > 0.0) {
    const double ang = std::atan2(s, c);
    scale(ang / s, ax);
    rotate(ax, v);
  }
  if (twist != 0.0) {
    double w[3] = {twist * n_new[0], twist * n_new[1], twist * n_new[2]};
    rotate(w, v);
  }
}

// the twist part of a frame update: axis n_new, cos and sin of the angle
struct FrameTwist {
  double u[3], ct, st;
  bool twist;
  void set_twist(const double *n_new, double angle)
  {
    copy(n_new, u);
    twist = angle != 0.0;
    if (twist) cos_sin(angle, ct, st);
    else {
      ct = 1.0;
      st = 0.0;
    }
  }
};

/* The same update in closed form, set up once per bond and step and applied to every
   stored vector of the bond (no trigonometry for the change of normal:
   v' = c v + k x v + (k.v)/(1+c) k with k = n_old x n_new, c = n_old.n_new; the twist,
   if any, then turns v' about n_new by Rodrigues' formula).  Applying the two rotations
   one after the other costs less than composing them into a matrix for the two or
   three vectors a bond carries. */
struct FrameRotation : FrameTwist {
  double k[3], c, f;      // n_old x n_new, n_old . n_new, 1 / (1 + c)
  // (written with scalar temporaries: the same operations in the same order as with
  // cross() and dot(), but no partial reads of vectors just stored, which stalled the
  // store-to-load forwarding of the CPU on the 3D bond's hot path)
  void apply(double *v) const
  {
    const double v0 = v[0], v1 = v[1], v2 = v[2];
    const double fkv = f * (k[0] * v0 + k[1] * v1 + k[2] * v2);
    double w0 = c * v0 + (k[1] * v2 - k[2] * v1) + fkv * k[0];
    double w1 = c * v1 + (k[2] * v0 - k[0] * v2) + fkv * k[1];
    double w2 = c * v2 + (k[0] * v1 - k[1] * v0) + fkv * k[2];
    if (twist) {
      const double uw = (1.0 - ct) * (u[0] * w0 + u[1] * w1 + u[2] * w2);
      const double x0 = ct * w0 + st * (u[1] * w2 - u[2] * w1) + uw * u[0];
      const double x1 = ct * w1 + st * (u[2] * w0 - u[0] * w2) + uw * u[1];
      const double x2 = ct * w2 + st * (u[0] * w1 - u[1] * w0) + uw * u[2];
      w0 = x0;
      w1 = x1;
      w2 = x2;
    }
    v[0] = w0;
    v[1] = w1;
    v[2] = w2;
  }
};

// from k = n_old x n_new and c = n_old . n_new when the caller has them already
inline FrameRotation frame_rotation_kc(const double *k, double c, const double *n_new, double twist)
{
  FrameRotation R;
  copy(k, R.k);
  R.c = c;
  R.f = R.c > -1.0 ? 1.0 / (1.0 + R.c) : 0.0;
  R.set_twist(n_new, twist);
  return R;
}

inline FrameRotation frame_rotation(const double *n_old, const double *n_new, double twist)
{
  double k[3];
  cross(n_old, n_new, k);
  return frame_rotation_kc(k, dot(n_old, n_new), n_new, twist);
}

/* The same rotation for a vector of the old tangent plane (v . n_old = 0), as a bond's
   stored shear force and bending moment are: the smallest rotation n_old -> n_new then
   reduces to  v' = v - (v . n_new) / (1 + c) (n_old + n_new)  and the twist about n_new
   (v' . n_new = 0) to  v'' = cos(twist) v' + sin(twist) n_new x v'.  Equal to
   FrameRotation::apply on such vectors to round-off (FrameUpdate.TangentEqualsGeneral), in
   about half the operations: no cross product for the change of normal, no axial part in
   the twist. */
struct TangentRotation : FrameTwist {
  double s[3], f;         // n_old + n_new, 1 / (1 + c)
  void apply(double *v) const
  {
    const double v0 = v[0], v1 = v[1], v2 = v[2];
    const double g = f * (u[0] * v0 + u[1] * v1 + u[2] * v2);
    const double w0 = v0 - g * s[0], w1 = v1 - g * s[1], w2 = v2 - g * s[2];
    if (!twist) {
      v[0] = w0;
      v[1] = w1;
      v[2] = w2;
      return;
    }
    v[0] = ct * w0 + st * (u[1] * w2 - u[2] * w1);
    v[1] = ct * w1 + st * (u[2] * w0 - u[0] * w2);
    v[2] = ct * w2 + st * (u[0] * w1 - u[1] * w0);
  }
};

// set up in place (c = n_old . n_new when the caller has it already): built in a
// temporary and copied, its flag's one-byte store stalled the 16-byte loads of the copy
inline void set_tangent_rotation(TangentRotation &R, const double *n_old, const double *n_new,
                                 double c, double twist)
{
  for (int d = 0; d < 3; d++) R.s[d] = n_old[d] + n_new[d];
  R.f = c > -1.0 ? 1.0 / (1.0 + c) : 0.0;
  R.set_twist(n_new, twist);
}

inline TangentRotation tangent_rotation(const double *n_old, const double *n_new, double c,
                                        double twist)
{
  TangentRotation R;
  set_tangent_rotation(R, n_old, n_new, c, twist);
  return R;
}

}    // namespace cdem
#endif
