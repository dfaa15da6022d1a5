"""Report figures for surgeons: matplotlib (Agg), each saved as PNG and SVG.

Inputs are SI (s, m, m/s, Pa, J/m); every function converts to the units a reader expects on the axes:
mm, ms, m/s, MPa, degrees, J/cm. Each figure has a plain-words title, labelled axes, gridlines and a
legend where there is more than one line. Functions return the Figure; `save_figure` writes both files,
`save_figures` several figures at once (one of them in a forked copy of the process).
"""
from __future__ import annotations

import multiprocessing
from pathlib import Path
from typing import Callable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402

MM, MS, MPA, J_PER_CM = 1e3, 1e3, 1e-6, 1e-2   # multiply SI values by these
STRESS_CMAP = "turbo"                         # rainbow like the seed paper's FE stress plots
BULLET_COLOUR = "0.25"
FIGSIZE = (7.5, 4.5)

plt.rcParams.update({
    "axes.grid": True, "grid.alpha": 0.35, "axes.titlesize": 12, "axes.labelsize": 11,
    "legend.fontsize": 10, "legend.framealpha": 0.9, "savefig.dpi": 150, "figure.dpi": 100,
    "svg.fonttype": "none",  # keep text as text in SVG
})


def save_figure(fig: plt.Figure, stem: str | Path) -> list[Path]:
    """Write `<stem>.png` and `<stem>.svg`, close the figure, return both paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    for path in paths:
        fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return paths


# How long the forked copy of save_figures may take for its figures before they are drawn here instead [s]
FORKED_FIGURES_TIMEOUT_S = 120.0


def _draw_and_save(makers: Mapping[str, Callable[[], plt.Figure]], folder: Path) -> None:
    for stem, make in makers.items():
        save_figure(make(), folder / stem)


def save_figures(makers: Mapping[str, Callable[[], plt.Figure]], folder: str | Path,
                 forked: Sequence[str] = ()) -> list[Path]:
    """Make and save each figure (stem -> a function returning its Figure) into `folder` (save_figure:
    PNG and SVG); returns the paths in the order of `makers`.

    The figures named in `forked` are made and saved by a forked copy of this process while this one
    does the others. Drawing is single-threaded Python, and a finished case's figures cost a
    preview run a noticeable share of its time: 4.3-4.6 s of the 7N6 `preview`'s 37 s, 1.5-2.3 s of
    them its section maps (session 29, cProfile). The copy is forked, not spawned: it has matplotlib
    loaded and the data in memory (a spawned one would first import them, ~1.5 s of CPU), and it
    leaves with os._exit (multiprocessing), so nothing of this process is closed or flushed twice.
    It draws nothing but the figures, so the solver's OpenMP threads, which a fork does not copy, are
    never needed there. Where fork is missing, or the copy fails or outlasts FORKED_FIGURES_TIMEOUT_S,
    its figures are drawn here after the others: the files are the same either way."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    in_child = {stem: makers[stem] for stem in forked if stem in makers}
    child = None
    if in_child and "fork" in multiprocessing.get_all_start_methods():
        child = multiprocessing.get_context("fork").Process(target=_draw_and_save, args=(in_child, folder),
                                                            name="woundsim-figures", daemon=False)
        try:
            child.start()
        except (OSError, AssertionError):      # (AssertionError: this process is a daemon, which may not fork)
            child = None
    if child is None:
        in_child = {}
    paths: dict[str, list[Path]] = {}
    try:
        for stem, make in makers.items():
            if stem not in in_child:
                paths[stem] = save_figure(make(), folder / stem)
    finally:
        if child is not None:
            child.join(FORKED_FIGURES_TIMEOUT_S)
            if child.is_alive():
                child.kill()
                child.join()
    if child is not None:
        for stem, make in in_child.items():
            files = [(folder / stem).with_suffix(suffix) for suffix in (".png", ".svg")]
            if child.exitcode == 0 and all(f.is_file() and f.stat().st_size > 0 for f in files):
                paths[stem] = files
            else:
                paths[stem] = save_figure(make(), folder / stem)
    return [path for stem in makers for path in paths[stem]]


def _axes(title: str, xlabel: str, ylabel: str, figsize=FIGSIZE):
    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
    return fig, ax


def _mark_back_face(ax, block_length_m: float | None, horizontal: bool = True) -> None:
    if block_length_m is None:
        return
    line = ax.axhline if horizontal else ax.axvline
    line(block_length_m * MM, color="0.3", ls="--", lw=1,
         label=f"back of gelatin block ({block_length_m * MM:.0f} mm)")


def plot_depth_vs_time(time_s, depth_m, block_length_m: float | None = None, label: str | None = None) -> plt.Figure:
    """How deep the bullet tip is in the gelatin at each moment (seed Fig. 5)."""
    fig, ax = _axes("How deep the bullet has gone into the gelatin",
                    "Time since the bullet hit the gelatin (ms)", "Depth of the bullet tip (mm)")
    ax.plot(np.asarray(time_s) * MS, np.asarray(depth_m) * MM, lw=2, label=label or "bullet tip")
    _mark_back_face(ax, block_length_m)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(loc="lower right")
    return fig


def plot_stressed_zone(time_s, max_diameter_m, section_diameter_m, z_section_m: float,
                       threshold_pa: float, label: str | None = None) -> plt.Figure:
    """Diameter of the over-stressed gelatin vs time, anywhere and in the mid-depth section (seed Fig. 6)."""
    who = f" — {label}" if label else ""
    fig, ax = _axes(f"Width of the gelatin zone under damaging stress{who}",
                    "Time since the bullet hit the gelatin (ms)", "Diameter of the stressed zone (mm)")
    t = np.asarray(time_s) * MS
    ax.plot(t, np.asarray(max_diameter_m) * MM, lw=2, label="widest point anywhere in the block")
    ax.plot(t, np.asarray(section_diameter_m) * MM, lw=2, ls="--",
            label=f"at depth {z_section_m * MM:.0f} mm (mid-block cut)")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(loc="best", title=f"gelatin at ≥ {threshold_pa * MPA:.2f} MPa equivalent stress\n"
                                "(about its yield strength)")
    return fig


def plot_velocity_and_yaw(time_s, speed_m_s, yaw_deg, neck_time_s: float | None = None,
                          exit_time_s: float | None = None) -> plt.Figure:
    """Two panels over a shared time axis: bullet speed, and how far it has turned from its path (yaw)."""
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 6), layout="constrained")
    t = np.asarray(time_s) * MS
    top.plot(t, speed_m_s, lw=2, color="C0", label="bullet speed")
    top.set(title="Bullet speed and tumbling in the gelatin", ylabel="Speed (m/s)")
    top.set_ylim(bottom=0)
    bottom.plot(t, yaw_deg, lw=2, color="C3", label="angle between bullet axis and flight direction")
    bottom.axhline(10, color="0.4", ls=":", lw=1, label="10° threshold")
    bottom.set(xlabel="Time since the bullet hit the gelatin (ms)", ylabel="Yaw angle (degrees)",
               ylim=(0, 180), yticks=[0, 30, 60, 90, 120, 150, 180])
    for ax in (top, bottom):  # event lines in both panels, named once (top legend)
        labelled = ax is top
        if exit_time_s is not None and np.isfinite(exit_time_s):
            ax.axvline(exit_time_s * MS, color="0.3", ls="--", lw=1,
                       label="bullet leaves the block" if labelled else None)
        if neck_time_s is not None and np.isfinite(neck_time_s):
            ax.axvline(neck_time_s * MS, color="C3", ls=":", lw=1,
                       label="tumbling begins (yaw passes 10°)" if labelled else None)
        ax.legend(loc="best")
    bottom.set_xlim(left=0)
    return fig


def plot_energy_deposit(depth_m, dedx_j_per_m, label: str | None = None,
                        block_length_m: float | None = None) -> plt.Figure:
    """Energy the bullet hands to the gelatin per cm of depth, along the track."""
    fig, ax = _axes("Where along the track the bullet deposits its energy",
                    "Depth in the gelatin (mm)", "Energy deposited (J per cm of depth)")
    x, y = np.asarray(depth_m) * MM, np.asarray(dedx_j_per_m) * J_PER_CM
    ax.plot(x, y, lw=2, label=label or "energy deposited")
    ax.fill_between(x, 0, y, alpha=0.2)
    _mark_back_face(ax, block_length_m, horizontal=False)
    ax.set_xlim(left=0)
    ax.set_ylim(0, 1.15 * max(float(np.nanmax(y, initial=0.0)), 1e-9))  # headroom for the legend
    ax.legend(loc="best")
    return fig


def draw_section_map(ax, points_m: np.ndarray, quads: np.ndarray, von_mises_pa: np.ndarray,
                     is_bullet: np.ndarray, vmax_mpa: float, mirror_x: bool = False):
    """Shot-plane von Mises map on `ax`: depth z horizontal, transverse x vertical, mm, equal aspect.

    `quads` (nf, 4) index `points_m` (current positions); per-face stress and bullet flag. Returns the
    gelatin PolyCollection (for the colour bar).
    """
    zx = points_m[:, [2, 0]] * MM
    polys = zx[quads]
    if mirror_x:  # quarter model: draw the missing x < 0 half of the cut as a mirror image
        polys = np.concatenate([polys, polys * np.array([1.0, -1.0])])
        von_mises_pa = np.concatenate([von_mises_pa, von_mises_pa])
        is_bullet = np.concatenate([is_bullet, is_bullet])
    # the cut's thousands of quads are drawn as one image in the SVG (rasterized; axes, labels and
    # text stay vector): as ~20 000 SVG paths the section maps took 1.9 of the 7N6 preview's 4.2 s of
    # plotting, and the file was several MB (session 22)
    gel = PolyCollection(polys[~is_bullet], array=np.asarray(von_mises_pa)[~is_bullet] * MPA,
                         cmap=STRESS_CMAP, clim=(0.0, vmax_mpa), edgecolors="face", linewidths=0.2,
                         rasterized=True)
    ax.add_collection(gel)
    ax.add_collection(PolyCollection(polys[is_bullet], facecolors=BULLET_COLOUR,
                                     edgecolors=BULLET_COLOUR, linewidths=0.2, label="bullet", rasterized=True))
    ax.set_aspect("equal")
    ax.autoscale_view()
    return gel


def plot_section_maps(snapshots: Sequence[Mapping], block_length_m: float, block_half_width_m: float,
                      mirror_x: bool = False, vmax_mpa: float | None = None, label: str | None = None) -> plt.Figure:
    """Stress maps of the shot-plane cut at several times, one row each, one shared colour bar (seed Fig. 3/4).

    Each snapshot is a mapping with keys time_s, points_m, quads, von_mises_pa (per quad), is_bullet.
    The colour scale is shared so that rows can be compared; by default it ends at the largest gelatin
    stress of all rows (pass `vmax_mpa` to compare cases on one scale; higher values then saturate).
    """
    peak_mpa = max(float(np.max(s["von_mises_pa"][~np.asarray(s["is_bullet"], bool)], initial=0.0))
                   for s in snapshots) * MPA
    if vmax_mpa is None:
        vmax_mpa = peak_mpa or 1.0
    # Size each row to the block's aspect ratio so equal-aspect maps do not float in white space.
    width_in = 8.0
    map_width_in = width_in - 2.6                      # minus y label and colour bar
    row_in = 0.7 + map_width_in * (2.2 * block_half_width_m) / (1.06 * block_length_m)
    fig, axes = plt.subplots(len(snapshots), 1, figsize=(width_in, 1.0 + row_in * len(snapshots)),
                             layout="constrained", squeeze=False, sharex=True)
    who = f" — {label}" if label else ""
    fig.suptitle(f"Stress in the gelatin around the wound track (cut along the shot line){who}")
    w = block_half_width_m * MM
    for ax, snap in zip(axes[:, 0], snapshots):
        gel = draw_section_map(ax, snap["points_m"], snap["quads"], snap["von_mises_pa"],
                               np.asarray(snap["is_bullet"], bool), vmax_mpa, mirror_x)
        ax.add_patch(Rectangle((0, -w), block_length_m * MM, 2 * w, fill=False, ec="k", lw=1, ls="--",
                               label="gelatin block before the shot"))
        ax.set_title(f"t = {snap['time_s'] * MS:.2f} ms after impact", loc="left", fontsize=11)
        ax.set_ylabel("Sideways from the\nshot line (mm)")
        ax.grid(False)  # gridlines would hide the stress pattern
        lo, hi = ax.dataLim.x0, ax.dataLim.x1
        ax.set_xlim(min(-0.03 * block_length_m * MM, lo), max(1.03 * block_length_m * MM, hi))
        ax.set_ylim(min(-1.1 * w, ax.dataLim.y0), max(1.1 * w, ax.dataLim.y1))
    axes[-1, 0].set_xlabel("Depth in the gelatin along the shot line (mm)   —   the bullet travels left to right")
    handles, names = axes[0, 0].get_legend_handles_labels()
    handles.append(Patch(facecolor="white", edgecolor="0.5", lw=0.5))  # eroded elements are not drawn
    names.append("destroyed gelatin (permanent channel)")
    fig.legend(handles, names, loc="outside lower center", ncols=len(names), fontsize=9, frameon=False)
    bar = fig.colorbar(gel, ax=axes[:, 0], shrink=0.9, extend="max" if peak_mpa > vmax_mpa else "neither")
    bar.set_label("Equivalent (von Mises) stress (MPa)")
    return fig


def section_snapshot(reference_nodes, elements, material_id, bullet_ids, time_s, displacement, alive,
                     von_mises_pa) -> dict:
    """One entry for `plot_section_maps` from solver arrays (faces from `solver.output.faces`)."""
    from solver.output.faces import section_faces

    quads, owners = section_faces(reference_nodes, elements, alive)
    return {"time_s": time_s, "points_m": reference_nodes + displacement, "quads": quads,
            "von_mises_pa": np.asarray(von_mises_pa)[owners],
            "is_bullet": np.isin(np.asarray(material_id)[owners], list(bullet_ids))}


def compare(cases: Mapping[str, tuple[np.ndarray, np.ndarray]], title: str, xlabel: str, ylabel: str,
            x_factor: float = 1.0, y_factor: float = 1.0) -> plt.Figure:
    """Overlay several cases on one axis: `cases` maps a legend label to (x, y) in SI.

    Pass the factors that convert to the axis units, e.g. for stressed-zone diameter vs time:
    compare({"7N6": (t, d1), "V-MAX": (t, d2)}, "...", "Time (ms)", "Diameter (mm)", MS, MM).
    """
    fig, ax = _axes(title, xlabel, ylabel)
    for label, (x, y) in cases.items():
        ax.plot(np.asarray(x) * x_factor, np.asarray(y) * y_factor, lw=2, label=label)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(loc="best")
    return fig
