/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: granular normal sub-model "hooke/deform"
------------------------------------------------------------------------- */

#include "gran_sub_mod_normal_hooke_deform.h"

#include "cdem_contact_law.h"
#include "domain.h"
#include "error.h"
#include "granular_model.h"

using namespace LAMMPS_NS;
using namespace Granular_NS;

GranSubModNormalHookeDeform::GranSubModNormalHookeDeform(GranularModel *gm, LAMMPS *lmp) :
    GranSubModNormal(gm, lmp), emod(0.0), thickness(0.0), knfac(0.0), dim(3), series(false)
{
  num_coeffs = 3;    // E*, thickness (used in 2D only), viscous damping coefficient
}

void GranSubModNormalHookeDeform::coeffs_to_local()
{
  emod = coeffs[0];
  thickness = coeffs[1];
  damp = coeffs[2];
  dim = domain->dimension;
  if (!(emod > 0.0))
    error->all(FLERR, "Granular normal model hooke/deform: E* = {} must be > 0", emod);
  if (dim == 2 && !(thickness > 0.0))
    error->all(FLERR,
               "Granular normal model hooke/deform: thickness t = {} must be > 0 in 2D "
               "(forces are per thickness t)", thickness);
  if (damp < 0.0)
    error->all(FLERR, "Granular normal model hooke/deform: damping = {} must be >= 0", damp);
  if (thickness < 0.0)
    error->all(FLERR, "Granular normal model hooke/deform: thickness t = {} must be >= 0",
               thickness);
}

void GranSubModNormalHookeDeform::mix_coeffs(double *icoeffs, double *jcoeffs)
{
  // series springs of the two materials give the harmonic mean of E*
  coeffs[0] = 2.0 * icoeffs[0] * jcoeffs[0] / (icoeffs[0] + jcoeffs[0]);
  coeffs[1] = 0.5 * (icoeffs[1] + jcoeffs[1]);
  coeffs[2] = mix_geom(icoeffs[2], jcoeffs[2]);
  coeffs_to_local();
}

double GranSubModNormalHookeDeform::calculate_forces()
{
  if (gm->contact_type == PAIR)
    knfac = series ? cdem::contact_kn_series(emod, gm->radi, gm->radj, thickness, dim)
                   : cdem::contact_kn(emod, gm->radi, gm->radj, thickness, dim);
  else    // a rigid wall has no deformable half (the same in hooke/series)
    knfac = cdem::contact_kn_wall(emod, gm->radi, thickness, dim);
  return knfac * gm->delta;
}
