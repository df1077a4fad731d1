"""Plots of concrete-dem results (matplotlib, Agg backend, files only).

Every axis carries its quantity and unit; lengths are shown in mm, forces
in kN, stresses in MPa, energies in J (per model thickness).
"""

import math

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import analysis  # noqa: E402

MODE_STYLE = {
    1: ("tension failure", "tab:red", "o"),
    2: ("shear failure", "tab:blue", "s"),
    3: ("softening started", "tab:orange", "^"),
    4: ("softening bond broken", "tab:purple", "D"),
}
MM, KN, MPA = 1e3, 1e-3, 1e-6


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


def plot_force_cmod(cmod, force, path, peak_index=None, title=None, stages=None):
    """Force (kN) against CMOD (mm); peak and load stages marked."""
    cmod = np.asarray(cmod, float)
    force = np.asarray(force, float)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.plot(cmod * MM, force * KN, "-", lw=1.2, color="k", label="platen force")
    if peak_index is not None:
        ax.plot(cmod[peak_index] * MM, force[peak_index] * KN, "o", color="tab:red",
                label="peak %.3f kN" % (force[peak_index] * KN))
    if stages:
        for st in stages:
            if st["index"] is None or st["branch"] == "peak":
                continue
            i = st["index"]
            ax.plot(cmod[i] * MM, force[i] * KN, "x", color="tab:blue", ms=5)
            ax.annotate(st["label"], (cmod[i] * MM, force[i] * KN), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("CMOD (mm)")
    ax.set_ylabel("force P (kN)")
    ax.set_xlim(left=min(0.0, float(np.nanmin(cmod * MM))))
    ax.set_ylim(bottom=min(0.0, float(np.nanmin(force * KN))))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def plot_stress_strain(strain, stress, path, chord=None, title=None):
    """Stress (MPa) against strain (-) with the chord-modulus points."""
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.plot(np.asarray(strain) * 1e3, np.asarray(stress) * MPA, "-k", lw=1.2,
            label="simulation")
    if chord:
        e = np.array([chord["eps1"], chord["eps2"]])
        s = np.array([chord["sig1"], chord["sig2"]])
        ax.plot(e * 1e3, s * MPA, "o-", color="tab:red",
                label="chord E = %.2f GPa" % (chord["E"] * 1e-9))
    ax.set_xlabel("strain (10$^{-3}$)")
    ax.set_ylabel("stress (MPa)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def _outline(ax, outline):
    if outline is None:
        return
    if isinstance(outline, dict) and "rect" in outline:
        for (x0, y0, w, h) in outline["rect"]:
            ax.add_patch(plt.Rectangle((x0 * MM, y0 * MM), w * MM, h * MM, fill=False,
                                       lw=0.8, color="0.4"))
        return
    x, y = outline[0], outline[1]
    ax.scatter(np.asarray(x) * MM, np.asarray(y) * MM, s=0.4, c="0.8",
               marker=".", linewidths=0, rasterized=True, zorder=0)


def _extent(outline, x=None, y=None, xlim=None, ylim=None):
    """Plot limits (m): explicit limits, else the outline, else the points."""
    def rng(vals):
        vals = [np.asarray(v, float) for v in vals if v is not None and np.size(v)]
        if not vals:
            return None
        v = np.concatenate(vals)
        lo, hi = float(np.min(v)), float(np.max(v))
        pad = 0.02 * (hi - lo) if hi > lo else 1e-3
        return lo - pad, hi + pad
    ox = oy = None
    if isinstance(outline, dict) and "rect" in outline:
        ox = [np.array([r[0], r[0] + r[2]]) for r in outline["rect"]]
        oy = [np.array([r[1], r[1] + r[3]]) for r in outline["rect"]]
    elif outline is not None:
        ox, oy = [outline[0]], [outline[1]]
    xl = xlim or rng(ox or [x])
    yl = ylim or rng(oy or [y])
    return xl, yl


def _panels(n, xl=None, yl=None, width=4.2, height=3.2):
    """Figure with n panels shaped after the data aspect ratio."""
    aspect = None
    if xl and yl and xl[1] > xl[0]:
        aspect = (yl[1] - yl[0]) / (xl[1] - xl[0])
    if aspect is not None and aspect < 0.6:
        ncol, width, height = 1, 7.5, 7.5 * aspect + 1.0
    else:
        ncol = min(n, 2) if n > 1 else 1
        if aspect is not None:
            height = width * min(aspect, 2.0) + 0.8
    nrow = int(math.ceil(n / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(width * ncol, height * nrow),
                             squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes.flat


def _limits(ax, xl, yl):
    if xl:
        ax.set_xlim(xl[0] * MM, xl[1] * MM)
    if yl:
        ax.set_ylim(yl[0] * MM, yl[1] * MM)
    ax.set_aspect("equal", adjustable="box")


def plot_event_maps(events, stages, path, outline=None, color_by="mode",
                    classes=None, edges=None, xlim=None, ylim=None):
    """Crack-event maps, one panel per load stage (events up to its time).

    ``color_by='mode'``: colour and marker by failure mode; marker size by
    energy class.  ``color_by='class'``: colour by AE-like energy class.
    ``stages``: list of dicts with ``label`` and ``time``.
    """
    stages = [s for s in stages if s.get("time") is not None]
    if not stages:
        stages = [{"label": "all events", "time": np.inf}]
    xl, yl = _extent(outline, events.get("x"), events.get("y"), xlim, ylim)
    fig, axes = _panels(len(stages), xl, yl)
    t = np.asarray(events.get("time", []), float)
    x = np.asarray(events.get("x", []), float) * MM
    y = np.asarray(events.get("y", []), float) * MM
    mode = np.asarray(events.get("mode", np.zeros(t.shape)), int)
    cls = np.zeros(t.shape, int) if classes is None else np.asarray(classes)
    ncls = int(cls.max()) if cls.size else 0
    size = 3.0 + 6.0 * cls
    cmap = plt.get_cmap("viridis", max(ncls, 1))
    for ax, st in zip(axes, stages):
        _outline(ax, outline)
        sel = t <= st["time"]
        if color_by == "mode":
            for m, (name, col, mk) in MODE_STYLE.items():
                s = sel & (mode == m)
                if np.any(s):
                    ax.scatter(x[s], y[s], s=size[s], c=col, marker=mk, linewidths=0,
                               label="%s (%d)" % (name, s.sum()))
        else:
            for k in range(0, ncls + 1):
                s = sel & (cls == k)
                if not np.any(s):
                    continue
                if k == 0:
                    lab, col = "E = 0 (%d)" % s.sum(), "0.6"
                else:
                    lab = "class %d" % k
                    if edges is not None and len(edges) > k:
                        lab += " [%.1e, %.1e) J" % (edges[k - 1], edges[k])
                    lab += " (%d)" % s.sum()
                    col = cmap(k - 1)
                ax.scatter(x[s], y[s], s=size[s], color=col, linewidths=0, label=lab)
        ax.set_title("%s: %d events" % (st["label"], int(sel.sum())), fontsize=9)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        _limits(ax, xl, yl)
        if sel.any():
            ax.legend(fontsize=6, loc="upper right", markerscale=1.5)
    return _save(fig, path)


def plot_bond_map(bonds, path, outline=None, fractions=(0.1, 0.2, 0.3), title=None,
                  xlim=None, ylim=None):
    """Bonds in tension above 10/20/30 % of the largest tensile force, with
    broken bonds (crack) and softening bonds."""
    fmax, masks = analysis.tension_bonds(bonds, fractions)
    crack, soft = analysis.bond_states(bonds)
    x = np.asarray(bonds["x"], float) * MM
    y = np.asarray(bonds["y"], float) * MM
    xl, yl = _extent(outline, bonds["x"], bonds["y"], xlim, ylim)
    fig, axes = _panels(1, xl, yl, 6.5, 4.5)
    ax = axes[0]
    _outline(ax, outline)
    cols = plt.get_cmap("Reds")(np.linspace(0.35, 0.95, len(fractions)))
    for f, c in zip(sorted(fractions), cols):
        m = masks[f]
        ax.scatter(x[m], y[m], s=1.5, color=c, linewidths=0,
                   label="fn > %d %% of %.3g N (%d)" % (round(f * 100), fmax, m.sum()))
    ax.scatter(x[soft], y[soft], s=3, color="tab:orange", linewidths=0,
               label="softening 0<D<1 (%d)" % soft.sum())
    ax.scatter(x[crack], y[crack], s=3, color="k", linewidths=0,
               label="broken (%d)" % crack.sum())
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    _limits(ax, xl, yl)
    ax.legend(fontsize=6, loc="upper right", markerscale=3)
    if title:
        ax.set_title(title, fontsize=9)
    return _save(fig, path)


def plot_damage_maps(snaps, results, labels, path, x_mid, half_width, xlim=None,
                     ylim=None):
    """Softening (0<D<1) and broken bonds near the ligament, one panel per
    snapshot, with the FPZ (y_tip..y_end) and the band marked."""
    fig, axes = _panels(len(snaps), None, None, 3.4, 4.2)
    for ax, b, r, lab in zip(axes, snaps, results, labels):
        crack, soft = analysis.bond_states(b)
        x = np.asarray(b["x"], float) * MM
        y = np.asarray(b["y"], float) * MM
        ax.scatter(x[soft], y[soft], s=2, color="tab:orange", linewidths=0,
                   label="softening")
        ax.scatter(x[crack], y[crack], s=2, color="k", linewidths=0, label="broken")
        ax.axvline((x_mid - half_width) * MM, color="0.6", lw=0.6, ls="--")
        ax.axvline((x_mid + half_width) * MM, color="0.6", lw=0.6, ls="--")
        if r.get("y_tip") is not None:
            ax.plot([x_mid * MM] * 2, [r["y_tip"] * MM, r["y_end"] * MM], "-",
                    color="tab:green", lw=3, alpha=0.6,
                    label="FPZ %.1f mm" % (r["L_fpz"] * MM))
        ax.set_title(lab, fontsize=9)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        if xlim:
            ax.set_xlim(*(np.asarray(xlim) * MM))
        if ylim:
            ax.set_ylim(*(np.asarray(ylim) * MM))
        ax.legend(fontsize=6, loc="upper right", markerscale=3)
    return _save(fig, path)


def plot_fpz_lengths(labels, L_fpz, path, y_tip=None):
    """FPZ length (mm) at each load stage (and crack-tip height)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    idx = np.arange(len(labels))
    ax.plot(idx, np.asarray(L_fpz, float) * MM, "o-", color="tab:green",
            label="L$_{FPZ}$")
    if y_tip is not None:
        yt = np.array([np.nan if v is None else v for v in y_tip], float)
        ax.plot(idx, yt * MM, "s--", color="k", label="crack-tip height y$_{tip}$")
    ax.set_xticks(idx)
    ax.set_xticklabels(labels, rotation=30, fontsize=8)
    ax.set_xlabel("load stage")
    ax.set_ylabel("length (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_stress_profiles(profiles, path, y_notch_tip=None):
    """Normal stress sigma_xx (MPa) along the ligament height y (mm).

    ``profiles``: list of (label, y, sigma_xx).
    """
    fig, ax = plt.subplots(figsize=(5, 5))
    for lab, y, s in profiles:
        ax.plot(np.asarray(s) * MPA, np.asarray(y) * MM, "-o", ms=2.5, lw=1, label=lab)
    ax.axvline(0, color="0.5", lw=0.6)
    if y_notch_tip is not None:
        ax.axhline(y_notch_tip * MM, color="0.5", ls="--", lw=0.6, label="notch tip")
    ax.set_xlabel(r"normal stress $\sigma_{xx}$ (MPa, tension +)")
    ax.set_ylabel("height above bottom face y (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path)


def plot_size_effect(fit, path, title=None):
    """log sigma_N vs log D with the fitted law and its two asymptotes."""
    D = np.asarray(fit["D"], float)
    s = np.asarray(fit["sigma_N"], float)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.loglog(D * MM, s * MPA, "o", color="k", label="simulations")
    if fit.get("valid"):
        Bft, D0 = fit["Bft"], fit["D0"]
        lo = min(D.min(), D0) / 10.0
        hi = max(D.max(), D0) * 10.0
        Dg = np.geomspace(lo, hi, 200)
        ax.loglog(Dg * MM, analysis.size_effect_law(Dg, Bft, D0) * MPA, "-",
                  color="tab:blue",
                  label=r"SEL: $B f_t$ = %.3g MPa, $D_0$ = %.3g mm" % (Bft * MPA, D0 * MM))
        ax.loglog(Dg * MM, np.full(Dg.shape, Bft) * MPA, "--", color="0.5",
                  label="strength criterion")
        ax.loglog(Dg * MM, Bft * np.sqrt(D0 / Dg) * MPA, ":", color="0.3",
                  label="LEFM (slope -1/2)")
        ax.set_ylim(s.min() * MPA / 3.0, Bft * MPA * 1.5)
    ax.set_xlabel("beam depth D (mm)")
    ax.set_ylabel(r"nominal strength $\sigma_N$ (MPa)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def plot_aggregate_size(fit, a0, path):
    """sigma_N against d_max with the aggregate size-effect law."""
    d = np.asarray(fit["d_max"], float)
    s = np.asarray(fit["sigma_N"], float)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(d * MM, s * MPA, "o", color="k", label="simulations")
    if fit.get("valid"):
        dg = np.linspace(d.min() * 0.5, d.max() * 1.5, 200)
        ax.plot(dg * MM, analysis.aggregate_size_law(a0, dg, fit["Bft"], fit["n"]) * MPA,
                "-", color="tab:blue",
                label=r"$B f_t$ = %.3g MPa, n = %.3g" % (fit["Bft"] * MPA, fit["n"]))
    ax.set_xlabel(r"maximum aggregate size $d_{max}$ (mm)")
    ax.set_ylabel(r"nominal strength $\sigma_N$ (MPa)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_brazilian_size(fit, path):
    """Splitting strength against d_max with sigma = Bft / sqrt(1 + d0/d_max)."""
    d = np.asarray(fit["d_max"], float)
    s = np.asarray(fit["sigma_N"], float)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(d * MM, s * MPA, "o", color="k", label="simulations")
    dg = np.linspace(d.min() * 0.5, d.max() * 1.5, 200)
    ax.plot(dg * MM, analysis.brazilian_size_law(dg, fit["Bft"], fit["d0"]) * MPA, "-",
            color="tab:blue",
            label=r"$B f_t$ = %.3g MPa, $d_0$ = %.3g mm" % (fit["Bft"] * MPA, fit["d0"] * MM))
    ax.set_xlabel(r"maximum aggregate size $d_{max}$ (mm)")
    ax.set_ylabel("splitting strength (MPa)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_hondros(sim_v, sim_h, alpha, path, title=None):
    """Measured stresses along the loaded (vertical) and horizontal diameters
    against the Hondros solution, both normalised by F/(pi R l).

    ``sim_v``/``sim_h``: dicts with ``rho`` (r/R, signed or not), ``xx``,
    ``yy`` already normalised (dimensionless).
    """
    rho = np.linspace(0, 0.999, 300)
    # normalised Hondros: F = pi R l -> prefactor 1/alpha
    hv = analysis.hondros(rho, math.pi, 1.0, 1.0, alpha)
    hh = analysis.hondros_horizontal(rho, math.pi, 1.0, 1.0, alpha)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, h, sim, name in ((axes[0], hv, sim_v, "loaded (vertical) diameter"),
                             (axes[1], hh, sim_h, "horizontal diameter")):
        ax.plot(rho, h[0], "-", color="tab:red", label=r"Hondros $\sigma_{xx}$")
        ax.plot(rho, h[1], "-", color="tab:blue", label=r"Hondros $\sigma_{yy}$")
        if sim is not None and len(sim["rho"]):
            r = np.abs(np.asarray(sim["rho"]))
            ax.plot(r, sim["xx"], "o", ms=3, color="tab:red", mfc="none",
                    label=r"DEM $\sigma_{xx}$")
            ax.plot(r, sim["yy"], "s", ms=3, color="tab:blue", mfc="none",
                    label=r"DEM $\sigma_{yy}$")
        ax.axhline(0, color="0.5", lw=0.6)
        vals = [h[0][rho <= 0.9], h[1][rho <= 0.9]]
        if sim is not None and len(sim["rho"]):
            vals += [np.asarray(sim["xx"]), np.asarray(sim["yy"])]
        v = np.concatenate([np.ravel(a) for a in vals])
        v = v[np.isfinite(v)]
        if v.size:
            pad = 0.15 * (v.max() - v.min() + 1e-12)
            ax.set_ylim(v.min() - pad, v.max() + pad)
        ax.set_xlabel(r"$\rho = r/R$ (-)")
        ax.set_ylabel(r"$\sigma \,/\, (F/\pi R l)$ (-, tension +)")
        ax.set_title(name + r", 2$\alpha$ = %.1f$^\circ$" % math.degrees(2 * alpha),
                     fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)
