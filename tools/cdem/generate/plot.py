"""Pictures of generated specimens (matplotlib, Agg): particles by type, bonds by type.

  /usr/bin/python3 -m cdem.generate.plot OUT.data OUT.png [--bonds] [--window x0 x1 y0 y1]
                                    [--width-px 2000] [--aggregates OUT.json]
"""
import argparse
import json

import numpy as np

ATOM_COLOURS = {1: "#b9b9b9", 2: "#7a4a1e", 3: "#3060c0"}     # matrix, aggregate, plate
BOND_COLOURS = {1: "#1f77b4", 2: "#d62728", 3: "#2ca02c"}      # mortar, ITZ, intra-aggregate


def plot(data, png, bonds=False, window=None, width_px=2000, title=None, agg_json=None,
         dpi=150, colours=32):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection, LineCollection

    from .files import read_data
    d = read_data(data)
    at = d["atoms"]
    x, y, diam, typ = at[:, 5], at[:, 6], at[:, 3], at[:, 2].astype(int)
    if window is None:
        x0, x1 = (x - 0.5 * diam).min(), (x + 0.5 * diam).max()
        y0, y1 = (y - 0.5 * diam).min(), (y + 0.5 * diam).max()
    else:
        x0, x1, y0, y1 = window
    sel = (x + diam > x0) & (x - diam < x1) & (y + diam > y0) & (y - diam < y1)
    aspect = (y1 - y0) / (x1 - x0)
    w_in = width_px / dpi
    fig = plt.figure(figsize=(w_in, max(w_in * aspect, 1.0) + (0.4 if title else 0.0)), dpi=dpi)
    ax = fig.add_axes([0, 0, 1, 1 if not title else 1 - 0.4 / (max(w_in * aspect, 1.0) + 0.4)])
    cols = np.array([ATOM_COLOURS[t] for t in (1, 2, 3)])
    ec = EllipseCollection(diam[sel], diam[sel], np.zeros(sel.sum()), units="xy",
                           offsets=np.column_stack([x[sel], y[sel]]), offset_transform=ax.transData,
                           facecolors=cols[typ[sel] - 1], edgecolors="none")
    ax.add_collection(ec)
    if bonds and d["bonds"].size:
        b = d["bonds"]
        ia, ib = b[:, 2] - 1, b[:, 3] - 1      # ids are 1..N in file order
        keep = sel[ia] & sel[ib]
        segs = np.stack([np.column_stack([x[ia[keep]], y[ia[keep]]]),
                         np.column_stack([x[ib[keep]], y[ib[keep]]])], axis=1)
        bc = [BOND_COLOURS[t] for t in b[keep, 1]]
        ax.add_collection(LineCollection(segs, colors=bc, linewidths=0.6))
    if agg_json:
        with open(agg_json) as fh:
            js = json.load(fh)
        rows = np.array(js.get("aggregates", {}).get("rows", []))
        if rows.size:
            dd = 2 * rows[:, 2]
            ax.add_collection(EllipseCollection(dd, dd, np.zeros(len(dd)), units="xy",
                                                offsets=rows[:, :2], offset_transform=ax.transData,
                                                facecolors="none", edgecolors="k", linewidths=0.4))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=9, y=0.995)
    fig.savefig(png, dpi=dpi)
    plt.close(fig)
    if colours:
        _quantise(png, colours)


def _quantise(png, colours):
    """Re-save as an optimised palette PNG (few flat colours: a fraction of the size)."""
    try:
        from PIL import Image
    except ImportError:
        return
    im = Image.open(png).convert("RGB")
    im.quantize(colors=colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(
        png, optimize=True)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("data")
    p.add_argument("png")
    p.add_argument("--bonds", action="store_true")
    p.add_argument("--window", type=float, nargs=4, default=None)
    p.add_argument("--width-px", type=int, default=2000)
    p.add_argument("--aggregates", default=None, help="OUT.json to outline the aggregate circles")
    p.add_argument("--title", default=None)
    p.add_argument("--colours", type=int, default=32, help="palette size of the PNG (0 = RGB)")
    a = p.parse_args(argv)
    plot(a.data, a.png, a.bonds, a.window, a.width_px, a.title, a.aggregates, colours=a.colours)


if __name__ == "__main__":
    main()
