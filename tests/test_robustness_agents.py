"""Agent folders under bad input (issue 16; docs/robustness.md): a card is checked
against itself and its files at load time, so a bad one fails there, naming the file,
and never at the first action with a raw numpy or torch error."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from policies.agents import AGENTS_DIR, SHIPPED, AgentLoadError, file_sha256, load_agent_dir

SOURCE = AGENTS_DIR / SHIPPED["ppo"]
#: the network's input size, that of the normalisation statistics (29 for ppo-v5: the
#: observation and its coin)
N = json.loads((SOURCE / "card.json").read_text())["obs_dim"]


@pytest.fixture()
def agent(tmp_path) -> Path:
    folder = tmp_path / "agent"
    shutil.copytree(SOURCE, folder)
    return folder


def edit_card(folder: Path, edit) -> None:
    card = json.loads((folder / "card.json").read_text())
    edit(card)
    (folder / "card.json").write_text(json.dumps(card))


def write_normalization(folder: Path, **arrays) -> None:
    """Replace normalization.npz (keys as given) and record its new checksum, so that only
    the content is wrong."""
    good = dict(np.load(SOURCE / "normalization.npz"))
    good.update(arrays)
    np.savez(folder / "normalization.npz", **{k: v for k, v in good.items() if v is not None})
    digest = file_sha256(folder / "normalization.npz")
    edit_card(folder, lambda c: c["sha256"].update({"normalization.npz": digest}))


def test_the_shipped_agent_loads_and_acts(agent):
    policy = load_agent_dir(agent)
    assert policy.act(np.zeros((2, policy.obs_dim))).shape == (2, 3)


def test_a_card_without_checksums_is_refused_even_with_plausible_weights(agent):
    import torch

    state = torch.load(agent / "policy.pt", weights_only=True)
    torch.save({k: torch.zeros_like(v) for k, v in state.items()}, agent / "policy.pt")
    edit_card(agent, lambda c: c.pop("sha256"))
    with pytest.raises(AgentLoadError, match="sha256"):
        load_agent_dir(agent)


@pytest.mark.parametrize("edit, problem", [
    (lambda c: c["sha256"].pop("normalization.npz"), "no checksum of \\['normalization.npz'\\]"),
    (lambda c: c["sha256"].update({"policy.pt": "abc"}), "sha256.policy.pt"),
    (lambda c: c.update(action_repeat=4, hyperparams={**c["hyperparams"], "action_repeat": 1}),
     "action_repeat: the card says 4, its training config"),
    (lambda c: c.update(frame_stack=2), "frame_stack: the card says 2"),
    (lambda c: c.update(echo_memory=3, hyperparams={**c["hyperparams"], "echo_memory": 0}),
     "echo_memory: the card says 3"),
    (lambda c: c.update(residual={"base": "pid", "scale": 0.5},
                        hyperparams={**c["hyperparams"], "residual": None}),
     "residual: the card says"),
    (lambda c: c.update(residual={"base": "pid", "scale": 9.0}), "residual.scale"),
    (lambda c: c.update(action_repeat=50), "action_repeat"),
    (lambda c: c.update(frame_stack=True), "frame_stack"),
    (lambda c: c.update(action_dim=4), "action_dim"),
    (lambda c: c.update(obs_dim="28"), "obs_dim"),
    (lambda c: c.update(obs_dim=-1), "obs_dim"),
    (lambda c: c.update(algo="dqn"), "dqn"),
    (lambda c: c.update(policy_kwargs={"net_arch": "wide"}), "policy_kwargs"),
    (lambda c: c.update(schema="sur-agent/9"), "schema"),
])
def test_a_card_that_contradicts_itself_or_its_ranges_is_refused(agent, edit, problem):
    edit_card(agent, edit)
    with pytest.raises(AgentLoadError, match=problem) as err:
        load_agent_dir(agent)
    assert "card.json" in str(err.value)


@pytest.mark.parametrize("text", ["{", "[1, 2]", "\xff\xfe", "[" * 100_000])
def test_an_unreadable_card_is_named(agent, text):
    (agent / "card.json").write_bytes(text.encode("latin-1"))
    with pytest.raises(AgentLoadError, match="card.json"):
        load_agent_dir(agent)


@pytest.mark.parametrize("arrays, problem", [
    ({"mean": np.full(N, np.nan)}, "finite"),
    ({"var": np.full(N, np.inf)}, "finite"),
    ({"var": -np.ones(N)}, "var >= 0"),
    ({"mean": np.zeros(N - 1)}, rf"shape \({N},\)"),  # short: a raw broadcast error at act
    ({"mean": np.zeros((N, 1)), "var": np.ones((N, 1))}, rf"shape \({N},\)"),
    ({"clip_obs": np.array(0.0)}, "clip_obs"),
    ({"epsilon": np.array([1e-8, 1e-8])}, "epsilon"),
    ({"epsilon": None}, "no array 'epsilon'"),
    ({"mean": np.array([{"x": 1}] * N, dtype=object)}, "cannot read"),
])
def test_bad_normalization_fails_at_load_naming_the_file(agent, arrays, problem):
    write_normalization(agent, **arrays)
    with pytest.raises(AgentLoadError, match=problem) as err:
        load_agent_dir(agent)
    assert "normalization.npz" in str(err.value)


def test_a_corrupt_normalization_file_with_its_checksum_is_named(agent):
    (agent / "normalization.npz").write_bytes(b"PK\x03\x04 not really a zip")
    digest = file_sha256(agent / "normalization.npz")
    edit_card(agent, lambda c: c["sha256"].update({"normalization.npz": digest}))
    with pytest.raises(AgentLoadError, match="normalization.npz: cannot read"):
        load_agent_dir(agent)


def test_batching_moves_a_learned_agents_actions_by_float32_rounding_only():
    """Why ``--workers 1`` and ``--workers 2`` differ for ``ppo`` (docs/evaluation.md,
    Protocol): the float32 network's matrix products take kernels chosen by batch size
    (MKL: small batches another path), so a robot's action depends on how many robots
    share the call, by rounding only. Baselines act per robot, bit for bit. (Every call
    starts its robots' episodes, as a rollout does: ``ppo`` draws a coin per episode.)"""
    from policies import load_policy

    policy = load_policy("ppo")
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(64, policy.obs_dim))

    def first_action(batch):
        policy.reset(batch)
        return policy.act(batch)

    together = first_action(obs)
    alone = np.concatenate([first_action(obs[i:i + 1]) for i in range(len(obs))])
    pairs = np.concatenate([first_action(obs[i:i + 2]) for i in range(0, len(obs), 2)])
    for other in (alone, pairs):
        assert np.abs(other - together).max() <= 1e-6  # the documented bound
