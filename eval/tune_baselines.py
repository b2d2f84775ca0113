"""Tuning the classical baselines on a dev set that shares nothing with the leaderboard.

The **dev set** (:func:`dev_episodes`):

- procedural layouts ``procedural-{easy,medium,hard}@<seed>``, layout seeds 500000-500199;
- variants of the six paper scenarios (``sur_gym.scenarios.variants``): the mirror image,
  the static obstacles shifted +-0.15 m and +-0.3 m sideways (:data:`DEV_SHIFTS_M`), and
  perturbed layouts with perturbation seeds 500000 and up; with ``conditions`` (``--conditions``)
  also the mirror image in other water (mean currents of :data:`DEV_CURRENTS`) and, in a
  pool, in other pools (walls moved by :data:`DEV_POOL_OFFSETS_M`);
- episode seeds 90000 and up everywhere.

Never used here: the leaderboard's suites (``eval/suites/*.yaml``: their layouts), its
episode seeds (0-9, 1000-1009, 2000-2009, 3000-3009, 4000-4009), and the paper scenarios
as shipped (unvaried), whatever the seed. :func:`check_dev_episode` refuses them.

The **test set** (:func:`test_episodes`, for the report, never for a choice): the paper
scenarios as shipped and variants whose geometry the dev set never contains: the static
obstacles shifted +-0.1, +-0.2 and +-0.25 m (:data:`TEST_SHIFTS_M`), perturbed layouts
with perturbation seeds 100-109, and the mirror images of those shifts and of the first
five perturbations (not the plain mirror image: the dev set has it), and the shipped
layout in other water (:data:`TEST_CURRENTS`: 0.05 and 0.1 m/s towards +x, +y, -x, -y)
and other pools (:data:`TEST_POOL_OFFSETS_M`); episode seeds 0-9. Its groups are the
kinds of variant (``<name>~mirrored``, ``~shifted``, ``~perturbed``, ``~current``,
``~pool``; a mirrored shift counts as mirrored).

**Tuning** (:func:`tune`) is a coordinate search with a fixed budget: for each parameter
in :data:`SEARCH_SPACE` in turn, every candidate value is evaluated with the others held
at the best so far, on a fixed sample of the dev set; the best score is kept (ties keep
the current value). The score is the mean success rate over the groups (procedural
levels and paper-scenario variants, equally weighted) minus 0.001 per second of mean
episode time. Run::

    python -m eval.tune_baselines tune --policy smc-apf --budget 40 --out tuning.json
    python -m eval.tune_baselines dev --policy smc-apf      # the dev scores of a config
    python -m eval.tune_baselines test --policy smc-apf     # the held-out report
    python -m eval.tune_baselines mirror --policy smc-apf --perturbations 10 --episodes 60
        # dev layouts against their mirror images: does success depend on the side?

``docs/baselines.md`` records how it was run and what it chose; the chosen values are
the defaults of the config dataclasses (frozen: they are not tuned again on the test).
"""

from __future__ import annotations

import argparse
import ast
import functools
import json
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

import baselines
from baselines.base import replace_path
from baselines.vertical import VerticalConfig
from eval.atomic import atomic_write
from eval.rollout import ENV_ID, run_mixed
from eval.suites import DEV_EPISODE_SEED, DEV_LAYOUT_SEEDS, DEV_SUITE, available_suites, load_suite
from sur_gym.registration import ENV_IDS
from sur_gym.scenarios import SHIPPED_SCENARIOS, Scenario, load_scenario
from sur_gym.scenarios.schema import PoolBounds
from sur_gym.scenarios.variants import mirrored, perturbed, resized_pool, shifted, with_current

LEADERBOARD_SEEDS = frozenset(s for base in (0, 1000, 2000, 3000, 4000)
                              for s in range(base, base + 10))
TEST_PERTURB_SEEDS = range(100, 110)
DEV_SHIFTS_M = (-0.3, -0.15, 0.15, 0.3)  # what the frozen defaults were tuned on
TEST_SHIFTS_M = (-0.25, -0.2, -0.1, 0.1, 0.2, 0.25)  # none of them a dev shift
TEST_MIRRORED_PERTURBATIONS = 5
# other water and other pools (speed m/s, world direction deg; wall offsets m); the dev
# set applies its values to the mirror image, the test set its own to the shipped layout
DEV_CURRENTS = tuple((v, d) for v in (0.04, 0.08) for d in (45, 135, 225, 315))
TEST_CURRENTS = tuple((v, d) for v in (0.05, 0.10) for d in (0, 90, 180, 270))
DEV_POOL_OFFSETS_M = (-0.05, 0.15, 0.35)
TEST_POOL_OFFSETS_M = (-0.1, 0.25, 0.5)
LEVELS = ("easy", "medium", "hard")


# ----- the dev and test sets ---------------------------------------------------------------
@functools.cache
def _suite_layouts() -> frozenset[str]:
    """The layouts of every shipped suite but the dev suite (the evaluation's layouts;
    read once: the dev set checks hundreds of episodes against them)."""
    return frozenset(spec for name in available_suites() if name != DEV_SUITE
                     for spec in load_suite(name).specs)


def check_dev_episode(scenario: Any, seed: int) -> None:
    """Raise ``ValueError`` for an episode that the dev set must not contain."""
    if seed in LEADERBOARD_SEEDS or seed < DEV_EPISODE_SEED:
        raise ValueError(f"episode seed {seed} is not a dev seed (>= {DEV_EPISODE_SEED})")
    name = scenario if isinstance(scenario, str) else scenario.name
    if name in SHIPPED_SCENARIOS:
        raise ValueError(f"'{name}' as shipped is a test scenario; use its variants")
    if isinstance(scenario, str) and scenario in _suite_layouts():
        raise ValueError(f"'{scenario}' is a leaderboard layout")


def paper_variants(scenario: Scenario, perturb_seeds: Iterable[int],
                   shifts_m: Sequence[float], mirror_plain: bool = True,
                   mirror_shifts: bool = False,
                   mirrored_perturbations: int = 0) -> list[Scenario]:
    """Variants of ``scenario`` that are valid scenarios (a shift that pushes an obstacle
    out of the pool is left out): its mirror image if ``mirror_plain``, its static
    obstacles shifted by each of ``shifts_m`` (each followed by its mirror image if
    ``mirror_shifts``), its perturbations with ``perturb_seeds``, then the mirror images of
    the first ``mirrored_perturbations`` of them."""
    out = [mirrored(scenario)] if mirror_plain else []
    if any(not ob.is_moving for ob in scenario.obstacles):
        for offset in shifts_m:
            try:
                variant = shifted(scenario, offset)
            except ValueError:
                continue
            out += [variant, mirrored(variant)] if mirror_shifts else [variant]
    if scenario.obstacles:
        perturbations = [perturbed(scenario, seed) for seed in perturb_seeds]
        out += perturbations + [mirrored(p) for p in perturbations[:mirrored_perturbations]]
    return out


def condition_variants(scenario: Scenario, currents: Sequence[tuple[float, float]],
                       pool_offsets_m: Sequence[float]) -> list[Scenario]:
    """``scenario`` in other water, one variant per ``(speed m/s, direction deg)`` of
    ``currents``, and, in a pool, in other pools, its walls moved by each of
    ``pool_offsets_m`` (a move that puts a wall through the layout is left out)."""
    out = [with_current(scenario, speed, direction) for speed, direction in currents]
    if isinstance(scenario.bounds, PoolBounds):
        for offset in pool_offsets_m:
            try:
                out.append(resized_pool(scenario, offset))
            except ValueError:  # walls through the layout
                continue
    return out


def variant_kind(name: str) -> str:
    """``current``, ``pool``, ``mirrored``, ``shifted`` or ``perturbed``, from a variant's
    name (other water or another pool first; a mirrored shift or perturbation is
    ``mirrored``)."""
    for mark, kind in (("~current", "current"), ("~pool", "pool"),
                       ("~mirror", "mirrored"), ("~shift", "shifted"),
                       ("~perturb", "perturbed")):
        if mark in name:
            return kind
    raise ValueError(f"'{name}' is not the name of a variant")


def dev_episodes(layouts_per_level: int = 200, perturbations: int = 10,
                 episodes_per_variant: int = 3,
                 mirrored_variants: bool = False,
                 conditions: bool = False) -> list[tuple[Any, int, str]]:
    """(scenario, episode seed, group) triples of the dev set (see the module docstring);
    the first ``layouts_per_level`` layout seeds of each level. ``mirrored_variants``
    adds the mirror images of the dev shifts and perturbations (the wide dev set),
    ``conditions`` the mirror image in the dev currents and pools (groups
    ``<name>~current``, ``<name>~pool``)."""
    out = []
    for level in LEVELS:
        for k, layout in enumerate(DEV_LAYOUT_SEEDS[:layouts_per_level]):
            out.append((f"procedural-{level}@{layout}", DEV_EPISODE_SEED + k,
                        f"procedural-{level}"))
    for name in SHIPPED_SCENARIOS:
        base = load_scenario(name)
        variants = paper_variants(
            base, DEV_LAYOUT_SEEDS[:perturbations], DEV_SHIFTS_M,
            mirror_shifts=mirrored_variants,
            mirrored_perturbations=perturbations if mirrored_variants else 0)
        if conditions:  # on the mirror image: the test set's are on the shipped layout
            variants += condition_variants(mirrored(base), DEV_CURRENTS, DEV_POOL_OFFSETS_M)
        for variant in variants:
            kind = variant_kind(variant.name)
            group = f"{name}~{kind if kind in ('current', 'pool') else 'variants'}"
            for k in range(episodes_per_variant):
                out.append((variant, DEV_EPISODE_SEED + k, group))
    for scenario, seed, _ in out:
        check_dev_episode(scenario, seed)
    return out


def test_episodes(episodes: int = 10) -> list[tuple[Any, int, str]]:
    """The held-out report's episodes: each paper scenario as shipped (group ``<name>``)
    and its held-out variants (groups ``<name>~<kind>``, :func:`variant_kind`), episode
    seeds 0..episodes-1."""
    out = []
    for name in SHIPPED_SCENARIOS:
        out += [(name, k, name) for k in range(episodes)]
        base = load_scenario(name)
        variants = paper_variants(base, TEST_PERTURB_SEEDS, TEST_SHIFTS_M, mirror_plain=False,
                                  mirror_shifts=True,
                                  mirrored_perturbations=TEST_MIRRORED_PERTURBATIONS)
        for variant in variants + condition_variants(base, TEST_CURRENTS, TEST_POOL_OFFSETS_M):
            group = f"{name}~{variant_kind(variant.name)}"
            out += [(variant, k, group) for k in range(episodes)]
    return out


#: episode seeds of the mirror-gap measurement (dev seeds, after the dev set's own)
MIRROR_EPISODE_SEED = DEV_EPISODE_SEED + 2000
MIRROR_SCENARIOS = ("table3", "case2_static", "case3_moving", "pool_obstacles")


def mirror_episodes(perturbations: int = 10, episodes: int = 60
                    ) -> list[tuple[Any, int, str]]:
    """Dev layouts and their mirror images, for :func:`mirror_gaps`: the first
    ``perturbations`` dev perturbations of each paper scenario with obstacles
    (:data:`MIRROR_SCENARIOS`), each as it is (group ``<name>@<seed>:plain``) and mirrored
    (``...:mirror``), ``episodes`` episode seeds from :data:`MIRROR_EPISODE_SEED` each."""
    out = []
    for name in MIRROR_SCENARIOS:
        base = load_scenario(name)
        for seed in DEV_LAYOUT_SEEDS[:perturbations]:
            layout = perturbed(base, seed)
            for tag, scenario in (("plain", layout), ("mirror", mirrored(layout))):
                out += [(scenario, MIRROR_EPISODE_SEED + k, f"{name}@{seed}:{tag}")
                        for k in range(episodes)]
    for scenario, seed, _ in out:
        check_dev_episode(scenario, seed)
    return out


def mirror_gaps(groups: dict[str, dict]) -> dict[str, Any]:
    """From :func:`evaluate`'s groups of :func:`mirror_episodes`: the mean success, and per
    layout the gap between its success and its mirror image's (a policy without a side
    preference has gaps of sampling noise only), their mean and the largest."""
    layouts = [g.removesuffix(":plain") for g in groups if g.endswith(":plain")]
    gaps = {k: groups[k + ":plain"]["success_rate"] - groups[k + ":mirror"]["success_rate"]
            for k in layouts}
    worst = max(gaps, key=lambda k: abs(gaps[k]))
    return {"success_rate": float(np.mean([r["success_rate"] for r in groups.values()])),
            "gaps": gaps, "mean_abs_gap": float(np.mean(np.abs(list(gaps.values())))),
            "largest_gap": {"layout": worst, "gap": gaps[worst]}}


# ----- evaluating a policy -------------------------------------------------------------------
def evaluate(make_policy: Callable[[], Any], episodes: Sequence[tuple[Any, int, str]],
             max_batch: int = 256, env_id: str = ENV_ID) -> dict[str, Any]:
    """Success rate, mean time and the failed episodes per group, and the score."""
    policy = make_policy()
    results = run_mixed(policy, [(s, seed) for s, seed, _ in episodes],
                        max_batch=max_batch, keep_trajectory=lambda k: False, env_id=env_id)
    groups: dict[str, list[dict]] = {}
    for (_, seed, group), res in zip(episodes, results, strict=True):
        groups.setdefault(group, []).append(res["metrics"] | {"seed": seed,
                                                               "scenario": res["scenario"]})
    out: dict[str, Any] = {"groups": {}}
    for group, rows in groups.items():
        out["groups"][group] = {
            "episodes": len(rows),
            "success_rate": float(np.mean([r["success"] for r in rows])),
            "on_path_rate": float(np.mean([r["on_path"] for r in rows])),
            "collision_rate": float(np.mean([r["collisions"] > 0 for r in rows])),
            "time_s": float(np.mean([r["time_s"] for r in rows])),
            "failed": [f"{r['scenario']}#{r['seed']}" for r in rows if not r["success"]],
            "per_scenario": _per_scenario(rows),
        }
    out["score"] = score(out["groups"])
    if hasattr(policy, "avoidance_shares"):
        out["avoidance_shares"] = policy.avoidance_shares()
    return out


def _per_scenario(rows: list[dict]) -> dict[str, float]:
    """Success rate of each scenario (variant) among ``rows``."""
    by: dict[str, list[bool]] = {}
    for r in rows:
        by.setdefault(r["scenario"], []).append(bool(r["success"]))
    return {name: float(np.mean(ok)) for name, ok in by.items()}


def score(groups: dict[str, dict]) -> float:
    """Mean success rate over the groups minus 0.001 per second of mean episode time."""
    rates = [g["success_rate"] for g in groups.values()]
    times = [g["time_s"] for g in groups.values()]
    return float(np.mean(rates) - 0.001 * np.mean(times))


# ----- the search -------------------------------------------------------------------------------
#: parameter path (dotted, into the policy's config dataclass) -> candidate values
SEARCH_SPACE: dict[str, dict[str, tuple]] = {
    "smc-apf": {
        "apf_gain": (0.0, 0.005, 0.01, 0.02),
        "avoidance.r_a_m": (0.4, 0.45, 0.5),
        "avoidance.r_s_m": (0.9, 1.1, 1.3),
        "avoidance.side.tie_rad": (0.6, 1.0, 1.4),
        "avoidance.side.scan_rad": (0.0, 1.2, 1.4),
        "avoidance.memory.drop_unsupported": (True, False),
        "avoidance.hold_range_m": (0.6, 0.8, 1.0),
        "avoidance.mover_speed_mps": (0.03, 0.06, 0.1),
        "avoidance.encounter.look_s": (1.5, 2.5),
        "avoidance.encounter.lane_pass_m": (0.0, 0.6, 1.2),
        "avoidance.vertical": (VerticalConfig(), None),
        "cruise_speed_mps": (0.2, 0.24),
        "avoidance.side.switch_rad": (1.2, 1.6, 2.0, 2.5, 3.2),  # added later (docs)
        "avoidance.vertical.after_look_range_m": (None, 1.0, 0.8, 0.6),  # added later
    },
    # PID and FC share the avoidance layer; their own gains keep their defaults
    "pid": {
        "avoidance.side.scan_sweep_s": (4.0, 8.0),
        "avoidance.side.tie_rad": (0.6, 1.0),
        "avoidance.r_a_m": (0.45, 0.5),
        "cruise_speed_mps": (0.2, 0.24),
    },
    "fc": {
        "avoidance.side.scan_sweep_s": (4.0, 8.0),
        "avoidance.side.tie_rad": (0.6, 1.0),
        "avoidance.r_a_m": (0.45, 0.5),
        "cruise_speed_mps": (0.2, 0.24),
    },
}


def get_path(config: Any, path: str) -> Any:
    for part in path.split("."):
        config = getattr(config, part)
    return config


def default_config(policy: str) -> Any:
    return baselines.make_policy(policy).cfg


def tune(policy: str, episodes: Sequence[tuple[Any, int, str]], budget: int,
         log: Callable[[str], None] = print, env_id: str = ENV_ID) -> dict[str, Any]:
    """Coordinate search (see the module docstring) of at most ``budget`` evaluations."""
    config = default_config(policy)
    best = evaluate(lambda: baselines.make_policy(policy, config=config), episodes,
                    env_id=env_id)
    history = [{"changes": {}, "score": best["score"]}]
    log(f"start: score {best['score']:.4f}")
    used = 1
    seen = {config}  # the configs (frozen dataclasses) already evaluated
    for path, values in SEARCH_SPACE[policy].items():
        current = get_path(config, path)
        for value in values:
            if used >= budget:
                break
            trial = replace_path(config, path, value)
            if trial in seen:
                continue
            seen.add(trial)
            res = evaluate(lambda trial=trial: baselines.make_policy(policy, config=trial),
                           episodes, env_id=env_id)
            used += 1
            history.append({"changes": {path: value}, "score": res["score"]})
            log(f"{path} = {value}: score {res['score']:.4f} (best {best['score']:.4f})")
            if res["score"] > best["score"]:
                best, config, current = res, trial, value
        log(f"{path}: keep {current}")
    chosen = {path: get_path(config, path) for path in SEARCH_SPACE[policy]}
    return {"policy": policy, "evaluations": used, "chosen": chosen, "best": best,
            "history": history}


# ----- the command line ----------------------------------------------------------------------
def _print_groups(res: dict[str, Any]) -> None:
    for group, g in sorted(res["groups"].items()):
        print(f"{group:28s} {g['success_rate']:6.1%} of {g['episodes']:4d}  "
              f"on path {g['on_path_rate']:6.1%}  "
              f"time {g['time_s']:6.1f} s  failed: {', '.join(g['failed'][:6])}"
              f"{' ...' if len(g['failed']) > 6 else ''}")
        if len(g["per_scenario"]) > 1:
            worst = min(g["per_scenario"], key=g["per_scenario"].get)
            print(f"{'':28s} worst variant {worst} {g['per_scenario'][worst]:.0%}")
    print(f"score {res['score']:.4f}")
    if "avoidance_shares" in res:
        print("avoidance shares of the acceleration:", res["avoidance_shares"])


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eval.tune_baselines", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=("tune", "dev", "test", "mirror"))
    ap.add_argument("--policy", default="smc-apf",
                    help="a baseline, or (dev and test only) any name sur-eval loads")
    ap.add_argument("--layouts", type=int, default=40, help="dev layouts per level")
    ap.add_argument("--perturbations", type=int, default=5)
    ap.add_argument("--episodes", type=int, default=3,
                    help="episodes per variant (mirror: per layout and per mirror image)")
    ap.add_argument("--mirrored", action="store_true",
                    help="dev/tune: add the mirror images of the dev shifts and perturbations")
    ap.add_argument("--conditions", action="store_true",
                    help="dev/tune: add the mirror image in the dev currents and pools")
    ap.add_argument("--budget", type=int, default=40, help="evaluations (tune)")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="override a config field (dotted path, a Python literal of the "
                         "field's kind), dev/test/mirror")
    ap.add_argument("--out", help="write the result as JSON")
    ap.add_argument("--env-id", choices=ENV_IDS, default=ENV_ID,
                    help="the env version the episodes run on (default: %(default)s)")
    args = ap.parse_args(argv)
    if args.policy not in baselines.known_policies():  # an agent: dev/test only, as shipped
        from policies import load_policy

        if args.command == "tune" or args.set:
            ap.error(f"'{args.policy}' is not a baseline: only dev and test, without --set")
        load_policy(args.policy)  # an unknown name fails here, before any episode

        def make() -> Any:
            return load_policy(args.policy)
    else:
        config = default_config(args.policy)
        for item in args.set:
            path, _, value = item.partition("=")
            try:
                config = replace_path(config, path, ast.literal_eval(value))
            except (ValueError, SyntaxError) as err:
                ap.error(f"--set {item}: {err}")

        def make() -> Any:
            return baselines.make_policy(args.policy, config=config)

    warnings.filterwarnings("ignore", module="sur_gym.ideal")  # layouts without a passage
    start = time.perf_counter()
    if args.command == "test":
        res = evaluate(make, test_episodes(args.episodes), env_id=args.env_id)
        _print_groups(res)
    elif args.command == "mirror":
        res = evaluate(make, mirror_episodes(args.perturbations, args.episodes),
                       env_id=args.env_id)
        res |= mirror_gaps(res["groups"])
        for layout, gap in res["gaps"].items():
            print(f"{layout:28s} {res['groups'][layout + ':plain']['success_rate']:6.1%} "
                  f"mirrored {res['groups'][layout + ':mirror']['success_rate']:6.1%}"
                  f"  gap {gap:+.1%}")
        print(f"success {res['success_rate']:.2%}  mean |gap| {res['mean_abs_gap']:.1%}  "
              f"largest {res['largest_gap']['gap']:+.1%} ({res['largest_gap']['layout']})")
    else:
        eps = dev_episodes(args.layouts, args.perturbations, args.episodes, args.mirrored,
                           args.conditions)
        if args.command == "dev":
            res = evaluate(make, eps, env_id=args.env_id)
            _print_groups(res)
        else:
            res = tune(args.policy, eps, args.budget, env_id=args.env_id)
            print(json.dumps(res["chosen"], indent=1, default=repr))
            _print_groups(res["best"])
    res["wall_s"] = time.perf_counter() - start
    print(f"wall {res['wall_s']:.0f} s")
    if args.out:
        atomic_write(args.out, json.dumps(res, indent=1, default=repr) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
