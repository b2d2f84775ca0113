"""Export a training checkpoint as a safe agent folder (what ``sur-train`` exports at the
end of a run), for runs stopped before their end or to pick an earlier checkpoint:
``python scripts/export_checkpoint.py RUN_DIR/checkpoints/model_<n>_steps.zip OUT_DIR``.
With ``--run-record SEED HYPERPARAMS`` and no ``RUN_DIR/run.json`` yet, it also writes
the run's record as ``sur-train`` would have at the end (timesteps, wall time from
``eval/learning_curve.csv``, config, commit), marked ``stopped_at_checkpoint``, so that
``python -m train.ship`` can select among stopped runs.

The checkpoint and its ``model_vecnormalize_<n>_steps.pkl`` are unpickled, so only export
checkpoints of your own runs. The card records the run's ``agent_io.json``, the
checkpoint it came from and, with ``--run-record``, the training config.
"""

from __future__ import annotations

import argparse
import json
import pickle
from pathlib import Path

from eval.meta import git_commit_sha
from policies.algos import algorithm
from train.config import load_config
from train.export import export_agent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--name", default=None, help="agent name on the card (default: the algo)")
    ap.add_argument("--env-id", default="SUR-Obstacles-v1")
    ap.add_argument("--run-record", nargs=2, metavar=("SEED", "HYPERPARAMS"), default=None)
    args = ap.parse_args()
    run_dir = args.checkpoint.parent.parent
    io = json.loads((run_dir / "agent_io.json").read_text())
    algo = algorithm(io["algo"])
    model = algo.model_class().load(args.checkpoint, device="cpu")
    stats = args.checkpoint.with_name(
        args.checkpoint.stem.replace("model_", "model_vecnormalize_", 1) + ".pkl")
    normalize = None
    if stats.is_file():
        with stats.open("rb") as f:
            normalize = pickle.load(f)  # VecNormalize without its env: statistics only
    config = (load_config(algo.name, args.run_record[1], env_id=args.env_id).model_dump()
              if args.run_record else None)
    export_agent(model, normalize, args.out, {
        "name": args.name or algo.name, "version": "1", "env_id": args.env_id,
        "timesteps": int(model.num_timesteps), "commit": git_commit_sha(),
        "exported_from": str(args.checkpoint), **{k: io[k] for k in io if k != "algo"},
        "hyperparams": config})
    print(f"exported {args.checkpoint} ({model.num_timesteps:,} steps) -> {args.out}")
    if args.run_record and not (run_dir / "run.json").is_file():
        seed, hyperparams = int(args.run_record[0]), args.run_record[1]
        cfg = load_config(algo.name, hyperparams, env_id=args.env_id)
        curve = (run_dir / "eval" / "learning_curve.csv").read_text().splitlines()[1:]
        wall = max((float(row.split(",")[1]) for row in curve), default=float("nan"))
        (run_dir / "run.json").write_text(json.dumps({
            "algo": algo.name, "env_id": args.env_id, "seed": seed,
            "timesteps": int(model.num_timesteps), "wall_time_s": wall, "n_envs": cfg.n_envs,
            "hyperparams_file": hyperparams, "config": cfg.model_dump(),
            "commit": git_commit_sha(), "stopped_at_checkpoint": str(args.checkpoint)},
            indent=2, default=str) + "\n")


if __name__ == "__main__":
    main()
