"""sur-bench: throughput of the SUR envs against Gymnasium's own envs, in the same run.

Every row runs the same loop: random actions drawn from the env's own action space
*before* the clock starts (Gymnasium's ``Box.sample`` alone costs ~70 us, more than our
whole step, and would hide the simulator's speed), then ``step`` and resets (autoreset for
vector envs, counted like Gymnasium's ``benchmark_vector_step``) for a fixed wall time:
- single env: ``gym.make("SUR-Obstacles-v0")`` vs ``gym.make("CartPole-v1")``;
- native vector env at 1, 64 and 1024 robots (robot-steps/s) vs a ``SyncVectorEnv`` of
  single SUR envs (what users would get without the native one).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import gymnasium as gym
import numpy as np

import sur_gym  # noqa: F401
from sur_gym.registration import ENV_IDS

ENV_ID = ENV_IDS[0]


ACTION_BUFFER = 4096


def benchmark_single(env: gym.Env, seconds: float, seed: int = 0) -> float:
    """Steps per second of a single env (resets included, not counted as steps)."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(ACTION_BUFFER)]
    env.reset(seed=seed)
    env.step(actions[0])
    env.reset(seed=seed)
    steps, start = 0, time.perf_counter()
    while True:
        for k in range(256):
            _, _, terminated, truncated, _ = env.step(actions[(steps + k) % ACTION_BUFFER])
            if terminated or truncated:
                env.reset()
        steps += 256
        if time.perf_counter() - start > seconds:
            break
    return steps / (time.perf_counter() - start)


def benchmark_vector(env, seconds: float, seed: int = 0) -> float:
    """Robot-steps per second of a vector env; NEXT_STEP autoreset steps not counted."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(64)]
    env.reset(seed=seed)
    env.step(actions[0])
    env.reset(seed=seed)
    steps, k, start = 0, 0, time.perf_counter()
    previous_done = np.zeros(env.num_envs, dtype=bool)
    while time.perf_counter() - start < seconds:
        _, _, terminated, truncated, _ = env.step(actions[k % len(actions)])
        steps += env.num_envs - int(np.count_nonzero(previous_done))
        previous_done = terminated | truncated
        k += 1
    return steps / (time.perf_counter() - start)


def measure(scenario: str, seconds: float, sizes: list[int], sync_size: int,
            repeat: int = 1) -> dict:
    """Every row ``repeat`` times, interleaved (machine drift hits all rows alike); the
    median is reported."""
    cart = gym.make("CartPole-v1")
    single = gym.make(ENV_ID, scenario=scenario)
    vectors = {n: gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                               scenario=scenario) for n in sizes}
    sync = gym.make_vec(ENV_ID, num_envs=sync_size, vectorization_mode="sync",
                        scenario=scenario)
    samples: dict[str, list[float]] = {}
    for _ in range(repeat):
        samples.setdefault("CartPole-v1 (single)", []).append(benchmark_single(cart, seconds))
        samples.setdefault("SUR single", []).append(benchmark_single(single, seconds))
        for n, venv in vectors.items():
            samples.setdefault(f"SUR vector x{n}", []).append(benchmark_vector(venv, seconds))
        samples.setdefault(f"SUR SyncVectorEnv x{sync_size}", []).append(
            benchmark_vector(sync, seconds))
    for venv in [*vectors.values(), sync]:
        venv.close()
    rows = {name: float(np.median(values)) for name, values in samples.items()}
    ratios = {
        "single / CartPole-v1": rows["SUR single"] / rows["CartPole-v1 (single)"],
    }
    big = max(sizes)
    ratios[f"vector x{big} / SyncVectorEnv x{sync_size}"] = (
        rows[f"SUR vector x{big}"] / rows[f"SUR SyncVectorEnv x{sync_size}"])
    return {"steps_per_s": rows, "ratios": ratios}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="sur-bench", description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="table3")
    parser.add_argument("--seconds", type=float, default=2.0, help="per measurement")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 64, 1024])
    parser.add_argument("--sync-size", type=int, default=64)
    parser.add_argument("--repeat", type=int, default=3, help="median of this many runs")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args(argv)
    started = time.time()
    result = measure(args.scenario, args.seconds, args.sizes, args.sync_size, args.repeat)
    result["meta"] = {
        "scenario": args.scenario, "seconds_per_row": args.seconds, "repeat": args.repeat,
        "python": sys.version.split()[0], "gymnasium": gym.__version__,
        "sur_gym": sur_gym.__version__, "cpu_count": os.cpu_count(),
        "machine": platform.machine(), "processor": platform.processor() or "unknown",
        "wall_time_s": round(time.time() - started, 1),
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"sur-bench on scenario {args.scenario!r} ({os.cpu_count()} CPUs, median of "
          f"{args.repeat} x {args.seconds:g} s per row)")
    print(f"{'environment':34s} {'(robot-)steps/s':>16s}")
    for name, value in result["steps_per_s"].items():
        print(f"{name:34s} {value:16,.0f}")
    for name, value in result["ratios"].items():
        print(f"{name:34s} {value:16.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
