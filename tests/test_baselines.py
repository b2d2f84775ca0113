"""Classical baselines: stability condition, convergence, smoothness, success, bad input."""

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import baselines
import sur_gym  # noqa: F401  (registers the ids)
from baselines.aco import ACOConfig, Grid, StaticMap, plan_aco
from baselines.base import ObservationLayoutError
from baselines.fuzzy import MamdaniSystem, five_terms
from baselines.plane import PlaneModel
from baselines.smc_apf import (
    SlidingGains,
    SMCAPFConfig,
    SMCAPFPolicy,
    gains_positive_definite,
    q_matrix,
    sliding_acceleration,
)
from eval.rollout import run_episodes
from sur_gym.dynamics import horizontal_plane_rates
from sur_gym.parameters import DEFAULT_PARAMS
from sur_gym.scenarios import load_scenario

ENV_ID = "SUR-Obstacles-v0"
POLICIES = ("smc-apf", "pid", "fc", "aco")


def test_import_registers_all_baselines():
    assert set(POLICIES) <= set(baselines.known_policies())


@pytest.mark.parametrize("channel", ["heading", "pitch"])
def test_default_gains_satisfy_the_positive_definiteness_condition(channel):
    g = getattr(SMCAPFConfig(), channel)
    assert gains_positive_definite(g)
    q = q_matrix(g)
    # eq. (30): |Q| = h1 (k2 + k3) - 1/4 with c1 = k3
    assert np.isclose(np.linalg.det(q), g.h1 * (g.k2 + g.k3) - 0.25)
    assert np.all(np.linalg.eigvalsh(q) > 0)


def test_positive_definiteness_check_rejects_bad_gains():
    assert not gains_positive_definite(SlidingGains(k2=0.05, k3=0.05, h1=1.0, eps1=0.1,
                                                    boundary=0.1))
    assert not gains_positive_definite(SlidingGains(k2=1.0, k3=1.0, h1=-1.0, eps1=0.1,
                                                    boundary=0.1))


def test_sliding_mode_heading_converges_on_the_plane_model_from_90_degrees():
    """Eq. (6) integrated with 10 ms steps; the yaw moment saturates at the actuator limit
    left by the surge command (0.5)."""
    g = SMCAPFConfig().heading
    plane = PlaneModel.from_params(DEFAULT_PARAMS)
    u, v, r, psi = 0.2, 0.0, 0.0, np.pi / 2
    surge = plane.cruise_command(np.array(0.2))
    dt = 0.01
    for _ in range(int(20.0 / dt)):
        accel, _ = sliding_acceleration(np.array(psi), np.array(r), np.array(0.0), g)
        yaw = np.clip(plane.yaw_command(accel, np.array(r), np.array(u), np.array(v)),
                      -(1 - surge), 1 - surge)
        ud, vd, rd = horizontal_plane_rates(DEFAULT_PARAMS, u, v, r,
                                            plane.max_surge_n * surge,
                                            plane.max_yaw_n_m * float(yaw))
        u, v, r = u + dt * float(ud), v + dt * float(vd), r + dt * float(rd)
        psi += dt * r
    assert abs(psi) < np.radians(0.5)
    assert abs(r) < 0.01


def test_smc_apf_commands_do_not_chatter_under_disturbance():
    env = gym.make(ENV_ID, scenario="case1_tracking")  # current + force noise + uncertainty
    policy = baselines.make_policy("smc-apf")
    obs, info = env.reset(seed=0)
    policy.reset(obs[None], [info], [env.unwrapped.scenario])
    commands = []
    for _ in range(300):
        action = policy.act(obs[None])[0]
        commands.append(action)
        obs, *_ = env.step(action)
    rate = np.abs(np.diff(np.array(commands), axis=0))
    assert rate.mean() < 0.05  # mean |delta command| per step
    assert np.percentile(rate, 99) < 0.5


@pytest.mark.parametrize("name", ["smc-apf", "pid", "aco"])
def test_the_baselines_pass_table3_and_its_mirror_image(name):
    """table3 and its mirror image, 3 dev seeds each. FC is not held to it: without a
    side preference it fails both images more often than not (docs/baselines.md); its
    lack of a preference is tested in tests/test_mirror_parity.py."""
    from sur_gym.scenarios.variants import mirrored

    table3 = load_scenario("table3")
    results = [r for s in (table3, mirrored(table3))
               for r in run_episodes(baselines.make_policy(name), s, [90000, 90001, 90002])]
    assert all(r["metrics"]["success"] for r in results), \
        [r["metrics"]["success"] for r in results]


def test_smc_apf_passes_table3_on_its_open_side_in_a_cross_current():
    """The mirror image of table3 in dev currents of 4 and 8 cm/s towards the near wall's
    diagonal: drifted off the post's echo arc, SMC-APF chose the wall side on the arc's
    near end and hit the wall in every episode before the side rule weighed the whole arc
    (``SideConfig.whole_echo``)."""
    from sur_gym.scenarios.variants import mirrored, with_current

    base = mirrored(load_scenario("table3"))
    results = [r for speed in (0.04, 0.08)
               for r in run_episodes(baselines.make_policy("smc-apf"),
                                     with_current(base, speed, 225), [90000, 90001])]
    assert all(r["metrics"]["success"] for r in results), \
        [r["metrics"]["success"] for r in results]


def test_unknown_policy_name_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown policy 'lqr'") as err:
        baselines.make_policy("lqr")
    for name in POLICIES:
        assert name in str(err.value)


@pytest.mark.parametrize("name", POLICIES)
def test_wrong_observation_layout_is_a_clear_error(name):
    policy = baselines.make_policy(name)
    scen = load_scenario("table3")
    with pytest.raises(ObservationLayoutError, match="expected"):
        policy.reset(np.zeros((2, 27)), None, [scen, scen])
    with pytest.raises(ObservationLayoutError, match="layout"):
        policy.act(np.zeros((1, 31)))


def _vector_obs(n, seeds, scenario="table3"):
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                        scenario=scenario)
    obs, infos = venv.reset(seed=seeds)
    rows = [{"position": infos["position"][i]} for i in range(n)]
    return venv, obs, rows, list(venv.unwrapped.world.scenarios)


@pytest.mark.parametrize("name", POLICIES)
def test_reset_with_a_mask_resets_only_those_robots(name):
    venv, obs, rows, scenes = _vector_obs(2, [0, 1])
    policy = baselines.make_policy(name)
    policy.reset(obs, rows, scenes)
    for _ in range(15):
        obs, *_ = venv.step(policy.act(obs))
    venv.close()
    before = {k: np.array(v, copy=True) for k, v in _state(policy).items()}
    assert before["memory"][1].any()  # robot 1 has seen the pole
    policy.reset(obs, rows, scenes, mask=np.array([True, False]))
    after = _state(policy)
    for key in before:
        np.testing.assert_array_equal(after[key][1], before[key][1], err_msg=key)
    assert not after["memory"][0].any()
    assert after["ilos"][0].sum() == 0.0


def _state(policy):
    state = {"memory": policy.memory.valid, "ilos": policy.ilos,
             "side": policy.sides.side, "scan": policy.sides.scan_phase,
             "mode": policy.encounter.mode, "rate": policy.encounter.rate}
    if hasattr(policy, "psi_ref"):
        state["psi_ref"] = policy.psi_ref.x
    if hasattr(policy, "integrals"):
        state["integrals"] = policy.integrals
    if hasattr(policy, "plans"):
        state["plans"] = policy.plans
        state["tracker_integrals"] = policy.tracker.integrals
    return state


def test_aco_plan_clears_the_inflated_static_map():
    scen = load_scenario("table3")
    cfg = ACOConfig()
    smap = StaticMap.from_scenario(scen)
    ref = scen.path_array()
    grid = Grid(smap, ref, cfg)
    plan = plan_aco(grid, ref[0], ref[-1], ref, cfg, np.random.default_rng(0))
    assert plan is not None
    np.testing.assert_allclose(plan[0], ref[0])
    np.testing.assert_allclose(plan[-1], ref[-1])
    for a, b in zip(plan[:-1], plan[1:]):
        assert grid.line_free(a, b)
    # it goes round the pole on the +y side (the wall is on the other)
    assert plan[:, 1].max() > 0.52 + 0.05 + 0.27


def test_aco_needs_the_scenarios_at_reset():
    policy = baselines.make_policy("aco")
    env = gym.make(ENV_ID, scenario="table3")
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="scenario"):
        policy.reset(obs[None])


def test_fuzzy_engine_matches_a_hand_computed_rule_base():
    terms = five_terms(1.0)
    system = MamdaniSystem({"e": terms}, five_terms(1.0),
                           [("NB", "PB"), ("NS", "PS"), ("Z", "Z"), ("PS", "NS"), ("PB", "NB")],
                           (-1.0, 1.0), resolution=201)
    out = system.evaluate(e=np.array([-1.0, 0.0, 0.5, 2.0]))
    assert out[0] > 0.6 and abs(out[1]) < 1e-9 and np.isclose(out[2], -0.5, atol=0.02)
    assert out[3] < -0.6
    with pytest.raises(ValueError, match="unknown term"):
        MamdaniSystem({"e": terms}, five_terms(1.0), [("XX", "Z")], (-1.0, 1.0))


def test_policies_are_configurable_dataclasses():
    cfg = dataclasses.replace(SMCAPFConfig(), cruise_speed_mps=0.15)
    policy = baselines.make_policy("smc-apf", config=cfg)
    assert policy.cfg.cruise_speed_mps == 0.15


def _straight_run(obstacle: dict, config: SMCAPFConfig | None = None) -> dict:
    """One SMC-APF episode (default config unless ``config``) along a straight 1 m deep
    path over or past ``obstacle``; the highest hull centre, the vertical modes used and
    the outcome."""
    scenario = {
        "schema": "sur-scenario/1", "name": "vertical_probe", "bounds": {"type": "open_water"},
        "robots": [{"name": "sur0", "path_m": [[0.0, 0.0, -1.0], [6.0, 0.0, -1.0]]}],
        "obstacles": [obstacle], "time_limit_s": 120.0,
    }
    env = gym.make(ENV_ID, scenario=scenario)
    policy = baselines.make_policy("smc-apf", config=config or SMCAPFConfig())
    obs, info = env.reset(seed=0)
    policy.reset(obs[None], [info])
    top_z, modes, done = -np.inf, set(), False
    while not done:
        obs, _, term, trunc, info = env.step(policy.act(obs[None])[0])
        top_z = max(top_z, info["position"][2])
        modes.add(int(policy.vertical.mode[0]))
        done = term or trunc
    return {"top_z": top_z, "modes": modes, "reached": info["reached"],
            "collision": info["collision"]}


def test_smc_apf_climbs_over_a_low_block_and_goes_round_a_tall_post():
    """Paper Sect. 4.2.2: S1 is avoided in the vertical plane. A 1.2 m wide block whose top
    is 0.1 m below the path (the hull would hit it) must be flown over, with the hull
    bottom above the top; a post of the same width up to the surface cannot be, and the
    look-up probe must send the robot round it (it never climbs over)."""
    from baselines.vertical import OVER

    block = _straight_run({"type": "cylinder", "name": "block", "center_m": [3.0, 0.0, -2.05],
                           "radius_m": 0.6, "height_m": 1.9})  # top at z = -1.1
    assert block["reached"] and not block["collision"]
    assert OVER in block["modes"]
    assert block["top_z"] - 0.27 > -1.1  # the hull bottom cleared the top
    post = _straight_run({"type": "cylinder", "name": "post", "center_m": [3.0, 0.0, -1.5],
                          "radius_m": 0.6, "height_m": 3.0})  # z -3.0 .. 0.0
    assert post["reached"] and not post["collision"]
    assert OVER not in post["modes"]


def test_smc_apf_probes_a_low_block_seen_first_from_near_after_its_look():
    """A low block whose edge is 1.55 m from the start is seen at once; the look at it
    (static or moving?) ends nearer than the probe's usual 1.2 m and R_s. The probe
    straight after the look (``after_look_range_m``) must still find it low and fly
    over; without it the robot never probes and grazes the block's top going round."""
    from baselines.vertical import OVER

    block = {"type": "cylinder", "name": "block", "center_m": [2.05, 0.1, -2.05],
             "radius_m": 0.5, "height_m": 1.9}  # top at z = -1.1, under the hull
    over = _straight_run(block)
    assert over["reached"] and not over["collision"] and OVER in over["modes"]
    assert over["top_z"] - 0.27 > -1.1  # the hull bottom cleared the top
    cfg = SMCAPFConfig()
    never = dataclasses.replace(cfg, avoidance=dataclasses.replace(
        cfg.avoidance, vertical=dataclasses.replace(cfg.avoidance.vertical,
                                                    after_look_range_m=None)))
    assert OVER not in _straight_run(block, never)["modes"]


def test_the_look_round_turns_first_to_the_drift_side_else_away_from_the_point():
    """Four robots with a tie between the sides start a look round. Port first always
    ("port", the old order) is a side preference: a mirror image scans the other side
    first. With "drift" the first sweep turns to the side the disturbance pushes the
    robot to, else away from the blocking point (rule 5's side), so that the mirror
    image of every input (both sides negated) gets the mirror image of the scan."""
    from baselines.avoidance import SideChooser, SideConfig

    drift = np.array([1.0, -1.0, 0.0, 0.0])
    away = np.array([-1.0, 1.0, 1.0, -1.0])

    def first_sweep(order: str, drift_side, away_side) -> np.ndarray:
        sides = SideChooser(SideConfig(scan_first=order))
        sides.resize(4)
        tie = np.full(4, 0.5)
        chosen = sides.choose(tie, tie, np.zeros((4, 2), dtype=bool), np.zeros(4),
                              away_side, np.zeros(4), np.ones(4, dtype=bool),
                              np.zeros(4, dtype=bool), np.zeros(4, dtype=bool),
                              drift_side=drift_side)
        assert (chosen == 0).all() and sides.scanning.all()  # looking round, no side yet
        return sides.scan_heading()

    scan = SideConfig().scan_rad
    np.testing.assert_allclose(first_sweep("port", drift, away), [scan] * 4)
    np.testing.assert_allclose(first_sweep("drift", drift, away), [scan, -scan, scan, -scan])
    np.testing.assert_allclose(first_sweep("drift", -drift, -away), [-scan, scan, -scan, scan])
    np.testing.assert_allclose(first_sweep("away", drift, away), [-scan, scan, scan, -scan])
    with pytest.raises(ValueError, match="scan_first"):
        SideConfig(scan_first="starboard")


def test_a_head_on_first_echo_gives_no_side_by_the_order_of_its_stored_points():
    """table3: the post dead ahead of the start. Its first echo is stored as an arc
    symmetric about the course, and the point the side rules read was the arc's end
    stored first, its starboard end: "away" then said port on every seed, and on the
    mirror image too. Seen by the arc's centre, the tie is the sensor noise's coin."""
    from baselines.base import make_configured

    def first_sweeps(config: dict) -> set[float]:
        scenario, out = load_scenario("table3"), set()
        for seed in range(90000, 90012):
            policy = make_configured("pid", config)
            env = gym.make(ENV_ID, scenario=scenario)
            obs, info = env.reset(seed=seed)
            policy.reset(obs[None], [info], [scenario])
            for _ in range(50):
                obs = env.step(policy.act(obs[None])[0])[0]
                if policy.sides.scanning[0]:
                    break
            assert policy.sides.scanning[0]
            out.add(float(policy.sides.first_sweep[0]))
        return out

    assert first_sweeps({"avoidance.side.echo_centre": False}) == {1.0}  # port, always
    assert first_sweeps({}) == {1.0, -1.0}


def test_past_lane_marks_points_beyond_a_passed_movers_lane_only_while_crossing_it():
    """Encounter.past_lane: True only for robots in a hurry (crossing the lane of a mover
    just let pass) whose point lies lane_depth_m or more past the place the mover was
    seen, along the route; never with the rule off."""
    from baselines.avoidance import Encounter, EncounterConfig

    enc = Encounter(EncounterConfig(lane_depth_m=0.5))
    enc.resize(4)
    enc.anchor[:] = [2.0, 0.7, -0.4]
    enc.hurry[:] = [True, True, True, False]
    direction = np.tile([1.0, 0.0, 0.0], (4, 1))
    points = np.array([[2.9, 0.7, -0.4],   # a post 0.9 m past the lane: beyond it
                       [2.2, 1.2, -0.4],   # 0.2 m past: the thing let pass
                       [1.0, 0.7, -0.4],   # behind the robot's crossing
                       [2.9, 0.7, -0.4]])  # beyond, but not crossing
    np.testing.assert_array_equal(enc.past_lane(points, direction), [True, False, False, False])
    off = Encounter(EncounterConfig(lane_depth_m=0.0))
    off.resize(4)
    off.hurry[:] = True
    assert not off.past_lane(points, direction).any()


def _vertical_variant(**fields) -> SMCAPFConfig:
    """SMC-APF's default config with fields of its vertical avoidance changed."""
    cfg = SMCAPFConfig()
    return dataclasses.replace(cfg, avoidance=dataclasses.replace(
        cfg.avoidance, vertical=dataclasses.replace(cfg.avoidance.vertical, **fields)))


def _outcomes(scenario, configs, seeds, env_id: str = "SUR-Obstacles-v2"
              ) -> list[tuple[bool, bool]]:
    """(reached, collision) of one SMC-APF episode per config and seed."""
    out = []
    for config in configs:
        policy = SMCAPFPolicy(config)
        env = gym.make(env_id, scenario=scenario)
        for seed in seeds:
            obs, _ = env.reset(seed=seed)
            policy.reset(obs[None])
            while True:
                obs, _, terminated, truncated, info = env.step(policy.act(obs[None])[0])
                if terminated or truncated:
                    out.append((info["reached"], info["collision"]))
                    break
    return out


def test_smc_apf_crosses_a_shuttles_lane_without_lingering_beside_the_next_post():
    """A dev layout (pool_obstacles perturbed with seed 500017, not a leaderboard or test
    layout): the first post stands 0.9 m past the shuttle's lane. Having let the shuttle
    pass, the robot must not turn round the post at half speed inside the lane, where the
    shuttle meets it on its way back: with the lane depth it reaches the target, without
    it (lane_depth_m 0) the shuttle hits it, in the same episode."""
    from sur_gym.scenarios.variants import perturbed

    scenario = perturbed(load_scenario("pool_obstacles"), 500017)
    cfg = SMCAPFConfig()
    off = dataclasses.replace(cfg, avoidance=dataclasses.replace(
        cfg.avoidance, encounter=dataclasses.replace(cfg.avoidance.encounter,
                                                     lane_depth_m=0.0)))
    outcomes = _outcomes(scenario, (cfg, off), [90000], env_id="SUR-Obstacles-v1")
    assert outcomes == [(True, False), (False, True)]


def test_smc_apf_waiting_for_a_mover_in_a_cross_current_keeps_off_the_pool_wall():
    """A dev condition (pool_obstacles mirrored, in a 0.08 m/s current towards 135 deg:
    across the first leg, towards the near wall; no leaderboard or test layout): the shuttle
    is seen at the start and let pass, and the hull, which thrusts only along its held
    heading, drifts sideways meanwhile. With the drift guard (the held heading turned back
    towards the place the wait began, hold_drift_band_m) it reaches the target in both
    episodes; without it (0) it is carried into the wall within 11 s."""
    from sur_gym.scenarios.variants import mirrored, with_current

    scenario = with_current(mirrored(load_scenario("pool_obstacles")), 0.08, 135.0)
    outcomes = []
    for band in (SMCAPFConfig().hold_drift_band_m, 0.0):
        policy = SMCAPFPolicy(dataclasses.replace(SMCAPFConfig(), hold_drift_band_m=band))
        env = gym.make("SUR-Obstacles-v2", scenario=scenario)
        for seed in (90000, 90001):
            obs, _ = env.reset(seed=seed)
            policy.reset(obs[None])
            while True:
                obs, _, terminated, truncated, info = env.step(policy.act(obs[None])[0])
                if terminated or truncated:
                    outcomes.append((band > 0, info["reached"], info["collision"],
                                     info["time_s"] < 11.0))
                    break
    assert outcomes == [(True, True, False, False)] * 2 + [(False, False, True, True)] * 2


def test_below_range_judges_an_echo_lost_over_a_block_by_its_last_reading():
    """Over a low block the map must not store echoes that may come from its top. An echo
    lost this step is stored at the cone's trailing edge from the *last* reading, so that
    reading decides: 1.0 m ahead, 0.15 m above the top, with a level nose (cone half-angle
    22.5 deg), the lower edge reaches the top from 0.15 / sin(22.5 deg) = 0.39 m on, so the
    threshold is 0.39 m. Judged by the current reading (no echo: the point 4.5 m out, far
    from the probed edge) there was none (inf), and the top edge became a post."""
    from types import SimpleNamespace

    from baselines.vertical import OVER, VerticalAvoidance, VerticalConfig

    for edge_from_last, expect in ((True, 0.15 / np.sin(np.radians(22.5))), (False, np.inf)):
        vertical = VerticalAvoidance({"half_angle": np.radians(22.5), "max_range": 4.5},
                                     VerticalConfig(edge_from_last=edge_from_last), 0.3)
        vertical.resize(1)
        vertical.mode[:] = OVER
        vertical.z_top[:] = -1.1
        vertical.edge[:] = [1.0, 0.0]
        dec = SimpleNamespace(theta=np.zeros(1), pos=np.array([[0.0, 0.0, -0.95]]),
                              ranges_m=np.array([[4.5]]), rot=np.eye(3)[None])
        mount = np.array([[0.0, 0.0, -0.95]])
        got = vertical.below_range(dec, mount, last_m=np.array([1.0]))
        np.testing.assert_allclose(got, [expect])


def test_smc_apf_over_a_block_does_not_swerve_round_its_top_edge():
    """A dev episode (case2_static's mirror image, seed 91320; no leaderboard or test
    layout): the robot flies over S1, the low block under the path, and turns while an
    echo of its top edge is lost. With ``edge_from_last`` that echo is known to come from
    below and it reaches the target; without it the edge is stored as a post at beam
    height, the robot swerves round it over the top, circles and hits the block."""
    from sur_gym.scenarios.variants import mirrored

    scenario = mirrored(load_scenario("case2_static"))
    configs = (SMCAPFConfig(), _vertical_variant(edge_from_last=False))
    assert _outcomes(scenario, configs, [91320]) == [(True, False), (False, True)]


def test_smc_apf_climbs_over_a_block_at_speed_in_a_following_current():
    """A dev condition (case2_static's mirror image in a 0.08 m/s current along its first
    leg; no leaderboard or test layout): slowing down while still below the climb height
    leaves the hull, which climbs only by thrusting along its pitched nose, no thrust to
    climb with, and the current carries it into S1's edge within 16 s. Without the slowing
    in a following current (``follow_push_mps2``) it clears S1 in both episodes."""
    from sur_gym.scenarios.variants import mirrored, with_current

    scenario = with_current(mirrored(load_scenario("case2_static")), 0.08, 45.0)
    configs = (SMCAPFConfig(), _vertical_variant(follow_push_mps2=None))
    outcomes = _outcomes(scenario, configs, [90001, 90002])
    assert outcomes == [(True, False)] * 2 + [(False, True)] * 2


def _first_verdicts(scenario, config: SMCAPFConfig, seeds) -> list[tuple[bool, float]]:
    """Per episode: did the encounter ever let the obstacle pass as a mover (YIELD), and
    the line-of-sight rate it measured for it (m/s, + receding)."""
    from baselines.avoidance import YIELD

    out = []
    for seed in seeds:
        policy = SMCAPFPolicy(config)
        env = gym.make("SUR-Obstacles-v2", scenario=scenario)
        obs, info = env.reset(seed=seed)
        policy.reset(obs[None], [info])
        yielded, rate = False, 0.0
        while True:
            obs, _, terminated, truncated, info = env.step(policy.act(obs[None])[0])
            if policy.encounter.mode[0] == YIELD and not yielded:
                yielded, rate = True, float(policy.encounter.rate[0])
            if terminated or truncated:
                break
        out.append((yielded, rate))
    return out


def test_smc_apf_does_not_read_an_off_axis_post_as_receding_while_a_current_drifts_it():
    """A static post 17 degrees to starboard of the heading (inside the 22.5-degree half
    cone) and a 0.05 m/s current to port: while the robot looks at the post it drifts
    away from it, and the echo, placed on the beam's axis by the prediction, seems to
    recede (+0.04 m/s) until the post leaves the cone's edge. With the threshold raised by
    the cross-drift share the look calls it static; without (0) it is let pass as a mover
    moving away, and its stored points are then forgotten."""
    from sur_gym.scenarios import validate_scenario_dict

    scenario = validate_scenario_dict({
        "schema": "sur-scenario/1", "name": "off_axis_post", "bounds": {"type": "open_water"},
        "robots": [{"name": "sur0", "path_m": [[0, 0, -1], [6, 0, -1]]}],
        "obstacles": [{"type": "cylinder", "name": "P", "center_m": [2.2, -0.6, -1.5],
                       "radius_m": 0.1, "height_m": 3.0}],
        "disturbance": {"current": {"speed_mps": 0.05, "direction_rad": math.pi / 2}},
        "time_limit_s": 60.0})
    cfg = SMCAPFConfig()
    assert cfg.avoidance.encounter.cross_drift_share > 0
    off = dataclasses.replace(cfg, avoidance=dataclasses.replace(
        cfg.avoidance, encounter=dataclasses.replace(cfg.avoidance.encounter,
                                                     cross_drift_share=0.0)))
    seeds = (90000, 90001)
    assert [y for y, _ in _first_verdicts(scenario, cfg, seeds)] == [False, False]
    without = _first_verdicts(scenario, off, seeds)
    assert all(y and rate > off.avoidance.encounter.recede_mps for y, rate in without)
