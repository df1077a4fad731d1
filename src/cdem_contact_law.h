/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: linear contact stiffness by the deformability method
   (doc/theory/contact.md).  No LAMMPS types.

     k_n = E* A_c / L,   k_s = k_n / kappa*
     L   = R_i + R_j                 (particle-particle)
     A_c = 2 r t  (2D, thickness t)  or  pi r^2 (3D),   r = min(R_i, R_j)

   A rigid wall (fix wall/gran) has no deformable half: r = R_i, L = R_i.

   The series form (hooke/series): each particle a spring of its own section,
   k_i = E* A_c(R_i) / R_i, the contact k_n = k_i k_j / (k_i + k_j).
------------------------------------------------------------------------- */
#ifndef CDEM_CONTACT_LAW_H
#define CDEM_CONTACT_LAW_H

#include <algorithm>
#include <cmath>

namespace cdem {

inline double contact_area(double r, double thickness, int dim)
{
  return dim == 2 ? 2.0 * r * thickness : M_PI * r * r;
}

// normal stiffness (N/m) of a particle-particle contact
inline double contact_kn(double E, double Ri, double Rj, double thickness, int dim)
{
  return E * contact_area(std::min(Ri, Rj), thickness, dim) / (Ri + Rj);
}

// normal stiffness (N/m) of the contact as two particle springs in series (hooke/series):
// particle i is a spring of area A_c(R_i) and length R_i, k_i = E* A_c(R_i) / R_i, and
// k_n = k_i k_j / (k_i + k_j): in 2D k_n = E* t whatever the radii, in 3D
// pi E* R_i R_j / (R_i + R_j); equal to contact_kn() for equal radii
inline double contact_kn_series(double E, double Ri, double Rj, double thickness, int dim)
{
  const double ki = E * contact_area(Ri, thickness, dim) / Ri;
  const double kj = E * contact_area(Rj, thickness, dim) / Rj;
  return ki * kj / (ki + kj);
}

// normal stiffness (N/m) of a particle-rigid wall contact
inline double contact_kn_wall(double E, double Ri, double thickness, int dim)
{
  return E * contact_area(Ri, thickness, dim) / Ri;
}

}    // namespace cdem
#endif
