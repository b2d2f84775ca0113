"""The README's first example and every script in ``examples/`` run as a user runs them
(tiny budgets through the scripts' environment variables)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from eval.results import read_results

ROOT = Path(__file__).resolve().parent.parent


def test_the_readmes_first_code_block_runs_and_renders_a_frame():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    assert "render" in block
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    frame = namespace["frame"]
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0  # a picture, not a blank
    namespace["env"].close()


def _run(script: str, out: Path, **env: str) -> str:
    res = subprocess.run([sys.executable, str(ROOT / "examples" / script), str(out)],
                         cwd=ROOT, capture_output=True, text=True, timeout=600,
                         env={**os.environ, **env})
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return res.stdout + res.stderr


def test_render_example_writes_the_frame(tmp_path):
    _run("render_env.py", tmp_path)
    with Image.open(tmp_path / "table3_frame.png") as im:
        assert im.size == (960, 480)


def test_train_evaluate_compare_example_on_a_tiny_budget(tmp_path):
    out = _run("train_evaluate_compare.py", tmp_path, SUR_EXAMPLE_TIMESTEPS="4096",
               SUR_EXAMPLE_EPISODES="2")
    assert "[ppo seed 0] 4,096/4,096 steps (100 %)" in out  # progress lines
    assert (tmp_path / "runs" / "ppo" / "seed0" / "export" / "card.json").is_file()
    ppo, smc = read_results(tmp_path / "ppo.json"), read_results(tmp_path / "smc-apf.json")
    assert [e.seed for e in ppo.episodes] == [e.seed for e in smc.episodes] == [0, 1]
    with Image.open(tmp_path / "ppo_vs_smc-apf.png") as im:
        assert im.size[0] > 1000
    assert "B - A" in out and "Success (%)" in out  # the comparison table
