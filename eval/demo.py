"""sur-demo: one episode of a policy on a scenario; prints its Table 3 metrics and writes
a trajectory plot (top and side views, the env's own ``rgb_array`` render)."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import sur_gym  # noqa: F401
from eval.atomic import atomic_open
from eval.cli_common import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    OneLineParser,
    at_least,
    check_output_folder,
    sigterm_as_interrupt,
)
from eval.metrics import Trajectory, episode_metrics
from policies import PolicyError, load_policy
from sur_gym.registration import LATEST_ENV_ID
from sur_gym.scenarios import ScenarioError


def run_demo(policy_name: str, scenario: str, seed: int, out_dir: Path) -> dict:
    import baselines  # noqa: F401  (registers the baselines)

    policy = load_policy(policy_name)
    # the latest id: the episode metrics are the same on every version (they differ in
    # reward only), and v0 prints Gymnasium's "out of date" warning
    env = gym.make(LATEST_ENV_ID, scenario=scenario, render_mode="rgb_array")
    obs, info = env.reset(seed=seed)
    scene = env.unwrapped.scenario
    traj = Trajectory.start(scene, info)
    policy.reset(obs[None], [info], [scene])
    done = False
    while not done:
        action = policy.act(obs[None])[0]
        obs, _, terminated, truncated, info = env.step(action)
        traj.record(action, info)
        done = terminated or truncated
    frame = env.render()
    env.close()
    out_dir.mkdir(parents=True, exist_ok=True)
    image = out_dir / f"demo_{scene.name}.png"
    import matplotlib.image

    with atomic_open(image, "wb") as f:  # no half-written figure
        matplotlib.image.imsave(f, frame, format="png")
    return {"metrics": episode_metrics(traj), "image": image, "scenario": scene.name}


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="sur-demo", description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="smc-apf",
                        help="baseline name, shipped agent or exported agent folder")
    parser.add_argument("--scenario", default="table3", help="scenario name or file")
    parser.add_argument("--seed", type=at_least(0), default=0, help="episode seed")
    parser.add_argument("--out", type=Path, default=Path("out"),
                        help="folder of the trajectory plot")
    args = parser.parse_args(argv)
    try:
        with sigterm_as_interrupt():
            check_output_folder(args.out, "--out")
            result = run_demo(args.policy, args.scenario, args.seed, args.out)
    except (PolicyError, ScenarioError, ValueError) as err:  # bad input: one line
        print(f"sur-demo: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("sur-demo: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    m = result["metrics"]
    print(f"{args.policy} on {result['scenario']} (seed {args.seed})")
    rows = [("success", m["success"]), ("Length (cm)", f"{100 * m['path_length_m']:.1f}"),
            ("Time (s)", f"{m['time_s']:.1f}"), ("Maximum error (cm)",
                                                 f"{100 * m['max_error_m']:.2f}"),
            ("max tracking error, no obstacle near (cm)",
             f"{100 * m['max_tracking_error_m']:.2f}"),
            ("min clearance (cm)", f"{100 * m['min_clearance_m']:.1f}"),
            ("collisions", m["collisions"]), ("control effort", f"{m['control_effort']:.3f}"),
            ("chattering", f"{m['chattering']:.4f}")]
    for name, value in rows:
        print(f"  {name:42s} {value}")
    print(f"trajectory plot: {result['image']}")
    return 0 if np.isfinite(m["time_s"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
