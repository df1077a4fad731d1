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
   matrix form frame_rotation() below; this Rodrigues form is kept as the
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

/* The same update as a matrix, built once per bond and step and applied to
   every stored vector of the bond (no trigonometry for the change of
   normal: v' = c v + k x v + (k.v)/(1+c) k with k = n_old x n_new,
   c = n_old.n_new; the twist, if any, is applied as a rotation about n_new). */
struct FrameRotation {
  double m[3][3];
  void apply(double *v) const
  {
    const double a = m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2];
    const double b = m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2];
    v[2] = m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2];
    v[0] = a;
    v[1] = b;
  }
};

inline FrameRotation frame_rotation(const double *n_old, const double *n_new, double twist)
{
  FrameRotation R;
  double k[3];
  cross(n_old, n_new, k);
  const double c = dot(n_old, n_new);
  const double f = c > -1.0 ? 1.0 / (1.0 + c) : 0.0;
  // [k]x = skew(k)
  const double K[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) R.m[i][j] = (i == j ? c : 0.0) + K[i][j] + f * k[i] * k[j];
  if (twist != 0.0) {
    // compose with the rotation by `twist` about n_new
    const double ct = std::cos(twist), st = std::sin(twist);
    const double *u = n_new;
    const double U[3][3] = {{0, -u[2], u[1]}, {u[2], 0, -u[0]}, {-u[1], u[0], 0}};
    double T[3][3], M[3][3];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) T[i][j] = (i == j ? ct : 0.0) + st * U[i][j] + (1 - ct) * u[i] * u[j];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) M[i][j] = T[i][0] * R.m[0][j] + T[i][1] * R.m[1][j] + T[i][2] * R.m[2][j];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) R.m[i][j] = M[i][j];
  }
  return R;
}

}    // namespace cdem
#endif
