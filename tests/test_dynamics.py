"""Physics against analytic results: terminal speed, free decay, current drift, turn rate,
pitch equilibrium, actuator lag, integrator convergence and the plane models."""

import math

import numpy as np
import pytest

from sur_gym import dynamics
from sur_gym.parameters import DEFAULT_PARAMS as P

COEF = dynamics.coefficients(P)
ZERO3 = np.zeros(3)


def simulate(state, command, duration_s, current=ZERO3, force=ZERO3, dt=0.1, substeps=1,
             coef=COEF, record=False):
    state = np.array(state, dtype=float)
    work = np.empty((6, dynamics.STATE_SIZE))
    levels = np.empty(3)
    dynamics.allocate(np.asarray(command, float), levels)
    history = []
    for _ in range(int(round(duration_s / dt))):
        dynamics.rk4_advance(state, levels, coef, np.asarray(current, float),
                             np.asarray(force, float), dt, substeps, work)
        if record:
            history.append(state.copy())
    return (state, np.array(history)) if record else state


def rest_state(**kw):
    s = np.zeros(dynamics.STATE_SIZE)
    names = ["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]
    for k, v in kw.items():
        s[names.index(k)] = v
    dynamics.set_attitude(s, s[3], s[4], s[5])
    return s


def test_terminal_surge_speed_matches_thrust_drag_balance():
    surge = 0.6
    force_n = 2 * P.propeller_max_thrust_n * surge
    final = simulate(rest_state(z=-1.0), [surge, 0, 0], 60.0)
    expected = P.terminal_speed_m_s(force_n)
    # closed form of F = a u + b u^2
    a, b = P.linear_drag_n_s_m, P.quadratic_drag_n_s2_m2
    assert expected == pytest.approx((-a + math.sqrt(a * a + 4 * b * force_n)) / (2 * b))
    assert final[6] == pytest.approx(expected, rel=1e-6)
    assert abs(final[7]) < 1e-9 and abs(final[8]) < 1e-9 and abs(final[11]) < 1e-9
    assert 0.15 < expected < 0.3  # cruise range implied by the paper's Table 3


def test_free_decay_is_monotone_and_analytic():
    u0 = 0.3
    _, hist = simulate(rest_state(u=u0), [0, 0, 0], 20.0, record=True)
    u = hist[:, 6]
    assert np.all(np.diff(u) < 0) and np.all(u > 0)
    a, b, m = P.linear_drag_n_s_m, P.quadratic_drag_n_s2_m2, P.effective_mass_kg
    t = 0.1 * np.arange(1, len(u) + 1)
    e = np.exp(-a * t / m)
    analytic = a * u0 * e / (a + b * u0 * (1 - e))  # m u' = -a u - b u^2
    np.testing.assert_allclose(u, analytic, rtol=2e-5)


def test_pure_current_carries_the_robot_along():
    current = np.array([0.08, -0.05, 0.0])
    final, hist = simulate(rest_state(z=-1.0), [0, 0, 0], 120.0, current=current,
                           record=True)
    # no thrust: the ground velocity grows along the current toward the water velocity
    # (slowly at the end: quadratic drag alone closes the gap like 1/t)
    v = final[6:9]
    assert abs(v[0] * current[1] - v[1] * current[0]) < 1e-12
    assert 0 < np.linalg.norm(current - v) < 0.002
    # the relative speed decays like the free decay from |current|
    rel = np.linalg.norm(hist[:, 6:9] - current, axis=1)
    a, b, m = P.linear_drag_n_s_m, P.quadratic_drag_n_s2_m2, P.effective_mass_kg
    t = 0.1 * np.arange(1, len(rel) + 1)
    c0 = np.linalg.norm(current)
    e = np.exp(-a * t / m)
    np.testing.assert_allclose(rel, a * c0 * e / (a + b * c0 * (1 - e)), rtol=1e-4, atol=1e-9)
    # and the displacement approaches current * t minus the lag distance (positive)
    assert 0 < 120.0 * c0 - np.linalg.norm(final[0:2]) < 2.0


def test_steady_turn_rate_balances_yaw_moment_and_damping():
    yaw = 0.5
    moment = P.propeller_max_thrust_n * P.propeller_lever_arm_m * (2 * yaw)
    c, d = P.rotational_linear_damping_n_m_s, P.rotational_quadratic_damping_n_m_s2
    expected = (-c + math.sqrt(c * c + 4 * d * moment)) / (2 * d)
    final = simulate(rest_state(z=-1.0), [0, yaw, 0], 30.0)
    assert final[11] == pytest.approx(expected, rel=1e-6)
    assert final[11] > 0  # positive yaw command turns counter-clockwise seen from above


def test_pitch_command_settles_at_the_restoring_equilibrium():
    pitch = 0.5
    moment = P.max_pitch_moment_n_m * pitch
    _, hist = simulate(rest_state(z=-1.0), [0, 0, pitch], 400.0, record=True)
    expected = math.asin(moment / (P.weight_n * P.metacentric_height_m))
    # a lightly damped pendulum (only appendage drag damps pitch): it oscillates about the
    # equilibrium with a shrinking amplitude
    early, late = hist[:200, 4], hist[-200:, 4]
    assert np.ptp(late) < 0.2 * np.ptp(early)
    assert 0.5 * (late.max() + late.min()) == pytest.approx(expected, abs=2e-3)


def test_positive_pitch_dives_when_moving_forward():
    final = simulate(rest_state(z=-1.0), [0.8, 0, 0.6], 20.0)
    assert final[4] > 0.1 and final[2] < -1.3


def test_roll_disturbance_decays():
    _, hist = simulate(rest_state(z=-1.0, phi=0.3), [0, 0, 0], 120.0, record=True)
    peaks = np.abs(hist[:, 3])
    assert peaks[-200:].max() < 0.1 * 0.3
    # a damped oscillator: the envelope of successive maxima decreases
    maxima = [peaks[i] for i in range(1, len(peaks) - 1)
              if peaks[i] >= peaks[i - 1] and peaks[i] >= peaks[i + 1]]
    assert all(x > y for x, y in zip(maxima, maxima[1:]))


def test_actuator_lag_is_exact_first_order():
    state = rest_state(z=-1.0)
    final = simulate(state, [1.0, 0, 0], 0.1)
    expected = 1.0 - math.exp(-0.1 / P.thruster_time_constant_s)
    assert final[12] == pytest.approx(expected, abs=1e-15)
    assert final[13] == pytest.approx(expected, abs=1e-15)


def test_allocation_saturates_each_actuator():
    levels = np.empty(3)
    dynamics.allocate(np.array([0.9, 0.5, -3.0]), levels)
    np.testing.assert_allclose(levels, [0.4, 1.0, -1.0])


def test_one_rk4_step_per_control_step_is_converged():
    start = rest_state(z=-1.0, u=0.1)
    command = [0.8, 0.4, 0.3]
    coarse = simulate(start, command, 20.0, substeps=1)
    fine = simulate(start, command, 20.0, substeps=16)
    assert np.linalg.norm(coarse[0:3] - fine[0:3]) < 1e-3
    assert abs(coarse[5] - fine[5]) < 1e-3


def test_full_model_reduces_to_the_horizontal_plane_model():
    state = rest_state(z=-1.0, u=0.2, v=0.05, r=0.3, psi=0.4)
    levels = np.array([0.3, 0.7, 0.0])
    out = np.empty(dynamics.STATE_SIZE)
    dynamics.derivative(state, levels, COEF, ZERO3, ZERO3, out)
    surge_n = P.propeller_max_thrust_n * (levels[0] + levels[1])
    yaw_nm = P.propeller_max_thrust_n * P.propeller_lever_arm_m * (levels[1] - levels[0])
    u_dot, v_dot, r_dot = dynamics.horizontal_plane_rates(P, 0.2, 0.05, 0.3, surge_n, yaw_nm)
    # the full model's drag is isotropic |v_r| v_r; the plane model's is per axis u|u|
    speed = math.hypot(0.2, 0.05)
    b, m = P.quadratic_drag_n_s2_m2, P.effective_mass_kg
    assert out[6] == pytest.approx(u_dot + b * (0.2 * 0.2 - speed * 0.2) / m, rel=1e-9)
    assert out[7] == pytest.approx(v_dot + b * (0.05 * 0.05 - speed * 0.05) / m, rel=1e-9)
    assert out[11] == pytest.approx(r_dot, rel=1e-9)
    # kinematics eq. (4)
    assert out[0] == pytest.approx(0.2 * math.cos(0.4) - 0.05 * math.sin(0.4))
    assert out[1] == pytest.approx(0.2 * math.sin(0.4) + 0.05 * math.cos(0.4))


def test_full_model_reduces_to_the_vertical_plane_model():
    state = rest_state(z=-1.0, u=0.2, w=-0.03, q=0.1, theta=0.2)
    levels = np.array([0.5, 0.5, 0.4])
    out = np.empty(dynamics.STATE_SIZE)
    dynamics.derivative(state, levels, COEF, ZERO3, ZERO3, out)
    surge_n = P.propeller_max_thrust_n * 1.0
    pitch_nm = P.max_pitch_moment_n_m * 0.4
    u_dot, w_dot, q_dot = dynamics.vertical_plane_rates(P, 0.2, -0.03, 0.1, 0.2, surge_n,
                                                        pitch_nm)
    assert out[10] == pytest.approx(q_dot, rel=1e-9)
    speed = math.hypot(0.2, 0.03)
    b, m = P.quadratic_drag_n_s2_m2, P.effective_mass_kg
    assert out[6] == pytest.approx(u_dot + b * (0.2 * 0.2 - speed * 0.2) / m, rel=1e-9)
    assert out[8] == pytest.approx(w_dot + b * (-0.03 * 0.03 + speed * 0.03) / m, rel=1e-9)
    # eq. (9) sign: positive pitch and forward speed make z decrease (dive)
    assert out[2] < 0


def test_quaternion_attitude_matches_the_euler_rotation_of_eq2():
    state = np.zeros(dynamics.STATE_SIZE)
    for angles in [(0.1, -0.4, 2.0), (-1.0, 0.7, -3.0), (0.3, 0.2, 0.1)]:
        dynamics.set_attitude(state, *angles)
        q = state[dynamics.QUAT:dynamics.QUAT + 4]
        rot = np.array(dynamics.quaternion_rotation(*q)).reshape(3, 3)
        np.testing.assert_allclose(rot, dynamics.rotation_matrix(*angles), atol=1e-12)


def test_attitude_integration_follows_euler_rates_of_eq2():
    """Constant body rates: the integrated Euler angles obey eq. (2)'s lower block."""
    state = rest_state(z=-5.0, phi=0.2, theta=-0.3, psi=1.0, p=0.05, q=-0.04, r=0.1)
    coef = COEF.copy()
    coef[dynamics.C_INERTIA] = 1e12  # freeze the body rates
    coef[dynamics.C_RESTORING] = 0.0
    phi, theta, psi = 0.2, -0.3, 1.0
    p, q, r = 0.05, -0.04, 0.1
    h = 0.001
    for _ in range(2000):  # reference: the Euler-rate ODE with tiny explicit steps
        sf, cf, tt, ct = math.sin(phi), math.cos(phi), math.tan(theta), math.cos(theta)
        phi, theta, psi = (phi + h * (p + sf * tt * q + cf * tt * r),
                           theta + h * (cf * q - sf * r), psi + h * (sf * q + cf * r) / ct)
    final = simulate(state, [0, 0, 0], 2.0, coef=coef)
    np.testing.assert_allclose(final[3:6], [phi, theta, psi], atol=2e-4)


def test_rotation_matrix_is_orthonormal_and_matches_eq2():
    for angles in [(0.1, -0.4, 2.0), (-1.0, 0.7, -3.0), (0.0, 0.0, 0.0)]:
        rot = dynamics.rotation_matrix(*angles)
        np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(rot) == pytest.approx(1.0)
        phi, theta, psi = angles
        rz = np.array([[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0],
                       [0, 0, 1]])
        ry = np.array([[math.cos(theta), 0, math.sin(theta)], [0, 1, 0],
                       [-math.sin(theta), 0, math.cos(theta)]])
        rx = np.array([[1, 0, 0], [0, math.cos(phi), -math.sin(phi)],
                       [0, math.sin(phi), math.cos(phi)]])
        np.testing.assert_allclose(rot, rz @ ry @ rx, atol=1e-12)


def test_derived_parameters_follow_sphere_hydrodynamics():
    assert P.frontal_area_m2 == pytest.approx(math.pi * 0.27**2)
    assert P.quadratic_drag_n_s2_m2 == pytest.approx(0.5 * 1000 * 0.5 * math.pi * 0.27**2)
    assert P.added_mass_kg == pytest.approx(0.5 * 1000 * 7.9 / 1000)
    assert P.full_sphere_volume_m3 * 1000 == pytest.approx(82.45, abs=0.05)
