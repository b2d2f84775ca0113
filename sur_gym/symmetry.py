"""The task's mirror symmetry: how an observation and an action change under a reflection.

Reflect a scenario across a vertical plane whose normal is the world y axis
(``sur_gym.scenarios.variants.mirrored`` of a pool, say) and drive the reflected robot
with reflected actions: every observation of the reflected episode is the original one
with some entries negated (:func:`observation_reflection_signs`); the dynamics, the
sensor and the path geometry are symmetric (``tests/test_symmetry.py`` checks it step for
step). A lateral quantity (body y, roll, roll and yaw rates, sin(psi), the yaw command)
changes sign; the rest does not. Under a plane with another normal, only the absolute
heading (sin and cos of psi) transforms otherwise: every other entry is in the body frame.
"""

from __future__ import annotations

import numpy as np

from sur_gym.world import observation_layout, observation_size

#: the action (surge, yaw, pitch) of the mirror image: the yaw command turns the other way
ACTION_REFLECTION_SIGNS = np.array([1.0, -1.0, 1.0])

# (field, index within it) of the entries that change sign
_LATERAL = (("velocity_body_mps", 1), ("angular_velocity_radps", 0),
            ("angular_velocity_radps", 2), ("attitude", 0), ("attitude", 2),
            ("cross_track_body_m", 1), ("lookahead_body_m", 1), ("path_tangent_body", 1),
            ("target_body_m", 1), ("previous_action", 1))
#: the entries that hold the absolute heading (sin psi, cos psi): a world quantity
HEADING_ENTRIES = (("attitude", 2), ("attitude", 3))


def observation_reflection_signs(n_beams: int = 1) -> np.ndarray:
    """+-1 per observation entry: the observation of the mirror image (across a plane with
    normal world y) of a state is ``signs * obs``."""
    layout = observation_layout(n_beams)
    signs = np.ones(observation_size(n_beams))
    for field, k in _LATERAL:
        signs[layout[field].start + k] = -1.0
    return signs


def heading_entries(n_beams: int = 1) -> list[int]:
    """Indices of sin(psi) and cos(psi) in the observation."""
    layout = observation_layout(n_beams)
    return [layout[field].start + k for field, k in HEADING_ENTRIES]
