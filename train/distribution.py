"""The training distribution: a pool of procedural layouts over difficulty levels.

Generating a layout costs 2-12 ms, more than a hundred env steps, so training draws from
a pool generated once per run (seeded by the run's seed) instead of generating at every
reset. Held-out evaluation uses layouts from other seeds (the eval suites' frozen seeds),
so agents are scored on layouts they never saw.
"""

from __future__ import annotations

import copy

import numpy as np

from sur_gym.parameters import HULL_RADIUS_M
from sur_gym.scenarios import (
    SHIPPED_SCENARIOS,
    Scenario,
    ScenarioError,
    ScenarioSource,
    generate_procedural,
    load_scenario,
)
from sur_gym.scenarios.variants import mirrored, perturbed, with_current

#: perturbation seeds of the training pool's paper-like layouts are drawn from here: above
#: the held-out report's (``eval.tune_baselines.TEST_PERTURB_SEEDS``, 100-109) and the dev
#: set's (500000 and up) seeds, so that training never sees their layouts
PAPER_PERTURB_SEEDS = (10**7, 2**31 - 1)


def tighten(scenario: Scenario, rng: np.random.Generator) -> Scenario:
    """A copy of a procedural layout moved close to the surface and (in a pool) with the
    walls drawn in around it: the conditions of the paper's pool experiments (hull top
    0.15 m under the surface, walls 0.25 m away), which the generator's roomy layouts
    never show. Falls back to the original layout if the result is not valid."""
    d = copy.deepcopy(scenario.to_dict())
    robots, obstacles = d["robots"], d["obstacles"]
    points = [p for r in robots for p in r["path_m"]] + [r["start_m"] for r in robots
                                                         if r["start_m"] is not None]
    top = max(p[2] for p in points)
    target_top = -HULL_RADIUS_M - rng.uniform(0.08, 0.35)  # hull top 8-35 cm under
    dz = target_top - top
    for o in obstacles:  # spheres must stay submerged: limit the lift
        if o["type"] == "sphere":
            zs = [o["center_m"][2]] + ([o["motion"]["to_m"][2]] if "to_m" in o["motion"] else [])
            dz = min(dz, min(-(z + o["radius_m"]) - 0.02 for z in zs))
    if dz <= 0.0:
        return scenario

    def up(p):
        return [p[0], p[1], p[2] + dz]

    for r in robots:
        r["path_m"] = [up(p) for p in r["path_m"]]
        if r["start_m"] is not None:
            r["start_m"] = up(r["start_m"])
    for o in obstacles:
        o["center_m"] = up(o["center_m"])
        for key in ("to_m", "orbit_center_m"):
            if key in o["motion"]:
                o["motion"][key] = up(o["motion"][key])
        if o["type"] == "cylinder":  # cut what would stick out of the water
            bottom = o["center_m"][2] - o["height_m"] / 2
            top_z = min(o["center_m"][2] + o["height_m"] / 2, 0.0)
            o["height_m"] = top_z - bottom
            o["center_m"][2] = (top_z + bottom) / 2
    if d["bounds"]["type"] == "pool":
        d["bounds"]["min_m"][2] = d["bounds"]["min_m"][2] + dz
        lo = np.min(points, axis=0)[:2] - HULL_RADIUS_M - rng.uniform(0.2, 0.6, size=2)
        hi = np.max(points, axis=0)[:2] + HULL_RADIUS_M + rng.uniform(0.2, 0.6, size=2)
        for o in obstacles:  # keep every obstacle (and its motion) inside
            for c in [o["center_m"]] + [o["motion"][k] for k in ("to_m",) if k in o["motion"]]:
                lo = np.minimum(lo, np.array(c[:2]) - o["radius_m"] - 0.05)
                hi = np.maximum(hi, np.array(c[:2]) + o["radius_m"] + 0.05)
        d["bounds"]["min_m"][:2] = np.maximum(d["bounds"]["min_m"][:2], lo).tolist()
        d["bounds"]["max_m"][:2] = np.minimum(d["bounds"]["max_m"][:2], hi).tolist()
    d["name"] = scenario.name + "+tight"
    try:
        return Scenario.model_validate(d)
    except (ScenarioError, ValueError):
        return scenario


def clear(scenario: Scenario) -> Scenario:
    """A copy of a layout without its obstacles: a pure path-tracking episode. A share of
    these in the training pool lets an agent learn that following the path pays before it
    can avoid anything: with an obstacle on every path (the generator's rule), driving
    ahead ends in a collision (-100) within seconds, and holding still (-0.5 per second)
    is the better return until avoidance is learned."""
    d = copy.deepcopy(scenario.to_dict())
    d["obstacles"] = []
    d["name"] = scenario.name + "+clear"
    return Scenario.model_validate(d)


def paper_like(rng: np.random.Generator, across_m: float | None = None,
               current_mps: float | None = None,
               weights: dict[str, float] | None = None) -> Scenario:
    """A training layout like one of the paper's six scenarios (drawn uniformly, or by
    ``weights``: name -> relative weight, names left out weigh 0): its
    obstacles moved by :func:`sur_gym.scenarios.variants.perturbed` (up to 0.3 m along and
    ``across_m``, default 0.15 m, across the path) with a seed from
    :data:`PAPER_PERTURB_SEEDS`, and with probability 1/2 mirrored. Why: the procedural
    levels never show the paper's long straight legs at 1 m depth (the target 13 m away
    at the start, beyond the generator's range) nor its shallow pools, and a policy
    trained only on them meets those observations first at evaluation. The shipped
    scenarios themselves and the held-out report's variants are never drawn. With
    ``current_mps``, half the layouts get a mean current drawn uniformly up to that
    speed, towards a uniform direction, instead of their own (:func:`with_current`)."""
    if weights is None:  # the draw of configurations without weights unchanged
        index = int(rng.integers(len(SHIPPED_SCENARIOS)))
    else:
        w = np.array([float(weights.get(name, 0.0)) for name in SHIPPED_SCENARIOS])
        index = int(rng.choice(len(SHIPPED_SCENARIOS), p=w / w.sum()))
    base = load_scenario(SHIPPED_SCENARIOS[index])
    seed = int(rng.integers(*PAPER_PERTURB_SEEDS))
    spread = {} if across_m is None else {"across_m": across_m}
    layout = perturbed(base, seed, **spread) if base.obstacles else base
    mirror = rng.uniform() < 0.5
    if mirror:
        layout = mirrored(layout)
    if not base.obstacles and not mirror:  # a tracking scenario as shipped: mirror it
        layout = mirrored(layout)
    if current_mps is not None and rng.uniform() < 0.5:  # no draw without: pools unchanged
        speed, direction_deg = rng.uniform(0.0, current_mps), rng.uniform(-180.0, 180.0)
        layout = with_current(layout, round(speed, 3), round(direction_deg, 1))
    return layout


class LayoutPool(ScenarioSource):
    """``pool_size`` layouts per level; a fraction ``one_way_fraction`` of them drawn with
    paths that bend back on themselves (``generate_procedural(turns="one-way")``), a
    fraction ``tight_fraction`` passed through :func:`tighten` and a fraction
    ``clear_fraction`` through :func:`clear`. With ``paper_fraction`` > 0 that share of the
    resets draws from a further pool of ``pool_size`` :func:`paper_like` layouts, their
    obstacles moved up to ``paper_across_m`` (default 0.15 m) across the path, half of them
    in a current of up to ``paper_current_mps`` if given, their paper scenarios weighted by
    ``paper_weights`` if given."""

    def __init__(self, levels: dict[str, float], pool_size: int, seed: int,
                 tight_fraction: float = 0.0, one_way_fraction: float = 0.0,
                 clear_fraction: float = 0.0, paper_fraction: float = 0.0,
                 paper_across_m: float | None = None,
                 paper_current_mps: float | None = None,
                 paper_weights: dict[str, float] | None = None):
        if not 0.0 <= paper_fraction < 1.0:
            raise ValueError(f"paper_fraction must be in [0, 1), got {paper_fraction}")
        names = sorted(levels)
        weights = np.array([float(levels[k]) for k in names])
        if len(names) == 0 or (weights < 0).any() or weights.sum() <= 0:
            raise ValueError(f"level weights must be >= 0 with a positive sum, got {levels}")
        self.name = "pool(" + ",".join(f"{k}={levels[k]:g}" for k in names) + ")"
        self.level = "pool"
        self._scenario = None
        self.weights = weights / weights.sum()
        rng = np.random.default_rng([seed, 8725])  # disjoint from the eval suites' seeds
        self.pools: list[list[Scenario]] = []
        for level, w in zip(names, self.weights):
            pool = []
            for _ in range(pool_size if w > 0 else 0):
                # no extra draw at 0: pools of configurations without the option unchanged
                one_way = one_way_fraction > 0 and rng.uniform() < one_way_fraction
                layout = generate_procedural(level, rng, turns="one-way" if one_way else "level")
                if rng.uniform() < tight_fraction:
                    layout = tighten(layout, rng)
                if clear_fraction > 0 and rng.uniform() < clear_fraction:
                    layout = clear(layout)
                pool.append(layout)
            self.pools.append(pool)
        self.paper_fraction = float(paper_fraction)
        paper_rng = np.random.default_rng([seed, 8726])  # the level pools stay as they were
        self.paper_pool = [paper_like(paper_rng, paper_across_m, paper_current_mps,
                                      paper_weights)
                           for _ in range(pool_size if paper_fraction else 0)]

    def sample(self, rng: np.random.Generator) -> Scenario:
        # no extra draw at 0: the reset streams of configurations without it unchanged
        if self.paper_fraction > 0 and rng.uniform() < self.paper_fraction:
            return self.paper_pool[int(rng.integers(len(self.paper_pool)))]
        level = rng.choice(len(self.pools), p=self.weights)
        pool = self.pools[level]
        return pool[int(rng.integers(len(pool)))]
