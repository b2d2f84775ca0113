"""Top (x-y) and side (x-z) views of one robot's scene, drawn with matplotlib.

``rgb_array`` draws off-screen (Agg) and returns an ``(H, W, 3) uint8`` frame; ``human``
shows the same figure in a window (it needs an interactive matplotlib backend).
"""

from __future__ import annotations

import math

import numpy as np

from sur_gym import obstacles as obs_mod


class Renderer:
    def __init__(self, mode: str, size_px: tuple[int, int] = (960, 480)):
        import matplotlib

        self.mode = mode
        if mode == "rgb_array":
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self.fig = Figure(figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100)
            self.canvas = FigureCanvasAgg(self.fig)
            self._plt = None
        else:
            import matplotlib.pyplot as plt

            if matplotlib.get_backend().lower() == "agg":
                import warnings

                warnings.warn("render_mode='human' with the non-interactive Agg backend: "
                              "frames are drawn but not shown", stacklevel=3)
            self._plt = plt
            self.fig = plt.figure(figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100)
            self.canvas = self.fig.canvas
        self.ax_top, self.ax_side = self.fig.subplots(1, 2)

    def draw(self, world, i: int, trail: np.ndarray | None):
        from matplotlib.patches import Circle, Rectangle, Wedge

        scenario = world.scenarios[i]
        j = int(world.robot_index[i])
        pos = world.state[i, 0:3]
        psi, theta = world.state[i, 5], world.state[i, 4]
        hull = world.params.hull_radius_m
        wps = np.asarray(scenario.robots[j].path_m)
        centres = world.obstacle_positions(i)
        half_cone = 0.5 * world.sensor.cone_angle_rad
        reading = float(world.sensor_hold[i, 0])
        b = world.bounds[i]
        for ax, (a, c), title in ((self.ax_top, (0, 1), "top view (x-y)"),
                                  (self.ax_side, (0, 2), "side view (x-z)")):
            ax.clear()
            ax.set_title(f"{scenario.name}: {title}, t = {world.t[i]:.1f} s", fontsize=9)
            ax.set_aspect("equal")
            ax.set_xlabel(["x", "y", "z"][a] + " (m)")
            ax.set_ylabel(["x", "y", "z"][c] + " (m)")
            lo = np.minimum(wps.min(axis=0), pos) - 1.0
            hi = np.maximum(wps.max(axis=0), pos) + 1.0
            for k in (a, c):
                if math.isfinite(b[k]):
                    lo[k] = b[k] - 0.1
                if math.isfinite(b[3 + k]):
                    hi[k] = b[3 + k] + 0.1
            ax.set_xlim(lo[a], hi[a])
            ax.set_ylim(lo[c], hi[c])
            if all(math.isfinite(b[k]) and math.isfinite(b[3 + k]) for k in (a, c)):
                ax.add_patch(Rectangle((b[a], b[c]), b[3 + a] - b[a], b[3 + c] - b[c],
                                       fill=False, lw=1.5, ec="0.3"))
            if c == 2:
                ax.axhline(0.0, color="tab:blue", lw=1, ls="--")  # water surface
            ax.plot(wps[:, a], wps[:, c], "--", color="tab:green", lw=1.2, label="reference")
            ax.plot(wps[-1, a], wps[-1, c], "*", color="tab:green", ms=12)
            for k in range(world.n_obs[i]):
                row = world.obst[i, k]
                r = row[obs_mod.O_RADIUS]
                ctr = centres[k]
                moving = int(row[obs_mod.O_MOTION]) != obs_mod.MOTION_STATIC
                colour = "tab:orange" if moving else "tab:red"
                if int(row[obs_mod.O_KIND]) == obs_mod.KIND_CYLINDER and c == 2:
                    hh = row[obs_mod.O_HALF_HEIGHT]
                    ax.add_patch(Rectangle((ctr[a] - r, ctr[2] - hh), 2 * r, 2 * hh,
                                           color=colour, alpha=0.6))
                else:
                    ax.add_patch(Circle((ctr[a], ctr[c]), r, color=colour, alpha=0.6))
            for jj in range(world.groups[i, 0], world.groups[i, 1]):
                if jj != i:
                    ax.add_patch(Circle((world.state[jj, a], world.state[jj, c]), hull,
                                        color="tab:purple", alpha=0.4))
            if trail is not None and len(trail) > 1:
                ax.plot(trail[:, a], trail[:, c], color="tab:blue", lw=1.2, label="robot")
            ax.add_patch(Circle((pos[a], pos[c]), hull, fill=False, ec="tab:blue", lw=1.5))
            # the beam axis projected on this view: (cos psi cos theta, sin psi cos theta,
            # -sin theta) in world coordinates
            axis = (math.cos(psi) * math.cos(theta), math.sin(psi) * math.cos(theta),
                    -math.sin(theta))
            heading = math.degrees(math.atan2(axis[c], axis[a]))
            apex = (pos[a] + hull * math.cos(math.radians(heading)),
                    pos[c] + hull * math.sin(math.radians(heading)))
            ax.add_patch(Wedge(apex, reading, heading - math.degrees(half_cone),
                               heading + math.degrees(half_cone), color="gold", alpha=0.35))
        self.ax_top.legend(loc="upper right", fontsize=7)
        self.fig.tight_layout()
        if self.mode == "rgb_array":
            self.canvas.draw()
            return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()
        self.canvas.draw_idle()
        self._plt.pause(1.0 / 30)
        return None

    def close(self):
        if self._plt is not None:
            self._plt.close(self.fig)
