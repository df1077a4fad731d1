/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: fix random/field -- a stationary Gaussian random field over
   the simulation box, generated once by the spectral method (circulant
   embedding, FFTW3) and read by the bond styles bpm/parallel and
   bpm/softening (keyword "field") as per-bond strength multipliers when a
   bond is initialised.  Rank 0 generates the field and broadcasts it, so every
   rank count sees the same field for the same seed.  Doc: doc/fix_random_field.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(random/field,FixRandomField);
// clang-format on
#else

#ifndef LMP_FIX_RANDOM_FIELD_H
#define LMP_FIX_RANDOM_FIELD_H

#include "fix.h"

#include "cdem_random_field.h"

#include <vector>

namespace LAMMPS_NS {

class FixRandomField : public Fix {
 public:
  FixRandomField(class LAMMPS *, int, char **);
  ~FixRandomField() override;
  int setmask() override { return 0; }
  void init() override;
  double compute_vector(int) override;

  // strength multiplier m = T(g(x)) at a point x (box units); 1 when cov = 0
  double multiplier(const double *x);
  // the unit Gaussian field g at x (multilinear between nodes, rescaled to unit variance)
  double gaussian(const double *x);

 private:
  int seed;
  cdem::Correlation corr;
  double length, spacing;
  cdem::MarginalTransform marginal;
  char *file;

  int generated, dim;
  int nbox[3];        // grid nodes per dimension covering the box
  double lo[3];       // position of node 0
  std::vector<double> g;    // field at the box nodes, x fastest
  double stats[4];    // nodes, mean, sd, clipped spectral weight

  void generate();
  void write_file() const;
};

}    // namespace LAMMPS_NS

#endif
#endif
