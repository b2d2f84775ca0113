"""6-DOF rigid-body dynamics of the SUR, eqs. (1)-(3) of the paper, and the plane models.

The state of one robot is a flat vector ``[eta(6), nu(6), actuator(3), quaternion(4)]``
with eta = [x, y, z, phi, theta, psi] (world frame, z up) and nu = [u, v, w, p, q, r]
(body frame, velocity over ground). ``actuator`` holds the three thrust levels
(left propeller, right propeller, water-jet pitch pair) in [-1, 1], each following its
command with a first-order lag. The attitude is integrated as a unit quaternion
(scalar first): the same rotation as eq. (2), without its singularity at theta = 90 deg
and without trigonometry in the hot loop; the Euler angles in eta are recomputed from it
after every step (and are what observations and infos report).

Hydrodynamics act on the velocity relative to the water, nu_r = nu - [R^T V_c, 0]. For a
sphere (isotropic rigid-body and added mass about the centre of gravity) the Kirchhoff
equations in a constant, irrotational current reduce to

    m_eff * v_dot = F(v_r) - m_eff * (omega x v)
    I * omega_dot = T(omega) (+ the paper's uncertain terms g_q, g_r)

with F, T the thrust, restoring, drag and disturbance forces and moments; see
docs/model.md for the derivation. All functions here are numba kernels for one robot;
``sur_gym.world`` loops them over the batch.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sur_gym.parameters import SURParams

RIGID_SIZE = 12  # eta and nu
ACTUATOR_SIZE = 3
QUAT = RIGID_SIZE + ACTUATOR_SIZE  # first index of the attitude quaternion (w, x, y, z)
STATE_SIZE = QUAT + 4

# Per-robot physical coefficients, packed in one float array [n_robots, COEF_SIZE] so that
# parameter uncertainty (scaled drag, added mass) is per robot.
C_MASS = 0  # effective translational mass m + m_a, kg
C_INERTIA = 1  # moment of inertia, kg m^2
C_LIN_DRAG = 2  # N s/m
C_QUAD_DRAG = 3  # N s^2/m^2
C_ROT_LIN = 4  # N m s
C_ROT_QUAD = 5  # N m s^2
C_NET_BUOYANCY = 6  # B - W, N
C_RESTORING = 7  # B * BG, N m
C_SURGE_MAX = 8  # per propeller, N
C_YAW_LEVER = 9  # propeller lever arm, m
C_PITCH_MAX = 10  # maximum pitch moment of the water-jet pair, N m
C_THRUSTER_TAU = 11  # s
C_G_Q = 12  # uncertain pitch acceleration term g_q, rad/s^2
C_G_R = 13  # uncertain yaw acceleration term g_r, rad/s^2
COEF_SIZE = 14


def coefficients(
    params: SURParams,
    drag_factor: float = 1.0,
    added_mass_factor: float = 1.0,
    g_q: float = 0.0,
    g_r: float = 0.0,
) -> np.ndarray:
    """Pack the coefficients of one robot; the factors model parameter uncertainty."""
    coef = np.zeros(COEF_SIZE)
    coef[C_MASS] = params.mass_kg + added_mass_factor * params.added_mass_kg
    coef[C_INERTIA] = params.inertia_kg_m2
    coef[C_LIN_DRAG] = drag_factor * params.linear_drag_n_s_m
    coef[C_QUAD_DRAG] = drag_factor * params.quadratic_drag_n_s2_m2
    coef[C_ROT_LIN] = drag_factor * params.rotational_linear_damping_n_m_s
    coef[C_ROT_QUAD] = drag_factor * params.rotational_quadratic_damping_n_m_s2
    coef[C_NET_BUOYANCY] = params.net_buoyancy_fraction * params.weight_n
    coef[C_RESTORING] = params.restoring_moment_n_m
    coef[C_SURGE_MAX] = params.propeller_max_thrust_n
    coef[C_YAW_LEVER] = params.propeller_lever_arm_m
    coef[C_PITCH_MAX] = params.max_pitch_moment_n_m
    coef[C_THRUSTER_TAU] = params.thruster_time_constant_s
    coef[C_G_Q] = g_q
    coef[C_G_R] = g_r
    return coef


@numba.njit(cache=True, inline="always")
def rotation_entries(phi, theta, psi):
    """Body-to-world rotation, the upper-left block of J_Theta in eq. (2), as a row-major
    9-tuple (a tuple, not an array, so the hot loop never allocates)."""
    return _rotation_from_trig(math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                               math.cos(psi), math.sin(psi))


@numba.njit(cache=True, inline="always")
def _rotation_from_trig(cf, sf, ct, st, cp, sp):
    return (cp * ct, cp * st * sf - sp * cf, cf * st * cp + sp * sf,
            sp * ct, sp * st * sf + cp * cf, cf * sp * st - cp * sf,
            -st, sf * ct, cf * ct)


@numba.njit(cache=True)
def rotation_matrix(phi, theta, psi):
    """Body-to-world rotation matrix (3, 3) of eq. (2)."""
    e = rotation_entries(phi, theta, psi)
    rot = np.empty((3, 3))
    for k in range(9):
        rot[k // 3, k % 3] = e[k]
    return rot


@numba.njit(cache=True, inline="always")
def quaternion_rotation(qw, qx, qy, qz):
    """Body-to-world rotation of a unit quaternion, row-major 9-tuple."""
    return (1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qw * qz), 2.0 * (qx * qz + qw * qy),
            2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), 2.0 * (qy * qz - qw * qx),
            2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))


@numba.njit(cache=True)
def set_attitude(state, phi, theta, psi):
    """Set the Euler angles (Z-Y-X, eq. 2) and the matching quaternion of one state."""
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    state[3], state[4], state[5] = phi, theta, psi
    state[QUAT] = cr * cp * cy + sr * sp * sy
    state[QUAT + 1] = sr * cp * cy - cr * sp * sy
    state[QUAT + 2] = cr * sp * cy + sr * cp * sy
    state[QUAT + 3] = cr * cp * sy - sr * sp * cy


@numba.njit(cache=True, inline="always")
def _normalise_and_sync_euler(state):
    qw, qx, qy, qz = state[QUAT], state[QUAT + 1], state[QUAT + 2], state[QUAT + 3]
    norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / norm, qx / norm, qy / norm, qz / norm
    state[QUAT], state[QUAT + 1], state[QUAT + 2], state[QUAT + 3] = qw, qx, qy, qz
    r00, _, _, r10, _, _, r20, r21, r22 = quaternion_rotation(qw, qx, qy, qz)
    state[3] = math.atan2(r21, r22)
    state[4] = math.asin(min(1.0, max(-1.0, -r20)))
    state[5] = math.atan2(r10, r00)


@numba.njit(cache=True, inline="always")
def allocate(command, out):
    """Thrust allocation with saturation: [surge, yaw, pitch] in [-1, 1] to the three
    actuator levels (left propeller, right propeller, water-jet pair), each clipped."""
    surge, yaw, pitch = command[0], command[1], command[2]
    out[0] = min(1.0, max(-1.0, surge - yaw))  # left (port) propeller
    out[1] = min(1.0, max(-1.0, surge + yaw))  # right (starboard) propeller
    out[2] = min(1.0, max(-1.0, pitch))


@numba.njit(cache=True)
def derivative(state, levels, coef, current_world, force_world, out):
    """Time derivative of the 12 rigid-body states of one robot (eqs. 1-3) under the
    actuator ``levels`` now; the actuator lag itself is integrated exactly elsewhere."""
    u, v, w = state[6], state[7], state[8]
    p, q, r = state[9], state[10], state[11]
    qw, qx, qy, qz = state[QUAT], state[QUAT + 1], state[QUAT + 2], state[QUAT + 3]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = quaternion_rotation(qw, qx, qy, qz)
    # kinematics, eq. (1)-(2): position rate = R nu_1; attitude rate as the quaternion
    # equivalent of eq. (2)'s lower block, q_dot = q (x) (0, omega) / 2
    out[0] = r00 * u + r01 * v + r02 * w
    out[1] = r10 * u + r11 * v + r12 * w
    out[2] = r20 * u + r21 * v + r22 * w
    # Euler angles are derived and the actuator lag has a closed form: not integrated
    out[3] = out[4] = out[5] = 0.0
    out[RIGID_SIZE] = out[RIGID_SIZE + 1] = out[RIGID_SIZE + 2] = 0.0
    out[QUAT] = 0.5 * (-qx * p - qy * q - qz * r)
    out[QUAT + 1] = 0.5 * (qw * p + qy * r - qz * q)
    out[QUAT + 2] = 0.5 * (qw * q - qx * r + qz * p)
    out[QUAT + 3] = 0.5 * (qw * r + qx * q - qy * p)

    # velocity relative to the water (current rotated into the body frame)
    ur = u - (r00 * current_world[0] + r10 * current_world[1]
              + r20 * current_world[2])
    vr = v - (r01 * current_world[0] + r11 * current_world[1]
              + r21 * current_world[2])
    wr = w - (r02 * current_world[0] + r12 * current_world[1]
              + r22 * current_world[2])
    speed_r = math.sqrt(ur * ur + vr * vr + wr * wr)
    lin = coef[C_LIN_DRAG]
    quad = coef[C_QUAD_DRAG] * speed_r  # isotropic quadratic drag of a sphere

    left, right, jets = levels[0], levels[1], levels[2]
    thrust_x = coef[C_SURGE_MAX] * (left + right)
    # restoring: net buoyancy along world z and the buoyancy couple (CB above CG)
    gx, gy, gz = r20, r21, r22  # world z axis in body coordinates
    nb = coef[C_NET_BUOYANCY]
    # external disturbance force w_e, world frame -> body frame
    fx = r00 * force_world[0] + r10 * force_world[1] + r20 * force_world[2]
    fy = r01 * force_world[0] + r11 * force_world[1] + r21 * force_world[2]
    fz = r02 * force_world[0] + r12 * force_world[1] + r22 * force_world[2]

    mass = coef[C_MASS]
    fx_tot = thrust_x + nb * gx + fx - (lin + quad) * ur
    fy_tot = nb * gy + fy - (lin + quad) * vr
    fz_tot = nb * gz + fz - (lin + quad) * wr
    # m_eff (v_dot + omega x v) = F
    out[6] = fx_tot / mass - (q * w - r * v)
    out[7] = fy_tot / mass - (r * u - p * w)
    out[8] = fz_tot / mass - (p * v - q * u)

    inertia = coef[C_INERTIA]
    rot_lin, rot_quad = coef[C_ROT_LIN], coef[C_ROT_QUAD]
    restoring = coef[C_RESTORING]
    yaw_moment = coef[C_SURGE_MAX] * coef[C_YAW_LEVER] * (right - left)
    pitch_moment = coef[C_PITCH_MAX] * jets
    # buoyancy couple r_B x (B g_body) with r_B = (0, 0, BG): (-gy, gx, 0) * B * BG
    out[9] = (-restoring * gy - (rot_lin + rot_quad * abs(p)) * p) / inertia
    out[10] = (pitch_moment + restoring * gx - (rot_lin + rot_quad * abs(q)) * q) / inertia
    out[10] += coef[C_G_Q]
    out[11] = (yaw_moment - (rot_lin + rot_quad * abs(r)) * r) / inertia + coef[C_G_R]



@numba.njit(cache=True, inline="always")
def _levels_at(state, levels_cmd, decay, out):
    for j in range(ACTUATOR_SIZE):
        out[j] = levels_cmd[j] + (state[RIGID_SIZE + j] - levels_cmd[j]) * decay


@numba.njit(cache=True, inline="always")
def _stage(state, k, h, tmp):
    """RK4 stage point (only the integrated entries: all that ``derivative`` reads)."""
    for j in range(3):
        tmp[j] = state[j] + h * k[j]
    for j in range(6, RIGID_SIZE):
        tmp[j] = state[j] + h * k[j]
    for j in range(QUAT, STATE_SIZE):
        tmp[j] = state[j] + h * k[j]


@numba.njit(cache=True)
def rk4_advance(state, levels_cmd, coef, current_world, force_world, dt_s, substeps, work):
    """Advance one robot by ``substeps`` classical RK4 steps of ``dt_s / substeps``.

    The first-order actuator lag has a closed form, l(t) = c + (l0 - c) exp(-t / tau),
    used at each RK4 stage time; RK4 integrates position, velocities and the attitude
    quaternion, whose time constants (> 0.3 s) are long against the 0.1 s control step.
    ``work`` is scratch space of shape (6, STATE_SIZE): the hot loop never allocates."""
    h = dt_s / substeps
    k1, k2, k3, k4, tmp, lv = work[0], work[1], work[2], work[3], work[4], work[5]
    tau = coef[C_THRUSTER_TAU]
    decay_half = math.exp(-0.5 * h / tau)
    decay_full = decay_half * decay_half
    for _ in range(substeps):
        _levels_at(state, levels_cmd, 1.0, lv)
        derivative(state, lv, coef, current_world, force_world, k1)
        _levels_at(state, levels_cmd, decay_half, lv)
        _stage(state, k1, 0.5 * h, tmp)
        derivative(tmp, lv, coef, current_world, force_world, k2)
        _stage(state, k2, 0.5 * h, tmp)
        derivative(tmp, lv, coef, current_world, force_world, k3)
        _levels_at(state, levels_cmd, decay_full, lv)
        _stage(state, k3, h, tmp)
        derivative(tmp, lv, coef, current_world, force_world, k4)
        for j in range(STATE_SIZE):  # derived Euler and actuator entries have k = 0
            state[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        for j in range(ACTUATOR_SIZE):
            state[RIGID_SIZE + j] = lv[j]
        _normalise_and_sync_euler(state)


def horizontal_plane_rates(params: SURParams, u, v, r, surge_force_n, yaw_moment_n_m, g_r=0.0):
    """Eq. (6): surge, sway and yaw accelerations of the decoupled horizontal model.

    The sign convention is thrust positive forward (the paper writes the thrust with the
    drag terms); the quadratic terms use u|u| as in the paper. Vectorised over arrays."""
    c = params.plane_model()
    u, v, r = np.asarray(u), np.asarray(v), np.asarray(r)
    u_dot = c["m22"] / c["m11"] * v * r - (c["X_u"] * u + c["X_uu"] * u * np.abs(u)) / c["m11"]
    u_dot = u_dot + surge_force_n / c["m11"]
    v_dot = -c["m11"] / c["m22"] * u * r - (c["Y_v"] * v + c["Y_vv"] * v * np.abs(v)) / c["m22"]
    r_dot = (c["m11"] - c["m22"]) / c["m33"] * u * v
    r_dot = r_dot - (c["N_r"] * r + c["N_rr"] * r * np.abs(r)) / c["m33"]
    r_dot = r_dot + yaw_moment_n_m / c["m33"] + g_r
    return u_dot, v_dot, r_dot


def vertical_plane_rates(params: SURParams, u, w, q, theta, surge_force_n, pitch_moment_n_m,
                         g_q=0.0):
    """Eq. (7): surge, heave and pitch accelerations of the decoupled vertical model.

    Adds the hydrostatic restoring moment -B*BG*sin(theta) that the paper folds into g_q.
    Positive theta is nose down (the robot dives when moving forward)."""
    c = params.plane_model()
    u, w, q = np.asarray(u), np.asarray(w), np.asarray(q)
    # omega x v in the x-z plane is (q w, 0, -q u): our form of the paper's u-w coupling
    u_dot = -w * q + (surge_force_n - c["X_u"] * u - c["X_uu"] * u * np.abs(u)) / c["m11"]
    w_dot = u * q - (c["Z_w"] * w + c["Z_ww"] * w * np.abs(w)) / c["m55"]
    q_dot = (pitch_moment_n_m - c["pitch_restoring_n_m"] * np.sin(theta)
             - c["M_q"] * q - c["M_qq"] * q * np.abs(q)) / c["m66"] + g_q
    return u_dot, w_dot, q_dot
