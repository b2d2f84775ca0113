"""Converting desired accelerations into normalised commands with the plane models.

The sliding-mode laws (and the model-based surge loop) design against the decoupled
horizontal and vertical plane models, paper eqs. (6)-(7), whose coefficients come from
``sur_gym.parameters.DEFAULT_PARAMS.plane_model()`` (the *nominal* model: the env may
scale drag and added mass and add g_r, g_q per episode, which the robust term absorbs).

- yaw:   m33 r_dot = N - N_r r - N_rr r|r| + (m11 - m22) u v,  N = max_yaw_moment * yaw_cmd
- pitch: m66 q_dot = M - M_q q - M_qq q|q| - B BG sin(theta), M = max_pitch_moment * pitch_cmd
- surge: m11 u_dot = F - X_u u - X_uu u|u|,                   F = max_surge_force * surge_cmd
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sur_gym.parameters import DEFAULT_PARAMS, SURParams


@dataclasses.dataclass(frozen=True)
class PlaneModel:
    """Nominal plane-model coefficients (SI) and the actuators' maxima."""

    m11: float
    m22: float
    m33: float
    m66: float
    x_u: float
    x_uu: float
    n_r: float
    n_rr: float
    m_q: float
    m_qq: float
    restoring_n_m: float  # B * BG
    max_surge_n: float
    max_yaw_n_m: float
    max_pitch_n_m: float

    @classmethod
    def from_params(cls, params: SURParams = DEFAULT_PARAMS) -> PlaneModel:
        c = params.plane_model()
        return cls(m11=c["m11"], m22=c["m22"], m33=c["m33"], m66=c["m66"], x_u=c["X_u"],
                   x_uu=c["X_uu"], n_r=c["N_r"], n_rr=c["N_rr"], m_q=c["M_q"],
                   m_qq=c["M_qq"], restoring_n_m=c["pitch_restoring_n_m"],
                   max_surge_n=params.max_surge_force_n,
                   max_yaw_n_m=params.max_yaw_moment_n_m,
                   max_pitch_n_m=params.max_pitch_moment_n_m)

    def yaw_command(self, r_dot_cmd: np.ndarray, r: np.ndarray, u: np.ndarray,
                    v: np.ndarray) -> np.ndarray:
        """Normalised yaw command (unclipped) giving the yaw acceleration ``r_dot_cmd``."""
        moment = (self.m33 * r_dot_cmd + self.n_r * r + self.n_rr * r * np.abs(r)
                  - (self.m11 - self.m22) * u * v)
        return moment / self.max_yaw_n_m

    def pitch_command(self, q_dot_cmd: np.ndarray, q: np.ndarray,
                      theta: np.ndarray) -> np.ndarray:
        """Normalised pitch command (unclipped) giving ``q_dot_cmd``; compensates the
        hydrostatic restoring moment B BG sin(theta)."""
        moment = (self.m66 * q_dot_cmd + self.m_q * q + self.m_qq * q * np.abs(q)
                  + self.restoring_n_m * np.sin(theta))
        return moment / self.max_pitch_n_m

    def surge_command(self, u_dot_cmd: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Normalised surge command (unclipped) giving ``u_dot_cmd`` at speed ``u``."""
        force = self.m11 * u_dot_cmd + self.x_u * u + self.x_uu * u * np.abs(u)
        return force / self.max_surge_n

    def cruise_command(self, speed_mps: np.ndarray) -> np.ndarray:
        """Steady surge command for a speed (drag balance)."""
        return self.surge_command(np.zeros_like(speed_mps), speed_mps)
