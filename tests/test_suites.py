"""The shipped suites: sizes, feasibility of the Table 3 variants, a dev set apart."""

from __future__ import annotations

import hashlib
import json
import warnings

import numpy as np
import pytest

from eval.evaluate import episode_seeds
from eval.freeze import FILTER_EPISODE_SEEDS, suite_candidates
from eval.leaderboard import PROTOCOLS
from eval.suites import (
    DEV_EPISODE_SEED,
    DEV_SUITE,
    STANDARD_SUITES,
    available_suites,
    load_suite,
)
from sur_gym.ideal import ideal_path, min_max_error_m
from sur_gym.parameters import HULL_RADIUS_M
from sur_gym.scenarios import SHIPPED_SCENARIOS, TABLE3_VARIANTS, load_scenario

LAYOUT_FIELDS_IGNORED = ("name", "description", "paper_ref")


def layout_hash(scenario) -> str:
    """A scenario's content without its names: two suites share a layout when it matches."""
    data = {k: v for k, v in scenario.to_dict().items() if k not in LAYOUT_FIELDS_IGNORED}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


@pytest.fixture(scope="module")
def suites():
    return {name: load_suite(name) for name in available_suites()}


def test_the_procedural_suites_hold_fifty_layouts_and_none_they_rejected(suites):
    for level in ("easy", "medium", "hard"):
        s = suites[f"procedural-{level}"]
        assert len(s.names) >= 50
        assert all(n.startswith(f"procedural-{level}@") for n in s.names)
        assert not set(s.rejected) & set(s.names)


def test_the_procedural_suites_are_their_draws_in_order(suites):
    # kept and rejected together are the first candidates of the documented draw, the
    # kept ones in draw order: the files are what eval.freeze made, not picked by hand
    for level in ("easy", "medium", "hard"):
        s = suites[f"procedural-{level}"]
        drawn = [f"procedural-{level}@{seed}" for seed in
                 suite_candidates(level, len(s.names) + len(s.rejected))]
        assert sorted(drawn) == sorted([*s.names, *s.rejected])
        assert [n for n in drawn if n in set(s.names)] == list(s.names)


def test_table3_variants_are_shipped_feasible_and_differ_by_seed(suites):
    s = suites["table3-variants"]
    assert len(s.names) >= 8 and set(s.names) == set(TABLE3_VARIANTS)
    for name in s.names:
        scen = load_scenario(name)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an incomplete ideal path warns
            ideal = ideal_path(scen)
        assert ideal.complete, name
        bound = min_max_error_m(scen)
        assert np.isfinite(bound) and bound < 1.0, name
        lo, hi = np.asarray(scen.bounds.min_m), np.asarray(scen.bounds.max_m)
        assert np.all(ideal.path_m >= lo + HULL_RADIUS_M - 1e-6), name  # the hull fits
        assert np.all(ideal.path_m <= hi - HULL_RADIUS_M + 1e-6), name
        noise = scen.disturbance
        assert noise.current.speed_std_mps > 0 or noise.force_noise.max_n > 0, name


def test_the_oracle_solves_every_table3_variant():
    from baselines import make_policy
    from eval.rollout import run_episodes

    policy = make_policy("oracle")
    for name in TABLE3_VARIANTS:
        (row,) = run_episodes(policy, name, [0])
        assert row["metrics"]["success"], name


def test_the_dev_set_shares_no_layout_and_no_seed_with_any_suite(suites):
    dev = suites[DEV_SUITE]
    assert DEV_SUITE not in STANDARD_SUITES
    assert dev.episode_seed == DEV_EPISODE_SEED
    dev_layouts = {layout_hash(load_scenario(spec)): name
                   for spec, name in zip(dev.specs, dev.names)}
    for other in STANDARD_SUITES:
        s = suites[other]
        assert s.episode_seed is None  # the leaderboard's own seeds
        shared = [n for spec, n in zip(s.specs, s.names)
                  if layout_hash(load_scenario(spec)) in dev_layouts]
        assert not shared, f"{other} shares layouts with the dev set: {shared}"
    # episode seeds: every leaderboard protocol's against the dev set's, with as many
    # groups and episodes as the largest protocol
    full = PROTOCOLS["full"]
    board = {s for p in PROTOCOLS.values() for e in {p.episodes, p.layout_episodes or 1}
             for g in episode_seeds(p.seed, e, p.seed_groups) for s in g}
    dev_seeds = {s for g in episode_seeds(dev.episode_seed, full.episodes, full.seed_groups)
                 for s in g}
    assert not board & dev_seeds
    assert not (board | dev_seeds) & set(FILTER_EPISODE_SEEDS)  # the filter's seeds, too


def geometry(scenario) -> str:
    """A scenario's layout alone: bounds, robots (paths, starts) and obstacles."""
    data = scenario.to_dict()
    return json.dumps({k: data[k] for k in ("bounds", "robots", "obstacles")}, sort_keys=True)


def test_no_leaderboard_layout_is_one_the_baselines_were_tuned_on(suites):
    # eval.tune_baselines tunes on procedural dev seeds and on variants of the paper
    # scenarios (mirror images, shifts, perturbations): none may be a leaderboard layout,
    # by geometry (the table3 variants add weak noise to table3's geometry)
    from eval.tune_baselines import LEADERBOARD_SEEDS, dev_episodes

    tuned = dev_episodes(mirrored_variants=True)  # the wide dev set: all the others too
    board = {geometry(load_scenario(spec)): (suite, spec) for suite in STANDARD_SUITES
             for spec in suites[suite].specs}
    names = {spec for suite in STANDARD_SUITES for spec in suites[suite].specs}
    for scenario, seed, _ in tuned:
        if isinstance(scenario, str):  # a procedural layout, named by its seed
            assert scenario not in names, scenario
        else:
            assert geometry(scenario) not in board, (scenario.name, board.get(geometry(scenario)))
        assert seed not in LEADERBOARD_SEEDS
    protocol = {s for p in PROTOCOLS.values() for e in {p.episodes, p.layout_episodes or 1}
                for g in episode_seeds(p.seed, e, p.seed_groups) for s in g}
    assert protocol <= LEADERBOARD_SEEDS  # the tuner refuses every seed the board uses


def test_no_held_out_variant_has_the_geometry_of_a_dev_variant():
    # the held-out report's mirrored, shifted and perturbed layouts must be layouts the
    # tuning never saw: compared by geometry, not by name (the plain mirror image and the
    # +-0.15/0.3 m shifts are dev layouts and must not come back under the test's seeds)
    from eval.suites import DEV_LAYOUT_SEEDS
    from eval.tune_baselines import TEST_PERTURB_SEEDS, dev_episodes, test_episodes

    dev = {geometry(s): s.name
           for s, _, _ in dev_episodes(layouts_per_level=0, mirrored_variants=True,
                                       conditions=True)
           if not isinstance(s, str)}
    test = [(load_scenario(s) if isinstance(s, str) else s, g)  # str: a shipped scenario
            for s, _, g in test_episodes(1)]
    groups = {g for _, g in test}
    for name in ("table3", "case2_static", "case3_moving", "pool_obstacles"):
        assert {f"{name}~mirrored", f"{name}~shifted", f"{name}~perturbed"} <= groups
    assert {f"{name}~current" for name in SHIPPED_SCENARIOS} <= groups  # other water
    assert {"table3~pool", "pool_tracking~pool", "pool_obstacles~pool"} <= groups
    for scenario, _ in test:
        assert geometry(scenario) not in dev, (scenario.name, dev.get(geometry(scenario)))
    # the perturbation seeds differ, so do the draws at any --perturbations
    assert not set(TEST_PERTURB_SEEDS) & set(DEV_LAYOUT_SEEDS)


def test_rejected_layouts_are_not_loaded(tmp_path):
    (tmp_path / "s.yaml").write_text(
        "schema: sur-suite/1\nname: s\nscenarios: [table3]\nrejected: [not-a-scenario]\n")
    assert load_suite(tmp_path / "s.yaml").rejected == ("not-a-scenario",)


def test_the_selection_set_shares_no_layout_and_no_seed_with_the_leaderboard(suites):
    """What chooses the shipped seed (train.ship) is apart from what ranks it."""
    from train import ship

    board_layouts = {layout_hash(load_scenario(spec)) for other in STANDARD_SUITES
                     for spec in suites[other].specs}
    for spec in [*ship.SELECTION, *ship.MULTI_SELECTION]:
        assert layout_hash(load_scenario(spec)) not in board_layouts, spec
    # the paper-like selection layouts: no leaderboard, dev or held-out report layout
    from eval.tune_baselines import dev_episodes, test_episodes

    others = {geometry(load_scenario(s) if isinstance(s, str) else s)
              for s, _, _ in [*dev_episodes(0, 200, 1, mirrored_variants=True),
                              *test_episodes(1)]}
    paper_like = ship.paper_selection()
    assert len(paper_like) == 42
    for scenario in paper_like:
        assert layout_hash(scenario) not in board_layouts, scenario.name
        if scenario.obstacles:  # the tracking ones' mirror image is a dev layout
            assert geometry(scenario) not in others, scenario.name
    board = {s for p in PROTOCOLS.values() for e in {p.episodes, p.layout_episodes or 1}
             for g in episode_seeds(p.seed, e, p.seed_groups) for s in g}
    assert ship.SELECTION_SEED not in board and ship.SELECTION_SEED >= DEV_EPISODE_SEED
