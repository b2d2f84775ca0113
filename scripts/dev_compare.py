"""Success, on-path (``eval.metrics``: a success that covered the path's free
stretches) and collision rates of policies on the dev layouts (model selection; never a
leaderboard suite): ``python scripts/dev_compare.py POLICY [POLICY ...] [--layouts N]``.

Dev layouts: ``procedural-{medium,hard}@500000..`` (layout seeds 500000-500199, the dev
range of docs/evaluation.md), one episode each with episode seed 90000. With ``--paper K``
also the dev set's variants of the paper scenarios (``eval.tune_baselines``: the mirror
image, the dev shifts and K dev perturbations, each with its mirror image), two episodes
each (seeds 90000, 90001); their figure is the mean of the variants' success rates, then
the same over the mirror images and over the others (a side preference shows there).
With ``--conditions`` also the dev set's mirror images in other water and other pools
(``eval.tune_baselines``: currents, pools), reported apart.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from eval.rollout import ENV_ID, run_mixed
from eval.tune_baselines import dev_episodes, variant_kind
from policies import load_policy
from sur_gym.registration import ENV_IDS

DEV_SEED = 90000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+")
    ap.add_argument("--layouts", type=int, default=30, help="per level")
    ap.add_argument("--levels", default="medium,hard")
    ap.add_argument("--paper", type=int, default=0, metavar="K",
                    help="add the paper variants with K dev perturbations")
    ap.add_argument("--conditions", action="store_true",
                    help="add the paper scenarios' mirror images in the dev currents and pools")
    ap.add_argument("--env-id", choices=ENV_IDS, default=ENV_ID)
    args = ap.parse_args()
    paper = _paper_variants(args.paper) if args.paper else []
    conditions = _condition_variants() if args.conditions else []
    for name in args.policies:
        policy = load_policy(name, trust=True)

        def run(episodes, policy=policy):
            return run_mixed(policy, episodes, max_batch=128, keep_trajectory=lambda k: False,
                             env_id=args.env_id)

        start = time.perf_counter()
        cells = []
        for level in args.levels.split(","):
            layouts = [f"procedural-{level}@{500000 + k}" for k in range(args.layouts)]
            rows = run([(sc, DEV_SEED) for sc in layouts])
            ok = np.mean([r["metrics"]["success"] for r in rows])
            hit = np.mean([r["metrics"]["collisions"] > 0 for r in rows])
            cells.append(f"{level} {ok:.2f} (on path {_on_path(rows):.2f}, collisions "
                         f"{hit:.2f})")
        if paper:
            rows = run(paper)
            by: dict[str, list[bool]] = {}
            for r in rows:
                by.setdefault(r["scenario"], []).append(bool(r["metrics"]["success"]))
            rates = [np.mean(v) for v in by.values()]
            mirror = [np.mean(v) for k, v in by.items() if "~mirror" in k]
            plain = [np.mean(v) for k, v in by.items() if "~mirror" not in k]
            cells.append(f"paper variants {np.mean(rates):.2f} ({len(rates)} variants; "
                         f"mirror images {np.mean(mirror):.2f}, the others "
                         f"{np.mean(plain):.2f}; on path {_on_path(rows):.2f})")
        if conditions:
            rows = run(conditions)
            for kind in ("current", "pool"):
                mine = [r for r in rows if variant_kind(r["scenario"]) == kind]
                ok = [r["metrics"]["success"] for r in mine]
                cells.append(f"{kind} {np.mean(ok):.2f} ({len(ok)} episodes; on path "
                             f"{_on_path(mine):.2f})")
        print(f"{name}: " + ", ".join(cells) + f" [{time.perf_counter() - start:.0f} s]",
              flush=True)


def _on_path(rows: list[dict]) -> float:
    """The share of the episodes that succeeded on the path (``eval.metrics``)."""
    return float(np.mean([r["metrics"]["on_path"] for r in rows]))


def _paper_variants(perturbations: int) -> list[tuple[object, int]]:
    """The wide dev set's paper variants (``eval.tune_baselines.dev_episodes`` with the
    mirror images), two episodes each."""
    return [(variant, seed) for variant, seed, _ in
            dev_episodes(0, perturbations, 2, mirrored_variants=True)]


def _condition_variants() -> list[tuple[object, int]]:
    """The dev set's currents and pools (on the paper scenarios' mirror images), two
    episodes each."""
    return [(variant, seed) for variant, seed, group in dev_episodes(0, 0, 2, conditions=True)
            if group.endswith(("~current", "~pool"))]


if __name__ == "__main__":
    main()
