"""Success and collision rates of policies on the dev layouts (model selection; never a
leaderboard suite): ``python scripts/dev_compare.py POLICY [POLICY ...] [--layouts N]``.

Dev layouts: ``procedural-{medium,hard}@500000..`` (layout seeds 500000-500199, the dev
range of docs/evaluation.md), one episode each with episode seed 90000.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from eval.rollout import run_mixed
from policies import load_policy

DEV_SEED = 90000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+")
    ap.add_argument("--layouts", type=int, default=30, help="per level")
    ap.add_argument("--levels", default="medium,hard")
    args = ap.parse_args()
    for name in args.policies:
        policy = load_policy(name, trust=True)
        start = time.perf_counter()
        cells = []
        for level in args.levels.split(","):
            layouts = [f"procedural-{level}@{500000 + k}" for k in range(args.layouts)]
            rows = run_mixed(policy, [(sc, DEV_SEED) for sc in layouts], max_batch=128,
                             keep_trajectory=lambda k: False)
            ok = np.mean([r["metrics"]["success"] for r in rows])
            hit = np.mean([r["metrics"]["collisions"] > 0 for r in rows])
            cells.append(f"{level} {ok:.2f} (collisions {hit:.2f})")
        print(f"{name}: " + ", ".join(cells) + f" [{time.perf_counter() - start:.0f} s]",
              flush=True)


if __name__ == "__main__":
    main()
