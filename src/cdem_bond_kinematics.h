/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: kinematics of a bond over one step (header-only, no LAMMPS
   types), used by BondBPMEvolving::kinematics / carry and unit-tested in
   tests/unit/test_contact_law.cpp.

   Input: the unit normals of the previous step n_old and of this step n (i -> j),
   the distances d1, d2 of the contact point from the two centres, and the
   particle rotations of the step th1 = omega_i dt, th2 = omega_j dt.
   Increments, objective and second-order accurate:
     phi  = rotation of the bond line from n_old to n (exact angle)
     nm   = mid-step normal (n_old + n)/|n_old + n|
     dus  = [d1 (phi - th1) + d2 (phi - th2)] x nm, turned into the new tangent
            plane by the half-step rotation nm -> n: the relative displacement of
            the two material points at the contact (d1 + d2 = r); a rigid rotation
            (phi = th1 = th2) gives exactly zero for any step size
     dtht = (th2 - th1) . nm (twist), dthb = the tangent-plane rest, turned as dus
     twist of the frame = mean spin about nm, 0.5 (th1 + th2) . nm
   A stored vector v (shear force, moment) is carried from the old to the new
   frame by frame.apply(v) and projected back onto the tangent plane.
   increments_2d() is the same with every vector in the xy plane and every
   rotation about z (n_z = 0, th = th_z z): phi = atan2(n_old x n, n_old . n)
   about z, dus = a z x n, dthb = (th2 - th1) z, dtht = twist = 0, and a stored
   vector turns as v -> (v . t_old) t_new + v_z z with t = z x n -- no frame
   matrix and no trigonometry; equal to increments_3d() to round-off.
------------------------------------------------------------------------- */
#ifndef CDEM_BOND_KINEMATICS_H
#define CDEM_BOND_KINEMATICS_H

#include "cdem_vec.h"

namespace cdem {

struct BondIncrements {
  double dus[3];     // shear displacement increment of j relative to i (new tangent plane)
  double dthb[3];    // relative rotation increment, tangent-plane part
  double dtht;       // relative rotation increment about the normal
  double twist;      // frame spin about the normal (mean of the two particles)
};

// 3D: increments and the frame rotation for the stored vectors
inline void increments_3d(const double *n_old, const double *n, double d1, double d2,
                          const double *th1, const double *th2, BondIncrements &inc,
                          TangentRotation &frame)
{
  double nm[3] = {n_old[0] + n[0], n_old[1] + n[1], n_old[2] + n[2]};
  scale(1.0 / norm(nm), nm);
  // k = n_old x n and c = n_old . n serve the bond-line rotation and the frame update
  double k[3];
  cross(n_old, n, k);
  const double c = dot(n_old, n);
  const double s2 = dot(k, k);
  const double aos = s2 > 0.0 ? angle_over_sin_sq(s2, c) : 1.0;
  const double phi[3] = {aos * k[0], aos * k[1], aos * k[2]};
  double a[3];
  for (int d = 0; d < 3; d++) a[d] = d1 * (phi[d] - th1[d]) + d2 * (phi[d] - th2[d]);
  cross(a, nm, inc.dus);
  const double dth[3] = {th2[0] - th1[0], th2[1] - th1[1], th2[2] - th1[2]};
  inc.dtht = dot(dth, nm);
  for (int d = 0; d < 3; d++) inc.dthb[d] = dth[d] - inc.dtht * nm[d];
  inc.twist = 0.5 * (dot(th1, nm) + dot(th2, nm));
  // the increments, taken in the mid plane (both lie in it), join the stored vectors in
  // the new plane; the stored vectors lie in the old plane (carry_3d keeps them there)
  TangentRotation half;
  set_tangent_rotation(half, nm, n, dot(nm, n), 0.0);
  half.apply(inc.dus);
  half.apply(inc.dthb);
  set_tangent_rotation(frame, n_old, n, c, inc.twist);
}

inline void carry_3d(const TangentRotation &frame, const double *n, double *v)
{
  frame.apply(v);
  project_out(n, v);    // round-off only: keep it in the tangent plane
}

// 2D (xy plane, rotations th1z, th2z about z): the in-plane tangents t = z x n of the
// old and new normal are returned for carry_2d
inline void increments_2d(const double *n_old, const double *n, double d1, double d2,
                          double th1z, double th2z, BondIncrements &inc, double *t_old,
                          double *t_new)
{
  const double sz = n_old[0] * n[1] - n_old[1] * n[0];
  const double cz = n_old[0] * n[0] + n_old[1] * n[1];
  const double phi = sz == 0.0 ? 0.0 : sz * angle_over_sin(sz < 0.0 ? -sz : sz, cz);
  const double a = d1 * (phi - th1z) + d2 * (phi - th2z);
  t_old[0] = -n_old[1];
  t_old[1] = n_old[0];
  t_old[2] = 0.0;
  t_new[0] = -n[1];
  t_new[1] = n[0];
  t_new[2] = 0.0;
  for (int c = 0; c < 3; c++) inc.dus[c] = a * t_new[c];
  inc.dthb[0] = inc.dthb[1] = 0.0;
  inc.dthb[2] = th2z - th1z;
  inc.dtht = inc.twist = 0.0;
}

inline void carry_2d(const double *t_old, const double *t_new, double *v)
{
  const double a = dot(v, t_old);
  v[0] = a * t_new[0];
  v[1] = a * t_new[1];    // v[2] (a moment about z) is unchanged
}

}    // namespace cdem
#endif
