/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: granular normal sub-model "hooke/deform"
   Linear (Hookean) contact whose stiffness follows the deformability
   method, k_n = E* A_c / (R_i + R_j), see doc/gran_sub_mod_normal_hooke_deform.md.
------------------------------------------------------------------------- */
#ifdef GRAN_SUB_MOD_CLASS
// clang-format off
GranSubModStyle(hooke/deform,GranSubModNormalHookeDeform,NORMAL);
// clang-format on
#else

#ifndef GRAN_SUB_MOD_NORMAL_HOOKE_DEFORM_H
#define GRAN_SUB_MOD_NORMAL_HOOKE_DEFORM_H

#include "gran_sub_mod_normal.h"

namespace LAMMPS_NS {
namespace Granular_NS {

  class GranSubModNormalHookeDeform : public GranSubModNormal {
   public:
    GranSubModNormalHookeDeform(class GranularModel *, class LAMMPS *);
    void coeffs_to_local() override;
    void mix_coeffs(double *, double *) override;
    double calculate_forces() override;
    // stiffness of the contact being evaluated (valid inside calculate_forces and after)
    double current_stiffness() const { return knfac; }

   protected:
    double emod, thickness, knfac;
    int dim;
    bool series;    // hooke/series: the particles' springs in series (set by that sub-model)
  };

}    // namespace Granular_NS
}    // namespace LAMMPS_NS

#endif
#endif
