/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: bond style bpm/softening
   Exponential-softening contact bond with an elliptic mixed-mode yield
   surface.  The law is cdem_softening_law.h; this class maps it onto
   LAMMPS (see doc/bond_bpm_softening.md).
------------------------------------------------------------------------- */

#ifdef BOND_CLASS
// clang-format off
BondStyle(bpm/softening,BondBPMSoftening);
// clang-format on
#else

#ifndef LMP_BOND_BPM_SOFTENING_H
#define LMP_BOND_BPM_SOFTENING_H

#include "bond_bpm_evolving.h"
#include "cdem_softening_law.h"

#include <vector>

namespace LAMMPS_NS {

class BondBPMSoftening : public BondBPMEvolving {
 public:
  BondBPMSoftening(class LAMMPS *);
  void init_style() override;
  void coeff(int, char **) override;
  double single(int, double, int, int, double &) override;

 protected:
  // by bond type, either bond_coeff form (raw per-contact stiffness/strength,
  // or moduli/stresses turned into per-contact values by the deformability method)
  std::vector<cdem::SofteningBondParams> params;
  double dtol;

  void allocate() override;
  int parse_keyword(int, char **, int) override;
  void write_style_settings(FILE *) override;
  void read_style_settings(FILE *) override;
  int coeff_ints() const override;
  int coeff_doubles() const override;
  void pack_coeffs(int, int *, double *) const override;
  void unpack_coeffs(int, const int *, const double *) override;
  double normal_stiffness(int type, int i1, int i2) const override;
  cdem::SofteningBondSection section(int type, int i1, int i2) const;    // cdem::make_section of a bond
  void init_state(int type, int i1, int i2, double mult, double *state) override;
  int bond_step(int type, int i1, int i2, const Kinematics &k, double *h, int eflag) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
