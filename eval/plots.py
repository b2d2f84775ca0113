"""Report figures (PNG bytes): trajectories with the scene, and the path error over time.

- :func:`trajectory_figure`: like the paper's Fig. 18, every policy's trajectory on one
  figure, in 3-D and in top (x-y) and side (x-z) views, with the reference path, the
  target, the pool outline and the obstacles (static red; moving orange, drawn where they
  start with their track dotted).
- :func:`error_figure`: like Fig. 16, the distance from the reference path over time per
  policy, with the paper's 5 cm tracking bound, and below it when an obstacle was within
  the activation radius.
- :func:`results_figure`: both, one above the other, for the first episode of one
  scenario in each of several results files (``sur-eval plot``).

Figures are ``matplotlib.figure.Figure`` objects on the Agg canvas (no pyplot state, no
display), or drawn into a given (sub)figure (``into``); the data come from
:class:`eval.results.TrajectoryRecord` s (positions and the error series of
:func:`eval.metrics.error_series`).
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure, FigureBase
from matplotlib.patches import Circle, Rectangle
from matplotlib.ticker import MaxNLocator

from eval.results import ResultsFile, TrajectoryRecord
from sur_gym.scenarios import CylinderObstacle, PoolBounds, Scenario, load_scenario

# policies: none of the scene's colours (reference green, static red, moving orange)
COLOURS = ("tab:blue", "tab:purple", "tab:brown", "tab:pink", "tab:cyan", "tab:olive",
           "tab:gray", "black", "navy", "magenta")
TRACKING_BOUND_M = 0.05  # the paper's "error < 0.05 m without obstacles"


def colour_map(labels) -> dict[str, str]:
    """A fixed colour per label (same order -> same colours in every figure)."""
    return {lab: COLOURS[i % len(COLOURS)] for i, lab in enumerate(labels)}


def png_bytes(fig: Figure, dpi: int = 90) -> bytes:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _obstacle_track(obstacle, t_end: float, n: int = 40) -> np.ndarray:
    return np.array([obstacle.center_at(t) for t in np.linspace(0.0, t_end, n)])


def _draw_plane(ax, scene: Scenario, trajs: Mapping[str, TrajectoryRecord],
                colours: Mapping[str, str], a: int, c: int, t_end: float) -> None:
    names = "xyz"
    wps = scene.path_array(0)
    pts = [wps] + [np.asarray(t.position_m) for t in trajs.values()]
    pts += [_obstacle_track(ob, t_end, 8) for ob in scene.obstacles if ob.is_moving]
    lo = np.min([p.min(axis=0) for p in pts], axis=0) - 0.3
    hi = np.max([p.max(axis=0) for p in pts], axis=0) + 0.3
    b = scene.bounds
    if isinstance(b, PoolBounds):
        bmin, bmax = np.asarray(b.min_m), np.asarray(b.max_m)
        ax.add_patch(Rectangle((bmin[a], bmin[c]), bmax[a] - bmin[a], bmax[c] - bmin[c],
                               fill=False, lw=1.2, ec="0.35"))
        lo = np.minimum(lo, bmin - 0.05)
        hi = np.maximum(hi, bmax + 0.05)
    if c == 2:
        ax.axhline(0.0, color="tab:blue", lw=0.8, ls="--", alpha=0.6)
        hi[2] = max(hi[2], 0.1)
    for ob in scene.obstacles:
        colour = "tab:orange" if ob.is_moving else "tab:red"
        ctr = ob.center_at(0.0)
        if isinstance(ob, CylinderObstacle) and c == 2:
            patch = Rectangle((ctr[a] - ob.radius_m, ctr[2] - ob.height_m / 2),
                              2 * ob.radius_m, ob.height_m, color=colour, alpha=0.45)
        else:
            patch = Circle((ctr[a], ctr[c]), ob.radius_m, color=colour, alpha=0.45)
        ax.add_patch(patch)
        if ob.is_moving:
            track = _obstacle_track(ob, t_end)
            ax.plot(track[:, a], track[:, c], ":", color=colour, lw=1.2)
    ax.plot(wps[:, a], wps[:, c], "--", color="tab:green", lw=1.4, label="reference")
    ax.plot(wps[0, a], wps[0, c], "o", color="tab:green", ms=5)
    ax.plot(wps[-1, a], wps[-1, c], "*", color="tab:green", ms=11)
    for label, t in trajs.items():
        p = np.asarray(t.position_m)
        ax.plot(p[:, a], p[:, c], color=colours[label], lw=1.4, label=label)
    ax.set_xlim(lo[a], hi[a])
    ax.set_ylim(lo[c], hi[c])
    if c != 2:  # the side view keeps a free aspect: depth changes stay visible
        ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{names[a]} (m)")
    ax.set_ylabel(f"{names[c]} (m)")
    ax.grid(alpha=0.3)


def _equal_3d(ax, point_sets, pad_m: float = 0.3, min_share: float = 0.35) -> None:
    """Equal scale on the three axes around the data (each axis at least ``min_share``
    of the longest, so a level path does not flatten the box)."""
    pts = np.concatenate(point_sets)
    lo, hi = pts.min(axis=0) - pad_m, pts.max(axis=0) + pad_m
    span = hi - lo
    longest = span.max()
    span = np.maximum(span, min_share * longest)
    mid = 0.5 * (lo + hi)
    ax.set_xlim(mid[0] - span[0] / 2, mid[0] + span[0] / 2)
    ax.set_ylim(mid[1] - span[1] / 2, mid[1] + span[1] / 2)
    ax.set_zlim(mid[2] - span[2] / 2, mid[2] + span[2] / 2)
    ax.set_box_aspect(tuple(span))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))


TRAJECTORY_SIZE_IN = (13.5, 4.2)


def error_size_in(n_trajectories: int) -> tuple[float, float]:
    return 9.0, 3.4 + 0.22 * n_trajectories


def trajectory_figure(scene: Scenario, trajs: Mapping[str, TrajectoryRecord],
                      colours: Mapping[str, str] | None = None, title: str = "",
                      into: FigureBase | None = None) -> FigureBase:
    """3-D, top and side views of ``trajs`` (label -> trajectory) in ``scene`` (a new
    figure, or drawn into ``into``)."""
    colours = dict(colours or colour_map(trajs))
    t_end = max([t.time_s[-1] for t in trajs.values()] or [scene.time_limit_s])
    fig = into if into is not None else Figure(figsize=TRAJECTORY_SIZE_IN)
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    wps = scene.path_array(0)
    ax3.plot(wps[:, 0], wps[:, 1], wps[:, 2], "--", color="tab:green", lw=1.4,
             label="reference")
    ax3.scatter(*wps[-1], marker="*", color="tab:green", s=80)
    for ob in scene.obstacles:
        ctr = ob.center_at(0.0)
        colour = "tab:orange" if ob.is_moving else "tab:red"
        if isinstance(ob, CylinderObstacle):
            ang = np.linspace(0, 2 * np.pi, 24)
            zz = np.array([ctr[2] - ob.height_m / 2, ctr[2] + ob.height_m / 2])
            xs = ctr[0] + ob.radius_m * np.cos(ang)[None, :].repeat(2, 0)
            ys = ctr[1] + ob.radius_m * np.sin(ang)[None, :].repeat(2, 0)
            ax3.plot_surface(xs, ys, zz[:, None].repeat(24, 1), color=colour, alpha=0.35,
                             linewidth=0)
        else:
            u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 16), np.linspace(0, np.pi, 9))
            ax3.plot_surface(ctr[0] + ob.radius_m * np.cos(u) * np.sin(v),
                             ctr[1] + ob.radius_m * np.sin(u) * np.sin(v),
                             ctr[2] + ob.radius_m * np.cos(v), color=colour, alpha=0.35,
                             linewidth=0)
        if ob.is_moving:
            track = _obstacle_track(ob, t_end)
            ax3.plot(track[:, 0], track[:, 1], track[:, 2], ":", color=colour)
    for label, t in trajs.items():
        p = np.asarray(t.position_m)
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], color=colours[label], lw=1.4, label=label)
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    _equal_3d(ax3, [wps, *[np.asarray(t.position_m) for t in trajs.values()]])
    ax3.set_title("3-D", fontsize=9)
    for k, (a, c, name) in enumerate(((0, 1, "top view (x-y)"), (0, 2, "side view (x-z)"))):
        ax = fig.add_subplot(1, 3, 2 + k)
        _draw_plane(ax, scene, trajs, colours, a, c, t_end)
        ax.set_title(name, fontsize=9)
    fig.axes[1].legend(loc="best", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    # fixed margins: tight_layout would draw the figure once more (half the cost)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.13, top=0.86, wspace=0.28)
    return fig


def error_figure(trajs: Mapping[str, TrajectoryRecord],
                 colours: Mapping[str, str] | None = None, title: str = "",
                 into: FigureBase | None = None) -> FigureBase:
    """Distance from the reference path (cm) over time (s) for each trajectory, and below
    it one bar per trajectory showing when an obstacle was within the activation radius
    (a new figure, or drawn into ``into``)."""
    colours = dict(colours or colour_map(trajs))
    fig = into if into is not None else Figure(figsize=error_size_in(len(trajs)))
    grid = fig.add_gridspec(2, 1, height_ratios=[4.0, 0.5 + 0.3 * len(trajs)], hspace=0.08)
    ax = fig.add_subplot(grid[0])
    strip = fig.add_subplot(grid[1], sharex=ax)
    for row, (label, t) in enumerate(trajs.items()):
        time = np.asarray(t.time_s)
        ax.plot(time, 100.0 * np.asarray(t.error_m), color=colours[label], lw=1.3,
                label=label)
        strip.fill_between(time, row - 0.35, row + 0.35,
                           where=np.asarray(t.obstacle_active, dtype=bool),
                           color=colours[label], step="post", lw=0)
    ax.axhline(100.0 * TRACKING_BOUND_M, color="0.4", ls="--", lw=0.9,
               label="5 cm (paper, no obstacle)")
    ax.set_ylabel("path error (cm)")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    ax.tick_params(labelbottom=False)
    ax.set_title(title or "distance from the reference path", fontsize=9)
    strip.set_yticks(range(len(trajs)), list(trajs), fontsize=7)
    strip.set_ylim(-0.6, len(trajs) - 0.4)
    strip.invert_yaxis()
    strip.set_xlabel("time (s)")
    strip.set_ylabel("obstacle\nactive", fontsize=7)
    strip.grid(alpha=0.3, axis="x")
    fig.subplots_adjust(left=0.12, right=0.98, top=0.92, bottom=0.12)
    return fig


class PlotError(ValueError):
    """Results files that cannot be drawn together (no common recorded trajectory)."""


def labelled(results: Sequence[tuple[str, ResultsFile]]) -> dict[str, ResultsFile]:
    """Each ``(source, results)`` under its policy's name, or ``policy (source)`` where two
    files hold the same policy."""
    counts: dict[str, int] = {}
    for _, r in results:
        counts[r.policy] = counts.get(r.policy, 0) + 1
    out: dict[str, ResultsFile] = {}
    for source, r in results:
        label = r.policy if counts[r.policy] == 1 else f"{r.policy} ({source})"
        while label in out:  # the same file twice
            label += "'"
        out[label] = r
    return out


def common_scenario(results: Mapping[str, ResultsFile], scenario: str | None = None) -> str:
    """``scenario`` if every file recorded a trajectory there, else (``None``) the first
    such scenario of the first file; :class:`PlotError` saying what is missing."""
    recorded = {label: list(dict.fromkeys(t.scenario for t in r.trajectories))
                for label, r in results.items()}
    empty = [label for label, names in recorded.items() if not names]
    if empty:
        raise PlotError(f"no trajectories recorded in {', '.join(empty)} (written with "
                        "--trajectories none?): run sur-eval run with --trajectories "
                        "first or all")
    if scenario is not None:
        missing = [label for label, names in recorded.items() if scenario not in names]
        if missing:
            raise PlotError(f"no trajectory of scenario {scenario!r} in {', '.join(missing)}"
                            f"; recorded: " + "; ".join(f"{k}: {', '.join(v)}"
                                                       for k, v in recorded.items()))
        return scenario
    first = next(iter(recorded.values()))
    for name in first:
        if all(name in names for names in recorded.values()):
            return name
    raise PlotError("the files have no scenario with a recorded trajectory in common: "
                    + "; ".join(f"{k}: {', '.join(v)}" for k, v in recorded.items()))


def results_figure(results: Mapping[str, ResultsFile], scenario: str | None = None
                   ) -> tuple[Figure, str]:
    """The trajectories (3-D, top and side views, with the scene's obstacles) and the path
    error over time of the first recorded episode of ``scenario`` (default: see
    :func:`common_scenario`) in every results file, overlaid; label -> results. Returns
    the figure and the scenario drawn."""
    name = common_scenario(results, scenario)
    trajs = {}
    for label, r in results.items():
        mine = [t for t in r.trajectories if t.scenario == name]
        trajs[label] = min(mine, key=lambda t: t.seed)
    scene_data = next(r.scenes[name] for r in results.values() if name in r.scenes)
    scene = load_scenario(scene_data)
    colours = colour_map(trajs)
    width, top_h = TRAJECTORY_SIZE_IN
    bottom_h = error_size_in(len(trajs))[1]
    fig = Figure(figsize=(width, top_h + bottom_h))
    top, bottom = fig.subfigures(2, 1, height_ratios=[top_h, bottom_h])
    seeds = ", ".join(sorted({str(t.seed) for t in trajs.values()}))
    trajectory_figure(scene, trajs, colours, f"{name}: trajectories (seed {seeds})", into=top)
    error_figure(trajs, colours, into=bottom)
    return fig, name
