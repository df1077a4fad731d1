/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: common adapter for BPM bond styles with evolving history
------------------------------------------------------------------------- */

#include "bond_bpm_evolving.h"

#include "cdem_bond_kinematics.h"

#include "atom.h"
#include "cdem_vec.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_bond_history.h"
#include "fix_random_field.h"
#include "fix_store_local.h"
#include "force.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

using namespace LAMMPS_NS;

namespace {
// FixBondHistory keeps its "bond list values are newer than the atoms' copies" flag
// protected; a pointer to the member, formed in a derived class, is the standard way to
// reach it (the class is never instantiated)
struct BondHistoryAccess : public FixBondHistory {
  static int FixBondHistory::*updated_flag() { return &BondHistoryAccess::updated_bond_flag; }
};
}    // namespace

BondBPMEvolving::BondBPMEvolving(LAMMPS *_lmp) :
    BondBPM(_lmp), thickness(0.0), dim(3), nstate(0), id_fix_events(nullptr),
    fix_events(nullptr), events_every(0), damage_flag(0), index_damage(-1), id_fix_damage(nullptr),
    field_flag(0), h_mult(-1), id_fix_field(nullptr), fix_field(nullptr),
    restart_settings_read(0), dt_checked(-1.0), nref_bad(0), ref_worst(0.0), ref_worst_r0(0.0),
    synced_step(-1)
{
  for (double &c : counters) c = 0.0;
  ref_worst_tags[0] = ref_worst_tags[1] = 0;
  update_flag = 1;    // history evolves every step
  comm_reverse = 3;   // check_time_step with newton_bond on: stiffness sums of ghost atoms
}

/* ----------------------------------------------------------------------
   bond styles (and nhistory) that wrote the restart file(s) read since the
   last run setup, per LAMMPS instance: names the writer when the history of
   this style is missing (check_restart_history)
------------------------------------------------------------------------- */

static std::map<const LAMMPS *, std::vector<std::string>> &restart_writers()
{
  static std::map<const LAMMPS *, std::vector<std::string>> writers;
  return writers;
}

std::string BondBPMEvolving::label() const
{
  if (force->bond_style && utils::strmatch(force->bond_style, "^hybrid"))
    return fmt::format("{} (sub-style of bond_style {})", sname, force->bond_style);
  return sname;
}

BondBPMEvolving::~BondBPMEvolving()
{
  if (id_fix_events && modify->get_fix_by_id(id_fix_events)) modify->delete_fix(id_fix_events);
  delete[] id_fix_events;
  delete[] id_fix_damage;
  delete[] id_fix_field;
}

/* ---------------------------------------------------------------------- */

int BondBPMEvolving::parse_keyword(int narg, char **arg, int iarg)
{
  if (strcmp(arg[iarg], "thickness") == 0) {
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "bond_style thickness", error);
    thickness = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    if (!(thickness > 0.0))
      error->all(FLERR, "Bond style {}: thickness t = {} must be > 0", label(),
                 thickness);
    return 2;
  }
  if (strcmp(arg[iarg], "events") == 0) {
    if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "bond_style events", error);
    delete[] id_fix_events;
    id_fix_events = utils::strdup(arg[iarg + 1]);
    events_every = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
    if (events_every <= 0)
      error->all(FLERR, "Bond style {}: events every N = {} must be > 0", label(),
                 events_every);
    return 3;
  }
  if (strcmp(arg[iarg], "damage/atom") == 0) {
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "bond_style damage/atom", error);
    delete[] id_fix_damage;
    id_fix_damage = utils::strdup(arg[iarg + 1]);
    damage_flag = 1;
    return 2;
  }
  if (strcmp(arg[iarg], "field") == 0) {
    // the history slot was reserved by settings() before the history fix was made
    if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "bond_style field", error);
    delete[] id_fix_field;
    id_fix_field = utils::strdup(arg[iarg + 1]);
    field_types = arg[iarg + 2];
    return 3;
  }
  return 0;
}

void BondBPMEvolving::enable_field()
{
  // one more history value per bond, after the kernel state: the strength multiplier
  if (field_flag) return;
  field_flag = 1;
  h_mult = H_STATE + nstate;
  nhistory = H_STATE + nstate + 1;
}

void BondBPMEvolving::settings(int narg, char **arg)
{
  // BondBPM::settings makes the history fix: its size must include the field's slot
  for (int iarg = 0; iarg < narg; iarg++)
    if (strcmp(arg[iarg], "field") == 0) enable_field();
  BondBPM::settings(narg, arg);

  for (std::size_t i = 0; i < leftover_iarg.size();) {
    const int iarg = leftover_iarg[i];
    const int used = parse_keyword(narg, arg, iarg);
    if (used == 0)
      error->all(FLERR, "Bond style {}: unknown keyword {}", label(), arg[iarg]);
    i += used;
  }

  make_fixes();
  if (damage_flag) {
    int flag, cols;
    index_damage = atom->find_custom(id_fix_damage, flag, cols);
    if (index_damage < 0) {
      modify->add_fix(fmt::format("CDEM_DAMAGE_{} all property/atom d_{}", id_fix_damage,
                                  id_fix_damage));
      index_damage = atom->find_custom(id_fix_damage, flag, cols);
    }
  }
}

void BondBPMEvolving::make_fixes()
{
  if (id_fix_events) {
    auto ifix = modify->get_fix_by_id(id_fix_events);
    if (!ifix)
      ifix = modify->add_fix(
          fmt::format("{} all STORE/LOCAL {} {}", id_fix_events, events_every, NEVENT));
    fix_events = dynamic_cast<FixStoreLocal *>(ifix);
    if (!fix_events) error->all(FLERR, "Fix {} exists and is not STORE/LOCAL", id_fix_events);
  }
}

/* ---------------------------------------------------------------------- */

void BondBPMEvolving::init_style()
{
  BondBPM::init_style();

  if (!atom->radius_flag || !atom->omega_flag || !atom->torque_flag || !atom->rmass_flag)
    error->all(FLERR, "Bond style {} requires an atom style with radius, rmass, omega and "
               "torque (e.g. bpm/sphere)", label());
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Bond style {} requires ghost atoms store velocity (comm_modify vel yes)",
               label());
  dim = domain->dimension;
  if (dim == 2 && !(thickness > 0.0))
    error->all(FLERR, "Bond style {} in 2D needs the out-of-plane thickness: add "
               "'thickness t' to bond_style (t = {} now)", label(), thickness);
  if (damage_flag) {
    int flag, cols;
    index_damage = atom->find_custom(id_fix_damage, flag, cols);
    if (index_damage < 0 && restart_settings_read) {
      // settings from a restart file: the per-atom values are restored from it here,
      // while the restart file's fix info is still held (until Modify::init)
      modify->add_fix(fmt::format("CDEM_DAMAGE_{} all property/atom d_{}", id_fix_damage,
                                  id_fix_damage));
      index_damage = atom->find_custom(id_fix_damage, flag, cols);
    }
    if (index_damage < 0 || flag != 1 || cols != 0)
      error->all(FLERR, "Bond style {}: damage/atom {} is not a per-atom double",
                 label(), id_fix_damage);
  }
  check_restart_history();

  // write_restart and write_data call init, then migrate atoms (comm->exchange, which
  // renumbers local atoms), and only then let FixBondHistory copy the bond list's values
  // to the atoms -- through the bond list of the last neighbour build, whose indices the
  // migration made stale: bonds of migrated atoms were written with other bonds' or old
  // values.  The atoms' copies are current when this style synced them at this step (the
  // last step of every run does): then the bond list's copy is not needed, and skipped.
  if (fix_bond_history && fix_bond_history->stored_flag && synced_step == update->ntimestep)
    fix_bond_history->*BondHistoryAccess::updated_flag() = 0;

  if (field_flag) {
    if (!id_fix_field) error->all(FLERR, "Bond style {}: field without a fix ID", label());
    auto *ifix = modify->get_fix_by_id(id_fix_field);
    if (!ifix)
      error->all(FLERR, "Bond style {}: field fix {} does not exist (define it with fix {} all "
                 "random/field ..., after read_restart too)", label(), id_fix_field, id_fix_field);
    fix_field = dynamic_cast<FixRandomField *>(ifix);
    if (!fix_field)
      error->all(FLERR, "Bond style {}: field fix {} is fix {}, not random/field", label(),
                 id_fix_field, ifix->style);
    int ilo, ihi;
    utils::bounds(FLERR, field_types, 1, atom->nbondtypes, ilo, ihi, error);
    field_on.assign(atom->nbondtypes + 1, 0);
    for (int t = ilo; t <= ihi; t++) field_on[t] = 1;
  }
}

/* ---------------------------------------------------------------------- */

void BondBPMEvolving::compute(int eflag, int vflag)
{
  // bonds are initialised lazily (init_bond); from now on FixBondHistory copies
  // the evolving values to the atoms before every re-neighbouring
  fix_bond_history->stored_flag = true;
  if (hybrid_flag) fix_bond_history->compress_history();
  ev_init(eflag, vflag);

  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = fix_bond_history->bondstore;

  // The per-atom copy of the history is what migrates with atoms and is read by
  // single() and restart files.  LAMMPS refreshes it before re-neighbouring, except
  // after a restart file was written since the last neighbour build (the restart
  // clears FixBondHistory's "updated" flag): then keep it current every step.
  // single() refreshes it on demand (sync_all_history), except under bond_style
  // hybrid, whose sub-list of bonds exists only inside compute(): sync every step.
  // Also on the last step of every run, so that the atoms' copies are current between
  // runs (write_restart, write_data: see init_style).
  const int sync_every_step = hybrid_flag || output->last_restart >= neighbor->lastcall ||
      update->ntimestep == update->endstep;
  synced_step = -1;

  Kinematics k;
  k.increments = !update->setupflag;
  double **x = atom->x, **omega = atom->omega;
  for (int n = 0; n < nbondlist; n++) {
#if defined(__GNUC__)
    // the atoms of the bond two ahead: a bond-step is too long for the CPU to reach their
    // loads by itself
    if (n + 2 < nbondlist) {
      const int *b = bondlist[n + 2];
      __builtin_prefetch(x[b[0]]);
      __builtin_prefetch(x[b[1]]);
      __builtin_prefetch(omega[b[0]]);
      __builtin_prefetch(omega[b[1]]);
    }
#endif
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    int i1 = bondlist[n][0], i2 = bondlist[n][1];
    order(i1, i2);

    double *h = bondstore[n];
    if (h[H_R0] <= 0.0 || std::isnan(h[H_R0])) init_bond(n, i1, i2);
    kinematics(i1, i2, h + H_N, k);
    if (!bond_step(type, i1, i2, k, h, eflag)) {
      if (!break_flag)
        error->one(FLERR, "Bond style {}: bond {}-{} broke with break no", label(),
                   atom->tag[i1], atom->tag[i2]);
      bondlist[n][2] = 0;
      process_broken(i1, i2);
      continue;
    }
    if (k.increments)
      for (int c = 0; c < 3; c++) h[H_N + c] = k.n[c];
    if (sync_every_step) sync_history(n, i1, i2);
  }
  if (sync_every_step) synced_step = update->ntimestep;
  if (update->setupflag) setup_checks();

  if (hybrid_flag) fix_bond_history->uncompress_history();
}

void BondBPMEvolving::sync_all_history()
{
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    int i1 = bondlist[n][0], i2 = bondlist[n][1];
    order(i1, i2);
    sync_history(n, i1, i2);
  }
  synced_step = update->ntimestep;
}

int BondBPMEvolving::fetch_history(int &i, int &j, double *h)
{
  if (synced_step != update->ntimestep && !hybrid_flag) sync_all_history();
  order(i, j);
  // only a local atom's copy is current (ghost atoms carry no bond arrays of their own:
  // their slots may hold those of an atom that was there before)
  const int nlocal = atom->nlocal;
  int m = i < nlocal ? find_history(i, j) : -1, owner = i;
  if (m < 0 && j < nlocal) {
    m = find_history(j, i);
    owner = j;
  }
  if (m < 0) return 0;
  for (int d = 0; d < nhistory; d++) h[d] = fix_bond_history->get_atom_value(owner, m, d);
  return h[H_R0] > 0.0;
}

/* ---------------------------------------------------------------------- */

void BondBPMEvolving::order(int &i1, int &i2) const
{
  // evaluate every bond in the same direction (low tag -> high tag) so two ranks
  // holding the same bond (newton_bond off) do identical arithmetic
  if (atom->tag[i2] < atom->tag[i1]) std::swap(i1, i2);
}

int BondBPMEvolving::find_history(int i, int j) const
{
  const tagint tj = atom->tag[j];
  for (int m = 0; m < atom->num_bond[i]; m++)
    if (atom->bond_atom[i][m] == tj) return m;
  return -1;
}

void BondBPMEvolving::sync_history(int n, int i1, int i2)
{
  // keep the per-atom copy current: single() (compute bond/local) and a
  // write_restart in the middle of a run read it (LAMMPS refreshes it only
  // before reneighboring)
  const double *h = fix_bond_history->bondstore[n];
  const int nlocal = atom->nlocal;
  if (i1 < nlocal) {
    const int m = find_history(i1, i2);
    if (m >= 0)
      for (int d = 0; d < nhistory; d++) fix_bond_history->update_atom_value(i1, m, d, h[d]);
  }
  if (i2 < nlocal) {
    const int m = find_history(i2, i1);
    if (m >= 0)
      for (int d = 0; d < nhistory; d++) fix_bond_history->update_atom_value(i2, m, d, h[d]);
  }
}

double BondBPMEvolving::init_bond(int n, int i1, int i2)
{
  double **x = atom->x;
  double *h = fix_bond_history->bondstore[n];
  double d[3] = {x[i2][0] - x[i1][0], x[i2][1] - x[i1][1], x[i2][2] - x[i1][2]};
  const double r = cdem::norm(d);
  if (!(r > 0.0)) error->one(FLERR, "Bond atoms {} {} coincide", atom->tag[i1], atom->tag[i2]);
  h[H_R0] = r;
  for (int k = 0; k < 3; k++) h[H_N + k] = d[k] / r;
  // reference state far from touching: counted once (a bond held by two ranks,
  // newton_bond off, by the owner of its lower tag), reported at setup
  const double rsum = atom->radius[i1] + atom->radius[i2];
  const double dev = (r - rsum) / rsum;
  if (std::fabs(dev) > REF_TOL && (force->newton_bond || i1 < atom->nlocal)) {
    nref_bad++;
    if (std::fabs(dev) > std::fabs(ref_worst)) {
      ref_worst = dev;
      ref_worst_r0 = r;
      ref_worst_tags[0] = atom->tag[i1];
      ref_worst_tags[1] = atom->tag[i2];
    }
  }
  const int type = neighbor->bondlist[n][2];
  double mult = 1.0;
  if (field_flag) {
    if (field_on[type]) {
      // the contact point, as in kinematics()
      const double gap = r - rsum;
      const double d1 = atom->radius[i1] + 0.5 * gap;
      double xc[3];
      for (int k = 0; k < 3; k++) xc[k] = x[i1][k] + d1 * d[k] / r;
      mult = fix_field->multiplier(xc);
      if (!(mult > 0.0) || !std::isfinite(mult))
        error->one(FLERR, "Bond style {}: the strength field {} gives bond {}-{} the multiplier "
                   "{} (must be > 0): use marginal lognormal or weibull, or a smaller cov",
                   label(), id_fix_field, atom->tag[i1], atom->tag[i2], mult);
    }
    h[h_mult] = mult;
  }
  init_state(type, i1, i2, mult, h + H_STATE);
  sync_history(n, i1, i2);
  return r;
}

/* ---------------------------------------------------------------------- */

void BondBPMEvolving::kinematics(int i1, int i2, const double *n_old, Kinematics &k)
{
  double **x = atom->x;
  double **omega = atom->omega;
  double *radius = atom->radius;

  double d[3] = {x[i2][0] - x[i1][0], x[i2][1] - x[i1][1], x[i2][2] - x[i1][2]};
  k.r = cdem::norm(d);
  for (int c = 0; c < 3; c++) k.n[c] = d[c] / k.r;
  const double gap = k.r - radius[i1] - radius[i2];
  k.d1 = radius[i1] + 0.5 * gap;
  k.d2 = radius[i2] + 0.5 * gap;
  for (int c = 0; c < 3; c++) k.xc[c] = x[i1][c] + k.d1 * k.n[c];

  if (!k.increments) {
    cdem::zero(k.inc.dus);
    cdem::zero(k.inc.dthb);
    k.inc.dtht = k.inc.twist = 0.0;
    return;
  }
  const double dt = update->dt;
  if (dim == 2) {
    cdem::increments_2d(n_old, k.n, k.d1, k.d2, omega[i1][2] * dt, omega[i2][2] * dt, k.inc,
                        k.t_old, k.t_new);
  } else {
    const double th1[3] = {omega[i1][0] * dt, omega[i1][1] * dt, omega[i1][2] * dt};
    const double th2[3] = {omega[i2][0] * dt, omega[i2][1] * dt, omega[i2][2] * dt};
    cdem::increments_3d(n_old, k.n, k.d1, k.d2, th1, th2, k.inc, k.frame);
  }
}

/* ---------------------------------------------------------------------- */

void BondBPMEvolving::record_event(int i1, int i2, const double *xc, int mode, double energy,
                                   double mix)
{
  // a bond held by two ranks (newton_bond off) is recorded by the owner of its lower tag
  if (!force->newton_bond && i1 >= atom->nlocal) return;
  switch (mode) {
    case EV_TENSION: counters[C_TENSION] += 1.0; break;
    case EV_SHEAR: counters[C_SHEAR] += 1.0; break;
    case EV_SOFTENING: counters[C_SOFTENING] += 1.0; break;
    case EV_SOFT_BROKEN: counters[C_SOFT_BROKEN] += 1.0; break;
  }
  if (mode != EV_SOFTENING) counters[C_ENERGY] += energy;
  if (!fix_events) return;
  const double time = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  double data[NEVENT] = {time, (double) atom->tag[i1], (double) atom->tag[i2], xc[0], xc[1],
                         xc[2], (double) mode, energy, mix};
  fix_events->add_data(data, i1, i2);
}

void BondBPMEvolving::set_damage(int i1, int i2, double d)
{
  double *dmg = atom->dvector[index_damage];
  const int nlocal = atom->nlocal;
  if (i1 < nlocal && d > dmg[i1]) dmg[i1] = d;
  if (i2 < nlocal && d > dmg[i2]) dmg[i2] = d;
}

/* ----------------------------------------------------------------------
   restart files, as LAMMPS' BPM styles: write_restart = BondBPM's overlay
   flag + settings + per-type coefficients; bond_style hybrid writes the
   settings only.  The settings block starts with RESTART_MAGIC; a file
   without it (written before the styles stored their settings) is read as
   before: nothing more is read and bond_style/bond_coeff must be given again.
------------------------------------------------------------------------- */

void BondBPMEvolving::write_string(FILE *fp, const std::string &str) const
{
  const int n = str.size() + 1;
  fwrite(&n, sizeof(int), 1, fp);
  fwrite(str.c_str(), sizeof(char), n, fp);
}

std::string BondBPMEvolving::read_string(FILE *fp) const
{
  int n = 0;
  if (comm->me == 0) utils::sfread(FLERR, &n, sizeof(int), 1, fp, nullptr, error);
  MPI_Bcast(&n, 1, MPI_INT, 0, world);
  if (n <= 0 || n > 4096) error->all(FLERR, "Bond style {}: corrupt restart file", label());
  std::vector<char> buf(n);
  if (comm->me == 0) utils::sfread(FLERR, buf.data(), sizeof(char), n, fp, nullptr, error);
  MPI_Bcast(buf.data(), n, MPI_CHAR, 0, world);
  buf[n - 1] = '\0';
  return std::string(buf.data());
}

void BondBPMEvolving::write_coeffs(FILE *fp)
{
  const int nt = atom->nbondtypes, ni = 1 + coeff_ints(), nd = coeff_doubles();
  std::vector<int> iv(ni * nt, 0);
  std::vector<double> dv(nd * nt, 0.0);
  for (int t = 1; t <= nt; t++) {
    iv[ni * (t - 1)] = setflag[t];
    pack_coeffs(t, &iv[ni * (t - 1) + 1], &dv[nd * (t - 1)]);
  }
  fwrite(iv.data(), sizeof(int), iv.size(), fp);
  fwrite(dv.data(), sizeof(double), dv.size(), fp);
}

void BondBPMEvolving::read_coeffs(FILE *fp)
{
  if (!allocated) allocate();
  const int nt = atom->nbondtypes, ni = 1 + coeff_ints(), nd = coeff_doubles();
  std::vector<int> iv(ni * nt, 0);
  std::vector<double> dv(nd * nt, 0.0);
  if (comm->me == 0) {
    utils::sfread(FLERR, iv.data(), sizeof(int), iv.size(), fp, nullptr, error);
    utils::sfread(FLERR, dv.data(), sizeof(double), dv.size(), fp, nullptr, error);
  }
  MPI_Bcast(iv.data(), iv.size(), MPI_INT, 0, world);
  MPI_Bcast(dv.data(), dv.size(), MPI_DOUBLE, 0, world);
  for (int t = 1; t <= nt; t++) {
    setflag[t] = iv[ni * (t - 1)];
    if (setflag[t]) unpack_coeffs(t, &iv[ni * (t - 1) + 1], &dv[nd * (t - 1)]);
  }
}

void BondBPMEvolving::write_restart(FILE *fp)
{
  BondBPM::write_restart(fp);
  write_restart_settings(fp);
  write_coeffs(fp);
}

void BondBPMEvolving::read_restart(FILE *fp)
{
  BondBPM::read_restart(fp);
  read_restart_settings(fp);
  if (!restart_settings_read) return;    // old file: settings and coefficients not stored
  read_coeffs(fp);
  max_stretch = std::max(max_stretch, 1.5);    // as coeff()
}

void BondBPMEvolving::write_restart_settings(FILE *fp)
{
  const int head[3] = {RESTART_MAGIC, RESTART_VERSION, nhistory};
  fwrite(head, sizeof(int), 3, fp);
  write_string(fp, sname);
  fwrite(&field_flag, sizeof(int), 1, fp);
  write_string(fp, id_fix_field ? id_fix_field : "");
  write_string(fp, field_types);
  const int flags[5] = {overlay_flag, break_flag, events_every, damage_flag, id_fix_events ? 1 : 0};
  fwrite(flags, sizeof(int), 5, fp);
  fwrite(&thickness, sizeof(double), 1, fp);
  write_string(fp, id_fix_events ? id_fix_events : "");
  write_string(fp, id_fix_damage ? id_fix_damage : "");
  write_style_settings(fp);
}

void BondBPMEvolving::read_restart_settings(FILE *fp)
{
  // peek at the marker; a file without it is left where it was
  int head[3] = {0, 0, 0};
  if (comm->me == 0) {
    const long pos = ftell(fp);
    if (fread(head, sizeof(int), 1, fp) != 1 || head[0] != RESTART_MAGIC) {
      head[0] = 0;
      fseek(fp, pos, SEEK_SET);
    } else {
      utils::sfread(FLERR, head + 1, sizeof(int), 2, fp, nullptr, error);
    }
  }
  MPI_Bcast(head, 3, MPI_INT, 0, world);
  if (head[0] != RESTART_MAGIC) {
    if (comm->me == 0)
      error->warning(FLERR, "Bond style {}: the restart file stores no settings or coefficients "
                     "of this style (older file): give bond_style and bond_coeff again", label());
    return;
  }
  if (head[1] < 1 || head[1] > RESTART_VERSION)
    error->all(FLERR, "Bond style {}: restart file settings version {}, this build reads 1 to {}",
               label(), head[1], RESTART_VERSION);
  const std::string writer = read_string(fp);
  if (writer != sname)
    error->all(FLERR, "Bond style {}: the restart file settings are those of bond style {}",
               label(), writer);
  if (head[1] >= 2) {
    int ff = 0;
    if (comm->me == 0) utils::sfread(FLERR, &ff, sizeof(int), 1, fp, nullptr, error);
    MPI_Bcast(&ff, 1, MPI_INT, 0, world);
    const std::string fid = read_string(fp), ftypes = read_string(fp);
    if (ff) {
      enable_field();
      delete[] id_fix_field;
      id_fix_field = utils::strdup(fid);
      field_types = ftypes;
    }
  }
  if (head[2] != nhistory)
    error->all(FLERR, "Bond style {}: the restart file was written by a build of {} with {} "
               "history values per bond, this build has {}: its bond state cannot be read. "
               "Continue with the build that wrote it", label(), writer, head[2], nhistory);
  restart_writers()[lmp].push_back(fmt::format("{} (nhistory {})", writer, head[2]));

  int flags[5];
  if (comm->me == 0) utils::sfread(FLERR, flags, sizeof(int), 5, fp, nullptr, error);
  MPI_Bcast(flags, 5, MPI_INT, 0, world);
  overlay_flag = flags[0];
  break_flag = flags[1];
  events_every = flags[2];
  damage_flag = flags[3];
  if (comm->me == 0) utils::sfread(FLERR, &thickness, sizeof(double), 1, fp, nullptr, error);
  MPI_Bcast(&thickness, 1, MPI_DOUBLE, 0, world);
  const std::string ev = read_string(fp), dmg = read_string(fp);
  delete[] id_fix_events;
  id_fix_events = (flags[4] && !ev.empty()) ? utils::strdup(ev) : nullptr;
  delete[] id_fix_damage;
  id_fix_damage = (damage_flag && !dmg.empty()) ? utils::strdup(dmg) : nullptr;
  if (!id_fix_damage) damage_flag = 0;
  read_style_settings(fp);
  restart_settings_read = 1;
  // the events fix now, so that dumps and computes can refer to it before the first run;
  // the damage/atom property is restored in init_style (its values come with the atoms)
  make_fixes();
}

/* ----------------------------------------------------------------------
   setup checks: rank 0 prints, once
------------------------------------------------------------------------- */

void BondBPMEvolving::setup_checks()
{
  check_time_step();
  report_reference();
  restart_writers().erase(lmp);    // the restart file(s) read before this run are dealt with
}

void BondBPMEvolving::check_restart_history()
{
  // a restart file was read since the last run (its per-atom fix data is still held)
  // but none of it was the history of this style: the bonds start from a reset state
  if (modify->nfix_restart_peratom <= 0 || !fix_bond_history || fix_bond_history->restart_reset)
    return;
  bigint nb_local = 0, nb = 0;
  for (int i = 0; i < atom->nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) {
      const int type = atom->bond_type[i][m];
      if (type > 0 && type <= atom->nbondtypes && setflag[type]) nb_local++;
    }
  MPI_Allreduce(&nb_local, &nb, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (!force->newton_bond) nb /= 2;
  if (nb == 0 || comm->me != 0) return;
  std::string by;
  for (const auto &w : restart_writers()[lmp])
    if (!utils::strmatch(w, "^" + sname + " ")) by += (by.empty() ? "" : ", ") + w;
  error->warning(FLERR, "Bond style {}: the restart file holds no bond history of this style{}: "
                 "the state of its {} bonds is RESET (reference length and normal at the current "
                 "positions, no damage, no stored forces)", label(),
                 by.empty() ? "" : " (its bonds were written by bond style " + by + ")", nb);
}

void BondBPMEvolving::check_time_step()
{
  // dt_c = min_i sqrt(m_i / K_i), K_i = sum of the normal stiffnesses of the bonds
  // of particle i (this style's bonds only: contacts and other styles add more)
  if (update->whichflag != 1) return;    // minimisation: no time step
  const double dt = update->dt;
  if (dt == dt_checked) return;
  dt_checked = dt;

  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int newton_bond = force->newton_bond;
  ksum.assign(nall, 0.0);
  kstiff.assign(nall, 0.0);
  ktype.assign(nall, 0.0);
  int **bondlist = neighbor->bondlist;
  for (int n = 0; n < neighbor->nbondlist; n++) {
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    const int i1 = bondlist[n][0], i2 = bondlist[n][1];
    const double k = normal_stiffness(type, i1, i2);
    for (const int i : {i1, i2}) {
      if (!newton_bond && i >= nlocal) continue;
      ksum[i] += k;
      if (k > kstiff[i]) {
        kstiff[i] = k;
        ktype[i] = type;
      }
    }
  }
  if (newton_bond) comm->reverse_comm(this);

  struct {
    double value;
    int rank;
  } mine = {0.0, comm->me}, worst;
  int iw = -1;
  double *rmass = atom->rmass;
  for (int i = 0; i < nlocal; i++) {
    if (!(ksum[i] > 0.0) || !(rmass[i] > 0.0)) continue;
    const double q = dt * sqrt(ksum[i] / rmass[i]);    // dt / dt_c,i
    if (q > mine.value) {
      mine.value = q;
      iw = i;
    }
  }
  MPI_Allreduce(&mine, &worst, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  if (!(worst.value > DT_WARN)) return;
  double info[4] = {0.0, 0.0, 0.0, 0.0};    // tag, m, K, bond type
  if (comm->me == worst.rank && iw >= 0) {
    info[0] = atom->tag[iw];
    info[1] = rmass[iw];
    info[2] = ksum[iw];
    info[3] = ktype[iw];
  }
  MPI_Bcast(info, 4, MPI_DOUBLE, worst.rank, world);
  if (comm->me == 0)
    error->warning(FLERR, "Bond style {}: time step {:.6g} s is {:.3g} x the stable estimate "
                   "dt_c = sqrt(m/K) = {:.6g} s of its bonds (particle {}: m = {:.6g} kg, K = "
                   "{:.6g} N/m summed over its bonds, stiffest bond type {}); warning above "
                   "{:.3g} dt_c (contacts add stiffness not counted here)", label(), dt,
                   worst.value, dt / worst.value, (tagint) info[0], info[1], info[2],
                   (int) info[3], DT_WARN);
}

int BondBPMEvolving::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = ksum[i];
    buf[m++] = kstiff[i];
    buf[m++] = ktype[i];
  }
  return m;
}

void BondBPMEvolving::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int ii = 0; ii < n; ii++) {
    const int j = list[ii];
    ksum[j] += buf[m++];
    const double k = buf[m++], t = buf[m++];
    if (k > kstiff[j]) {
      kstiff[j] = k;
      ktype[j] = t;
    }
  }
}

void BondBPMEvolving::report_reference()
{
  // bonds that took their reference state since the last report, far from touching
  bigint nbad = 0;
  MPI_Allreduce(&nref_bad, &nbad, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (nbad > 0) {
    struct {
      double value;
      int rank;
    } mine = {std::fabs(ref_worst), comm->me}, worst;
    MPI_Allreduce(&mine, &worst, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
    double info[4] = {ref_worst, ref_worst_r0, (double) ref_worst_tags[0],
                      (double) ref_worst_tags[1]};
    MPI_Bcast(info, 4, MPI_DOUBLE, worst.rank, world);
    if (comm->me == 0)
      error->warning(FLERR, "Bond style {}: {} bond(s) took their reference (stress-free) state "
                     "at an overlap or gap larger than {:.3g} (R_i + R_j); largest: {} of "
                     "{:.3g} (R_i + R_j), bond {}-{} with r0 = {:.6g}", label(), nbad, REF_TOL,
                     info[0] < 0.0 ? "overlap" : "gap", std::fabs(info[0]), (tagint) info[2],
                     (tagint) info[3], info[1]);
  }
  nref_bad = 0;
  ref_worst = ref_worst_r0 = 0.0;
  ref_worst_tags[0] = ref_worst_tags[1] = 0;
}
