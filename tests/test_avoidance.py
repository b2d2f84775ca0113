"""The shared avoidance layer: side choice without a default, the APF of eq. (37), the
moving-obstacle law of eqs. (31)-(35), the sonar map, the paper-only policy and the dev set."""

import numpy as np
import pytest

import baselines
from baselines.avoidance import (
    SideChooser,
    SideConfig,
    apf_repulsion,
    closed_sides,
    echo_centre,
    echo_turns,
    tangent_deflection,
)
from baselines.common import sensor_geometry
from baselines.sonar_memory import MemoryConfig, SonarMemory
from sur_gym.sensor import SensorConfig


def _choose(chooser, d_left, d_right, path_side=0.0, away=1.0, closed=(False, False),
            may_scan=False, wait=False, far_echo=False, psi=0.0):
    n = 1
    return chooser.choose(np.array([d_left]), np.array([d_right]),
                          np.array([closed], dtype=bool).reshape(n, 2),
                          np.array([path_side]), np.array([away]), np.array([psi]),
                          np.array([may_scan]), np.array([wait]), np.array([far_echo]))[0]


def _chooser(**kw):
    c = SideChooser(SideConfig(**kw))
    c.resize(1)
    return c


@pytest.mark.parametrize("args", [
    dict(d_left=0.3, d_right=1.5),  # free space: clearly less turn to port
    dict(d_left=0.5, d_right=0.6, path_side=1.0),  # a tie: the target / path side
    dict(d_left=0.5, d_right=0.6),  # no path side: the smaller turn
    dict(d_left=0.5, d_right=0.5, away=1.0),  # an exact tie: away from the point
])
def test_the_side_choice_mirrors_with_the_layout(args):
    """Every rule is symmetric: the mirror image of the inputs gives the other side, so
    no side is preferred by default."""
    side = _choose(_chooser(scan_rad=0.0), **args)
    mirror = dict(args, d_left=args["d_right"], d_right=args["d_left"],
                  path_side=-args.get("path_side", 0.0), away=-args.get("away", 1.0))
    assert side in (1.0, -1.0)
    assert _choose(_chooser(scan_rad=0.0), **mirror) == -side


def test_an_undecided_side_looks_round_first_and_then_takes_the_open_side():
    chooser = _chooser()
    # the map does not decide: a scan starts (no side yet), port sweep first
    assert _choose(chooser, 0.5, 0.5, may_scan=True) == 0.0
    assert chooser.scanning[0] and chooser.scan_heading()[0] == pytest.approx(1.4)
    psi = 0.0
    for _ in range(200):  # sweep: room seen to starboard only (a wall close to port)
        target = chooser.scan_heading()[0] if chooser.scanning[0] else psi
        psi += np.clip(target - psi, -0.08, 0.08)
        side = _choose(chooser, 0.5, 0.5, psi=psi, far_echo=psi < -0.9)
        if not chooser.scanning[0]:
            break
    assert chooser.scanned[0] and side == -1.0
    # a side closed by the map (after the scan) is not taken either
    closed = _chooser()
    closed.scanned[0] = True
    assert _choose(closed, 0.5, 0.7, closed=(True, False)) == -1.0


def test_a_robot_that_may_not_scan_chooses_at_once_unless_it_waits_anyway():
    assert _choose(_chooser(), 0.5, 0.5, path_side=1.0) == 1.0  # in a mover's lane
    assert _choose(_chooser(), 0.5, 0.5, path_side=1.0, wait=True) == 0.0  # looking


def test_closed_sides_sees_a_wall_beside_the_obstacle():
    # course +x; the obstacle point 1 m ahead; a wall point 0.6 m to starboard of it
    rel = np.array([[[1.0, 0.0, 0.0], [1.1, -0.6, 0.0], [0.9, 0.2, 0.0]]])
    valid = np.ones((1, 3), dtype=bool)
    out = closed_sides(rel, valid, rel[:, 0], np.array([0.0]), 0.35, 0.9, 1.2, 0.45)
    assert out.tolist() == [[False, True]]  # the point at +0.2 is the obstacle itself


def test_the_side_rules_read_the_blocking_point_not_a_nearer_wall_beside():
    # course +x; a wall point 0.5 m to starboard (nearest, but not in the way), a post
    # 0.85 m ahead and 0.3 m to port (its tangent cone holds the course)
    rel = np.array([[[0.0, -0.5, 0.0], [0.8, 0.3, 0.0]]])
    valid = np.ones((1, 2), dtype=bool)
    course = np.array([0.0])
    block = tangent_deflection(course, rel, valid, 0.45, 1.1, 0.45)[2]
    assert block.tolist() == [1]
    # seen from the post, the wall closes starboard; seen from the wall, the post would
    # "close" port, which mirrored the choice into the wall on the mirror image
    assert closed_sides(rel, valid, rel[:, block[0]], course, 0.35, 0.9, 1.2, 0.45).tolist() == [
        [False, True]]
    assert closed_sides(rel, valid, rel[:, 0], course, 0.35, 0.9, 1.2, 0.45).tolist() == [
        [True, False]]
    # nothing in the way: none (the controllers fall back to the nearest point)
    assert tangent_deflection(np.array([np.pi]), rel, valid, 0.45, 1.1, 0.45)[2].tolist() == [-1]


def test_a_side_is_chosen_on_the_whole_arc_of_an_echo_not_on_its_near_end():
    """One echo's arc across the cone, 1.0-1.2 m away and symmetric about the course, seen
    from a robot that has drifted to port of where it was stored: only its port end lies
    within R_s = 1.1 m. Within R_s alone starboard reads as clearly the smaller turn;
    with the whole arc it is a tie (the side rules then look round). A wall point of
    another echo does not count."""
    arc = [(1.2, -0.36), (1.17, -0.18), (1.13, 0.0), (1.11, 0.18), (1.0, 0.36)]
    rel = np.array([[[x, y, 0.0] for x, y in arc] + [[1.3, -0.8, 0.0]]])
    valid = np.ones((1, 6), dtype=bool)
    group = np.array([[4, 4, 4, 4, 4, 9]])
    course = np.array([0.0])
    d_left, d_right, block = tangent_deflection(course, rel, valid, 0.45, 1.1, 0.45)
    assert block.tolist() == [4]  # the port end
    tie = SideConfig().tie_rad
    assert d_left[0] - d_right[0] > tie  # the near end alone: "clearly" starboard
    left, right = echo_turns(course, rel, valid, group, block, 0.45, 1.1, 4.0, 0.45)
    assert abs(left[0] - right[0]) < tie
    assert right[0] > d_right[0] + 0.3  # the arc's starboard half now counts
    wall_too = tangent_deflection(course, rel, valid, 0.45, 4.0, 0.45)[1]
    assert wall_too[0] > right[0]  # the wall point (group 9) is not part of the echo


def test_apf_repulsion_is_eq_37_as_an_acceleration():
    gamma, r_s = 0.01, 1.1
    rel = np.array([[0.45, 0.0, 0.0], [0.0, -0.8, 0.0], [1.2, 0.0, 0.0]])  # p_o - p
    dist = np.linalg.norm(rel, axis=1)
    a = apf_repulsion(rel, dist, gamma, r_s, 10.0)
    # away from the point, gamma (R_s^2 - D^2) / D^5, zero beyond R_s
    np.testing.assert_allclose(a[0], [-gamma * (r_s**2 - 0.45**2) / 0.45**5, 0, 0])
    assert a[1, 1] > 0 and a[1, 0] == 0.0
    assert not a[2].any()
    assert np.linalg.norm(apf_repulsion(rel[:1] * 0.2, dist[:1] * 0.2, gamma, r_s, 1.0)) \
        == pytest.approx(1.0)  # bounded


def test_the_moving_obstacle_law_holds_the_range_at_r_o():
    """Eqs. (34)-(35): the robot's speed along the line of sight is the obstacle's own
    (its range rate) plus (u_dMO / D)(D - R_o)."""
    policy = baselines.make_policy("smc-apf")
    av = policy.avoidance
    policy._resize(3)
    policy.encounter.r_last[:] = [av.hold_range_m + 0.5, av.hold_range_m, 0.5]
    policy.encounter.rate[:] = [0.0, 0.0, -0.02]  # the third one comes closer
    from baselines.avoidance import YIELD
    speed = policy.creep_speed(None, np.full(3, YIELD))
    d = av.hold_range_m + 0.5
    assert speed[0] == pytest.approx(av.mover_speed_mps / d * 0.5)
    assert speed[1] == pytest.approx(0.0)
    assert speed[2] < 0  # backing off from an approaching mover


def test_the_map_drops_the_places_an_echo_did_not_come_from():
    """An echo's arc spans the cone; when a later, narrower view of the same echo is
    explained by the points inside the cone, the arc's points outside it go."""
    geo = sensor_geometry(SensorConfig())

    def run(drop):
        mem = SonarMemory(geo, MemoryConfig(drop_unsupported=drop), 0.1)
        mem.resize(1)
        mem.reset(np.ones(1, dtype=bool))
        from baselines.common import Decoded
        for x, reading in ((0.0, 1.5), (0.9, 0.6)):  # a post 1.77 m ahead of the start
            pos = np.array([[x, 0.0, 0.0]])
            dec = Decoded(vel_b=np.zeros((1, 3)), omega_b=np.zeros((1, 3)), phi=np.zeros(1),
                          theta=np.zeros(1), psi=np.zeros(1), depth=np.ones(1),
                          progress=np.zeros(1), prev_action=np.zeros((1, 3)),
                          ranges_m=np.array([[reading]]), rot=np.eye(3)[None],
                          vel_w=np.zeros((1, 3)), cross_w=np.zeros((1, 3)),
                          look_w=np.zeros((1, 3)), tangent_w=np.array([[1.0, 0, 0]]),
                          target_w=np.array([[5.0, 0, 0]]) - pos, pos=pos - 5.0 + 5.0)
            dec.pos = -dec.target_w
            mem.update(dec)
        return mem.pts[0][mem.valid[0]]

    kept, dropped = run(False), run(True)
    assert np.abs(kept[:, 1]).max() > 0.5  # the first arc's edges, 0.57 m off the axis
    assert np.abs(dropped[:, 1]).max() < 0.3


def test_a_latched_side_switches_only_past_the_margin_and_smc_apf_uses_two_rad():
    # a latched port side that has become 1.5 rad costlier than starboard: the shared
    # default margin (1.2 rad) switches, SMC-APF's (2.0 rad, tuned on dev) keeps it
    for margin, expected in ((1.2, -1.0), (2.0, 1.0)):
        chooser = _chooser(scan_rad=0.0, switch_rad=margin)
        assert _choose(chooser, 0.3, 1.5) == 1.0  # port chosen: clearly less turn
        assert _choose(chooser, 2.0, 0.5) == expected
        assert _choose(chooser, 2.6, 0.5) == -1.0  # 2.1 rad more: both switch
    smc = baselines.make_policy("smc-apf").sides.cfg
    paper = baselines.make_policy("smc-apf-paper").sides.cfg
    assert smc.switch_rad == paper.switch_rad == 2.0
    assert baselines.make_policy("pid").sides.cfg.switch_rad == 1.2  # the shared default


def test_smc_apf_paper_is_the_paper_method_without_our_additions():
    paper = baselines.make_policy("smc-apf-paper")
    full = baselines.make_policy("smc-apf")
    assert paper.name == "smc-apf-paper"
    assert not paper.avoidance.memory.persistent and full.avoidance.memory.persistent
    assert paper.vertical is None and full.vertical is not None
    assert paper.sides.cfg.scan_rad == 0.0 and full.sides.cfg.scan_rad > 0.0
    assert paper.cfg.heading == full.cfg.heading and paper.cfg.apf_gain == full.cfg.apf_gain


def test_only_aco_is_privileged():
    for name in ("smc-apf", "smc-apf-paper", "pid", "fc"):
        assert not baselines.make_policy(name).privileged
    assert baselines.make_policy("aco").privileged


def test_the_dev_set_shares_nothing_with_the_test_set():
    from eval.tune_baselines import (
        LEADERBOARD_SEEDS,
        check_dev_episode,
        dev_episodes,
        test_episodes,
    )

    dev = dev_episodes(layouts_per_level=3, perturbations=1, episodes_per_variant=1)
    assert {g for _, _, g in dev} >= {"procedural-hard", "table3~variants"}
    names = {s if isinstance(s, str) else s.name for s, _, _ in dev}
    assert not names & {"table3", "pool_obstacles"}
    assert all(seed >= 90000 for _, seed, _ in dev)
    test = test_episodes(1)
    test_names = {s if isinstance(s, str) else s.name for s, _, _ in test}
    # no variant is shared (by geometry: tests/test_suites.py), nor an episode seed
    assert all(seed < 90000 for _, seed, _ in test)
    assert not names & test_names
    with pytest.raises(ValueError, match="dev seed"):
        check_dev_episode("procedural-easy@500000", 3)
    with pytest.raises(ValueError, match="test scenario"):
        check_dev_episode("table3", 90000)
    from eval.suites import load_suite

    with pytest.raises(ValueError, match="leaderboard layout"):
        check_dev_episode(load_suite("procedural-medium").specs[0], 90000)
    check_dev_episode(load_suite("dev").specs[0], 90000)  # the dev suite's own: allowed
    assert 1005 in LEADERBOARD_SEEDS


def test_echo_centre_is_the_middle_of_the_echo_arc_not_one_of_its_ends():
    # one echo 0.8 m dead ahead, stored as its 5-point arc across the 22.5 deg cone, and
    # a wall point of another echo; the ends of the arc are tied for the nearest point
    half = np.radians(22.5)
    arc = [[0.8 * np.cos(a), 0.8 * np.sin(a), 0.0] for a in np.linspace(-half, half, 5)]
    rel = np.array([arc + [[1.0, -0.7, 0.0]]])
    valid = np.ones((1, 6), dtype=bool)
    group = np.array([[3, 3, 3, 3, 3, 4]])
    block = tangent_deflection(np.array([0.0]), rel, valid, 0.45, 1.1, 0.45)[2]
    assert block.tolist() == [0]  # the starboard end, by storage order alone
    centre, same = echo_centre(rel, valid, group, block, 0.45)
    assert abs(centre[0, 1]) < 1e-12  # on the beam's axis: no side
    np.testing.assert_allclose(centre[0, 0], 0.8 * np.mean(np.cos(np.linspace(-half, half, 5))))
    assert same.tolist() == [[True] * 5 + [False]]
    # its closed sides: the other echo's point closes starboard; seen from the arc's
    # starboard end the arc's own port end (0.61 m across) "closed" port
    assert closed_sides(rel, valid & ~same, centre, np.array([0.0]), 0.35, 0.9, 1.2,
                        0.45).tolist() == [[False, True]]
    assert closed_sides(rel, valid, rel[:, 0], np.array([0.0]), 0.35, 0.9, 1.2,
                        0.45)[0, 0]
