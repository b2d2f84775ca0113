"""Make the env, step it, and render what it sees: the Gymnasium API of sur-gym.

    .venv/bin/python examples/render_env.py [OUT_DIR]     # default out/examples

Writes ``OUT_DIR/table3_frame.png``: the env's own ``rgb_array`` render (top and side
views of the pool, the path, the obstacles, the robot and its sonar beam).
"""

import sys
from pathlib import Path

import gymnasium as gym
import matplotlib.image

import sur_gym  # noqa: F401  (registers SUR-Obstacles-v0, -v1 and -v2)

out_dir = Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples")
out_dir.mkdir(parents=True, exist_ok=True)

env = gym.make("SUR-Obstacles-v2", scenario="table3", render_mode="rgb_array")
obs, info = env.reset(seed=0)
print("observation", obs.shape, "action space", env.action_space)
total = 0.0
for _ in range(50):  # 5 s of random commands (surge, yaw, heave in [-1, 1])
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    total += reward
    if terminated or truncated:
        break
frame = env.render()  # uint8 [height, width, 3]
env.close()
print(f"position {info['position']}, return {total:.2f}, reward terms {info['reward_terms']}")
path = out_dir / "table3_frame.png"
matplotlib.image.imsave(path, frame)
print(f"frame {frame.shape} written to {path}")
