/* ----------------------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: fix bpm/history/data (portable bond state in data files)
------------------------------------------------------------------------- */

#include "fix_bpm_history_data.h"

#include "atom.h"
#include "bond_bpm.h"
#include "comm.h"
#include "error.h"
#include "fix_bond_history.h"
#include "force.h"
#include "modify.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixBPMHistoryData::FixBPMHistoryData(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), fbh(nullptr), nwrite(0), nwrite_local(0)
{
  wd_section = 1;    // write_data writes our section (comment lines)
  std::string file;
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "read") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix bpm/history/data read", error);
      file = arg[iarg + 1];
      iarg += 2;
    } else
      error->all(FLERR, "Fix bpm/history/data: unknown keyword {}", arg[iarg]);
  }
  if (!file.empty()) read_file(file);
}

int FixBPMHistoryData::setmask()
{
  return 0;
}

/* ---------------------------------------------------------------------- */

std::string FixBPMHistoryData::bond_style_name() const
{
  return force->bond_style ? force->bond_style : "none";
}

FixBondHistory *FixBPMHistoryData::history(const char *what)
{
  if (!force->bond || !dynamic_cast<BondBPM *>(force->bond))
    error->all(FLERR, "Fix bpm/history/data {}: needs a BPM bond style (bpm/parallel, "
               "bpm/softening, ...) defined before, bond_style is {}", what, bond_style_name());
  auto fixes = modify->get_fix_by_style("^BOND_HISTORY$");
  if (fixes.size() != 1)
    error->all(FLERR, "Fix bpm/history/data {}: needs exactly one bond history (found {}; "
               "bond_style hybrid is not supported)", what, fixes.size());
  auto f = dynamic_cast<FixBondHistory *>(fixes[0]);
  if (!f) error->all(FLERR, "Fix bpm/history/data {}: fix {} is not a bond history", what,
                     fixes[0]->id);
  return f;
}

/* ----------------------------------------------------------------------
   write_data: one row per bond (as LAMMPS' Bonds section: every bond with a
   non-zero type once, newton_bond off: by the atom with the lower ID),
   columns tag1 tag2 |type| h[0..nhistory-1] from the per-atom copy
------------------------------------------------------------------------- */

void FixBPMHistoryData::write_data_section_size(int /*mth*/, int &nx, int &ny)
{
  fbh = history("(write_data)");
  // per-atom copy current (write_data has normally done it already; then a no-op)
  fbh->pre_exchange();
  const int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;
  int n = 0;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) {
      if (atom->bond_type[i][m] == 0) continue;
      if (!newton_bond && atom->tag[i] > atom->bond_atom[i][m]) continue;
      n++;
    }
  nwrite_local = n;
  bigint nl = n;
  MPI_Allreduce(&nl, &nwrite, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  nx = n;
  ny = 3 + fbh->ndata;
}

void FixBPMHistoryData::write_data_section_pack(int /*mth*/, double **buf)
{
  const int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;
  const int nh = fbh->ndata;
  int n = 0;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) {
      const int type = atom->bond_type[i][m];
      if (type == 0) continue;
      if (!newton_bond && atom->tag[i] > atom->bond_atom[i][m]) continue;
      buf[n][0] = ubuf(atom->tag[i]).d;
      buf[n][1] = ubuf(atom->bond_atom[i][m]).d;
      buf[n][2] = type > 0 ? type : -type;
      for (int d = 0; d < nh; d++) buf[n][3 + d] = fbh->get_atom_value(i, m, d);
      n++;
    }
}

void FixBPMHistoryData::write_data_section_keyword(int /*mth*/, FILE *fp)
{
  utils::print(fp, "\n{} bond_style {} nhistory {} bonds {}\n", MARKER, bond_style_name(),
               fbh->ndata, nwrite);
  utils::print(fp, "# (fix bpm/history/data: one line per bond, '{} atom-ID-1 atom-ID-2 "
               "bond-type' then the bond style's {} history values; comment lines that "
               "read_data skips, set back by 'fix ID all bpm/history/data read FILE' after "
               "read_data and bond_style)\n", LINE_PREFIX, fbh->ndata);
}

void FixBPMHistoryData::write_data_section(int /*mth*/, FILE *fp, int n, double **buf,
                                           int /*index*/)
{
  const int nh = fbh->ndata;
  std::string line;
  char num[40];
  for (int r = 0; r < n; r++) {
    line = fmt::format("{} {} {} {}", LINE_PREFIX, (tagint) ubuf(buf[r][0]).i,
                       (tagint) ubuf(buf[r][1]).i, (int) buf[r][2]);
    for (int d = 0; d < nh; d++) {
      snprintf(num, sizeof(num), " %.17g", buf[r][3 + d]);
      line += num;
    }
    line += '\n';
    fputs(line.c_str(), fp);
  }
}

/* ----------------------------------------------------------------------
   read FILE: rank 0 finds the section and parses it, rows are broadcast in
   chunks, every rank sets the rows of the bonds it holds (on one or both
   atoms) in the per-atom copy of the bond history; FixBondHistory copies it
   into its bond list at the setup of the next run, and the bond style then
   takes every bond with r0 > 0 as initialised.
------------------------------------------------------------------------- */

static bool read_line(FILE *fp, std::string &line)
{
  line.clear();
  char buf[4096];
  while (fgets(buf, sizeof(buf), fp)) {
    line += buf;
    if (!line.empty() && line.back() == '\n') break;
  }
  if (line.empty()) return false;
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  return true;
}

void FixBPMHistoryData::read_file(const std::string &file)
{
  fbh = history("read");
  const int nh = fbh->ndata;
  const int ncol = 3 + nh;

  // header: "# BPM Bond History: bond_style NAME nhistory N bonds M"
  FILE *fp = nullptr;
  std::string line, writer;
  double head[3] = {0.0, 0.0, 0.0};    // found, nhistory, bonds
  if (comm->me == 0) {
    fp = fopen(file.c_str(), "r");
    if (!fp)
      error->one(FLERR, "Fix bpm/history/data: cannot open file {}: {}", file,
                 utils::getsyserror());
    while (read_line(fp, line)) {
      if (line.compare(0, strlen(MARKER), MARKER) != 0) continue;
      auto words = utils::split_words(line.substr(strlen(MARKER)));
      if (words.size() != 6 || words[0] != "bond_style" || words[2] != "nhistory" ||
          words[4] != "bonds")
        error->one(FLERR, "Fix bpm/history/data: malformed section header in {}: {}", file, line);
      writer = words[1];
      head[0] = 1.0;
      head[1] = utils::inumeric(FLERR, words[3], false, lmp);
      head[2] = utils::bnumeric(FLERR, words[5], false, lmp);
      break;
    }
  }
  MPI_Bcast(head, 3, MPI_DOUBLE, 0, world);
  int nw = writer.size() + 1;
  MPI_Bcast(&nw, 1, MPI_INT, 0, world);
  std::vector<char> wbuf(writer.c_str(), writer.c_str() + nw);
  wbuf.resize(nw);
  MPI_Bcast(wbuf.data(), nw, MPI_CHAR, 0, world);
  writer = wbuf.data();

  if (head[0] == 0.0)
    error->all(FLERR, "Fix bpm/history/data: {} has no BPM bond history section (write it with "
               "fix bpm/history/data defined at write_data)", file);
  if (writer != bond_style_name())
    error->all(FLERR, "Fix bpm/history/data: the bond history in {} was written by bond_style "
               "{}, the bond style now is {}", file, writer, bond_style_name());
  if ((int) head[1] != nh)
    error->all(FLERR, "Fix bpm/history/data: the bond history in {} has {} values per bond "
               "(bond_style {} of the build that wrote it), this build's {} has {}: the state "
               "cannot be read. Continue with a build of the same history layout (the bond style's "
               "keyword field adds one value per bond: use it in both runs or in neither)", file,
               (int) head[1], writer, bond_style_name(), nh);
  const bigint nbonds = (bigint) head[2];

  // per owned bond slot: set from the file
  const int nlocal = atom->nlocal;
  const int bpa = atom->bond_per_atom;
  std::vector<char> seen((std::size_t) nlocal * bpa, 0);

  int mapflag = 0;
  if (atom->map_style == Atom::MAP_NONE) {
    mapflag = 1;
    atom->map_init();
    atom->map_set();
  }

  std::vector<double> rows((std::size_t) CHUNK * ncol);
  std::vector<int> claimed(CHUNK), claimed_all(CHUNK);
  bigint nread = 0;
  while (nread < nbonds) {
    const int nchunk = (int) MIN((bigint) CHUNK, nbonds - nread);
    if (comm->me == 0) {
      for (int r = 0; r < nchunk; r++) {
        bool got;
        // comment lines of the section ("# ...") are not rows
        while ((got = read_line(fp, line)) && line.compare(0, 2, "# ") == 0) continue;
        if (!got)
          error->one(FLERR, "Fix bpm/history/data: {} ends after {} of the {} bond history "
                     "lines", file, nread + r, nbonds);
        const std::size_t np = strlen(LINE_PREFIX);
        if (line.compare(0, np, LINE_PREFIX) != 0)
          error->one(FLERR, "Fix bpm/history/data: line {} of {} bond history lines in {} "
                     "does not start with {}: {}", nread + r + 1, nbonds, file, LINE_PREFIX, line);
        const char *p = line.c_str() + np;
        for (int c = 0; c < ncol; c++) {
          char *end = nullptr;
          errno = 0;
          const double v = strtod(p, &end);
          if (end == p)
            error->one(FLERR, "Fix bpm/history/data: bond history line in {} has {} values, "
                       "expected {} (atom IDs, type, {} history values): {}", file, c, ncol,
                       nh, line);
          rows[(std::size_t) r * ncol + c] = v;
          p = end;
        }
        while (*p == ' ' || *p == '\t') p++;
        if (*p != '\0')
          error->one(FLERR, "Fix bpm/history/data: bond history line in {} has more than {} "
                     "values (atom IDs, type, {} history values): {}", file, ncol, nh, line);
      }
    }
    MPI_Bcast(rows.data(), nchunk * ncol, MPI_DOUBLE, 0, world);
    set_rows(nchunk, rows.data(), ncol, claimed.data());
    for (int r = 0; r < nchunk; r++) {
      // the rows are bond by bond: mark the slots as set
      const tagint t[2] = {(tagint) rows[(std::size_t) r * ncol],
                           (tagint) rows[(std::size_t) r * ncol + 1]};
      for (int s = 0; s < 2 && claimed[r]; s++) {
        const int i = atom->map(t[s]);
        if (i < 0 || i >= nlocal) continue;
        for (int m = 0; m < atom->num_bond[i]; m++)
          if (atom->bond_atom[i][m] == t[1 - s]) seen[(std::size_t) i * bpa + m] = 1;
      }
    }
    MPI_Allreduce(claimed.data(), claimed_all.data(), nchunk, MPI_INT, MPI_MAX, world);
    for (int r = 0; r < nchunk; r++)
      if (!claimed_all[r])
        error->all(FLERR, "Fix bpm/history/data: bond {}-{} of the bond history in {} is not "
                   "a bond of the data file (atoms missing, or not bonded)", (tagint) rows[(std::size_t) r * ncol],
                   (tagint) rows[(std::size_t) r * ncol + 1], file);
    nread += nchunk;
  }
  if (comm->me == 0) fclose(fp);

  // every bond held here must have had a line
  int bad = 0;
  tagint badtags[2] = {0, 0};
  for (int i = 0; i < nlocal && !bad; i++)
    for (int m = 0; m < atom->num_bond[i]; m++)
      if (atom->bond_type[i][m] != 0 && !seen[(std::size_t) i * bpa + m]) {
        bad = 1;
        badtags[0] = atom->tag[i];
        badtags[1] = atom->bond_atom[i][m];
        break;
      }
  int anybad = 0;
  MPI_Allreduce(&bad, &anybad, 1, MPI_INT, MPI_MAX, world);
  if (anybad) {
    if (bad)
      error->one(FLERR, "Fix bpm/history/data: bond {}-{} of the data file has no line in the "
                 "bond history of {}", badtags[0], badtags[1], file);
    MPI_Barrier(world);    // the rank with the bond stops all
  }

  if (mapflag) {
    atom->map_delete();
    atom->map_style = Atom::MAP_NONE;
  }
  if (comm->me == 0)
    utils::logmesg(lmp, "Fix bpm/history/data: history of {} bonds (bond_style {}, {} values "
                   "per bond) set from {}\n", nbonds, writer, nh, file);
}

void FixBPMHistoryData::set_rows(int nrows, const double *rows, int ncol, int *claimed)
{
  const int nlocal = atom->nlocal;
  const int nh = ncol - 3;
  for (int r = 0; r < nrows; r++) {
    const double *row = rows + (std::size_t) r * ncol;
    const tagint t[2] = {(tagint) row[0], (tagint) row[1]};
    const int type = (int) row[2];
    claimed[r] = 0;
    for (int s = 0; s < 2; s++) {
      const int i = atom->map(t[s]);
      if (i < 0 || i >= nlocal) continue;
      int m = -1;
      for (int k = 0; k < atom->num_bond[i]; k++)
        if (atom->bond_atom[i][k] == t[1 - s]) {
          m = k;
          break;
        }
      if (m < 0) {
        // newton_bond on: the bond is stored on one of the two atoms only
        if (force->newton_bond) continue;
        error->one(FLERR, "Fix bpm/history/data: the bond history has a bond {}-{} that the "
                   "data file's Bonds section does not have (atom {} has no bond to atom {})",
                   t[0], t[1], t[s], t[1 - s]);
      }
      const int btype = atom->bond_type[i][m] > 0 ? atom->bond_type[i][m] : -atom->bond_type[i][m];
      if (btype != type)
        error->one(FLERR, "Fix bpm/history/data: bond {}-{} has type {} in the data file's "
                   "Bonds section and {} in its bond history", t[0], t[1], btype, type);
      for (int d = 0; d < nh; d++) fbh->update_atom_value(i, m, d, row[3 + d]);
      claimed[r] = 1;
    }
  }
}
