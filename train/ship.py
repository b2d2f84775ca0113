"""Pick the best seed of a training sweep and ship it to ``agents/<algo>-v0/``.

``python -m train.ship --algo ppo --runs runs`` evaluates every ``runs/<algo>/seed*/export``
on a held-out selection set (procedural-medium layouts from seeds no training pool uses,
and not the leaderboard's frozen suites), copies the best to ``agents/<algo>-v0/`` and
writes its model card (``card.md``) with the command, hyperparameters, timesteps, wall
time, seeds, commit and the evaluation results of every seed.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np

from eval.rollout import run_episodes
from sur_gym.scenarios import SHIPPED_SCENARIOS
from train.agents import AGENTS_DIR, SHIPPED, load_agent_dir

SELECTION = [f"procedural-medium@{s}" for s in range(700_000, 700_020)]
PAPER = SHIPPED_SCENARIOS


def evaluate(policy, scenarios, seeds=(0,)) -> dict:
    results = [r for sc in scenarios for r in run_episodes(policy, sc, list(seeds))]
    ok = [r["metrics"]["success"] for r in results]
    coll = [r["metrics"]["collisions"] for r in results]
    return {"episodes": len(results), "success_rate": float(np.mean(ok)),
            "collision_rate": float(np.mean(coll)),
            "per_scenario": {r["scenario"]: bool(r["metrics"]["success"]) for r in results}
            if len(seeds) == 1 else None}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", choices=sorted(SHIPPED), required=True)
    parser.add_argument("--runs", type=Path, default=Path("runs"))
    parser.add_argument("--command", default="", help="the training command, for the card")
    args = parser.parse_args(argv)
    rows = []
    for run in sorted((args.runs / args.algo).glob("seed*")):
        if not (run / "export" / "card.json").is_file():
            continue
        policy = load_agent_dir(run / "export", name=args.algo)
        sel = evaluate(policy, SELECTION)
        paper = evaluate(policy, PAPER)
        summary = json.loads((run / "run.json").read_text())
        rows.append({"run": str(run), "seed": summary["seed"], "selection": sel,
                     "paper": paper, "summary": summary})
        print(f"{run}: selection success {sel['success_rate']:.2f}, "
              f"paper {paper['success_rate']:.2f}")
    if not rows:
        raise SystemExit(f"no exported runs under {args.runs / args.algo}")
    best = max(rows, key=lambda r: (r["selection"]["success_rate"],
                                    -r["selection"]["collision_rate"]))
    target = AGENTS_DIR / SHIPPED[args.algo]
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(Path(best["run"]) / "export", target)
    s = best["summary"]
    lines = [
        f"# {args.algo.upper()} agent `{SHIPPED[args.algo]}`", "",
        f"Stable-Baselines3 {args.algo.upper()} on `SUR-Obstacles-v0`, shipped seed "
        f"{best['seed']} (best of {len(rows)} on the held-out selection set).", "",
        "## How it was made", "",
        f"- command: `{args.command or f'sur-train --algo {args.algo} --seeds ...'}`",
        f"- shipped with: `python -m train.ship --algo {args.algo} --runs {args.runs}`",
        f"- hyperparameters: `{s['hyperparams_file']}` (copied below)",
        f"- timesteps: {s['timesteps']:,}; wall time {s['wall_time_s'] / 60:.1f} min on 2 CPU "
        f"cores (two seeds trained in parallel); {s['n_envs']} envs",
        f"- commit: `{s['commit']}`",
        "- training distribution: a pool of procedural layouts, levels and weights below; "
        "selection and evaluation layouts are drawn from other seeds", "",
        "```json", json.dumps(s["config"], indent=2), "```", "",
        "## Evaluation (deterministic actions)", "",
        "Selection set: 20 `procedural-medium` layouts (seeds 700000-700019), one episode "
        "each; paper suite: the six shipped scenarios, seed 0. The leaderboard has the full "
        "protocol with confidence intervals.", "",
        "| seed | timesteps | wall time (min) | selection success | selection collisions | "
        "paper-suite success |", "|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['seed']}{' (shipped)' if r is best else ''} | "
                     f"{r['summary']['timesteps']:,} | {r['summary']['wall_time_s'] / 60:.1f} | "
                     f"{r['selection']['success_rate']:.2f} | "
                     f"{r['selection']['collision_rate']:.2f} | "
                     f"{r['paper']['success_rate']:.2f} |")
    lines += ["", "Paper suite, shipped seed: " + ", ".join(
        f"{k}: {'success' if v else 'fail'}" for k, v in best["paper"]["per_scenario"].items()),
        ""]
    (target / "card.md").write_text("\n".join(lines))
    (target / "selection.json").write_text(json.dumps(rows, indent=2, default=str) + "\n")
    print(f"shipped {best['run']} -> {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
