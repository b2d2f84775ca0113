"""Pick the best seed of a training sweep and ship it to ``agents/<name>/``.

``python -m train.ship --algo ppo --runs runs`` evaluates every ``runs/<algo>/seed*/export``
on a held-out selection set, copies the best to ``agents/<name>/``
(``policies.agents.SHIPPED``) and writes its model card (``card.md``) with the command,
hyperparameters, timesteps, wall time, seeds, commit and the evaluation results of every
seed. The selection set: 20 procedural-medium layouts from seeds no training pool uses,
and 42 paper-like layouts (:func:`paper_selection`: perturbations and mirror images of
the paper scenarios that are neither dev, held-out nor training variants), one episode
each at a dev episode seed; none is a leaderboard layout or seed. The shipped seed has
the best mean of the two success rates. (Until the ninth session it was
procedural-medium alone, with the paper suite at the leaderboard's seed 0 as a column:
it picked `ppo-v2`'s weakest seed on paper layouts, and the column showed a leaderboard
seed to whoever shipped.)

``--algo ppo-multi`` does the same for the shared-parameter multi-robot runs
(``runs/ppo_multi/seed*``, from ``sur-train --algo ppo --multi``): selection on 20
``procedural-multi-medium`` layouts (seeds 800000-800019, not the leaderboard's), per-agent
success, every robot driven by the one policy; the second column is the shipped
multi-robot scenarios.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np

from eval import stats
from eval.multi_rollout import evaluate_multi_episodes
from eval.rollout import ENV_ID, run_episodes
from eval.tune_baselines import paper_variants
from policies.agents import AGENTS_DIR, SHIPPED, SHIPPED_MULTI, load_agent_dir
from sur_gym.scenarios import SHIPPED_MULTI_SCENARIOS, SHIPPED_SCENARIOS, Scenario, load_scenario

SELECTION = [f"procedural-medium@{s}" for s in range(700_000, 700_020)]
#: the paper-like half of the selection: every paper scenario with obstacles perturbed
#: with these seeds, each also mirrored, and the tracking scenarios mirrored. Apart from
#: the dev set's perturbations (500000-500199), the held-out report's (100-109), the
#: training pools' (10**7 and up) and every leaderboard layout (tests/test_suites.py)
PAPER_SELECTION_SEEDS = range(700_000, 700_005)
PAPER_SET = "paper-like selection (42 layouts, seed 90000)"
MULTI_SET = "shipped multi-robot scenarios, seeds 0-2"
MULTI_SELECTION = [f"procedural-multi-medium@{s}" for s in range(800_000, 800_020)]
#: the selection episodes' seed: from the dev range (>= 90000), none of the leaderboard's
SELECTION_SEED = 90_000
RUN_FOLDERS = {"ppo": "ppo", "sac": "sac", "ppo-multi": "ppo_multi", "ppo-residual": "ppo",
               "sac-residual": "sac"}


def paper_selection() -> list[Scenario]:
    """The paper-like selection layouts (:data:`PAPER_SELECTION_SEEDS`)."""
    out: list[Scenario] = []
    for name in SHIPPED_SCENARIOS:
        base = load_scenario(name)
        out += paper_variants(base, PAPER_SELECTION_SEEDS, (), mirror_plain=not base.obstacles,
                              mirrored_perturbations=len(PAPER_SELECTION_SEEDS))
    return out


def run_env_id(summary: dict) -> str:
    """The env a run trained on (run.json; runs from before the key trained on v0)."""
    return summary.get("env_id", "SUR-Obstacles-v0")


def selection_score(row: dict) -> tuple[float, float]:
    """What picks the shipped seed: the mean of the procedural-medium and the paper-like
    selection success, then fewer procedural collisions."""
    return (0.5 * (row["selection"]["success_rate"] + row["paper"]["success_rate"]),
            -row["selection"]["collision_rate"])


def evaluate(policy, scenarios, seeds=(0,), env_id: str = ENV_ID) -> dict:
    results = [r for sc in scenarios for r in run_episodes(policy, sc, list(seeds),
                                                           env_id=env_id)]
    ok = [r["metrics"]["success"] for r in results]
    coll = [r["metrics"]["collisions"] for r in results]
    return {"episodes": len(results), "success_rate": float(np.mean(ok)),
            "collision_rate": float(np.mean(coll)),
            "per_scenario": {r["scenario"]: bool(r["metrics"]["success"]) for r in results}
            if len(seeds) == 1 else None}


def evaluate_multi_set(policy, scenarios, seeds=(0,)) -> dict:
    """Per-agent success and collision rates of ``policy`` on every robot."""

    results = evaluate_multi_episodes(policy, [(sc, s) for sc in scenarios for s in seeds],
                                      trajectories=False)
    agents = [(r["scenario"], m) for r in results for m in r["agents"].values()]
    per_scenario: dict[str, list[bool]] = {}
    for name, m in agents:
        per_scenario.setdefault(name, []).append(bool(m["success"]))
    return {"episodes": len(results), "agent_episodes": len(agents),
            "success_rate": float(np.mean([m["success"] for _, m in agents])),
            "collision_rate": float(np.mean([m["collisions"] > 0 for _, m in agents])),
            "per_scenario": {k: float(np.mean(v)) for k, v in per_scenario.items()}}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", choices=sorted({**SHIPPED, **SHIPPED_MULTI}), required=True)
    parser.add_argument("--runs", type=Path, default=Path("runs"))
    parser.add_argument("--command", default="", help="the training command, for the card")
    parser.add_argument("--note", default="", help="a line for the card (e.g. a resume)")
    args = parser.parse_args(argv)
    multi = args.algo in SHIPPED_MULTI
    shipped = {**SHIPPED, **SHIPPED_MULTI}
    rows = []
    for run in sorted((args.runs / RUN_FOLDERS[args.algo]).glob("seed*")):
        card_file = run / "export" / "card.json"
        if not card_file.is_file():
            continue
        # a residual name ships only residual runs, a plain name only plain ones
        if bool(json.loads(card_file.read_text()).get("residual")) != \
                args.algo.endswith("-residual"):
            continue
        policy = load_agent_dir(run / "export", name=args.algo)
        summary = json.loads((run / "run.json").read_text())
        env_id = run_env_id(summary)  # each run is selected on its own env
        if multi:
            sel = evaluate_multi_set(policy, MULTI_SELECTION, seeds=(SELECTION_SEED,))
            paper = evaluate_multi_set(policy, SHIPPED_MULTI_SCENARIOS, seeds=(0, 1, 2))
        else:
            sel = evaluate(policy, SELECTION, seeds=(SELECTION_SEED,), env_id=env_id)
            paper = evaluate(policy, paper_selection(), seeds=(SELECTION_SEED,),
                             env_id=env_id)
        rows.append({"run": str(run), "seed": summary["seed"], "selection": sel,
                     "paper": paper, "summary": summary,
                     "paper_set": MULTI_SET if multi else PAPER_SET})
        print(f"{run}: selection success {sel['success_rate']:.2f}, "
              f"paper {paper['success_rate']:.2f}")
    if not rows:
        raise SystemExit(f"no exported runs under {args.runs / RUN_FOLDERS[args.algo]}")
    if multi:
        best = max(rows, key=lambda r: (r["selection"]["success_rate"],
                                        -r["selection"]["collision_rate"]))
    else:
        best = max(rows, key=selection_score)
    target = AGENTS_DIR / shipped[args.algo]
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(Path(best["run"]) / "export", target)
    s = best["summary"]
    if multi:
        what = ("shared-parameter PPO driving every robot of `sur_multi_v0` "
                f"(trained on `{s['scenario']}`, {s['n_robots']} robots x {s['n_worlds']} "
                "worlds)")
        envs = f"{s['n_worlds']} worlds x {s['n_robots']} robots"
        protocol = ("Selection set: 20 `procedural-multi-medium` layouts (seeds "
                    f"800000-800019), one episode each (episode seed {SELECTION_SEED}), "
                    "per-agent success; second column: the shipped multi-robot scenarios, "
                    "seeds 0-2. The leaderboard's multi-robot section has the full protocol "
                    "with confidence intervals.")
        second = "shipped multi scenarios, per-agent success"
    else:
        residual = json.loads((Path(best["run"]) / "export" / "card.json").read_text()).get(
            "residual")
        what = f"{s['algo'].upper()} on `{run_env_id(s)}`" + (
            f", correcting `{residual['base']}` (action = clip(base + {residual['scale']} x "
            "correction), train/residual.py)" if residual else "")
        envs = f"{s['n_envs']} envs"
        protocol = ("Selection set: 20 `procedural-medium` layouts (seeds 700000-700019) and "
                    f"{len(paper_selection())} paper-like layouts (each paper scenario with "
                    "obstacles perturbed with seeds 700000-700004, each also mirrored; the "
                    "tracking scenarios mirrored), one episode each (episode seed "
                    f"{SELECTION_SEED}); the shipped seed has the best mean of the two "
                    "success rates. The leaderboard has the paper suite and the full "
                    "protocol with confidence intervals.")
        second = "paper-like selection success"
    lines = [
        f"# {args.algo.upper()} agent `{shipped[args.algo]}`", "",
        f"Stable-Baselines3 {what}, shipped seed {best['seed']} (best of {len(rows)} on the "
        "held-out selection set).", "",
        "## How it was made", "",
        f"- command: `{args.command or f'sur-train --algo {args.algo} --seeds ...'}`",
        f"- shipped with: `python -m train.ship --algo {args.algo} --runs {args.runs}`",
        f"- hyperparameters: `{s['hyperparams_file']}` (copied below)",
        f"- timesteps: {s['timesteps']:,}; wall time {s['wall_time_s'] / 60:.1f} min (of the "
        f"last training call) on 2 CPU cores shared with the other seeds; {envs}",
        f"- commit: `{s['commit']}`",
        "- training distribution: procedural layouts (levels and weights below); selection "
        "and evaluation layouts are drawn from other seeds",
        *([f"- {args.note}"] if args.note else []), "",
        "```json", json.dumps(s["config"], indent=2), "```", "",
        "## Evaluation (deterministic actions)", "", protocol, "",
        "| run | timesteps | wall time (min) | selection success | selection collisions | "
        f"{second} |", "|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {Path(r['run']).name}{' (shipped)' if r is best else ''} | "
                     f"{r['summary']['timesteps']:,} | {r['summary']['wall_time_s'] / 60:.1f} | "
                     f"{r['selection']['success_rate']:.2f} | "
                     f"{r['selection']['collision_rate']:.2f} | "
                     f"{r['paper']['success_rate']:.2f} |")
    sel_rates = [r["selection"]["success_rate"] for r in rows]
    paper_rates = [r["paper"]["success_rate"] for r in rows]
    lines += ["", f"Across the {len(rows)} seed(s) (mean, 95 % bootstrap interval over seeds): "
              f"selection {stats.across_seeds_text(sel_rates)}, {second} "
              f"{stats.across_seeds_text(paper_rates)}; "
              f"the shipped seed: {best['selection']['success_rate']:.2f} and "
              f"{best['paper']['success_rate']:.2f}."]
    per = best["paper"]["per_scenario"] or {}
    lines += ["", "Shipped seed, per scenario: " + ", ".join(
        f"{k}: {('success' if v else 'fail') if isinstance(v, bool) else f'{v:.2f}'}"
        for k, v in per.items()), ""]
    (target / "card.md").write_text("\n".join(lines))
    (target / "selection.json").write_text(json.dumps(rows, indent=2, default=str) + "\n")
    print(f"shipped {best['run']} -> {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
