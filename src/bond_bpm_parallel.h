/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: bond style bpm/parallel
   Modified parallel bond (moment contribution factor, Coulomb shear
   strength with cap, residual friction); beta = 1, phi = 0 is the classic
   parallel bond.  The law is cdem_parallel_law.h; this class maps it onto
   LAMMPS (see doc/bond_bpm_parallel.md).
------------------------------------------------------------------------- */

#ifdef BOND_CLASS
// clang-format off
BondStyle(bpm/parallel,BondBPMParallel);
// clang-format on
#else

#ifndef LMP_BOND_BPM_PARALLEL_H
#define LMP_BOND_BPM_PARALLEL_H

#include "bond_bpm_evolving.h"
#include "cdem_parallel_law.h"

#include <vector>

namespace LAMMPS_NS {

class BondBPMParallel : public BondBPMEvolving {
 public:
  BondBPMParallel(class LAMMPS *);
  void coeff(int, char **) override;
  double single(int, double, int, int, double &) override;

 protected:
  std::vector<cdem::ParallelBondParams> params;    // by bond type
  int moments;

  void allocate() override;
  int parse_keyword(int, char **, int) override;
  void write_style_settings(FILE *) override;
  void read_style_settings(FILE *) override;
  int coeff_doubles() const override;
  void pack_coeffs(int, int *, double *) const override;
  void unpack_coeffs(int, const int *, const double *) override;
  double normal_stiffness(int type, int i1, int i2) const override;
  cdem::ParallelBondSection section(int type, int i1, int i2) const;    // cdem::make_section of a bond
  cdem::ParallelBondParams scaled_params(int type, double mult) const;    // strengths x mult
  void init_state(int type, int i1, int i2, double mult, double *state) override;
  int bond_step(int type, int i1, int i2, const Kinematics &k, double *h, int eflag) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
