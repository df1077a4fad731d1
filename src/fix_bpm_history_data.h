/* -*- c++ -*- ----------------------------------------------------------
   Part of concrete-dem (LAMMPS styles for DEM fracture of concrete).
   Distributed under the GNU General Public License version 2, as LAMMPS
   itself; see the file LICENSE.

   concrete-dem: fix bpm/history/data
   Portable bond state: write_data writes the bond history of the BPM bond
   style (LAMMPS' fix BOND_HISTORY, nhistory doubles per bond) as a text
   section keyed by the two atom IDs and the bond type, in full precision;
   `read FILE` sets it back on the bonds of a data file read with read_data,
   so that the bond style takes it as initialised (r0 > 0) instead of
   starting every bond from its current geometry.  The section is written as
   comment lines, which read_data skips (LAMMPS allows no fix of this kind
   before the simulation box exists, i.e. before read_data): the data file
   stays readable by any LAMMPS build.  See doc/fix_bpm_history_data.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(bpm/history/data,FixBPMHistoryData);
// clang-format on
#else

#ifndef LMP_FIX_BPM_HISTORY_DATA_H
#define LMP_FIX_BPM_HISTORY_DATA_H

#include "fix.h"

#include <string>

namespace LAMMPS_NS {

class FixBPMHistoryData : public Fix {
 public:
  FixBPMHistoryData(class LAMMPS *, int, char **);
  int setmask() override;

  void write_data_section_size(int, int &, int &) override;
  void write_data_section_pack(int, double **) override;
  void write_data_section_keyword(int, FILE *) override;
  void write_data_section(int, FILE *, int, double **, int) override;

  // first line of the section; the rest of it are lines starting with LINE_PREFIX
  static constexpr const char *MARKER = "# BPM Bond History:";
  static constexpr const char *LINE_PREFIX = "#H";
  static constexpr int CHUNK = 1024;    // rows broadcast at a time when reading

 private:
  class FixBondHistory *history(const char *what);    // the bond style's history, or error
  std::string bond_style_name() const;
  void read_file(const std::string &file);
  // set the rows (tag1 tag2 type values) on the owned atoms; claimed[r] = 1 if found here
  void set_rows(int nrows, const double *rows, int ncol, int *claimed);

  class FixBondHistory *fbh;
  bigint nwrite;    // bonds in the section being written (all ranks)
  int nwrite_local;
};

}    // namespace LAMMPS_NS

#endif
#endif
