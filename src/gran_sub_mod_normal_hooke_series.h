/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: granular normal sub-model "hooke/series"
   Linear (Hookean) contact of two particle springs in series,
   k_i = E* A_c(R_i) / R_i, k_n = k_i k_j / (k_i + k_j) (2D: E* t for any radii),
   see doc/gran_sub_mod_normal_hooke_series.md.  Coefficients, walls and the
   tangential model's coupling are those of hooke/deform.
------------------------------------------------------------------------- */

#ifdef GRAN_SUB_MOD_CLASS
// clang-format off
GranSubModStyle(hooke/series,GranSubModNormalHookeSeries,NORMAL);
// clang-format on
#else

#ifndef GRAN_SUB_MOD_NORMAL_HOOKE_SERIES_H
#define GRAN_SUB_MOD_NORMAL_HOOKE_SERIES_H

#include "gran_sub_mod_normal_hooke_deform.h"

namespace LAMMPS_NS {
namespace Granular_NS {

  class GranSubModNormalHookeSeries : public GranSubModNormalHookeDeform {
   public:
    GranSubModNormalHookeSeries(class GranularModel *, class LAMMPS *);
  };

}    // namespace Granular_NS
}    // namespace LAMMPS_NS

#endif
#endif
