"""eval.readme copies the generated leaderboard into the README between its markers."""

import base64

from eval.readme import END, START, update

MD = """# sur-gym leaderboard

reduced protocol: 2 seed groups x 5 episodes

## Table 3 (`table3`): ours beside the paper

| method | Length (cm) ours | paper |
|---|---|---|
| SMC-APF | 277 | 309 |

## Suite `paper`

All scenarios:

| policy | Success (%) |
|---|---|
| smc-apf | 93 |

### `table3`

| policy | Success (%) |
|---|---|
| smc-apf | 100 |
"""


def test_readme_block_is_replaced_and_the_figure_extracted(tmp_path):
    png = b"\x89PNG fake"
    (tmp_path / "leaderboard.md").write_text(MD)
    (tmp_path / "leaderboard.html").write_text(
        f'<img src="data:image/png;base64,{base64.b64encode(png).decode()}" '
        'alt="trajectories table3">')
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{START}\nold table\n{END}\noutro\n")
    update(readme, tmp_path)
    text = readme.read_text()
    assert "old table" not in text and text.startswith("intro") and text.endswith("outro\n")
    block = text[text.index(START):text.index(END)]
    assert "| SMC-APF | 277 | 309 |" in block and "| smc-apf | 93 |" in block
    assert "| smc-apf | 100 |" not in block  # only the suite-wide table
    assert "reduced protocol" in block
    assert (tmp_path / "table3_trajectories.png").read_bytes() == png
    update(readme, tmp_path)  # idempotent
    assert readme.read_text() == text


def test_readme_block_carries_the_multi_robot_suite_when_present(tmp_path):
    multi = ("\n## Multi-robot (`sur_multi_v0`)\n\n### Multi-robot suite `multi-shipped`\n\n"
             "All scenarios:\n\n| policy | Success per agent (%) |\n|---|---|\n| ppo | 75 |\n\n"
             "#### `multi_crossing`\n\n| policy | x |\n|---|---|\n| ppo | 1 |\n")
    (tmp_path / "leaderboard.md").write_text(MD + multi)
    (tmp_path / "leaderboard.html").write_text("")
    readme = tmp_path / "README.md"
    readme.write_text(f"{START}\n{END}\n")
    update(readme, tmp_path)
    text = readme.read_text()
    assert "| ppo | 75 |" in text and "| ppo | 1 |" not in text  # the suite table only
    (tmp_path / "leaderboard.md").write_text(MD)
    update(readme, tmp_path)
    assert "Multi-robot" not in readme.read_text()
