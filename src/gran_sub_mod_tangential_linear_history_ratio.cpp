/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: granular tangential sub-model "linear_history/ratio"
------------------------------------------------------------------------- */

#include "gran_sub_mod_tangential_linear_history_ratio.h"

#include "error.h"
#include "gran_sub_mod_normal_hooke_deform.h"
#include "granular_model.h"

using namespace LAMMPS_NS;
using namespace Granular_NS;

GranSubModTangentialLinearHistoryRatio::GranSubModTangentialLinearHistoryRatio(GranularModel *gm,
                                                                               LAMMPS *lmp) :
    GranSubModTangentialLinearHistory(gm, lmp), kappa(1.0), normal(nullptr)
{
  num_coeffs = 2;    // kappa*, mu
  size_history = 3;
}

void GranSubModTangentialLinearHistoryRatio::coeffs_to_local()
{
  kappa = coeffs[0];
  mu = coeffs[1];
  xt = 0.0;    // no viscous tangential damping: use fix damping/cundall
  k = 0.0;
  if (!(kappa > 0.0))
    error->all(FLERR, "Granular tangential model linear_history/ratio: kappa* = {} must be > 0",
               kappa);
  if (mu < 0.0)
    error->all(FLERR, "Granular tangential model linear_history/ratio: mu = {} must be >= 0", mu);
}

void GranSubModTangentialLinearHistoryRatio::init()
{
  normal = dynamic_cast<GranSubModNormalHookeDeform *>(gm->normal_model);
  if (!normal)
    error->all(FLERR, "Granular tangential model linear_history/ratio requires normal model "
                      "hooke/deform or hooke/series");
}

void GranSubModTangentialLinearHistoryRatio::calculate_forces()
{
  k = normal->current_stiffness() / kappa;
  GranSubModTangentialLinearHistory::calculate_forces();
}
