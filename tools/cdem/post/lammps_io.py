"""Readers for the files LAMMPS (and the concrete-dem decks) write.

Everything returns plain numpy arrays keyed by column name, so the analysis
functions in :mod:`cdem.post.analysis` stay independent of file formats.

Formats handled
---------------
* ``dump custom`` (``ITEM: TIMESTEP / NUMBER OF ATOMS / BOX BOUNDS / ATOMS
  cols...``) and ``dump local`` (``ITEM: NUMBER OF ENTRIES / ENTRIES
  cols...``; any ``dump_modify label``), one or many snapshots per file, or a
  file pattern such as ``bonds.*.txt`` (one file per snapshot, as LAMMPS
  writes for a ``*`` in the dump file name).  Optional ``ITEM: UNITS`` and
  ``ITEM: TIME`` blocks (``dump_modify units yes`` / ``time yes``),
  orthogonal, triclinic (``xy xz yz``) and general-triclinic (``abc origin``)
  boxes, gzip-compressed files (``.gz``).  Exactly the header layout of
  ``DumpCustom::header_item*`` / ``DumpLocal::write_header`` (LAMMPS
  4Feb2025).
* whitespace column files with a ``# name1 name2 ...`` header line, such as
  ``fix print ... title "# step time disp force cmod"`` output;
* thermo blocks of a LAMMPS log file (``Step ...`` header up to ``Loop
  time``);
* ``name value`` files (``meta.txt``, ``results.txt``, ``summary.txt``).
"""

import glob
import gzip
import io
import os
import re
import warnings

import numpy as np

from ..errors import InputError, InputWarning

__all__ = [
    "Snapshot", "iter_dump", "read_dump", "read_dump_custom", "read_dump_local",
    "concat_snapshots", "nearest_snapshot", "read_columns", "read_thermo_log",
    "read_keyvalue", "write_keyvalue", "write_csv", "INT_COLUMNS",
    "bond_midpoints", "add_broken_bonds", "complete_bond_snapshots",
]

#: Column names converted to integer arrays when all their values are integral.
INT_COLUMNS = frozenset([
    "id", "mol", "type", "proc", "procp1", "index", "id1", "id2", "mode",
    "status", "step", "btype", "batom1", "batom2", "c_id1", "c_id2",
])


class Snapshot(dict):
    """One dump snapshot: a dict ``column name -> 1-D numpy array``.

    Header information is kept in attributes so that it cannot collide with a
    column name (the events dump has its own ``time`` column):

    ``timestep`` (int), ``time`` (float or None, from ``ITEM: TIME``),
    ``count`` (number of rows), ``label`` (``'ATOMS'`` or ``'ENTRIES'`` ...),
    ``box`` ((3, 2), (3, 3) or (3, 4) array, one row per dimension as
    written), ``box_style`` (text after ``BOX BOUNDS``), ``units``,
    ``columns`` (list, file order), ``source`` (file name).
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.timestep = None
        self.time = None
        self.count = 0
        self.label = None
        self.box = None
        self.box_style = ""
        self.units = None
        self.columns = list(self.keys())
        self.source = None

    @property
    def bounds(self):
        """Orthogonal bounds ((xlo, xhi), (ylo, yhi), (zlo, zhi)).

        For a triclinic box the values written by LAMMPS are the bounding-box
        extents; they are returned as written (first two numbers per line).
        """
        if self.box is None:
            return None
        return self.box[:, :2]

    def select(self, mask):
        """New snapshot with the rows where ``mask`` (bool or index array)."""
        out = Snapshot({k: v[mask] for k, v in self.items()})
        for attr in ("timestep", "time", "label", "box", "box_style", "units",
                     "source"):
            setattr(out, attr, getattr(self, attr))
        out.columns = list(self.columns)
        out.count = len(next(iter(out.values()))) if out else 0
        return out

    def __repr__(self):
        return "Snapshot(timestep=%r, %s=%d, columns=%r)" % (
            self.timestep, (self.label or "rows").lower(), self.count,
            self.columns)


def _open_text(path):
    if str(path).endswith(".gz"):
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8")
    return open(path, "r", encoding="utf-8")


def _expand(path):
    """A file name, or a glob pattern -> list of files (sorted by timestep)."""
    path = os.fspath(path)
    if os.path.exists(path):
        return [path]
    files = glob.glob(path)
    if not files:
        raise FileNotFoundError(path)

    def key(name):
        nums = re.findall(r"\d+", os.path.basename(name))
        return (int(nums[-1]) if nums else -1, name)
    return sorted(files, key=key)


def _parse_rows(lines, ncol, where="dump"):
    if not lines:
        return np.zeros((0, ncol))
    try:
        arr = np.loadtxt(lines, ndmin=2, dtype=float, comments=None)
    except ValueError as e:
        raise InputError("%s: unreadable data rows (%s)" % (where, e)) from None
    if arr.shape[1] != ncol:
        raise InputError("%s: dump rows have %d values, header names %d columns"
                         % (where, arr.shape[1], ncol))
    return arr


def _to_columns(arr, names, int_columns):
    out = Snapshot()
    for j, name in enumerate(names):
        col = arr[:, j]
        if name in int_columns and col.size and np.all(np.isfinite(col)) \
                and np.all(col == np.round(col)):
            col = col.astype(np.int64)
        elif name in int_columns and not col.size:
            col = col.astype(np.int64)
        out[name] = np.ascontiguousarray(col)
    return out


class _Truncated(Exception):
    """End of file inside a snapshot (the file is still being written)."""


def _line(fh):
    """Next line; _Truncated at end of file or on a last line without newline
    (LAMMPS ends every line it writes with one: a line without it is cut)."""
    line = fh.readline()
    if not line or not line.endswith("\n"):
        raise _Truncated()
    return line


def _iter_one_file(path, rename, int_columns):
    """Snapshots of one dump file.  An incomplete last snapshot (a running job's
    dump, cut anywhere in its header or rows) is skipped with an InputWarning;
    corrupt content elsewhere raises InputError naming the file and timestep."""
    with _open_text(path) as fh:
        timestep = time = units = None
        nsnap = 0
        pending = False             # header items read since the last complete snapshot
        while True:
            line = fh.readline()
            if not line:
                if pending:
                    warnings.warn("%s: last snapshot (timestep %s) has a header only -- the "
                                  "file is still being written?  Skipped; %d complete "
                                  "snapshot(s) read" % (path, timestep, nsnap),
                                  InputWarning, stacklevel=3)
                elif nsnap == 0:
                    warnings.warn("%s: empty dump file (no snapshot yet): skipped" % path,
                                  InputWarning, stacklevel=3)
                return
            start = line
            line = line.strip()
            if not line:
                continue
            try:
                if not start.endswith("\n"):
                    raise _Truncated()
                if not line.startswith("ITEM:"):
                    raise InputError("%s: expected an ITEM: line after %d snapshot(s), got %r"
                                     % (path, nsnap, line[:80]))
                item = line[5:].strip()
                pending = True
                if item == "UNITS":
                    units = _line(fh).strip()
                elif item == "TIME":
                    time = _number(float, _line(fh), path, "TIME", timestep)
                elif item == "TIMESTEP":
                    timestep = _number(int, _line(fh), path, "TIMESTEP", timestep)
                elif item.startswith("NUMBER OF "):
                    label = item[len("NUMBER OF "):].strip()
                    count = _number(int, _line(fh), path, item, timestep)
                    box_style = ""
                    box = None
                    line = _line(fh).strip()
                    if line.startswith("ITEM: BOX BOUNDS"):
                        box_style = line[len("ITEM: BOX BOUNDS"):].strip()
                        box = np.array([[_number(float, v, path, "BOX BOUNDS", timestep)
                                         for v in _line(fh).split()] for _ in range(3)])
                        line = _line(fh).strip()
                    if not line.startswith("ITEM: "):
                        raise InputError("%s: missing column header after NUMBER OF %s "
                                         "(timestep %s)" % (path, label, timestep))
                    header = line[6:].split()
                    names = header[1:] if header and header[0] == label else header
                    if rename:
                        names = [rename.get(n, n) for n in names]
                    rows = [_line(fh) for _ in range(count)]
                    where = "%s, timestep %s" % (path, timestep)
                    snap = _to_columns(_parse_rows(rows, len(names), where), names,
                                       int_columns)
                    snap.timestep, snap.time, snap.units = timestep, time, units
                    snap.count, snap.label = count, label
                    snap.box, snap.box_style = box, box_style
                    snap.columns, snap.source = names, path
                    nsnap += 1
                    pending = False
                    yield snap
                    time = None
                else:
                    raise InputError("%s: unknown dump item %r" % (path, item))
            except _Truncated:
                warnings.warn("%s: last snapshot (timestep %s) is incomplete -- the file is "
                              "still being written?  Skipped; %d complete snapshot(s) read"
                              % (path, timestep, nsnap), InputWarning, stacklevel=3)
                return


def _number(kind, text, path, item, timestep):
    try:
        return kind(text.strip()) if isinstance(text, str) else kind(text)
    except ValueError:
        raise InputError("%s: bad value %r after ITEM: %s (timestep %s)"
                         % (path, text.strip()[:40], item, timestep)) from None


def iter_dump(path, rename=None, int_columns=INT_COLUMNS):
    """Iterate over the snapshots of a ``dump custom`` or ``dump local`` file.

    ``path`` may be a glob pattern (``'out/bonds.*.txt'``).  ``rename`` maps
    header names to new names (e.g. ``{'c_b[1]': 'id1'}``, for decks that do
    not use ``dump_modify colname``).
    """
    for name in _expand(path):
        yield from _iter_one_file(name, rename, int_columns)


def read_dump(path, rename=None, timesteps=None, every=1, label=None,
              int_columns=INT_COLUMNS):
    """All snapshots of a dump file (or pattern) as a list of :class:`Snapshot`.

    ``timesteps``: keep only these timesteps; ``every``: keep every n-th
    snapshot; ``label``: require this header label (``'ATOMS'`` for dump
    custom, ``'ENTRIES'`` for dump local).
    """
    keep = None if timesteps is None else set(int(t) for t in timesteps)
    out = []
    for i, snap in enumerate(iter_dump(path, rename, int_columns)):
        if label is not None and snap.label != label:
            raise ValueError("%s: snapshot label %s, expected %s"
                             % (snap.source, snap.label, label))
        if keep is not None and snap.timestep not in keep:
            continue
        if i % every:
            continue
        out.append(snap)
    return out


def read_dump_custom(path, **kw):
    """``dump custom`` snapshots (label ``ATOMS``); see :func:`read_dump`."""
    return read_dump(path, label="ATOMS", **kw)


def read_dump_local(path, **kw):
    """``dump local`` snapshots (label ``ENTRIES`` unless relabelled)."""
    return read_dump(path, **kw)


def concat_snapshots(snaps, dedupe=False, add_timestep=True):
    """Concatenate snapshots into one table (dict of arrays).

    ``add_timestep`` adds a ``timestep`` column (the snapshot's timestep per
    row).  ``dedupe`` drops repeated rows (all columns except ``timestep``
    equal), so a cumulative event dump and an incremental one give the same
    table.
    """
    snaps = list(snaps)
    if not snaps:
        return {}
    names = list(snaps[0].columns)
    cols = {n: np.concatenate([np.asarray(s[n]) for s in snaps]) for n in names}
    if add_timestep:
        cols["timestep"] = np.concatenate(
            [np.full(s.count, -1 if s.timestep is None else s.timestep, dtype=np.int64)
             for s in snaps])
    if dedupe and len(cols[names[0]]):
        stack = np.column_stack([cols[n].astype(float) for n in names])
        _, first = np.unique(stack, axis=0, return_index=True)
        first.sort()
        cols = {n: v[first] for n, v in cols.items()}
    return cols


def nearest_snapshot(snaps, timestep):
    """The snapshot whose timestep is closest to ``timestep``."""
    if not snaps:
        return None
    steps = np.array([s.timestep for s in snaps], dtype=float)
    return snaps[int(np.argmin(np.abs(steps - timestep)))]


def bond_midpoints(bonds, atoms):
    """A copy of the bond snapshot ``bonds`` with midpoint columns ``x y z``.

    The decks' bond dumps (``compute property/local batom1 batom2`` + ``compute
    bond/local``) carry the two particle ids (``id1 id2``) but no positions; the
    midpoints come from the particle snapshot ``atoms`` of the same step, joined by id.
    Bonds whose particles are missing from ``atoms`` get NaN.
    """
    ids = np.asarray(atoms["id"], dtype=np.int64)
    order = np.argsort(ids)
    sid = ids[order]
    out = bonds.select(np.arange(bonds.count))
    for k in ("x", "y", "z"):
        if k not in atoms:
            continue
        col = np.asarray(atoms[k], float)[order]
        mid = np.zeros(bonds.count)
        ok = np.ones(bonds.count, bool)
        for idc in ("id1", "id2"):
            b = np.asarray(bonds[idc], dtype=np.int64)
            j = np.clip(np.searchsorted(sid, b), 0, max(sid.size - 1, 0))
            hit = sid[j] == b if sid.size else np.zeros(b.shape, bool)
            ok &= hit
            mid += np.where(hit, col[j], 0.0)
        out[k] = np.where(ok, 0.5 * mid, np.nan)
        if k not in out.columns:
            out.columns.append(k)
    return out


def add_broken_bonds(bonds, events, time, modes=(1, 4)):
    """Append the bonds broken up to ``time`` (events of the given modes) as rows with
    ``status`` 2 (and ``D`` 1 if the snapshot has a damage column).

    The bond styles delete a bond when it breaks (tension failure of a parallel bond,
    mode 1; a softening bond reaching D = 1, mode 4), so a bond dump only holds the
    surviving bonds; the crack is in the event log (``events.txt``: time id1 id2 x y z
    mode ...).  Residual (shear-failed, mode 2) parallel bonds stay in the dump with
    status 1.  Events without a time column, or ``time`` None, add every event.
    """
    ev_mode = np.asarray(events.get("mode", []), dtype=np.int64)
    sel = np.isin(ev_mode, modes)
    if time is not None and "time" in events:
        sel &= np.asarray(events["time"], float) <= time * (1 + 1e-12)
    n = int(sel.sum())
    if n == 0:
        return bonds
    out = Snapshot()
    for k in bonds.columns:
        v = np.asarray(bonds[k])
        if k in events and k in ("id1", "id2", "x", "y", "z"):
            add = np.asarray(events[k])[sel].astype(v.dtype)
        elif k == "status":
            add = np.full(n, 2, dtype=v.dtype)
        elif k == "D":
            add = np.ones(n, dtype=v.dtype)
        else:
            add = np.zeros(n, dtype=v.dtype)
        out[k] = np.concatenate([v, add])
    for attr in ("timestep", "time", "label", "box", "box_style", "units", "source"):
        setattr(out, attr, getattr(bonds, attr))
    out.columns = list(bonds.columns)
    out.count = bonds.count + n
    return out


def complete_bond_snapshots(bond_snaps, atom_snaps=None, events=None):
    """Bond snapshots with positions and broken bonds, as the analysis expects.

    For each bond snapshot without ``x``: midpoints from the particle snapshot of the
    same timestep (:func:`bond_midpoints`; skipped with a ValueError if none has that
    step).  With ``events`` (a table from :func:`concat_snapshots` of events.txt), the
    bonds broken up to the snapshot's time (``ITEM: TIME`` of the bond or particle
    snapshot; else all) are appended with status 2 (:func:`add_broken_bonds`),
    unless the snapshot already lists broken bonds (status 2).
    """
    by_step = {a.timestep: a for a in (atom_snaps or [])}
    out = []
    for b in bond_snaps:
        if "x" not in b:
            a = by_step.get(b.timestep)
            if a is None:
                raise ValueError("bond snapshot at step %s has no positions and no particle "
                                 "snapshot of the same step" % b.timestep)
            b = bond_midpoints(b, a)
            if b.time is None:
                b.time = a.time
        has_broken = "status" in b and np.any(np.asarray(b["status"]) == 2)
        if events is not None and len(events.get("mode", [])) and not has_broken:
            b = add_broken_bonds(b, events, b.time)
        out.append(b)
    return out


class Table(dict):
    """Columns of a text table (``name -> array``); ``columns`` keeps order."""

    columns = ()
    header = ""


def read_columns(path, names=None):
    """Whitespace column file with a ``# name1 name2 ...`` header.

    The header is the last comment line before the first data line whose
    number of names equals the number of data columns (``fix print`` writes
    its ``title`` as the first line; the default title ``# Fix print output
    for fix ID`` is skipped because its word count does not match).  Later
    comment lines (e.g. a repeated header after a restart) and lines that do
    not parse as numbers are ignored.  Without a usable header the columns
    are named ``col0``, ``col1``, ... unless ``names`` is given.
    """
    comments, rows, ncol = [], [], None
    header = None
    with _open_text(path) as fh:
        for line in fh:
            s = line.strip()
            if not s:
                continue
            if not line.endswith("\n") and not s.startswith("#"):
                # last line cut by a running job (fix print writes whole lines)
                warnings.warn("%s: last line %r has no end of line (file still being "
                              "written?): skipped" % (path, s[:60]), InputWarning, stacklevel=2)
                break
            if s.startswith("#"):
                if ncol is None:
                    comments.append(s.lstrip("#").split())
                continue
            parts = s.split()
            try:
                vals = [float(v) for v in parts]
            except ValueError:
                continue
            if ncol is None:
                ncol = len(vals)
                for c in reversed(comments):
                    if len(c) == ncol:
                        header = c
                        break
            if len(vals) != ncol:
                continue
            rows.append(vals)
    if names is not None:
        header = list(names)
    if ncol is None:
        ncol = len(header) if header else 0
        if not header and comments:
            header = comments[-1]       # header-only file: the last comment line
            ncol = len(header)
    if header is None:
        header = ["col%d" % i for i in range(ncol)]
    if len(header) != ncol:
        raise InputError("%s: %d column names given for %d data columns"
                         % (path, len(header), ncol))
    arr = np.array(rows, dtype=float).reshape(len(rows), ncol)
    out = Table()
    for j, n in enumerate(header):
        col = arr[:, j]
        if n in INT_COLUMNS and col.size and np.all(col == np.round(col)):
            col = col.astype(np.int64)
        out[n] = col
    out.columns = list(header)
    out.header = " ".join(header)
    return out


def read_thermo_log(path):
    """Thermo output of a LAMMPS log: a list with one :class:`Table` per run.

    A block starts at a line whose first word is ``Step`` (or ``Time`` /
    ``Elapsed`` when ``thermo_style`` starts with them) following the
    ``Per MPI rank memory`` line, and ends at ``Loop time of``.  Warning and
    other non-numeric lines inside a block are skipped.  ``thermo_style
    multi/yaml`` formats are not parsed.
    """
    runs = []
    names = None
    rows = []
    armed = False
    with _open_text(path) as fh:
        for line in fh:
            s = line.strip()
            if s.startswith("Per MPI rank memory"):
                armed = True
                continue
            if armed and names is None:
                parts = s.split()
                if parts and parts[0] in ("Step", "Time", "Elapsed", "Elaplong", "CPU"):
                    names, rows = parts, []
                    continue
            if names is not None:
                if s.startswith("Loop time of"):
                    runs.append(_table(names, rows))
                    names, armed = None, False
                    continue
                parts = s.split()
                if len(parts) != len(names):
                    continue
                try:
                    rows.append([float(v) for v in parts])
                except ValueError:
                    continue
    if names is not None and rows:          # run interrupted: keep what is there
        runs.append(_table(names, rows))
    return runs


def _table(names, rows):
    arr = np.array(rows, dtype=float).reshape(-1, len(names))
    t = Table((n, arr[:, j]) for j, n in enumerate(names))
    if "Step" in t:
        t["Step"] = t["Step"].astype(np.int64)
    t.columns = list(names)
    t.header = " ".join(names)
    return t


def _parse_value(tok):
    try:
        v = int(tok)
        return v
    except ValueError:
        pass
    try:
        return float(tok)
    except ValueError:
        return tok


def read_keyvalue(path):
    """``name value`` lines -> dict (``#`` starts a comment).

    Values are int, float or str; a line with several values gives a list.
    Later lines override earlier ones.
    """
    out = {}
    with _open_text(path) as fh:
        for line in fh:
            s = line.split("#", 1)[0].strip()
            if not s:
                continue
            parts = s.split()
            if len(parts) == 1:
                out[parts[0]] = None
            elif len(parts) == 2:
                out[parts[0]] = _parse_value(parts[1])
            else:
                out[parts[0]] = [_parse_value(p) for p in parts[1:]]
    return out


def write_keyvalue(path, values, comments=()):
    """Write ``name value`` lines (floats with 10 significant digits)."""
    with open(path, "w", encoding="utf-8") as fh:
        for c in comments:
            fh.write("# %s\n" % c)
        for k, v in values.items():
            if v is None:
                continue
            if isinstance(v, float):
                fh.write("%s %.10g\n" % (k, v))
            else:
                fh.write("%s %s\n" % (k, v))


def write_csv(path, columns, names=None, fmt="%.10g"):
    """Write a dict of equal-length arrays as a comma-separated file."""
    names = list(names if names is not None else columns.keys())
    arr = np.column_stack([np.asarray(columns[n], dtype=float) for n in names]) \
        if names else np.zeros((0, 0))
    np.savetxt(path, arr, delimiter=",", header=",".join(names), comments="",
               fmt=fmt)
