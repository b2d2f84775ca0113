"""Physical parameters of the spherical underwater robot (SUR) and its water.

Every number is either taken from the paper (Table 1) or derived here from sphere
hydrodynamics; ``docs/model.md`` gives the derivation and the source of each value.
Derived constants are computed from the primary ones, never copied by hand.

Conventions: world frame x, y horizontal, z up, water surface at z = 0 (so the paper's
"z = -0.15 m" is 0.15 m below the surface). Body frame x forward (surge, sensor axis),
y to port, z up. Eq. (2) of the paper is the Z-Y-X rotation and holds unchanged; a
positive pitch theta points the nose down, as eq. (9) (z_dot = -u sin theta) implies.
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

from sur_gym.checks import FieldChecks

#: Hull radius (Table 1: diameter 540 mm). Used for collisions, clearances and validation.
HULL_RADIUS_M = 0.27
#: Fresh water at 25 C (Table 1).
WATER_DENSITY_KG_M3 = 1000.0
WATER_DYNAMIC_VISCOSITY_PA_S = 1.219e-3
GRAVITY_M_S2 = 9.81


@dataclasses.dataclass(frozen=True)
class SURParams:
    """Primary parameters; the derived ones are properties (see docs/model.md)."""

    mass_kg: float = 7.9  # Table 1, "approx. 7.9 kg"
    hull_radius_m: float = HULL_RADIUS_M
    water_density_kg_m3: float = WATER_DENSITY_KG_M3
    water_viscosity_pa_s: float = WATER_DYNAMIC_VISCOSITY_PA_S
    gravity_m_s2: float = GRAVITY_M_S2
    # Quadratic drag of a sphere at Re ~ 1e5 (subcritical): Cd ~ 0.47-0.5. The flooded,
    # perforated shell (holes, propeller guards) sits at the upper end.
    drag_coefficient: float = 0.5
    # Fraction of the mass in the thin outer shell (rest lumped in a compact core of
    # radius core_radius_m); sets the moments of inertia.
    shell_mass_fraction: float = 0.5
    core_radius_m: float = 0.10
    # Rotational damping comes from the appendages (4 water-jet nozzles / propeller
    # guards), each a flat plate of this frontal area at the hull radius.
    appendage_count: int = 4
    appendage_area_m2: float = 0.003
    appendage_drag_coefficient: float = 1.2
    # Centre of buoyancy above the centre of gravity (metacentric height): the SUR is
    # "highly stable" (paper ref. [24]); the value itself is an assumption.
    metacentric_height_m: float = 0.01
    # Net buoyancy (B - W) as a fraction of weight; 0 = trimmed neutrally buoyant.
    net_buoyancy_fraction: float = 0.0
    # Hybrid propulsion: two propellers (surge and, differentially, yaw) and four
    # vectored water-jets (pitch). Maximum thrust per unit and lever arms.
    propeller_max_thrust_n: float = 2.5
    propeller_lever_arm_m: float = 0.08
    waterjet_max_thrust_n: float = 1.0
    waterjet_lever_arm_m: float = 0.20
    thruster_time_constant_s: float = 0.1

    #: field -> (low, high): physical ranges wide enough for any robot of this class, so
    #: that a typo (a mass of 7.9e9, a negative radius) is an error naming the field
    RANGES: ClassVar[dict[str, tuple[float, float]]] = {
        "mass_kg": (1e-3, 1e3), "hull_radius_m": (1e-3, 5.0),
        "water_density_kg_m3": (500.0, 2000.0), "water_viscosity_pa_s": (1e-6, 1.0),
        "gravity_m_s2": (0.1, 100.0), "drag_coefficient": (0.0, 10.0),
        "shell_mass_fraction": (0.0, 1.0), "core_radius_m": (0.0, 5.0),
        "appendage_count": (0, 64), "appendage_area_m2": (0.0, 10.0),
        "appendage_drag_coefficient": (0.0, 10.0), "metacentric_height_m": (-1.0, 1.0),
        "net_buoyancy_fraction": (-1.0, 1.0), "propeller_max_thrust_n": (0.0, 1e3),
        "propeller_lever_arm_m": (0.0, 5.0), "waterjet_max_thrust_n": (0.0, 1e3),
        "waterjet_lever_arm_m": (0.0, 5.0), "thruster_time_constant_s": (0.0, 10.0),
    }

    def __post_init__(self):
        checks = FieldChecks()
        for name, (low, high) in self.RANGES.items():
            checks.number(name, getattr(self, name), low, high,
                          whole=name == "appendage_count")
        if checks.problems == [] and self.core_radius_m > self.hull_radius_m:
            checks.add(f"core_radius_m: must be at most hull_radius_m "
                       f"({self.hull_radius_m:g}), got {self.core_radius_m!r}")
        checks.raise_if_any("SURParams")

    # ----- derived: volumes, masses --------------------------------------------------
    @property
    def frontal_area_m2(self) -> float:
        return math.pi * self.hull_radius_m**2

    @property
    def sealed_volume_m3(self) -> float:
        """Water displaced by the sealed parts: neutral trim means rho V = m."""
        return self.mass_kg / self.water_density_kg_m3

    @property
    def full_sphere_volume_m3(self) -> float:
        return 4.0 / 3.0 * math.pi * self.hull_radius_m**3

    @property
    def added_mass_kg(self) -> float:
        """Potential-flow added mass of a sphere, 0.5 rho V, of the sealed volume.

        The shell is free-flooding (water passes through its openings), so the water
        it encloses is not carried along as a solid body would carry it."""
        return 0.5 * self.water_density_kg_m3 * self.sealed_volume_m3

    @property
    def effective_mass_kg(self) -> float:
        return self.mass_kg + self.added_mass_kg

    @property
    def inertia_kg_m2(self) -> float:
        """Principal moment of inertia (same about all axes by symmetry)."""
        shell = self.shell_mass_fraction * self.mass_kg
        core = self.mass_kg - shell
        return 2.0 / 3.0 * shell * self.hull_radius_m**2 + 0.4 * core * self.core_radius_m**2

    # ----- derived: damping ------------------------------------------------------------
    @property
    def linear_drag_n_s_m(self) -> float:
        """Stokes drag 6 pi mu R: negligible at cruise, keeps the decay finite at rest."""
        return 6.0 * math.pi * self.water_viscosity_pa_s * self.hull_radius_m

    @property
    def quadratic_drag_n_s2_m2(self) -> float:
        """0.5 rho Cd A on the full frontal area of the 540 mm hull."""
        return 0.5 * self.water_density_kg_m3 * self.drag_coefficient * self.frontal_area_m2

    @property
    def rotational_linear_damping_n_m_s(self) -> float:
        """Viscous torque on a rotating sphere, 8 pi mu R^3."""
        return 8.0 * math.pi * self.water_viscosity_pa_s * self.hull_radius_m**3

    @property
    def rotational_quadratic_damping_n_m_s2(self) -> float:
        """Appendage plates at radius R: N = n * 0.5 rho Cd A R^3 r|r|."""
        return (
            self.appendage_count
            * 0.5
            * self.water_density_kg_m3
            * self.appendage_drag_coefficient
            * self.appendage_area_m2
            * self.hull_radius_m**3
        )

    # ----- derived: restoring, actuation ---------------------------------------------
    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity_m_s2

    @property
    def buoyancy_n(self) -> float:
        return (1.0 + self.net_buoyancy_fraction) * self.weight_n

    @property
    def restoring_moment_n_m(self) -> float:
        """Buoyancy couple coefficient B * BG (moment = -B BG sin(theta))."""
        return self.buoyancy_n * self.metacentric_height_m

    @property
    def max_surge_force_n(self) -> float:
        return 2.0 * self.propeller_max_thrust_n

    @property
    def max_yaw_moment_n_m(self) -> float:
        return 2.0 * self.propeller_max_thrust_n * self.propeller_lever_arm_m

    @property
    def max_pitch_moment_n_m(self) -> float:
        return 2.0 * self.waterjet_max_thrust_n * self.waterjet_lever_arm_m

    def terminal_speed_m_s(self, force_n: float) -> float:
        """Steady speed where thrust equals linear + quadratic drag (analytic)."""
        a, b = self.linear_drag_n_s_m, self.quadratic_drag_n_s2_m2
        return (-a + math.sqrt(a * a + 4.0 * b * force_n)) / (2.0 * b)

    def plane_model(self) -> dict[str, float]:
        """Coefficients of the decoupled plane models, eqs. (6)-(7) of the paper.

        m11 = m22 = m55 (surge, sway, heave: a sphere's added mass is isotropic),
        m33 = m66 (yaw, pitch inertia), X_u, X_u|u| ... as named in the paper."""
        m = self.effective_mass_kg
        inertia = self.inertia_kg_m2
        return {
            "m11": m,
            "m22": m,
            "m44": m,
            "m55": m,
            "m33": inertia,
            "m66": inertia,
            "X_u": self.linear_drag_n_s_m,
            "Y_v": self.linear_drag_n_s_m,
            "Z_w": self.linear_drag_n_s_m,
            "X_uu": self.quadratic_drag_n_s2_m2,
            "Y_vv": self.quadratic_drag_n_s2_m2,
            "Z_ww": self.quadratic_drag_n_s2_m2,
            "N_r": self.rotational_linear_damping_n_m_s,
            "M_q": self.rotational_linear_damping_n_m_s,
            "N_rr": self.rotational_quadratic_damping_n_m_s2,
            "M_qq": self.rotational_quadratic_damping_n_m_s2,
            "pitch_restoring_n_m": self.restoring_moment_n_m,
        }


DEFAULT_PARAMS = SURParams()
