"""Success of trained checkpoints on the dev layouts (model selection, never a leaderboard
suite): ``python scripts/dev_eval.py RUN_DIR [RUN_DIR ...] [--layouts N]``.

Dev layouts are ``procedural-{easy,medium}@500000..`` with episode seed 90000 (the dev
ranges of docs/evaluation.md); each checkpoint ``model_<n>_steps.zip`` of a run is loaded
with its VecNormalize statistics (trusted: our own runs) and acts deterministically.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np

from eval.rollout import run_mixed
from policies.agents import load_agent_file

DEV_SEED = 90000


def dev_layouts(n: int) -> list[str]:
    return ([f"procedural-easy@{500000 + k}" for k in range(n // 2)]
            + [f"procedural-medium@{500000 + k}" for k in range(n)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--layouts", type=int, default=40, help="medium layouts (half as many easy)")
    ap.add_argument("--every", type=int, default=1, help="evaluate every k-th checkpoint")
    args = ap.parse_args()
    layouts = dev_layouts(args.layouts)
    for run in args.runs:
        zips = sorted((run / "checkpoints").glob("model_*_steps.zip"),
                      key=lambda f: int(re.findall(r"\d+", f.stem)[0]))
        for f in zips[::-1][::args.every][::-1]:
            policy = load_agent_file(f, trust=True)
            rows = run_mixed(policy, [(sc, DEV_SEED) for sc in layouts], max_batch=128,
                             keep_trajectory=lambda k: False)
            ok = np.array([r["metrics"]["success"] for r in rows], dtype=float)
            coll = np.array([r["metrics"]["collisions"] > 0 for r in rows], dtype=float)
            easy, medium = ok[: args.layouts // 2], ok[args.layouts // 2:]
            print(f"{run} {f.stem}: easy {easy.mean():.2f} medium {medium.mean():.2f} "
                  f"collisions {coll.mean():.2f}", flush=True)


if __name__ == "__main__":
    main()
