/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: granular normal sub-model "hooke/series"
------------------------------------------------------------------------- */

#include "gran_sub_mod_normal_hooke_series.h"

using namespace LAMMPS_NS;
using namespace Granular_NS;

GranSubModNormalHookeSeries::GranSubModNormalHookeSeries(GranularModel *gm, LAMMPS *lmp) :
    GranSubModNormalHookeDeform(gm, lmp)
{
  series = true;    // hooke/deform's force with cdem::contact_kn_series for particle pairs
}
