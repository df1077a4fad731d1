/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: granular tangential sub-model "linear_history/ratio"
   LAMMPS' linear_history (incremental shear spring kept in the contact
   plane, Coulomb slip at mu F_n) with k_s = k_n / kappa*, k_n taken from
   the normal sub-model hooke/deform of the same contact.
------------------------------------------------------------------------- */
#ifdef GRAN_SUB_MOD_CLASS
// clang-format off
GranSubModStyle(linear_history/ratio,GranSubModTangentialLinearHistoryRatio,TANGENTIAL);
// clang-format on
#else

#ifndef GRAN_SUB_MOD_TANGENTIAL_LINEAR_HISTORY_RATIO_H
#define GRAN_SUB_MOD_TANGENTIAL_LINEAR_HISTORY_RATIO_H

#include "gran_sub_mod_tangential.h"

namespace LAMMPS_NS {
namespace Granular_NS {

  class GranSubModNormalHookeDeform;

  class GranSubModTangentialLinearHistoryRatio : public GranSubModTangentialLinearHistory {
   public:
    GranSubModTangentialLinearHistoryRatio(class GranularModel *, class LAMMPS *);
    void coeffs_to_local() override;
    void init() override;
    void calculate_forces() override;

   protected:
    double kappa;
    GranSubModNormalHookeDeform *normal;
  };

}    // namespace Granular_NS
}    // namespace LAMMPS_NS

#endif
#endif
