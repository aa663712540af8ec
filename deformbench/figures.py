"""figure.png of a run: the paper's Fig. 3 panels, plus speeds, distances and the desired shape.

Physics runs add a first row of snapshots of object and robots (the top of the paper's Fig. 2)
and a last row with the grasp forces, the largest edge strain and the grasp errors over time.
Main rows, as in Fig. 3: initial (dashed) and final (solid) team shapes with robot 0 marked by a
square in both; the angle alpha_h of H (thick) with the team sizes s_q and s_d (thin, eqs. 6-8);
the deformation gamma (eq. 4). Second main row: the desired geometry {c_i}; robot speeds |u_i|;
distances between neighbouring robots with their Prop. 3 bounds (eq. 19). Phase boundaries are
dotted lines labelled with their strategy. A run in a world (docs/world.md) adds its obstacles at
the last sample, the paths of the moving ones (faint) and its bounds (dotted) to the team-shape
panel, and each snapshot's obstacles and bounds to its panel (one line each; none without a
world). Drawn with matplotlib's Agg canvas (no display).

A 3D team (desired points [x, y, z]) shares the layout; its first column holds two 3D views
(equal aspect), the team at the first and at the last sample, each with the fitted desired
shape H c_io + q_o of that sample (Fig. 1) and the object when it is recorded (no snapshot
row); in place of alpha_h the angle |rotation| of R_h = H / s_h, degrees, with the target angle
of a ``rotate`` or ``track`` phase (that of R_1). A 3D physics run's last row shows the sag of
the object where the grasp errors of a planar one are.
"""

from __future__ import annotations

import functools
import io
import math

import numpy as np

from deformbench import collector, timeseries
from deformbench.config import Config
from deformbench.shape import rotation_vector
from deformbench.world import World

__all__ = ["DPI", "DRAWN", "draw", "envelope", "fitted", "outline", "png", "shapes"]

#: Pixels per inch of figure.png.
DPI = 100

#: At most this many neighbour pairs get a distance curve (beyond, the panel is unreadable).
MAX_PAIRS = 6

#: Points of an obstacle's or the bounds' outline, and the colour of the world's lines.
OUTLINE_POINTS = 64
WORLD_COLOR = "0.35"


#: The timeseries keys :func:`draw` reads (those a run of the config records: alpha_h in 2D,
#: rotation in 3D, the physics keys of a physics run).
DRAWN = ("t", "q", "u", "phase", "gamma", "s_d", "s_q", "alpha_h", "rotation", "centroid", "H", "distance",
         "distance_lower", "distance_upper", "ghost", "object", "grasp_force", "grasp_error", "strain", "sag")


def shapes(config: Config) -> dict[str, tuple]:
    """The timeseries keys :func:`draw` reads and their shapes (None: the samples axis;
    :func:`deformbench.timeseries.shapes`)."""
    return timeseries.shapes(config, DRAWN)


#: matplotlib's settings while a figure is built and rasterised: text without glyph hinting
#: (FreeType's autohinter took about a sixth of figure.png's time; at 90-100 dpi the text looks
#: the same), and each title at the top of its axes (its automatic placement measures every
#: tick label of the axes to lift the title over ticks on top, which these figures never have).
RASTER = {"text.hinting": "none", "axes.titley": 1.0}


def png(data: dict[str, np.ndarray], config: Config, status: str = "completed") -> bytes:
    """The figure of a run as PNG bytes (see :func:`draw`), RGB: the figure is opaque, and an
    alpha channel a quarter more to compress."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    # a diverged run's data overflows; the collector would walk the process for the artists' sake
    with np.errstate(over="ignore", invalid="ignore"), matplotlib.rc_context(RASTER), collector.paused():
        canvas = FigureCanvasAgg(draw(data, config, status))
        canvas.figure.set_dpi(DPI)
        canvas.draw()
    buf = io.BytesIO()  # PIL drops the alpha channel faster than a strided NumPy copy does
    Image.fromarray(np.asarray(canvas.buffer_rgba())).convert("RGB").save(buf, format="png", compress_level=1,
                                                                        dpi=(DPI, DPI))
    return buf.getvalue()


def draw(data: dict[str, np.ndarray], config: Config, status: str = "completed"):
    """A matplotlib Figure of the recorded ``data`` (timeseries.npz keys) of ``config``.

    ``status`` (summary.json's) is named in the title when the run did not complete.
    """
    import matplotlib
    from matplotlib.figure import Figure

    with matplotlib.rc_context(_RC):
        return _draw(Figure, data, config, status)


#: Drawing settings: titles sit at a fixed height (the axes that label phases above them pass
#: a larger pad), so matplotlib does not measure every tick label of an axes and its twins to
#: place its title.
_RC = {"axes.titley": 1.0}

#: Title pad (points) of a 3D view: above its legend, where matplotlib put it when it placed it.
_VIEW_TITLE_PAD = 24.0

#: Title pad (points) above a row of phase labels: tick pad 3.5 + label 8 pt + the usual 6 pt.
_PHASE_TITLE_PAD = 20.0


def _draw(Figure, data, config: Config, status: str):
    """:func:`draw`, given matplotlib's Figure class."""
    planar = config.dim == 2
    held = "object" in data and len(data["t"]) > 0  # a physics object or an MSM one
    physics = held and "grasp_force" in data  # the grasp readouts of a physics run
    snapshots = held and planar  # a 3D team's object is drawn in its 3D views
    rows = [0.75] * snapshots + [1, 1] + [1] * physics
    fig = Figure(figsize=(16, 9.5 / 2 * sum(rows)), facecolor="white")  # opaque: png() drops alpha
    outer = fig.add_gridspec(len(rows), 1, height_ratios=rows, left=0.05, right=0.96,
                             top=1 - 1.15 / fig.get_figheight(), bottom=0.06 * 9.5 / fig.get_figheight(),
                             hspace=0.38)
    first = int(snapshots)  # the snapshot row comes first in a planar physics figure
    main = [outer[first + i].subgridspec(1, 3, wspace=0.4) for i in range(2)]
    views = ("shapes", "desired") if planar else ("initial", "final")
    ax = {key: fig.add_subplot(main[i][j], projection=None if planar or key not in views else "3d")
          for key, (i, j) in {views[0]: (0, 0), "sizes": (0, 1), "gamma": (0, 2),
                              views[1]: (1, 0), "speeds": (1, 1), "distances": (1, 2)}.items()}
    if snapshots:
        _snapshots(fig, outer[0], data, config)
    if physics:
        force_row = outer[first + 2].subgridspec(1, 3, wspace=0.4)
        ax.update({key: fig.add_subplot(force_row[j]) for j, key in
                   enumerate(("grasp_force", "strain", "grasp_error" if planar else "sag"))})
    colors = [f"C{i % 10}" for i in range(config.N)]
    fig.suptitle(_title(data, config, status), fontsize=12, y=1 - 0.19 / fig.get_figheight())  # 0.19 in from the top
    if planar:
        _shapes(ax["shapes"], data, colors, config.world_geometry)
        _desired(ax["desired"], config, colors)
    else:
        _view(ax["initial"], data, config, 0, colors)
        _view(ax["final"], data, config, -1, colors)
    if len(data["t"]):
        _sizes(ax["sizes"], data, config)
        _gamma(ax["gamma"], data)
        _speeds(ax["speeds"], data, config, colors)
        _distances(ax["distances"], data, colors)
        timed = ["sizes", "gamma", "speeds", "distances"]
        if physics:
            _physics(ax, data, colors)
            timed += ["grasp_force", "strain", "grasp_error" if planar else "sag"]
        span = (data["t"][0], max(data["t"][-1], data["t"][0] + config.dt))
        for key in timed:
            ax[key].set_xlim(*span)
            _phases(ax[key], config, span, label=key in ("sizes", "gamma"))
            ax[key].set_xlabel("t (s)")
            ax[key].grid(alpha=0.3)
    for a in fig.axes:
        _ticks(a)
    return fig


#: Most intervals between the major ticks of a plot's axis (maps of equal aspect keep
#: matplotlib's, whose x and y spacings match). A tick is five artists: ticks are most of the
#: drawing time.
TICK_BINS = 5


def _ticks(ax) -> None:
    """The major ticks of a planar ``ax``: at most about :data:`TICK_BINS` intervals on a plot of
    unequal aspect (a log axis: about as many decades), and only those inside the view:
    matplotlib's locators add one beyond each end, which it builds but does not draw."""
    from matplotlib.ticker import LogLocator, MaxNLocator

    if ax.name == "3d":
        return
    in_view = _in_view_locator()
    for axis in (ax.xaxis, ax.yaxis):  # a twin shares its host's x locator: wrapped once
        locator = axis.get_major_locator()
        if isinstance(locator, in_view):
            continue
        if ax.get_aspect() == "auto":
            log = axis.get_scale() == "log"
            locator = LogLocator(numticks=TICK_BINS + 1) if log else MaxNLocator(TICK_BINS, steps=[1, 2, 2.5, 5, 10])
        axis.set_major_locator(in_view(locator))


@functools.cache
def _in_view_locator():
    """A matplotlib Locator class: the ticks of another locator inside the axis' view."""
    from matplotlib.ticker import Locator

    class InView(Locator):
        def __init__(self, inner):
            self.inner = inner

        def set_axis(self, axis):
            super().set_axis(axis)
            self.inner.set_axis(axis)

        def __call__(self):
            locs = np.asarray(self.inner())
            scale = self.axis.get_transform()
            lo, hi = np.sort(scale.transform(np.asarray(self.axis.get_view_interval())))
            at = scale.transform(locs)
            tol = 1e-10 * (hi - lo)  # matplotlib's own tolerance for drawing a tick (Axis._update_ticks)
            return locs[(at >= lo - tol) & (at <= hi + tol)]

    return InView


#: Snapshots of object and robots in the top row of a physics figure (as in the paper's Fig. 2).
SNAPSHOTS = 6


#: Gap between two snapshot panels, a share of a panel's width.
SNAPSHOT_GAP = 0.08


def _snapshots(fig, cell, data, config: Config) -> None:
    """Object (line) and robots (dots, robot 0 a square) at evenly spaced times, one panel each.

    The panels share one Axes without ticks (one Axes' cost, not one a panel): panel n is the
    square [n (1 + gap) w, n (1 + gap) w + w] x [0, w] of its data space, w the side of the box
    around the row's object and robots, with a rectangle as its border and its time as a text
    above; each snapshot is translated into its panel, and each kind of mark of all panels is
    one line (NaN rows between panels)."""
    from matplotlib.patches import Rectangle

    t, obj, q = data["t"], data["object"], data["q"]
    picks = np.unique(np.linspace(0, len(t) - 1, SNAPSHOTS).round().astype(int))
    xy = np.concatenate([obj[picks, :, :2].reshape(-1, 2), q[picks].reshape(-1, 2)])
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    half = 0.55 * float(np.max(hi - lo)) + 1e-3
    corner, side = (lo + hi) / 2 - half, 2 * half  # the row's box: its corner (2,) and side
    lefts = np.arange(len(picks)) * (1 + SNAPSHOT_GAP) * side  # (P,) each panel's left edge
    shifts = np.column_stack([lefts, np.zeros_like(lefts)]) - corner  # (P, 2) the row's box into each panel
    ax = fig.add_subplot(cell)
    ax.set_axis_off()
    closed, style = _object_style(config)
    ax.plot(*_panels([_close(v) if closed else v for v in obj[picks, :, :2] + shifts[:, None]]).T, **style)
    robots = q[picks] + shifts[:, None]  # (P, N, 2)
    ax.plot(*_panels(robots[:, 1:]).T, "o", ms=math.sqrt(30), color="C0", mec="k", mew=0.5, zorder=3)
    ax.plot(*_panels(robots[:, :1]).T, "s", ms=math.sqrt(45), color="C0", mec="k", mew=1.0, zorder=4)
    if "ghost" in data:  # a mark outside its panel is not drawn (the panel clipped it)
        ghost = data["ghost"][picks] - corner  # (P, N, 2) in the row's box
        outside = np.any((ghost < 0.0) | (ghost > side), axis=-1, keepdims=True)
        ghost = np.where(outside, np.nan, ghost + lefts[:, None, None] * [1.0, 0.0])
        ax.plot(*_panels(ghost).T, "x", ms=math.sqrt(18), color="C2", mew=1.0, zorder=2)
    world = config.world_geometry
    if world is not None:
        _snapshot_world(ax, world, t[picks], lefts, corner, side)
    for left, k in zip(lefts, picks):
        ax.add_patch(Rectangle((left, 0.0), side, side, fill=False, lw=0.8, zorder=5, clip_on=False))
        ax.annotate(f"t = {t[k]:.3g} s", (left + half, side), xytext=(0, 6), textcoords="offset points",
                    ha="center", va="bottom", fontsize=9)
    legend = "orange: object; dots: robots (square: 0); x: H c_io + q_o" + ("" if world is None else "; grey: world")
    ax.annotate(legend, (0.0, 0.0), xytext=(0, -4),
                textcoords="offset points", ha="left", va="top", fontsize=8)
    ax.set_xlim(0.0, lefts[-1] + side)
    ax.set_ylim(0.0, side)
    ax.set_aspect("equal")


def _snapshot_world(ax, world: World, times: np.ndarray, lefts: np.ndarray, corner: np.ndarray,
                    side: float) -> None:
    """The obstacles and bounds at each snapshot's time (``times``, (P,)) in its panel (left
    edges ``lefts`` (P,), the row's box from ``corner`` (2,) of ``side``): one grey line, its
    points outside their panel dropped; none for an empty world."""
    bounds = [] if world.bounds is None else [world.bounds.outline(OUTLINE_POINTS)]
    if not (world.obstacles or bounds):
        return
    parts = []
    for left, t in zip(lefts, times):
        local = _panels([*(o.outline(t, OUTLINE_POINTS) for o in world.obstacles), *bounds]) - corner
        outside = np.any((local < 0.0) | (local > side), axis=-1, keepdims=True)
        parts.append(np.where(outside, np.nan, local + [left, 0.0]))
    ax.plot(*_panels(parts).T, color=WORLD_COLOR, lw=1.0, zorder=1)


def _panels(points) -> np.ndarray:
    """The points of each panel, a sequence of (K_n, 2), as one (sum K_n + P - 1, 2) array with a
    NaN row between panels (a line breaks there)."""
    gap = np.full((1, 2), np.nan)
    return np.concatenate([part for p in points for part in (gap, p)][1:])


def _close(v: np.ndarray) -> np.ndarray:
    """(V + 1, d) the closed line through the vertices v, (V, d)."""
    return np.vstack([v, v[:1]])


def _object_style(config: Config) -> tuple[bool, dict]:
    """How the object of ``config`` is drawn: (whether its line is closed, the ``plot`` keywords):
    a line along a rod, a closed line around a ring (of one row), dots over a sheet, a bar and a
    two-row MSM ring."""
    obj = getattr(config, "object", None)
    kind = getattr(obj, "kind", "rod")
    if kind in ("sheet", "bar") or (kind == "ring" and obj.model == "msm" and obj.msm_key("rows") > 1):
        return False, {"ls": "none", "marker": ".", "color": "C1", "ms": 2}
    return kind == "ring", {"ls": "-", "color": "C1", "lw": 2}


def _object(ax, v: np.ndarray, config: Config) -> None:
    """The object's vertices v, (V, 2) on a planar axes or (V, 3) on a 3D one (:func:`_object_style`)."""
    closed, style = _object_style(config)
    ax.plot(*(_close(v) if closed else v).T, **style)


def _physics(ax, data, colors) -> None:
    """Grasp force per gripper, peak edge strain and, planar, the grasp error or, 3D, the sag of
    the object over time (physics runs)."""
    t = data["t"]
    force = np.linalg.norm(data["grasp_force"], axis=-1)
    a = ax["grasp_force"]
    a.set_title("grasp force |f_i| on the object")
    for i, c in enumerate(colors):
        _curve(a, t, force[:, i], color=c, lw=1, label=f"robot {i}")
    a.set_ylabel("force (N)")
    a.legend(fontsize=8, ncol=2)
    a = ax["strain"]
    a.set_title("largest edge strain |stretch / rest length|")
    strain = np.abs(data["strain"]).max(axis=1)
    k = _small_decade(strain)
    _curve(a, t, strain / 10.0**k, color="C3", lw=1)
    a.set_ylabel("strain" if k == 0 else f"strain (x 1e{k})")
    if "grasp_error" in ax:
        a = ax["grasp_error"]
        a.set_title("grasp error (gripper to held vertices)")
        for i, c in enumerate(colors):
            _curve(a, t, 1e3 * data["grasp_error"][:, i], color=c, lw=1)
        a.set_ylabel("error (mm)")
    else:
        a = ax["sag"]
        a.set_title("sag of the object")
        _curve(a, t, 1e3 * data["sag"], color="C1", lw=1)
        a.set_ylabel("sag (mm)")


def _small_decade(y: np.ndarray) -> int:
    """The power of ten k of the largest finite |y| when it is below 1e-4, else 0: such a series
    is drawn as y / 10^k with "(x 1ek)" in its axis label, where matplotlib would print its
    multiplier above the axes, over the title (a cantilever's strain of 1e-5)."""
    finite = np.abs(y[np.isfinite(y)])
    peak = float(finite.max()) if finite.size else 0.0
    return math.floor(math.log10(peak)) if 0.0 < peak < 1e-4 else 0


def _title(data, config: Config, status: str) -> str:
    n = config.noise
    parts = [f"N = {config.N}", f"law: {config.controller.law}", f"dt = {config.dt:g} s",
             f"seed {config.seed}"]
    if n.measurement_std or n.actuation_std or n.bias:
        noise = f"noise: measurement {n.measurement_std:g} m, actuation {n.actuation_std:g} m/s"
        if n.bias:
            noise += f", robot {n.bias.robot} biased by {_vec(n.bias.velocity)} m/s"
        parts.append(noise)
    gamma = data["gamma"]
    if len(gamma):
        parts.append(f"gamma {gamma[0]:.3g} -> {gamma[-1]:.3g}")
    head = config.name + (f": {config.description}" if config.description else "")
    if status != "completed":
        rows = len(data["t"])
        head += f"  [{status} at t = {data['t'][-1]:.3g} s]" if rows else f"  [{status}: no samples]"
    return f"{head}\n" + "  |  ".join(parts)


def _vec(v) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def outline(q: np.ndarray) -> np.ndarray:
    """(N + 1, d) closed polygon through q, (N, d), in robot order (a segment for N = 2)."""
    return q if len(q) < 3 else np.vstack([q, q[:1]])


def fitted(c: np.ndarray, H: np.ndarray, centroid: np.ndarray) -> np.ndarray:
    """(N, d) the desired shape fitted to the team, H c_io + q_o (Fig. 1), of the desired points
    c (N, d), a sample's H (d, d) and centroid q_o (d,)."""
    return (c - c.mean(axis=0)) @ H.T + centroid


def _shapes(ax, data, colors, world: World | None) -> None:
    q = data["q"]
    ax.set_title("team shape: initial (dashed) and final (solid)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if not len(q):
        ax.text(0.5, 0.5, "no samples recorded", ha="center", transform=ax.transAxes)
        return
    for i, c in enumerate(colors):
        ax.plot(q[:, i, 0], q[:, i, 1], color=c, lw=0.8, alpha=0.45)
    if world is not None:
        _world(ax, world, data["t"])
    for k, style, label in ((0, "--", "initial"), (-1, "-", "final")):
        ring = outline(q[k])
        ax.plot(ring[:, 0], ring[:, 1], style, color="0.2", lw=1.6, label=label)
        ax.scatter(q[k, 1:, 0], q[k, 1:, 1], c=colors[1:], s=45, zorder=3, edgecolors="k", linewidths=0.6)
        ax.scatter(q[k, :1, 0], q[k, :1, 1], c=colors[:1], marker="s", s=90, zorder=4,
                   edgecolors="k", linewidths=1.0, label="robot 0" if k == 0 else None)
    ax.plot(*data["centroid"][[0, -1]].T, "x", color="0.3", ms=7, label="centroid")
    ax.legend(loc="best", fontsize=8)


def _world(ax, world: World, t: np.ndarray) -> None:
    """The obstacles at the last sample (grey), the paths of the moving ones over the samples
    ``t`` (T,) (faint) and the bounds (dotted): one line each, none for what the world lacks."""
    if world.obstacles:
        ax.plot(*_panels([o.outline(t[-1], OUTLINE_POINTS) for o in world.obstacles]).T, color=WORLD_COLOR,
                lw=1.2, label="obstacles")
        paths = [o.motion.at(t) for o in world.obstacles if o.motion.moves]
        if paths:
            ax.plot(*_panels(paths).T, color=WORLD_COLOR, lw=0.8, alpha=0.3)
    if world.bounds is not None:
        ax.plot(*world.bounds.outline(OUTLINE_POINTS).T, ":", color=WORLD_COLOR, lw=1.0, label="bounds")


def _view(ax, data, config: Config, k: int, colors) -> None:
    """3D view of the team at sample k (0 or -1) with the fitted desired shape H c_io + q_o of that
    sample (dashed) and the object if recorded; the final view adds the robots' paths."""
    q = data["q"]
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    if not len(q):
        ax.set_title("team shape")
        ax.text2D(0.5, 0.5, "no samples recorded", ha="center", transform=ax.transAxes)
        return
    ax.set_title(f"{'initial' if k == 0 else 'final'} team (t = {data['t'][k]:.3g} s), "
                 "fitted desired shape (dashed)", fontsize=10, pad=_VIEW_TITLE_PAD)
    desired = fitted(config.team.shape.c, data["H"][k], data["centroid"][k])
    seen = [q[k], desired]
    if "object" in data:
        _object(ax, data["object"][k], config)
        seen.append(data["object"][k])
    if k == -1:
        for i, color in enumerate(colors):
            ax.plot(*q[:, i].T, color=color, lw=0.8, alpha=0.45)
        seen.append(q.reshape(-1, 3))
    ax.plot(*outline(desired).T, "--", color="0.45", lw=1.3, label="H c_io + q_o")
    ax.plot(*outline(q[k]).T, "-", color="0.2", lw=1.6, label="team")
    ax.scatter(*q[k, 1:].T, c=colors[1:], s=40, edgecolors="k", linewidths=0.6, depthshade=False)
    ax.scatter(*q[k, :1].T, c=colors[:1], marker="s", s=80, edgecolors="k", depthshade=False, label="robot 0")
    points = np.concatenate(seen)
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points):  # a cube around everything drawn: equal aspect
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre, half = (lo + hi) / 2, 0.55 * float(np.max(hi - lo)) + 1e-3
        ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half),
               zlim=(centre[2] - half, centre[2] + half))
    ax.set_box_aspect((1, 1, 1))
    ax.legend(loc="upper left", fontsize=8)


def _desired(ax, config: Config, colors) -> None:
    c = config.team.shape.c
    ax.set_title("desired geometry {c_i}")
    ring = outline(c)
    ax.plot(ring[:, 0], ring[:, 1], "-", color="0.6", lw=1.0)
    ax.scatter(c[1:, 0], c[1:, 1], c=colors[1:], s=45, zorder=3, edgecolors="k", linewidths=0.6)
    ax.scatter(c[:1, 0], c[:1, 1], c=colors[:1], marker="s", s=90, zorder=4, edgecolors="k")
    centre = c.mean(axis=0)
    radius = np.linalg.norm(c - centre, axis=1)
    reach = float(radius.max())
    if len(c) == 1:  # a single point: a unit view around it
        reach = 1.0
        _note(ax, SINGLE_NOTE, 0.2)
    for i, p in enumerate(c):
        out = (p - centre) / radius[i] if radius[i] > 1e-9 * reach else np.array([0.0, 1.0])
        ax.annotate(str(i), p + 0.13 * reach * out, ha="center", va="center", fontsize=9)
    ax.set_xlim(centre[0] - 1.3 * reach, centre[0] + 1.3 * reach)
    ax.set_ylim(centre[1] - 1.3 * reach, centre[1] + 1.3 * reach)
    ax.set_aspect("equal", adjustable="box")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


#: What a figure's shape panels say for a team of one robot (deformbench.shape: a single point
#: fits any position by the identity).
SINGLE_NOTE = "a single robot: gamma = 0, sizes 0, H = I\nat every position"


def _note(ax, text: str, y: float = 0.75) -> None:
    """``text`` across ``ax`` at height ``y`` (axes fraction), on white: what a panel cannot show."""
    ax.text(0.5, y, text, ha="center", va="center", fontsize=9, color="0.3", transform=ax.transAxes,
            bbox={"facecolor": "white", "edgecolor": "0.7", "boxstyle": "round"}, zorder=6)


def _sizes(ax, data, config: Config) -> None:
    t = data["t"]
    planar = "alpha_h" in data
    name = "alpha_h" if planar else "|rotation| of R_h"
    ax.set_title(f"team sizes s_q, s_d (thin) and angle {name} (thick)", pad=_PHASE_TITLE_PAD)
    _curve(ax, t, data["s_q"], color="C0", lw=1.0, label="s_q (current)")
    _curve(ax, t, data["s_d"], color="C1", lw=1.0, label="s_d (destination)")
    targets = np.array([np.nan if getattr(p, "size", None) is None else p.size for p in config.phases])[data["phase"]]
    if np.isfinite(targets).any():
        _curve(ax, t, targets, ":", color="C1", lw=1.2, label="target size")
    ax.set_ylabel("size (m)")
    _min_span(ax, np.concatenate([data["s_q"], data["s_d"]]), 0.1)
    twin = ax.twinx()
    if planar:
        alpha = np.degrees(np.unwrap(data["alpha_h"]))
        _curve(twin, t, alpha, color="C3", lw=2.6, label="alpha_h (unwrapped)")
    else:
        alpha = np.degrees(np.linalg.norm(data["rotation"], axis=-1))
        _curve(twin, t, alpha, color="C3", lw=2.6, label="angle of R_h")
    angles = np.array([_target_angle(p, planar) for p in config.phases])[data["phase"]]
    if np.isfinite(angles).any():
        if planar:  # each target on the turn of alpha_h it is approached on
            angles += 360.0 * np.round((alpha - angles) / 360.0)
        _curve(twin, t, angles, ":", color="C3", lw=1.2, label="target angle")
    _min_span(twin, alpha, 10.0)
    twin.set_ylabel(f"{name} (deg)", color="C3")
    twin.tick_params(axis="y", colors="C3")
    lines = ax.get_lines() + twin.get_lines()
    twin.legend(lines, [line.get_label() for line in lines], loc="best", fontsize=8)
    if config.N == 1:
        _note(ax, SINGLE_NOTE)


def _target_angle(phase, planar: bool) -> float:
    """The target angle of H a phase steers to, degrees: alpha_1 (planar), the angle of R_1 (3D);
    NaN for a phase without one."""
    if planar:
        angle = getattr(phase, "angle_deg", None)
        return math.nan if angle is None else angle
    target = getattr(phase, "target", None)
    return math.nan if target is None else math.degrees(float(np.linalg.norm(rotation_vector(target))))


def _min_span(ax, values: np.ndarray, span: float) -> None:
    """Widen the y range of ``ax`` to at least ``span`` so rounding noise is not magnified."""
    finite = values[np.isfinite(values)]
    if finite.size and finite.max() - finite.min() < span:
        mid = (finite.max() + finite.min()) / 2.0
        ax.set_ylim(mid - 0.6 * span, mid + 0.6 * span)


def _gamma(ax, data) -> None:
    t, gamma = data["t"], data["gamma"]
    ax.set_title("deformation gamma (eq. 4)", pad=_PHASE_TITLE_PAD)
    _curve(ax, t, gamma, color="C2", lw=1.4)
    positive = gamma[np.isfinite(gamma) & (gamma > 0)]
    if positive.size and positive.max() > 100 * positive.min():
        _log_scale(ax, positive)
    if len(gamma) and gamma[0] > 0:
        below = np.flatnonzero(gamma <= 0.01 * gamma[0])
        if below.size:
            ax.axvline(t[below[0]], color="C2", ls="--", lw=0.8)
            ax.annotate(f"1 % of gamma(0) at {t[below[0]]:.3g} s", (t[below[0]], 0.5),
                        xycoords=("data", "axes fraction"), rotation=90, fontsize=8,
                        ha="right", va="center", color="C2")
    ax.set_ylabel("gamma (m^2)")
    if data["q"].shape[1] == 1:
        _note(ax, SINGLE_NOTE)


#: Unicode superscripts for the exponents of log-axis tick labels.
_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def _plain(label: str) -> str:
    """A log-axis tick label of matplotlib's, mathtext ``$\\mathdefault{2\\times10^{-3}}$``,
    as the same label in plain text, ``2×10⁻³`` (drawn without mathtext's parser)."""
    body = label.removeprefix("$\\mathdefault{").removesuffix("}$")
    mantissa, _, exponent = body.partition("^{")
    return mantissa.replace("\\times", "×") + exponent.removesuffix("}").translate(_SUPERSCRIPT)


#: Decades of a log axis above which it has no minor ticks (matplotlib labels none there, and
#: their 8 ticks a decade were a third of a physics figure's ticks, each a costly artist).
MINOR_DECADES = 3


def _log_scale(ax, values: np.ndarray) -> None:
    """A log y scale of ``ax`` for the positive ``values`` it shows, with matplotlib's tick labels
    written as plain text (:func:`_plain`); minor ticks only over at most :data:`MINOR_DECADES`."""
    from matplotlib.ticker import LogFormatterSciNotation, NullLocator

    class Plain(LogFormatterSciNotation):
        def __call__(self, x, pos=None):
            return _plain(super().__call__(x, pos))

    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(Plain())
    if math.log10(values.max() / values.min()) > MINOR_DECADES:
        ax.yaxis.set_minor_locator(NullLocator())
    else:
        ax.yaxis.set_minor_formatter(Plain(labelOnlyBase=False))


def _speeds(ax, data, config: Config, colors) -> None:
    t = data["t"]
    speed = np.linalg.norm(data["u"], axis=-1)
    ax.set_title("robot speeds |u_i| (commanded)")
    for i, c in enumerate(colors):
        _curve(ax, t, speed[:, i], color=c, lw=1.8 if i == 0 else 1.0, label=f"robot {i}")
    limit = config.team.max_speed
    if isinstance(limit, list):  # one per robot: each in its robot's colour
        for i, (v, c) in enumerate(zip(limit, colors)):
            ax.axhline(v, color=c, ls="--", lw=0.8, label="max_speed (each robot's)" if i == 0 else None)
    elif limit is not None:
        ax.axhline(limit, color="k", ls="--", lw=0.8, label="max_speed")
    ax.set_ylabel("speed (m/s)")
    if len(colors) <= 10:
        ax.legend(loc="best", fontsize=8, ncols=2)


def _distances(ax, data, colors) -> None:
    t = data["t"]
    n = data["q"].shape[1]
    pairs = [(i, i + 1) for i in range(n - 1)] + ([(n - 1, 0)] if n >= 3 else [])
    ax.set_title("neighbour distances (solid), Prop. 3 bounds (dashed)")
    ax.set_ylabel("distance (m)")
    if n == 1:
        _note(ax, "a single robot: no distances", 0.5)
        return
    top = 0.0
    for i, j in pairs[:MAX_PAIRS]:
        d = data["distance"][:, i, j]
        lo = np.maximum(data["distance_lower"][:, i, j], 0.0)
        hi = data["distance_upper"][:, i, j]
        _curve(ax, t, d, color=colors[i], lw=1.4, label=f"|q_{i}{j}|" if n <= 10 else f"|q_{i},{j}|")
        _curve(ax, t, lo, color=colors[i], lw=0.8, ls="--", alpha=0.7)
        _curve(ax, t, hi, color=colors[i], lw=0.8, ls="--", alpha=0.7)
        finite = d[np.isfinite(d)]
        top = max(top, float(finite.max()) if finite.size else 0.0)
    if 0.0 < top < math.inf:
        ax.set_ylim(0.0, 1.3 * top)
    ax.legend(loc="upper right", fontsize=8, ncols=2)  # above every distance (ylim 1.3 x the largest)


def envelope(t: np.ndarray, y: np.ndarray, columns: int) -> np.ndarray:
    """Indices of the samples that draw the curve y(t) on ``columns`` pixel columns: in each
    column (an equal share of [t[0], t[-1]]) the first smallest and the last largest y, with the
    first and the last sample, in time order; so every column's extremes survive (a peak one
    sample wide too). All indices when there are at most two samples a column or a non-finite y
    (a gap in the line). t, y: (T,), t increasing; returns (K,) int, K <= 2 columns + 2."""
    n = len(t)
    if n <= 2 * columns or not t[-1] > t[0] or not np.isfinite(y).all():
        return np.arange(n)
    column = np.minimum(((t - t[0]) * (columns / (t[-1] - t[0]))).astype(np.int64), columns - 1)
    first = np.flatnonzero(np.r_[True, column[1:] != column[:-1]])  # each column's first sample
    order = np.lexsort((y, column))  # by column, then by y (stable: the earliest of equal values first)
    return np.unique(np.r_[0, order[first], order[np.r_[first[1:], n] - 1], n - 1])


def _curve(ax, t: np.ndarray, y: np.ndarray, *args, **kwargs) -> None:
    """``ax.plot(t, y, *args, **kwargs)`` of a time series (T,) through its :func:`envelope` on
    the pixel columns of ``ax`` in figure.png."""
    columns = math.ceil(ax.get_position().width * ax.get_figure().get_figwidth() * DPI)
    keep = envelope(t, y, columns)
    ax.plot(t[keep], y[keep], *args, **kwargs)


def _phases(ax, config: Config, span: tuple[float, float], label: bool) -> None:
    """Dotted lines at the phase boundaries in the time ``span``; strategy labels above the axes."""
    starts = [0.0] + [p.until for p in config.phases[:-1]]
    ends = [p.until for p in config.phases[:-1]] + [config.duration]
    shown = [(a, b, p) for a, b, p in zip(starts, ends, config.phases) if a <= span[1]]
    for a, _, _ in shown[1:]:
        ax.axvline(a, color="0.4", ls=":", lw=1.0)
    for a, b, p in shown if label else ():  # where a top axis would put its tick labels
        ax.annotate(_phase_label(p), ((max(a, span[0]) + min(b, span[1])) / 2, 1.0), xytext=(0, 3.5),
                    xycoords=("data", "axes fraction"), textcoords="offset points", ha="center",
                    va="bottom", fontsize=8, color="0.25")


_LABELS = {
    "fix_size": lambda p: f"S1 {p.size:g} m",
    "rotate": lambda p: f"S2 {p.angle_deg:g} deg",
    "track": lambda p: f"track {p.size:g} m, {p.angle_deg:g} deg",
    "spin": lambda p: f"spin {p.rate_deg_s:g} deg/s",
}


def _phase_label(p) -> str:
    """A short label of a phase: its strategy and target (and + v when it transports)."""
    text = _LABELS[p.strategy](p) if p.strategy in _LABELS else p.strategy
    if p.centroid_velocity is not None:
        text += f" + v {_vec(p.centroid_velocity)}"
    return text
