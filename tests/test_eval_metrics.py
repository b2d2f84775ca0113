"""Metrics on synthetic trajectories, statistics and aggregation against known values."""

import itertools
import math
import time

import numpy as np
import pytest
from scipy import stats as sps
from test_eval_support import synthetic_trajectory

from eval import stats
from eval.aggregate import aggregate, metric_groups, per_scenario
from eval.metrics import (
    METRIC_NAMES,
    METRIC_SPECS,
    Trajectory,
    episode_metrics,
    error_series,
    path_points,
)
from sur_gym.obstacles import pack_obstacle
from sur_gym.scenarios import load_scenario
from sur_gym.scenarios.schema import CylinderObstacle, ShuttleMotion

LINE = [(0.0, 0.0, -1.0), (10.0, 0.0, -1.0)]


def straight(n=11, step=0.5, y=0.0):
    return [(k * step, y, -1.0) for k in range(n)]


# ----- per-episode metrics ---------------------------------------------------------------
def test_metric_specs_cover_every_metric_once():
    assert tuple(METRIC_SPECS) == METRIC_NAMES
    m = episode_metrics(synthetic_trajectory(straight(), LINE))
    assert set(m) == set(METRIC_NAMES)
    for name, spec in METRIC_SPECS.items():
        assert isinstance(m[name], spec.kind), name


def test_straight_line_on_the_path():
    traj = synthetic_trajectory(straight(11, 0.5), LINE, reached=True)
    m = episode_metrics(traj)
    assert m["path_length_m"] == pytest.approx(5.0)
    assert m["time_s"] == pytest.approx(1.0)
    assert m["max_error_m"] == pytest.approx(0.0, abs=1e-12)
    assert m["rms_error_m"] == pytest.approx(0.0, abs=1e-12)
    assert m["success"] and m["reached"] and m["collisions"] == 0
    assert m["final_distance_m"] == pytest.approx(5.0)


def test_known_maximum_deviation_and_rms():
    pos = straight(11, 0.5)
    pos[4] = (2.0, 0.3, -1.0)  # a 0.3 m sideways bump
    pos[6] = (3.0, 0.0, -0.8)  # 0.2 m above
    m = episode_metrics(synthetic_trajectory(pos, LINE))
    assert m["max_error_m"] == pytest.approx(0.3)
    assert m["rms_error_m"] == pytest.approx(math.sqrt((0.09 + 0.04) / 11))
    # the detour is longer than 5 m: two legs of hypot(0.5, 0.3) and two of hypot(0.5, 0.2)
    expected = 5.0 - 2.0 + 2 * math.hypot(0.5, 0.3) + 2 * math.hypot(0.5, 0.2)
    assert m["path_length_m"] == pytest.approx(expected)


def test_error_beyond_the_end_of_the_path_is_the_distance_to_the_end_point():
    err = error_series(synthetic_trajectory([(12.0, 0.0, -1.0), (13.0, 0.0, -1.0)], LINE))
    np.testing.assert_allclose(err, [2.0, 3.0])


def test_tracking_error_counts_only_steps_without_an_active_obstacle():
    pos = straight(11, 0.5)
    pos[5] = (2.5, 0.4, -1.0)  # large deviation while avoiding
    pos[8] = (4.0, 0.03, -1.0)  # small tracking error elsewhere
    active = np.zeros(11, bool)
    active[3:7] = True
    m = episode_metrics(synthetic_trajectory(pos, LINE, active=active))
    assert m["max_error_m"] == pytest.approx(0.4)
    assert m["max_tracking_error_m"] == pytest.approx(0.03)
    everywhere = episode_metrics(synthetic_trajectory(pos, LINE, active=np.ones(11, bool)))
    assert math.isnan(everywhere["max_tracking_error_m"])


# a U, like pool_tracking's: out 3 m, across 1.4 m, back; the target 1.4 m from the start
U_PATH = [(0.0, 0.0, -1.0), (3.0, 0.0, -1.0), (3.0, 1.4, -1.0), (0.0, 1.4, -1.0)]


def along(waypoints, n_per_leg=20, offset=(0.0, 0.0, 0.0)):
    """Positions along a polyline (its corners included), shifted by ``offset``."""
    w = np.asarray(waypoints, dtype=float)
    s = np.linspace(0.0, 1.0, n_per_leg, endpoint=False)[:, None]
    pts = [a + s * (b - a) for a, b in zip(w[:-1], w[1:])]
    return np.vstack([*pts, w[-1:]]) + np.asarray(offset)


def test_on_path_tells_a_shortcut_to_the_target_from_following_the_path():
    shortcut = along([U_PATH[0], U_PATH[-1]])  # straight up the open side of the U
    m = episode_metrics(synthetic_trajectory(shortcut, U_PATH, reached=True))
    # it passes within R_s (0.8 m by default) of the first 0.8 m of each 3 m arm only
    assert m["path_coverage"] == pytest.approx(2 * 0.8 / 7.4, abs=0.02)
    assert m["success"] and not m["on_path"]
    follow = along(U_PATH, offset=(0.0, 0.0, 0.1))
    m = episode_metrics(synthetic_trajectory(follow, U_PATH, reached=True))
    assert m["path_length_m"] > 7.0 and m["path_coverage"] == 1.0
    assert m["success"] and m["on_path"]


def test_path_points_are_spaced_and_keep_both_ends():
    pts = path_points(U_PATH, spacing_m=0.1)
    np.testing.assert_allclose(pts[[0, -1]], np.asarray(U_PATH)[[0, -1]])
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert gaps.max() <= 0.1 + 1e-9 and len(pts) == 2 * 30 + 14 + 1  # two arms, the base


@pytest.mark.parametrize("offset_m, covered", [(0.75, True), (0.85, False)])
def test_coverage_tolerance_is_the_activation_radius(offset_m, covered):
    """A run parallel to the path counts it covered within R_s and not beyond."""
    pos = along(LINE, offset=(0.0, offset_m, 0.0))
    for radius, expected in ((0.8, covered), (1.0, True)):
        traj = synthetic_trajectory(pos, LINE, reached=True)
        traj.activation_radius_m = radius
        assert (episode_metrics(traj)["path_coverage"] == 1.0) is expected


def _post(x_m, y_m, radius_m=0.1, motion=None):
    """A full-depth post as the env's obstacle row."""
    kw = {"motion": motion} if motion is not None else {}
    return pack_obstacle(CylinderObstacle(name="post", center_m=(x_m, y_m, -1.0),
                                          radius_m=radius_m, height_m=4.0, **kw))


def test_coverage_leaves_out_the_path_near_an_obstacle():
    """A 6 m swerve round a 2 m wide post on the line: the path within R_s of the post is
    not asked for, so the swerve is on the path; the same swerve with no post is not."""
    pos = along(LINE, n_per_leg=200)
    pos[(pos[:, 0] > 2.0) & (pos[:, 0] < 8.0), 1] = 2.0
    traj = synthetic_trajectory(pos, LINE, reached=True)
    m = episode_metrics(traj)
    # covered: x <= 2.8 and x >= 7.2 (within 0.8 m of the run or of its side steps)
    assert m["path_coverage"] == pytest.approx(5.6 / 10.0, abs=0.02) and not m["on_path"]
    traj.obstacles, traj.activation_radius_m = np.array([_post(5.0, 0.0, 1.0)]), 0.8
    m = episode_metrics(traj)
    # free: x <= 5 - 1.8 and x >= 5 + 1.8, 6.4 m of path, of which 5.6 m covered
    assert m["path_coverage"] == pytest.approx(5.6 / 6.4, abs=0.02) and m["on_path"]


def test_coverage_leaves_out_the_path_a_mover_sweeps():
    """A mover shuttling across the line at x = 5 keeps the path near its lane from
    counting, at the times it is there; parked far from the line it does not."""
    pos = along(LINE, n_per_leg=200)
    pos[(pos[:, 0] > 2.0) & (pos[:, 0] < 8.0), 1] = 2.0
    crossing = ShuttleMotion(to_m=(5.0, -3.0, -1.0), speed_mps=0.5)
    traj = synthetic_trajectory(pos, LINE, reached=True)  # 20 s: it crosses the line
    traj.obstacles, traj.activation_radius_m = np.array([_post(5.0, 3.0, 1.0, crossing)]), 0.8
    assert episode_metrics(traj)["on_path"]
    parked = np.array([_post(5.0, 3.0, 1.0)])  # static, 2 m off the line
    traj.obstacles = parked
    assert not episode_metrics(traj)["on_path"]


def test_a_failure_is_never_on_the_path():
    follow = along(U_PATH)
    timed_out = episode_metrics(synthetic_trajectory(follow, U_PATH))
    assert timed_out["path_coverage"] == 1.0
    assert not timed_out["success"] and not timed_out["on_path"]
    crashed = episode_metrics(synthetic_trajectory(follow, U_PATH, reached=True,
                                                   collision_at=len(follow) - 1))
    assert crashed["reached"] and not crashed["success"] and not crashed["on_path"]


def test_on_path_is_success_where_no_path_point_is_free():
    shortcut = along([LINE[0], LINE[-1]], offset=(0.0, 3.0, 0.0))
    for reached in (True, False):
        traj = synthetic_trajectory(shortcut, LINE, reached=reached)
        traj.obstacles = np.array([_post(x, 0.0, 0.5) for x in range(0, 11)])
        traj.activation_radius_m = 0.8
        m = episode_metrics(traj)
        assert math.isnan(m["path_coverage"])
        assert m["on_path"] is m["success"] is reached


def test_trajectories_of_a_scenario_know_its_obstacles():
    scenario = load_scenario("pool_obstacles")
    traj = Trajectory.from_arrays(scenario, time_s=np.zeros(1), position_m=np.zeros((1, 3)))
    assert traj.obstacles.shape[0] == len(scenario.obstacles) == 3
    assert traj.activation_radius_m == scenario.activation_radius_m


def test_collisions_and_clearance():
    clearance = np.linspace(0.5, -0.02, 11)
    traj = synthetic_trajectory(straight(), LINE, clearance=clearance, collision_at=10,
                                reached=True)
    m = episode_metrics(traj)
    assert m["collisions"] == 1
    assert not m["success"]  # reached, but with a collision
    assert m["min_clearance_m"] == pytest.approx(-0.02)
    free = episode_metrics(synthetic_trajectory(straight(), LINE, clearance=clearance + 0.1))
    assert free["collisions"] == 0 and free["min_clearance_m"] == pytest.approx(0.08)


def test_control_effort_and_chattering():
    const = np.full((10, 3), 0.5)
    m = episode_metrics(synthetic_trajectory(straight(), LINE, commands=const))
    assert m["control_effort"] == pytest.approx(0.25)
    assert m["chattering"] == pytest.approx(0.0)
    bang = np.zeros((10, 3))
    bang[:, 1] = [1.0, -1.0] * 5  # yaw flips every step: |change| 2 on one of 3 channels
    m = episode_metrics(synthetic_trajectory(straight(), LINE, commands=bang))
    assert m["control_effort"] == pytest.approx(1.0 / 3.0)
    assert m["chattering"] == pytest.approx(2.0 / 3.0)
    clipped = episode_metrics(synthetic_trajectory(straight(), LINE,
                                                   commands=np.full((10, 3), 3.0)))
    assert clipped["control_effort"] == pytest.approx(1.0)  # commands saturate at +-1


# ----- statistics ----------------------------------------------------------------------
def test_iqm_known_values():
    assert stats.iqm(np.arange(10.0)) == pytest.approx(4.5)  # mean of 2..7
    assert stats.iqm(np.arange(100.0)) == pytest.approx(49.5)  # mean of 25..74
    assert stats.iqm([1, 2, 3, 4, 5, 6, 7, 1000]) == pytest.approx(4.5)  # outlier trimmed
    assert stats.iqm([3.0, np.nan, 3.0]) == 3.0
    assert math.isnan(stats.iqm([]))
    assert stats.mean([1.0, np.nan, 3.0]) == 2.0


def test_wilson_interval_known_values():
    lo, hi = stats.wilson_interval(8, 10)
    assert (lo, hi) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    assert stats.wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert stats.wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert all(math.isnan(v) for v in stats.wilson_interval(0, 0))


def test_bootstrap_agrees_with_scipy_on_one_sample():
    x = np.random.default_rng(1).normal(10.0, 2.0, size=40)
    for name, fn in (("mean", np.mean), ("iqm", lambda v, axis=-1: sps.trim_mean(v, 0.25,
                                                                                 axis=axis))):
        ours = stats.bootstrap_ci([x], name, n_resamples=20000)
        ref = sps.bootstrap((x,), fn, method="percentile", n_resamples=20000,
                            rng=np.random.default_rng(2)).confidence_interval
        assert ours == pytest.approx((ref.low, ref.high), abs=0.06), name


def test_bootstrap_mean_interval_matches_normal_theory():
    x = np.random.default_rng(3).normal(0.0, 1.0, size=400)
    lo, hi = stats.bootstrap_ci([x], "mean")
    half = 1.96 * x.std(ddof=1) / math.sqrt(len(x))
    assert lo == pytest.approx(x.mean() - half, abs=0.02)
    assert hi == pytest.approx(x.mean() + half, abs=0.02)


def test_bootstrap_edge_cases_and_determinism():
    assert stats.bootstrap_ci([[2.0, 2.0, 2.0]]) == (2.0, 2.0)
    assert all(math.isnan(v) for v in stats.bootstrap_ci([[1.0]]))
    assert all(math.isnan(v) for v in stats.bootstrap_ci([[np.nan, np.nan]]))
    x = np.random.default_rng(0).random(20)
    assert stats.bootstrap_ci([x]) == stats.bootstrap_ci([x])


def _exact_two_stage_quantiles(groups, confidence=0.95):
    """Quantiles of the mean over every equally likely first-stage draw of groups whose
    values are constant within each group (the second stage then changes nothing)."""
    means = []
    for draw in itertools.product(range(len(groups)), repeat=len(groups)):
        means.append(sum(groups[g].sum() for g in draw) / sum(groups[g].size for g in draw))
    alpha = 1.0 - confidence
    return np.quantile(means, [alpha / 2, 1 - alpha / 2], method="inverted_cdf")


def test_two_stage_bootstrap_resamples_the_scenarios():
    # no spread within a scenario: the whole interval comes from drawing scenarios, and
    # matches the exact distribution of the 27 equally likely draws
    groups = [np.full(5, 1.0), np.full(5, 3.0), np.array([10.0])]
    lo, hi = stats.bootstrap_ci(groups, "mean", n_resamples=20000)
    exact = _exact_two_stage_quantiles(groups)
    assert (lo, hi) == pytest.approx(tuple(exact), abs=0.05)
    assert lo < 30.0 / 11.0 < hi and hi - lo > 1.0
    # a one-value scenario keeps its own size: the point estimate lies inside the CI
    rng = np.random.default_rng(4)
    groups = [rng.normal(5, 1, 6), rng.normal(9, 1, 6), np.array([7.0])]
    point = stats.iqm(np.concatenate(groups))
    lo, hi = stats.bootstrap_ci(groups, "iqm")
    assert lo <= point <= hi


def test_row_statistics_match_numpy_and_scipy_with_ragged_rows():
    rng = np.random.default_rng(6)
    rows = rng.normal(size=(50, 23))
    rows[rng.random(rows.shape) < 0.3] = np.nan
    for k, row in enumerate(rows):
        kept = row[np.isfinite(row)]
        assert stats._row_mean(rows)[k] == pytest.approx(kept.mean())
        assert stats._row_iqm(rows)[k] == pytest.approx(sps.trim_mean(kept, 0.25))
    assert np.isnan(stats._row_iqm(np.full((1, 4), np.nan)))[0]


def test_paired_difference_interval():
    rng = np.random.default_rng(5)
    a = rng.normal(0.0, 1.0, 50)
    # paired: every resample moves both sides together, the difference stays exactly 2
    diff, lo, hi = stats.paired_difference_ci([a], [a + 2.0], "mean")
    assert diff == pytest.approx(2.0) and (lo, hi) == pytest.approx((2.0, 2.0))
    diff, lo, hi = stats.paired_difference_ci([a], [rng.permutation(a)], "iqm")
    assert diff == pytest.approx(0.0) and lo < 0.0 < hi
    with pytest.raises(ValueError, match="unpaired"):
        stats.paired_difference_ci([a], [a[:-1]])


def test_paired_difference_of_one_scenario_is_scipys_paired_bootstrap():
    rng = np.random.default_rng(7)
    a = rng.normal(1.0, 1.0, 40)
    b = a + rng.normal(0.3, 0.5, 40)
    _, lo, hi = stats.paired_difference_ci([a], [b], "mean", n_resamples=20000)
    ref = sps.bootstrap((a, b), lambda x, y, axis=-1: np.mean(y, axis) - np.mean(x, axis),
                        paired=True, method="percentile", n_resamples=20000,
                        rng=np.random.default_rng(8)).confidence_interval
    assert (lo, hi) == pytest.approx((ref.low, ref.high), abs=0.03)


def test_paired_difference_resamples_scenarios():
    # A succeeds on scenarios 1-3 and fails on 4-6, B always succeeds: the difference is
    # 0.5, but it depends on which scenarios are drawn
    a = [np.full(10, 1.0 if g < 3 else 0.0) for g in range(6)]
    b = [np.ones(10) for _ in range(6)]
    diff, lo, hi = stats.paired_difference_ci(a, b, "mean", n_resamples=20000)
    assert diff == pytest.approx(0.5)
    # the difference of a resample is (scenarios drawn among 4-6) / 6: Binomial(6, 1/2) / 6
    assert (lo, hi) == pytest.approx((1 / 6, 5 / 6))
    # one scenario: the paired bootstrap of its episodes
    a1 = [np.array([1.0] * 6 + [0.0] * 4)]
    diff, lo, hi = stats.paired_difference_ci(a1, [np.ones(10)], "mean", n_resamples=20000)
    ref = sps.bootstrap((1.0 - a1[0],), np.mean, method="percentile", n_resamples=20000,
                        rng=np.random.default_rng(9)).confidence_interval
    assert diff == pytest.approx(0.4) and (lo, hi) == pytest.approx((ref.low, ref.high),
                                                                     abs=0.02)


def test_rate_interval_wilson_within_a_scenario_resampled_across():
    one = stats.Bootstrap([10])
    flags = np.array([1.0] * 8 + [0.0] * 2)
    assert one.rate_interval(flags) == stats.wilson_interval(8, 10)
    # over scenarios that differ the interval is much wider than the pooled Wilson one
    six = stats.Bootstrap([10] * 6)
    flags = np.repeat([1.0, 1.0, 1.0, 0.0, 0.0, 0.0], 10)
    lo, hi = six.rate_interval(flags)
    w_lo, w_hi = stats.wilson_interval(30, 60)
    assert lo < w_lo and hi > w_hi
    assert (lo, hi) == pytest.approx((1 / 6, 5 / 6))
    # every episode succeeds: no collapse to [1, 1], the pooled Wilson interval remains
    assert six.rate_interval(np.ones(60)) == pytest.approx(stats.wilson_interval(60, 60))


def test_aggregate_of_six_scenarios_is_fast():
    rng = np.random.default_rng(10)
    eps = [_episode(f"s{g}", k, rng.random() < 0.8, rng.normal(5.0, 1.0))
           for g in range(6) for k in range(50)]
    start = time.perf_counter()
    aggregate(eps)
    per_metric_s = (time.perf_counter() - start) / (len(METRIC_SPECS) - 1)
    assert per_metric_s < 0.2, per_metric_s  # measured about 0.01 s on 2 cores


# ----- aggregation ---------------------------------------------------------------------
def _episode(scenario, seed, success, length, **extra):
    row = {name: 0.0 for name, spec in METRIC_SPECS.items() if spec.kind is float}
    row.update(scenario=scenario, seed=seed, seed_group=0, success=success, reached=success,
               collisions=int(not success), path_length_m=length, **extra)
    return row


def test_aggregate_known_values():
    eps = [_episode("a", k, k < 3, 1.0 + k) for k in range(4)]  # 3 of 4 succeed
    eps += [_episode("b", k, True, 10.0) for k in range(2)]
    agg = aggregate(eps)
    assert agg.episodes == 6
    assert agg.success_rate == pytest.approx(5 / 6)
    # path length over successful episodes only: 1, 2, 3 (a) and 10, 10 (b)
    assert agg.path_length_m.n == 5
    assert agg.path_length_m.mean == pytest.approx(26.0 / 5)
    assert agg.path_length_m.iqm == pytest.approx(stats.iqm([1, 2, 3, 10, 10]))
    assert agg.max_error_m.n == 5  # the Table 3 metrics: successful episodes only
    assert agg.rms_error_m.n == 6  # every other metric: all episodes
    assert agg.collisions.mean == pytest.approx(1 / 6)
    # undefined (failed) episodes stay in their scenario as NaN: they are resampled too
    assert [len(g) for g in metric_groups(eps, "path_length_m")] == [4, 2]
    assert [int(np.isfinite(g).sum()) for g in metric_groups(eps, "path_length_m")] == [3, 2]
    # several scenarios: the success interval resamples them (and holds the pooled Wilson)
    w_lo, w_hi = stats.wilson_interval(5, 6)
    assert agg.success_ci95[0] <= w_lo and agg.success_ci95[1] >= w_hi
    scen = per_scenario(eps)
    assert list(scen) == ["a", "b"]
    assert scen["a"].success_rate == pytest.approx(0.75)
    assert scen["a"].success_ci95 == pytest.approx(stats.wilson_interval(3, 4))  # one scenario
    assert scen["b"].path_length_m.ci95 == (10.0, 10.0)


def test_on_path_rate_is_aggregated_like_the_success_rate():
    eps = [_episode("a", k, True, 1.0, on_path=k < 1) for k in range(4)]
    eps += [_episode("b", k, True, 1.0, on_path=True) for k in range(3)]
    agg = aggregate(eps)
    assert agg.success_rate == 1.0 and agg.on_path_rate == pytest.approx(4 / 7)
    w_lo, w_hi = stats.wilson_interval(4, 7)
    assert agg.on_path_ci95[0] <= w_lo and agg.on_path_ci95[1] >= w_hi
    scen = per_scenario(eps)
    assert scen["a"].on_path_ci95 == pytest.approx(stats.wilson_interval(1, 4))
    assert scen["b"].on_path_ci95 == pytest.approx(stats.wilson_interval(3, 3))
    assert not hasattr(agg, "on_path")  # a rate, not a MetricSummary


def test_aggregate_of_no_success_has_undefined_length():
    agg = aggregate([_episode("a", k, False, 5.0) for k in range(3)])
    assert agg.success_rate == 0.0
    assert agg.path_length_m.n == 0 and agg.path_length_m.mean is None
    assert agg.path_length_m.ci95 == (None, None)
