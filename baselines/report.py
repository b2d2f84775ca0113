"""The baselines report: ``python -m baselines.report [--out-dir reports] [--quick]``.

Runs, through ``eval.rollout.run_episodes`` (metrics from ``eval.metrics``; nothing is
computed here but means and counts of those metrics):

1. every baseline on ``table3`` for seeds 0..19 (the paper's Table 3 comparison);
2. SMC-APF on every shipped scenario, seeds 0..4;
3. SMC-APF's ``max_tracking_error_m`` on ``case1_tracking`` (the paper's "< 0.05 m
   without obstacles"), and every baseline's for comparison;
4. SMC-APF on a few procedural layouts (held-out check, seeds 0..9 of
   ``procedural-easy`` and ``procedural-medium``);
5. the cost of ``act`` per robot and step, for 1 and 256 robots.

Writes ``reports/baselines.json`` and ``reports/baselines.md`` (each written to a
temporary file and moved into place, so no half-written report is left) and prints
the Markdown.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import baselines
from eval.rollout import ENV_ID, run_episodes
from sur_gym.scenarios import SHIPPED_SCENARIOS

POLICIES = ("smc-apf", "pid", "fc", "aco")
#: Table 3 of the paper (real pool): length cm, time s, maximum error cm.
PAPER_TABLE3 = {
    "aco": {"path_length_cm": 362, "time_s": 21, "max_error_cm": 9.45},
    "fc": {"path_length_cm": 358, "time_s": 19, "max_error_cm": 8.56},
    "pid": {"path_length_cm": 374, "time_s": 23, "max_error_cm": 9.78},
    "smc-apf": {"path_length_cm": 309, "time_s": 16, "max_error_cm": 5.63},
}
SUMMARY_KEYS = ("path_length_m", "time_s", "max_error_m", "max_tracking_error_m",
                "min_clearance_m", "chattering", "control_effort")


def summarize(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Success count and the means (over all episodes) of the episode metrics."""
    ms = [r["metrics"] for r in results]
    out: dict[str, Any] = {
        "episodes": len(ms),
        "successes": int(sum(m["success"] for m in ms)),
        "collisions": int(sum(m["collisions"] for m in ms)),
        "seeds": [int(r["seed"]) for r in results],
        "failed_seeds": [int(r["seed"]) for r in results if not r["metrics"]["success"]],
    }
    for k in SUMMARY_KEYS:
        vals = np.array([m[k] for m in ms], dtype=float)
        finite = vals[np.isfinite(vals)]
        out[k] = {"mean": float(finite.mean()) if finite.size else math.nan,
                  "max": float(finite.max()) if finite.size else math.nan}
    return out


def per_step_cost(name: str, n: int, steps: int, scenario: str = "table3") -> float:
    """Microseconds of ``policy.act`` per robot and step (env time excluded)."""
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                        scenario=scenario)
    try:
        obs, infos = venv.reset(seed=list(range(n)))
        world = venv.unwrapped.world
        policy = baselines.make_policy(name)
        rows = [{"position": infos["position"][i]} for i in range(n)]
        policy.reset(obs, rows, list(world.scenarios))
        policy.act(obs)  # warm-up
        total = 0.0
        for _ in range(steps):
            t0 = time.perf_counter()
            actions = policy.act(obs)
            total += time.perf_counter() - t0
            obs, *_ = venv.step(actions)
    finally:
        venv.close()
    return 1e6 * total / (steps * n)


def build(quick: bool = False) -> dict[str, Any]:
    seeds20 = range(4) if quick else range(20)
    seeds5 = range(2) if quick else range(5)
    seeds10 = range(2) if quick else range(10)
    report: dict[str, Any] = {"schema": "sur-baselines-report/1", "paper_table3": PAPER_TABLE3}
    t_start = time.time()
    report["table3"] = {p: summarize(run_episodes(baselines.make_policy(p), "table3", seeds20))
                        for p in POLICIES}
    report["smc_apf_shipped"] = {
        s: summarize(run_episodes(baselines.make_policy("smc-apf"), s, seeds5))
        for s in SHIPPED_SCENARIOS}
    case1 = report["smc_apf_shipped"]["case1_tracking"]
    report["case1_tracking_error_m"] = case1["max_tracking_error_m"]
    report["case1_all"] = {
        p: case1 if p == "smc-apf" else summarize(
            run_episodes(baselines.make_policy(p), "case1_tracking", seeds5))
        for p in POLICIES}
    report["procedural"] = {
        s: {p: summarize(run_episodes(baselines.make_policy(p), s, seeds10))
            for p in POLICIES}
        for s in ("procedural-easy", "procedural-medium")}
    report["cost_us_per_robot_step"] = {
        p: {"n=1": per_step_cost(p, 1, 30 if quick else 200),
            "n=256": per_step_cost(p, 256, 5 if quick else 30)} for p in POLICIES}
    report["meta"] = {"quick": quick, "wall_time_s": time.time() - t_start,
                      "python": platform.python_version(), "numpy": np.__version__,
                      "machine": platform.machine(), "processor": platform.processor(),
                      "cpus": os.cpu_count()}
    return report


def _cm(x: float) -> str:
    return f"{100 * x:.1f}"


def markdown(rep: dict[str, Any]) -> str:
    lines = ["# Baselines report", "",
             "Generated by `python -m baselines.report`; every number comes from "
             "`eval.rollout.run_episodes` and `eval.metrics.episode_metrics`."
             + (" **Quick mode (fewer seeds): not the reference numbers.**"
                if rep["meta"]["quick"] else ""), "",
             f"## Table 3 on `table3` ({rep['table3']['smc-apf']['episodes']} seeds each)", "",
             "Means over the seeds; the paper's numbers (real pool) in brackets.", "",
             "| method | success | length (cm) | time (s) | max error (cm) | max tracking "
             "error (cm) | min clearance (cm) |",
             "|---|---|---|---|---|---|---|"]
    for p in ("aco", "fc", "pid", "smc-apf"):
        r, pt = rep["table3"][p], rep["paper_table3"][p]
        lines.append(
            f"| {p} | {r['successes']}/{r['episodes']} | {_cm(r['path_length_m']['mean'])} "
            f"({pt['path_length_cm']}) | {r['time_s']['mean']:.1f} ({pt['time_s']}) | "
            f"{_cm(r['max_error_m']['mean'])} ({pt['max_error_cm']}) | "
            f"{_cm(r['max_tracking_error_m']['mean'])} | {_cm(r['min_clearance_m']['mean'])} |")
    lines += ["", "## SMC-APF on the shipped scenarios", "",
              "| scenario | success | time (s) | length (m) | max error (m) | max tracking "
              "error (m) | min clearance (m) | failed seeds |", "|---|---|---|---|---|---|---|---|"]
    for s, r in rep["smc_apf_shipped"].items():
        lines.append(f"| {s} | {r['successes']}/{r['episodes']} | {r['time_s']['mean']:.1f} | "
                     f"{r['path_length_m']['mean']:.2f} | {r['max_error_m']['mean']:.3f} | "
                     f"{r['max_tracking_error_m']['mean']:.3f} | "
                     f"{r['min_clearance_m']['mean']:.3f} | {r['failed_seeds'] or '-'} |")
    te = rep["case1_tracking_error_m"]
    lines += ["", f"SMC-APF tracking error without obstacles on `case1_tracking`: mean "
              f"{te['mean']:.3f} m, worst {te['max']:.3f} m (target <= 0.05 m).", "",
              "Every baseline on `case1_tracking` (no obstacles; current, force noise and "
              "parameter spread):", "",
              "| method | success | max tracking error (m), mean | worst | time (s) |",
              "|---|---|---|---|---|"]
    for p, r in rep["case1_all"].items():
        lines.append(f"| {p} | {r['successes']}/{r['episodes']} | "
                     f"{r['max_tracking_error_m']['mean']:.3f} | "
                     f"{r['max_tracking_error_m']['max']:.3f} | {r['time_s']['mean']:.1f} |")
    lines += ["",
              "## Held-out check: procedural layouts", "",
              "| scenario | " + " | ".join(POLICIES) + " |", "|---|" + "---|" * len(POLICIES)]
    for s, per in rep["procedural"].items():
        cells = [f"{per[p]['successes']}/{per[p]['episodes']}" for p in POLICIES]
        lines.append(f"| {s} | " + " | ".join(cells) + " |")
    lines += ["", "## Cost of `act` (microseconds per robot per step)", "",
              "| method | n = 1 | n = 256 |", "|---|---|---|"]
    for p, c in rep["cost_us_per_robot_step"].items():
        lines.append(f"| {p} | {c['n=1']:.0f} | {c['n=256']:.1f} |")
    m = rep["meta"]
    lines += ["", f"Measured on {m['machine']} ({m['cpus']} CPUs), Python {m['python']}, "
              f"numpy {m['numpy']}; total wall time {m['wall_time_s']:.0f} s. ACO plans at "
              "reset (not in these numbers; identical planning problems share one plan).", ""]
    return "\n".join(lines)


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", default="reports", help="where to write baselines.{md,json}")
    ap.add_argument("--quick", action="store_true", help="few seeds (a smoke test)")
    args = ap.parse_args(argv)
    rep = build(quick=args.quick)
    md = markdown(rep)
    out = Path(args.out_dir)
    _write_atomic(out / "baselines.json", json.dumps(rep, indent=2, allow_nan=True) + "\n")
    _write_atomic(out / "baselines.md", md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
