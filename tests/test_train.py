"""Training pipeline: CLI smoke runs, resume, determinism, agent files."""

import json
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from policies.agents import AgentLoadError, load_agent_dir, load_agent_file
from train.cli import main as train_main
from train.config import ConfigError, load_config

SMALL = """
common: &common
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true}
  distribution: {levels: {easy: 1.0}, pool_size: 3}
SUR-Obstacles-v1:
  <<: *common
  n_envs: 4
  n_timesteps: 256
  hyperparams: HYPER
"""
PPO_HYPER = "{n_steps: 32, batch_size: 64, n_epochs: 2, policy_kwargs: {net_arch: [16, 16]}}"
SAC_HYPER = ("{learning_starts: 64, batch_size: 32, buffer_size: 2000, train_freq: 4, "
             "gradient_steps: 1, policy_kwargs: {net_arch: [16, 16]}}")


def small_config(tmp_path: Path, algo: str) -> Path:
    path = tmp_path / f"{algo}.yml"
    path.write_text(SMALL.replace("HYPER", PPO_HYPER if algo == "ppo" else SAC_HYPER))
    return path


def run_cli(tmp_path, algo, *extra):
    args = ["--algo", algo, "--hyperparams", str(small_config(tmp_path, algo)), "--out",
            str(tmp_path / "runs"), "--eval-freq", "128", "--checkpoint-freq", "128",
            "--no-progress", *extra]
    assert train_main(args) == 0
    return tmp_path / "runs" / algo / "seed0"


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_smoke_training_through_the_cli_writes_everything(tmp_path, algo):
    run = run_cli(tmp_path, algo, "--timesteps", "256")
    summary = json.loads((run / "run.json").read_text())
    assert summary["timesteps"] >= 256 and summary["algo"] == algo
    assert (run / "final_model.zip").is_file() and (run / "vecnormalize.pkl").is_file()
    assert list((run / "checkpoints").glob("model_*_steps.zip"))
    assert list((run / "tb").iterdir())  # TensorBoard events
    assert (run / "eval" / "evaluations.npz").is_file()  # held-out evaluation ran
    policy = load_agent_dir(run / "export")
    actions = policy.act(np.zeros((3, policy.obs_dim)))
    assert actions.shape == (3, 3) and np.all(np.abs(actions) <= 1)


def test_resume_continues_the_step_count(tmp_path):
    run = run_cli(tmp_path, "ppo", "--timesteps", "256")
    first = json.loads((run / "run.json").read_text())["timesteps"]
    run_cli(tmp_path, "ppo", "--timesteps", "512", "--resume", "--trust-model")
    summary = json.loads((run / "run.json").read_text())
    assert summary["resumed_from_steps"] > 0
    assert summary["resumed_from_steps"] <= first
    assert summary["timesteps"] >= 512
    steps = sorted(int(p.stem.split("_")[1]) for p in (run / "checkpoints").glob("model_*.zip"))
    assert steps[-1] >= 512 and steps[0] == 128  # the first run's checkpoints are kept


def test_same_seed_trains_the_same_model(tmp_path):
    import torch

    runs = []
    for k in range(2):
        d = tmp_path / f"r{k}"
        d.mkdir()
        runs.append(run_cli(d, "ppo", "--timesteps", "256"))
    a = torch.load(runs[0] / "export" / "policy.pt", weights_only=True)
    b = torch.load(runs[1] / "export" / "policy.pt", weights_only=True)
    assert a.keys() == b.keys()
    for key in a:
        assert torch.equal(a[key], b[key]), key


def test_sb3_zip_needs_the_trust_flag_and_corrupt_files_are_named(tmp_path):
    run = run_cli(tmp_path, "ppo", "--timesteps", "128")
    with pytest.raises(AgentLoadError, match="trust"):
        load_agent_file(run / "final_model.zip")
    assert load_agent_file(run / "final_model.zip", trust=True).act(np.zeros((1, 28))).shape \
        == (1, 3)
    # a checkpoint reads the observation statistics saved with it, not the final ones
    import pickle

    ckpt = run / "checkpoints" / "model_128_steps.zip"
    with (run / "checkpoints" / "model_vecnormalize_128_steps.pkl").open("rb") as f:
        saved = pickle.load(f).obs_rms
    np.testing.assert_allclose(load_agent_file(ckpt, trust=True).obs_mean, saved.mean)
    with (run / "vecnormalize.pkl").open("rb") as f:
        final = pickle.load(f).obs_rms
    np.testing.assert_allclose(load_agent_file(run / "final_model.zip", trust=True).obs_mean,
                               final.mean)
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(AgentLoadError, match="bad.zip"):
        load_agent_file(bad, trust=True)
    broken = tmp_path / "broken.zip"
    with zipfile.ZipFile(broken, "w") as z:
        z.writestr("other", "x")
    with pytest.raises(AgentLoadError, match="broken.zip"):
        load_agent_file(broken, trust=True)
    # an exported folder whose weights were modified fails its checksum
    export = tmp_path / "export"
    shutil.copytree(run / "export", export)
    (export / "policy.pt").write_bytes(b"garbage")
    with pytest.raises(AgentLoadError, match="checksum"):
        load_agent_dir(export)


def test_hyperparameter_file_errors_name_the_problem(tmp_path):
    bad = tmp_path / "bad.yml"
    bad.write_text("SUR-Obstacles-v1: {n_envs: 0, n_timesteps: 10}\n")
    with pytest.raises(ConfigError, match="n_envs"):
        load_config("ppo", bad)
    bad.write_text("SUR-Obstacles-v1: {n_timesteps: 10, learning_rat: 1}\n")
    with pytest.raises(ConfigError, match="learning_rat"):
        load_config("ppo", bad)
    with pytest.raises(ConfigError, match="not found"):
        load_config("ppo", tmp_path / "missing.yml")
    from train.config import HYPERPARAMS_DIR

    shipped = sorted(HYPERPARAMS_DIR.glob("*.yml"))
    assert len(shipped) >= 5
    for path in shipped:  # the shipped files are valid (ppo.yml, ppo-residual.yml, ...)
        assert load_config(path.stem.split("-")[0], path).n_timesteps > 0


def test_a_file_trains_on_the_default_env_or_else_its_newest_block(tmp_path):
    from sur_gym.registration import ENV_IDS
    from train.config import ENV_ID, config_env_id

    older, newer = ENV_IDS[0], ENV_IDS[-1]
    path = tmp_path / "h.yml"
    path.write_text(f"{older}: {{n_timesteps: 10}}\n")
    assert config_env_id("ppo", path) == older  # a file written for an older version
    assert load_config("ppo", path).n_timesteps == 10
    blocks = {older: 10, newer: 20, ENV_ID: 30}  # (ENV_ID may be the newest)
    path.write_text("".join(f"{e}: {{n_timesteps: {n}}}\n" for e, n in blocks.items()))
    assert config_env_id("ppo", path) == ENV_ID and load_config("ppo", path).n_timesteps == 30
    assert config_env_id("ppo", path, env_id=older) == older  # --env-id wins
    path.write_text("CartPole-v1: {n_timesteps: 10}\n")
    with pytest.raises(ConfigError, match="no block for any env id"):
        load_config("ppo", path)


def test_tightened_layouts_are_valid_and_near_the_surface():
    from sur_gym.parameters import HULL_RADIUS_M
    from sur_gym.scenarios import Scenario, generate_procedural
    from train.distribution import LayoutPool, tighten

    rng = np.random.default_rng(0)
    moved = 0
    for level in ("easy", "medium", "hard"):
        for seed in range(10):
            original = generate_procedural(level, seed)
            tight = tighten(original, rng)
            Scenario.model_validate(tight.to_dict())  # still a valid scenario
            top = max(p[2] for p in tight.robots[0].path_m)
            if tight is not original:
                moved += 1
                # lifted toward the surface, the hull still at least 8 cm under it
                assert max(p[2] for p in original.robots[0].path_m) < top
                assert top <= -HULL_RADIUS_M - 0.08 + 1e-9
    assert moved >= 25
    pool = LayoutPool({"easy": 1.0}, 6, seed=1, tight_fraction=1.0)
    again = LayoutPool({"easy": 1.0}, 6, seed=1, tight_fraction=1.0)
    assert [s.to_dict() for s in pool.pools[0]] == [s.to_dict() for s in again.pools[0]]
    assert all(s.name.endswith("+tight") for s in pool.pools[0])
    mixed = LayoutPool({"medium": 1.0}, 40, seed=1, one_way_fraction=0.5)
    n_one_way = sum(s.name.endswith("+one-way") for s in mixed.pools[0])
    assert 8 <= n_one_way <= 32  # binomial(40, 0.5): outside this range p < 1e-4
    plain = LayoutPool({"medium": 1.0}, 5, seed=1)
    assert not any("+one-way" in s.name for s in plain.pools[0])
    cleared = LayoutPool({"easy": 1.0}, 40, seed=1, clear_fraction=0.5)
    empty = [s for s in cleared.pools[0] if s.name.endswith("+clear")]
    assert 8 <= len(empty) <= 32 and all(not s.obstacles for s in empty)
    assert all(s.obstacles for s in cleared.pools[0] if not s.name.endswith("+clear"))


def test_paper_like_layouts_vary_the_paper_scenarios_and_never_the_test_ones():
    """``paper_fraction``: that share of resets draws from a pool of perturbed or mirrored
    paper scenarios, none of them a shipped layout or a held-out report variant, and the
    procedural pools (and their reset stream without it) stay as they were."""
    from eval.tune_baselines import test_episodes
    from sur_gym.scenarios import SHIPPED_SCENARIOS, load_scenario
    from train.distribution import LayoutPool

    pool = LayoutPool({"easy": 1.0}, 60, seed=3, paper_fraction=0.4)
    plain = LayoutPool({"easy": 1.0}, 60, seed=3)
    assert [s.to_dict() for s in pool.pools[0]] == [s.to_dict() for s in plain.pools[0]]
    held_out = {s.name if hasattr(s, "name") else s for s, _, _ in test_episodes(1)}
    names = [s.name for s in pool.paper_pool]
    assert len(names) == 60 and not set(names) & (held_out | set(SHIPPED_SCENARIOS))
    assert {n.split("~")[0] for n in names} == set(SHIPPED_SCENARIOS)  # all six drawn
    assert 10 <= sum(n.endswith("~mirror-y") for n in names) <= 50
    for s in pool.paper_pool:
        base = load_scenario(s.name.split("~")[0])
        assert len(s.obstacles) == len(base.obstacles)
        if base.obstacles:  # moved: at least one obstacle centre differs
            assert "~perturb@" in s.name
            assert any(not np.allclose(a.center_m, b.center_m)
                       for a, b in zip(s.obstacles, base.obstacles, strict=True))
    rng = np.random.default_rng(0)
    drawn = sum("~" in pool.sample(rng).name for _ in range(2000))
    assert 700 <= drawn <= 900  # binomial(2000, 0.4): p < 1e-6 outside
    with pytest.raises(ValueError, match="paper_fraction"):
        LayoutPool({"easy": 1.0}, 5, seed=0, paper_fraction=1.0)


def test_paper_like_layouts_move_obstacles_across_the_path_as_far_as_configured():
    """``paper_across_m``: the thin post of ``table3`` (on its straight path, which runs
    along x) ends up at most that far beside the line, and the draws use the range."""
    from train.distribution import LayoutPool

    def post_offsets(across_m):
        pool = LayoutPool({"easy": 1.0}, 150, seed=5, paper_fraction=0.5,
                          paper_across_m=across_m)
        return np.array([abs(s.obstacles[0].center_m[1] - s.path_array(0)[0, 1])
                         for s in pool.paper_pool if s.name.startswith("table3")])

    narrow, wide = post_offsets(0.15), post_offsets(0.3)
    assert len(narrow) >= 10 and len(wide) >= 10
    assert narrow.max() <= 0.15 + 1e-9 < wide.max() <= 0.3 + 1e-9
    assert (wide > 0.2).sum() >= 2  # uniform on [-0.3, 0.3]: a third of the draws


def test_paper_weights_set_how_often_each_paper_scenario_is_drawn():
    """``paper_weights``: the paper-like pool's layouts start from the weighted scenarios
    only (one left out weighs 0), about in proportion; a pool without weights draws as it
    did; an unknown scenario name or a bad weight is a config error naming it."""
    from pydantic import ValidationError

    from train.config import DistributionSpec
    from train.distribution import LayoutPool

    def bases(weights):
        pool = LayoutPool({"easy": 1.0}, 200, seed=7, paper_fraction=0.5,
                          paper_weights=weights)
        return [s.name.split("~")[0] for s in pool.paper_pool]

    drawn = bases({"table3": 3.0, "case2_static": 1.0})
    assert set(drawn) == {"table3", "case2_static"}
    assert 125 <= drawn.count("table3") <= 175  # binomial(200, 0.75): p < 1e-4 outside
    unweighted = LayoutPool({"easy": 1.0}, 200, seed=7, paper_fraction=0.5)
    assert bases(None) == [s.name.split("~")[0] for s in unweighted.paper_pool]
    assert len(set(bases(None))) == 6
    with pytest.raises(ValidationError, match="table4"):
        DistributionSpec(paper_fraction=0.5, paper_weights={"table4": 1.0})
    with pytest.raises(ValidationError, match="positive sum"):
        DistributionSpec(paper_fraction=0.5, paper_weights={"table3": 0.0})


def test_frame_stacked_agent_sees_what_vecframestack_gave_it_in_training(tmp_path):
    """The exported policy's own history must equal SB3's VecFrameStack over the same
    normalised observations, across an autoreset, or the agent acts on inputs it never saw."""
    from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

    from sur_gym.sb3 import SURVecEnv

    path = tmp_path / "ppo.yml"
    path.write_text(SMALL.replace("HYPER", PPO_HYPER).replace(
        "n_envs: 4", "n_envs: 4\n  frame_stack: 3"))
    run = tmp_path / "runs" / "ppo" / "seed0"
    assert train_main(["--algo", "ppo", "--hyperparams", str(path), "--out",
                       str(tmp_path / "runs"), "--timesteps", "128", "--eval-freq", "128",
                       "--no-progress"]) == 0
    policy = load_agent_dir(run / "export")
    assert policy.frame_stack == 3 and json.loads(
        (run / "export" / "card.json").read_text())["obs_dim"] == 3 * policy.obs_dim
    base = VecNormalize(SURVecEnv(2, scenario="table3"), training=False, norm_reward=False)
    base.obs_rms.mean, base.obs_rms.var = policy.obs_mean, policy.obs_std**2 - 1e-8
    stacked = VecFrameStack(base, 3)
    stacked.seed(0)
    want = stacked.reset()
    raw = base.get_original_obs()
    policy.reset(raw)
    seen = []
    original = policy.sb3_policy.predict
    policy.sb3_policy.predict = lambda x, deterministic: (seen.append(x.copy()) or
                                                          original(x, deterministic))
    ended = False
    for _ in range(700):  # table3 times out at 60 s: one autoreset on the way
        actions = policy.act(raw)
        np.testing.assert_allclose(seen[-1], want, rtol=1e-5, atol=1e-5)
        want, _, dones, _ = stacked.step(actions)
        raw = base.get_original_obs()
        if dones.any():
            ended = True
            policy.reset(raw, mask=dones)
    assert ended


def test_single_robot_init_from_starts_at_the_shipped_agent_and_resume_keeps_the_record(
        tmp_path):
    """`sur-train --algo ppo --init-from ppo` (with heading shaping and the held-out
    evaluation on): the run starts from the shipped weights (its first checkpoint is close
    to them, not to a fresh network), and the warm-start record survives a resume."""
    import torch

    path = tmp_path / "ppo.yml"
    cfg_text = Path("train/hyperparams/ppo.yml").read_text()
    cfg_text = cfg_text.replace("n_envs: 16", "n_envs: 4\n  shaping: {heading_per_s: 1.0}").replace(
        "n_steps: 256", "n_steps: 32").replace("batch_size: 512", "batch_size: 64").replace(
        "n_epochs: 10", "n_epochs: 1").replace("pool_size: 300", "pool_size: 3")
    path.write_text(cfg_text)
    args = ["--algo", "ppo", "--hyperparams", str(path), "--out", str(tmp_path / "runs"),
            "--eval-freq", "128", "--checkpoint-freq", "128", "--no-progress",
            "--init-from", "ppo-v0", "--env-id", "SUR-Obstacles-v0"]  # its own config
    assert train_main([*args, "--timesteps", "128"]) == 0
    run = tmp_path / "runs" / "ppo" / "seed0"
    shipped = torch.load(Path("agents/ppo-v0/policy.pt"), weights_only=True)
    ours = torch.load(run / "export" / "policy.pt", weights_only=True)
    key = "mlp_extractor.policy_net.0.weight"
    moved = (ours[key] - shipped[key]).abs().max().item()
    assert moved < 0.05 * shipped[key].abs().max().item()  # fine-tuned, not re-initialised
    assert json.loads((run / "run.json").read_text())["warm_start"]["name"] == "ppo"
    assert train_main([*args, "--timesteps", "256", "--resume", "--trust-model"]) == 0
    summary = json.loads((run / "run.json").read_text())
    assert summary["resumed_from_steps"] == 128 and summary["warm_start"]["name"] == "ppo"
    assert json.loads((run / "export" / "card.json").read_text())["warm_start"]["name"] == "ppo"


def test_warm_start_copies_a_shipped_agent_and_refuses_another_network():
    """`sur-train --multi --init-from ppo-v2` starts from that agent: the new model must
    act exactly as it does; a model with another network is a clear error, and so is a
    plain network started from a mirror-equivariant agent (ppo-v3; ppo-v4 and ppo-v5, `ppo`, also
    has one more input, its coin)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from policies.agents import load_agent
    from sur_gym.sb3 import MultiSURVecEnv
    from train.export import warm_start

    cfg = load_config("ppo", env_id="SUR-Obstacles-v0")  # ppo-v0's own network
    env = VecNormalize(MultiSURVecEnv(1, "multi_crossing"), **cfg.normalize.model_dump())
    model = PPO(cfg.policy, env, seed=0, device="cpu", **cfg.hyperparams)
    with pytest.raises(AgentLoadError, match="network does not match"):
        warm_start(model, env, "ppo-v3")  # mirror-equivariant: other buffers, other forward
    with pytest.raises(AgentLoadError, match="inputs of size 29 cannot start a ppo model with "
                                             "inputs of size 28"):
        warm_start(model, env, "ppo")  # ppo-v5 also sees its coin
    assert warm_start(model, env, "ppo-v2")["name"] == "ppo"
    shipped = load_agent("ppo-v2")
    obs = np.random.default_rng(0).normal(size=(5, shipped.obs_dim))
    ours, _ = model.policy.predict(env.normalize_obs(obs).astype(np.float32), deterministic=True)
    np.testing.assert_allclose(np.clip(ours, -1, 1), shipped.act(obs), atol=1e-6)
    assert env.obs_rms.count >= 1e4  # the statistics are kept, not overwritten at once
    small = PPO("MlpPolicy", env, seed=0, device="cpu", policy_kwargs={"net_arch": [8]})
    with pytest.raises(AgentLoadError, match="network does not match"):
        warm_start(small, env, "ppo-v2")


def test_heading_shaping_charges_one_minus_cos_of_the_heading_error_per_second():
    """Pointing along the path costs nothing, pointing back 2 w per second; at the end of
    an episode the terminal observation (not the next episode's first) gives the angle."""
    from gymnasium import spaces
    from stable_baselines3.common.vec_env import VecEnv

    from sur_gym.world import observation_layout
    from train.shaping import HeadingShaping

    tx = observation_layout(1)["path_tangent_body"].start
    dim = observation_layout(1)["sensor_range"].stop

    class Scripted(VecEnv):
        def __init__(self):
            super().__init__(3, spaces.Box(-np.inf, np.inf, (dim,), np.float32),
                             spaces.Box(-1, 1, (3,), np.float32))

        def reset(self):
            return np.zeros((3, dim), np.float32)

        def step_async(self, actions):
            pass

        def step_wait(self):
            obs = np.zeros((3, dim), np.float32)
            obs[:, tx] = [1.0, -1.0, 1.0]  # along, backwards, a fresh episode's first
            terminal = np.zeros(dim, np.float32)
            terminal[tx] = 0.0  # the robot ended its episode at 90 degrees
            infos = [{}, {}, {"terminal_observation": terminal}]
            return obs, np.full(3, 0.5, np.float32), np.array([False, False, True]), infos

        def close(self):
            pass

        def get_attr(self, name, indices=None):
            return [None] * 3

        def set_attr(self, name, value, indices=None):
            pass

        def env_method(self, name, *args, indices=None, **kwargs):
            return [None] * 3

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * 3

    env = HeadingShaping(Scripted(), heading_per_s=2.0, dt_s=0.1)
    env.reset()
    env.step_async(np.zeros((3, 3)))
    _, rewards, _, _ = env.step_wait()
    np.testing.assert_allclose(rewards, [0.5, 0.5 - 2.0 * 2.0 * 0.1, 0.5 - 2.0 * 1.0 * 0.1],
                               rtol=1e-6)
    with pytest.raises(ValueError, match="heading_per_s"):
        HeadingShaping(Scripted(), heading_per_s=-1.0)


def test_action_repeat_holds_each_robots_action_and_is_the_training_envs_motion():
    """An agent trained at an m-times longer control period chooses on a robot's first
    step after reset and every m-th step after, holding the action in between; the env
    that trains it (dt m x 0.1 s in m substeps) moves the robot exactly as m held 0.1 s
    steps do."""
    import gymnasium as gym
    from gymnasium import spaces

    import sur_gym  # noqa: F401
    from policies.agents import SB3Policy
    from train.config import BASE_DT_S, control_kwargs

    class Counting:  # stands in for an SB3 policy: action = how often it was asked
        observation_space = spaces.Box(-np.inf, np.inf, (28,), np.float32)

        def __init__(self):
            self.calls = 0

        def predict(self, x, deterministic=True):
            self.calls += 1
            return np.full((len(x), 3), self.calls / 10.0), None

    policy = SB3Policy(Counting(), None, None, action_repeat=3)
    obs = np.zeros((2, 28))
    policy.reset(obs)
    seen = [policy.act(obs)[:, 0].tolist() for _ in range(4)]
    assert seen == [[0.1, 0.1], [0.1, 0.1], [0.1, 0.1], [0.2, 0.2]]
    policy.reset(obs, mask=np.array([False, True]))  # robot 1 starts a new episode
    assert policy.act(obs)[:, 0].tolist() == [0.2, 0.3]
    with pytest.raises(AgentLoadError, match="frame_stack"):
        SB3Policy(Counting(), None, None, action_repeat=2, frame_stack=2)

    cfg = load_config("sac").model_copy(update={"action_repeat": 4})
    assert control_kwargs(cfg) == {"dt_s": 4 * BASE_DT_S, "substeps": 4}
    action = np.array([1.0, 0.3, -0.2], np.float32)
    fine = gym.make("SUR-Obstacles-v0", scenario="table3")
    coarse = gym.make("SUR-Obstacles-v0", scenario="table3", **control_kwargs(cfg))
    fine.reset(seed=0)
    coarse.reset(seed=0)
    for _ in range(8):
        fine_info = fine.step(action)[4]
    for _ in range(2):
        coarse_info = coarse.step(action)[4]
    np.testing.assert_array_equal(fine_info["position"], coarse_info["position"])
    np.testing.assert_array_equal(fine_info["velocity"], coarse_info["velocity"])


def test_action_repeat_config_errors_name_the_conflict(tmp_path):
    path = tmp_path / "sac.yml"
    base = Path("train/hyperparams/sac.yml").read_text()
    path.write_text(base.replace("  n_envs: 8\n", "  n_envs: 8\n  action_repeat: 4\n"
                                 "  env_kwargs: {dt_s: 0.2}\n"))
    with pytest.raises(ConfigError, match="action_repeat sets the control period"):
        load_config("sac", path, env_id="SUR-Obstacles-v0")
    path.write_text(base.replace("  n_envs: 8\n", "  n_envs: 8\n  action_repeat: 0\n"))
    with pytest.raises(ConfigError, match="action_repeat"):
        load_config("sac", path, env_id="SUR-Obstacles-v0")


def test_an_action_repeat_run_exports_agents_that_hold_their_actions(tmp_path):
    path = small_config(tmp_path, "sac")
    path.write_text(path.read_text().replace("  n_envs: 4\n", "  n_envs: 4\n  action_repeat: 2\n"))
    assert train_main(["--algo", "sac", "--hyperparams", str(path), "--out",
                       str(tmp_path / "runs"), "--eval-freq", "128", "--checkpoint-freq",
                       "128", "--no-progress", "--timesteps", "256"]) == 0
    run = tmp_path / "runs" / "sac" / "seed0"
    assert load_agent_dir(run / "export").action_repeat == 2
    assert load_agent_file(run / "final_model.zip", trust=True).action_repeat == 2
    assert load_agent_file(run / "checkpoints" / "model_128_steps.zip",
                           trust=True).action_repeat == 2


PRETRAIN = ("  pretrain: {teacher: smc-apf, rounds: 1, steps_per_round: 800, epochs: 40, "
            "batch_size: 64}\n  freeze_actor_steps: WARMUP\n")


def pretrain_config(tmp_path: Path, algo: str, warmup: int = 10_000) -> Path:
    path = small_config(tmp_path, algo)
    text = path.read_text().replace("[16, 16]", "[64, 64]")  # room to imitate the teacher
    path.write_text(text + PRETRAIN.replace("WARMUP", str(warmup)))
    return path


def _teacher_gap(policy, teacher_name: str, scenarios) -> float:
    """Mean squared difference between ``policy``'s and the teacher's actions along the
    teacher's own trajectories (both see the same observations), 6 s on each scenario."""
    import gymnasium as gym

    from policies import load_policy

    teacher = load_policy(teacher_name)
    gaps = []
    for scenario in scenarios:
        env = gym.make("SUR-Obstacles-v0", scenario=scenario)
        obs, _ = env.reset(seed=0)
        teacher.reset(obs[None])
        policy.reset(obs[None])
        for _ in range(60):
            label = teacher.act(obs[None])
            gaps.append(np.mean((policy.act(obs[None]) - label) ** 2))
            obs, *_ = env.step(label[0])
        env.close()
    return float(np.mean(gaps))


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_dagger_pretraining_moves_the_actor_to_the_teacher(tmp_path, algo):
    """The exported actor after imitation (frozen since: warm-up longer than the run)
    acts much more like SMC-APF than an untrained network of the same seed."""
    from train.distribution import LayoutPool

    config = pretrain_config(tmp_path, algo)
    untrained_config = tmp_path / "untrained.yml"
    untrained_config.write_text(config.read_text().split("  pretrain:")[0])
    for out, cfg in (("untrained", untrained_config), ("runs", config)):
        assert train_main(["--algo", algo, "--hyperparams", str(cfg), "--out",
                           str(tmp_path / out), "--timesteps", "64", "--no-progress"]) == 0
    untrained = tmp_path / "untrained" / algo / "seed0"
    run = tmp_path / "runs" / algo / "seed0"
    record = json.loads((run / "pretrain.json").read_text())
    assert [r["round"] for r in record["rounds"]] == [0, 1]
    assert record["rounds"][1]["labels"] == 2 * record["rounds"][0]["labels"] >= 1600
    card = json.loads((run / "export" / "card.json").read_text())
    assert card["pretrain"]["teacher"] == "smc-apf"
    # the training pool's layouts (the run imitated the teacher there; 1600 labels are
    # too few to generalise to new layouts)
    layouts = LayoutPool({"easy": 1.0}, 3, seed=0).pools[0]
    before = _teacher_gap(load_agent_dir(untrained / "export"), "smc-apf", layouts)
    after = _teacher_gap(load_agent_dir(run / "export"), "smc-apf", layouts)
    assert after < 0.5 * before, (before, after)


def test_freeze_actor_trains_only_the_critic_until_the_warmup_ends(tmp_path):
    import torch
    from stable_baselines3 import PPO

    from sur_gym.sb3 import SURVecEnv
    from train.imitation import FreezeActor, _actor_parameters

    env = SURVecEnv(4, scenario="procedural-easy")
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=2, seed=0,
                policy_kwargs={"net_arch": [16, 16]}, device="cpu")
    actor = [p.detach().clone() for p in _actor_parameters(model)]
    critic = [p.detach().clone() for p in model.policy.value_net.parameters()]
    model.learn(256, callback=FreezeActor(until_steps=512))
    assert all(torch.equal(a, p) for a, p in zip(actor, _actor_parameters(model)))
    assert not all(torch.equal(c, p) for c, p in zip(critic, model.policy.value_net.parameters()))
    model.learn(256, callback=FreezeActor(until_steps=256), reset_num_timesteps=False)
    assert not all(torch.equal(a, p) for a, p in zip(actor, _actor_parameters(model)))


def test_pretrain_config_errors_name_the_conflict(tmp_path, capsys):
    path = pretrain_config(tmp_path, "ppo")
    path.write_text(path.read_text().replace("n_envs: 4", "n_envs: 4\n  frame_stack: 4"))
    with pytest.raises(ConfigError, match="pretrain.*frame_stack"):
        load_config("ppo", path)
    path.write_text(pretrain_config(tmp_path, "ppo").read_text().replace(
        "rounds: 1", "rounds: -1"))
    with pytest.raises(ConfigError, match="pretrain.rounds"):
        load_config("ppo", path)
    args = ["--algo", "ppo", "--hyperparams", str(pretrain_config(tmp_path, "ppo")), "--out",
            str(tmp_path / "runs"), "--timesteps", "64", "--no-progress", "--init-from", "ppo"]
    assert train_main(args) == 2  # before any run starts, one line
    assert re.search("init-from.*pretrain", capsys.readouterr().err)


def test_dagger_fills_an_off_policy_replay_buffer_with_raw_transitions():
    """SAC pretraining stores the collected transitions as SB3 would: original
    observations (not the normalised ones the network sees), consecutive ones chained."""
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import VecNormalize

    from policies import load_policy
    from sur_gym.sb3 import SURVecEnv
    from train.imitation import Dataset, collect

    def make_env():
        env = SURVecEnv(2, scenario="procedural-easy@3")
        env.seed(7)
        return env

    raw_first = make_env().reset()
    env = VecNormalize(make_env(), norm_reward=False)
    model = SAC("MlpPolicy", env, buffer_size=1000, seed=0, device="cpu",
                policy_kwargs={"net_arch": [16, 16]})
    env.seed(7)  # SB3 seeded it with the model's seed
    data = Dataset()
    collect(model, env, load_policy("smc-apf"), 40, 1.0, np.random.default_rng(0), data)
    buf = model.replay_buffer
    assert buf.pos == 20 and len(data) == 40
    np.testing.assert_allclose(buf.observations[0], raw_first, rtol=1e-6)
    np.testing.assert_array_equal(buf.next_observations[:19], buf.observations[1:20])
    np.testing.assert_array_equal(buf.actions[:20].reshape(40, 3), data.arrays()[1])


def test_keep_imitating_pulls_the_actor_to_the_labels_until_it_has_decayed():
    import torch
    from stable_baselines3 import PPO

    from sur_gym.sb3 import SURVecEnv
    from train.config import PretrainSpec
    from train.imitation import Dataset, KeepImitating, _actor_parameters, _deterministic_action

    env = SURVecEnv(2, scenario="procedural-easy")
    model = PPO("MlpPolicy", env, n_steps=32, seed=0, device="cpu",
                policy_kwargs={"net_arch": [16, 16]})
    rng = np.random.default_rng(0)
    data = Dataset()
    obs = rng.normal(size=(256, env.observation_space.shape[0])).astype(np.float32)
    target = np.tile([0.5, -0.25, 0.1], (256, 1))
    data.add(obs, target)
    spec = PretrainSpec(keep_batches=20, keep_decay_steps=1000, batch_size=64,
                        learning_rate=1e-2)

    def gap():
        with torch.no_grad():
            act = _deterministic_action(model, torch.as_tensor(obs)).numpy()
        return float(np.mean((act - target) ** 2))

    from stable_baselines3.common.logger import configure

    model.set_logger(configure(None, []))
    keep = KeepImitating(data, spec, seed=0)
    keep.init_callback(model)
    before = gap()
    for _ in range(5):
        keep.on_rollout_start()
    assert gap() < 0.1 * before
    model.num_timesteps = 1000  # fully decayed: no more steps
    frozen = [p.detach().clone() for p in _actor_parameters(model)]
    keep.on_rollout_start()
    assert all(torch.equal(a, p) for a, p in zip(frozen, _actor_parameters(model)))


def test_a_keep_imitating_run_resumes_with_its_saved_labels(tmp_path, capsys):
    config = pretrain_config(tmp_path, "ppo", warmup=0)
    config.write_text(config.read_text().replace("batch_size: 64}", "batch_size: 64, "
                                                 "keep_batches: 2}"))
    args = ["--algo", "ppo", "--hyperparams", str(config), "--out", str(tmp_path / "runs"),
            "--checkpoint-freq", "128", "--no-progress"]
    assert train_main([*args, "--timesteps", "128"]) == 0
    run = tmp_path / "runs" / "ppo" / "seed0"
    assert (run / "pretrain_labels.npz").is_file()
    assert train_main([*args, "--timesteps", "256", "--resume", "--trust-model"]) == 0
    assert json.loads((run / "run.json").read_text())["timesteps"] == 256
    (run / "pretrain_labels.npz").unlink()
    assert train_main([*args, "--timesteps", "384", "--resume", "--trust-model"]) == 2
    assert "pretrain_labels.npz is missing" in capsys.readouterr().err


# ----- a command that talks ------------------------------------------------------------
def test_seeds_report_progress_and_end_with_the_run_folder_and_the_eval_command(
        tmp_path, capsys, monkeypatch):
    import shlex

    from policies import load_policy
    from train.cli import build_parser

    monkeypatch.chdir(tmp_path)
    config = small_config(tmp_path, "ppo")
    assert train_main(["--algo", "ppo", "--hyperparams", config.name, "--out", "runs",
                       "--timesteps", "256", "--eval-freq", "128", "--checkpoint-freq",
                       "100000", "--seeds", "0", "1", "--workers", "1"]) == 0
    captured = capsys.readouterr()
    for seed in (0, 1):  # one line per seed now and then, the held-out evaluations too
        assert f"[ppo seed {seed}] training: 0/256 steps" in captured.err
        assert f"[ppo seed {seed}] 256/256 steps (100 %)" in captured.err
        assert f"[ppo seed {seed}] held-out evaluation at 128 steps: success" in captured.err
        assert f"ppo seed {seed}: 256 steps in" in captured.out
        assert f"run folder runs/ppo/seed{seed}" in captured.out
    commands = [line.split("evaluate it: ", 1)[1] for line in captured.out.splitlines()
                if "evaluate it: " in line]
    assert len(commands) == 2
    argv = shlex.split(commands[1])
    assert argv[:2] == ["sur-eval", "run"]
    export = argv[argv.index("--policy") + 1]
    assert export == "runs/ppo/seed1/export" and load_policy(export) is not None
    # --help names every option and its default
    parser = build_parser()
    assert all(action.help for action in parser._actions)
    text = parser.format_help()
    assert "(default: 50000)" in text and "(default: runs)" in text


def test_an_rl_zoo_run_folder_loads_with_its_statistics_and_a_bare_zip_warns(tmp_path):
    import pickle
    import warnings

    run = run_cli(tmp_path, "ppo", "--timesteps", "64")
    # rl_zoo3's layout: logs/<algo>/<env id>_<exp id>/<env id>.zip, <env id>/vecnormalize.pkl
    zoo = tmp_path / "logs" / "ppo" / "SUR-Obstacles-v1_1"
    (zoo / "SUR-Obstacles-v1").mkdir(parents=True)
    shutil.copy(run / "final_model.zip", zoo / "SUR-Obstacles-v1.zip")
    shutil.copy(run / "final_model.zip", zoo / "best_model.zip")
    shutil.copy(run / "vecnormalize.pkl", zoo / "SUR-Obstacles-v1" / "vecnormalize.pkl")
    with (run / "vecnormalize.pkl").open("rb") as f:
        mean = pickle.load(f).obs_rms.mean
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # statistics found: no warning
        for path in (zoo, zoo / "SUR-Obstacles-v1.zip", zoo / "best_model.zip"):
            policy = load_agent_file(path, trust=True)
            np.testing.assert_array_equal(policy.obs_mean, mean)
    with pytest.raises(AgentLoadError, match="trust"):
        load_agent_file(zoo)  # the folder is a zip to SB3: trusted only
    bare = tmp_path / "bare"
    bare.mkdir()
    shutil.copy(run / "final_model.zip", bare / "model.zip")
    with pytest.warns(UserWarning, match="no observation statistics"):
        assert load_agent_file(bare / "model.zip", trust=True).obs_mean is None


def test_a_squashed_gsde_ppo_exports_and_acts_as_sb3_predicts(tmp_path):
    """ppo-sde.yml's policy (gSDE, tanh-squashed): the exported agent rebuilds the same
    network (squash_output needs use_sde beside it) and acts as SB3's deterministic
    predict does, inside [-1, 1] without clipping."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from train.export import export_agent

    cfg = load_config("ppo", Path("train/hyperparams/ppo-sde.yml"))
    assert cfg.hyperparams["use_sde"] and cfg.hyperparams["policy_kwargs"]["squash_output"]
    kwargs = {**cfg.hyperparams, "n_steps": 64, "batch_size": 32,
              "policy_kwargs": {**cfg.hyperparams["policy_kwargs"], "net_arch": [8]}}
    model = PPO("MlpPolicy", gym.make("SUR-Obstacles-v1", scenario="table3"), seed=0,
                device="cpu", **kwargs)
    with torch.no_grad():  # a mean far beyond the bounds, as a trained surge head has
        model.policy.action_net.bias.fill_(3.0)
    agent = load_agent_dir(export_agent(model, None, tmp_path / "sde", {"name": "sde"}))
    obs = np.random.default_rng(0).normal(size=(6, agent.obs_dim))
    expected, _ = model.policy.predict(obs.astype(np.float32), deterministic=True)
    ours = agent.act(obs)
    np.testing.assert_allclose(ours, expected, atol=1e-6)
    assert np.all(np.abs(ours) < 1.0) and np.all(ours > 0.99)  # tanh(3 + ...), not a clip


def test_the_training_benchmark_times_the_shipped_ppo_configuration():
    """sur-bench --train's ``ppo`` row is the configuration the shipped ``ppo`` agent was
    trained with (its card's hyperparameters), not another file's."""
    from policies.agents import AGENTS_DIR, SHIPPED
    from train.bench import TRAIN_ROWS

    algo, env_id, path = TRAIN_ROWS["ppo"]
    card = json.loads((AGENTS_DIR / SHIPPED["ppo"] / "card.json").read_text())
    assert card["env_id"] == env_id

    def known(now, then):
        """``now`` without the settings added after the card was written (``then``), which
        must be off (None or False) in the file"""
        if isinstance(now, dict) and isinstance(then, dict):
            assert all(now[k] in (None, False) for k in now.keys() - then.keys())
            return {k: known(v, then[k]) for k, v in now.items() if k in then}
        if isinstance(now, list) and isinstance(then, list) and len(now) == len(then):
            return [known(a, b) for a, b in zip(now, then)]
        return now

    dumped = load_config(algo, path, env_id=env_id).model_dump()
    assert known(dumped, card["hyperparams"]) == card["hyperparams"]
    plain = load_config(*TRAIN_ROWS["ppo-plain"][::2], env_id=TRAIN_ROWS["ppo-plain"][1])
    # ppo-plain: the same batches with a plain network (ppo.yml keeps 8 epochs)
    batches = ("n_steps", "batch_size")
    assert not plain.mirror and plain.n_envs == card["hyperparams"]["n_envs"]
    assert ({k: plain.hyperparams[k] for k in batches}
            == {k: card["hyperparams"]["hyperparams"][k] for k in batches})


def test_paper_like_layouts_in_random_currents_when_configured():
    """``paper_current_mps``: half the paper-like layouts get a mean current of at most
    that speed, towards any direction; the rest keep their own."""
    from train.distribution import LayoutPool

    wet = LayoutPool({"easy": 1.0}, 120, seed=7, paper_fraction=0.5, paper_current_mps=0.1)
    changed = [s for s in wet.paper_pool if "~current" in s.name]
    assert 40 <= len(changed) <= 80  # binomial(120, 0.5)
    speeds = np.array([s.disturbance.current.speed_mps for s in changed])
    directions = np.array([s.disturbance.current.direction_rad for s in changed])
    assert speeds.max() <= 0.1 and speeds.min() < 0.03 and speeds.max() > 0.07
    assert directions.min() < -2.0 and directions.max() > 2.0
    kept = [s for s in wet.paper_pool if "~current" not in s.name]
    assert all(s.disturbance.current.speed_mps in (0.0, 0.03) for s in kept)  # their own
