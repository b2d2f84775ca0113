"""Writing a trained model as a safe agent folder, and warm-starting from one.

:func:`export_agent` writes the folder format that :func:`policies.agents.load_agent_dir`
reads (``policy.pt``, ``normalization.npz``, ``card.json``; see :mod:`policies.agents`);
:func:`warm_start` initialises a new model from such a folder.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from eval.atomic import signals_deferred
from policies.agents import (
    AGENTS_DIR,
    ARCHIVED,
    CARD_SCHEMA,
    SHIPPED,
    SHIPPED_MULTI,
    AgentLoadError,
    file_sha256,
    load_agent_dir,
)
from policies.algos import algorithm_of_model


def export_agent(model, vec_normalize, out_dir: Path, card: dict[str, Any]) -> Path:
    """Write ``policy.pt``, ``normalization.npz`` and ``card.json`` for a trained model, as
    a unit: into a temporary folder beside ``out_dir``, then swapped in (an earlier export
    stays whole until the new one is)."""
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out_dir.parent, prefix=f".{out_dir.name}.",
                                    suffix=".tmp"))
    os.chmod(staging, 0o755)  # mkdtemp makes it private; an export is for sharing
    try:
        _write_agent_files(model, vec_normalize, staging, card)
        with signals_deferred():  # two renames: never a run folder without an export
            old = None
            if out_dir.exists():
                old = out_dir.with_name(f".{out_dir.name}.old")
                shutil.rmtree(old, ignore_errors=True)
                os.replace(out_dir, old)
            os.replace(staging, out_dir)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return out_dir


def _write_agent_files(model, vec_normalize, out_dir: Path, card: dict[str, Any]) -> None:
    import torch

    torch.save(model.policy.state_dict(), out_dir / "policy.pt")
    rms = vec_normalize.obs_rms if vec_normalize is not None else None
    np.savez(out_dir / "normalization.npz",
             mean=rms.mean if rms is not None else np.zeros(0),
             var=rms.var if rms is not None else np.zeros(0),
             clip_obs=np.array(vec_normalize.clip_obs if vec_normalize is not None else 10.0),
             epsilon=np.array(vec_normalize.epsilon if vec_normalize is not None else 1e-8))
    full = {
        "schema": CARD_SCHEMA,
        "algo": algorithm_of_model(model).name,
        # the algorithm passes use_sde to its policy beside policy_kwargs; the policy
        # cannot be rebuilt (squash_output needs it) without it
        "policy_kwargs": _plain({**model.policy_kwargs,
                                 **({"use_sde": True} if getattr(model, "use_sde", False)
                                    else {}), **_lstm_kwargs(model.policy)}),
        "obs_dim": int(np.prod(model.observation_space.shape)),
        "action_dim": int(np.prod(model.action_space.shape)),
        "sha256": {"policy.pt": file_sha256(out_dir / "policy.pt"),
                   "normalization.npz": file_sha256(out_dir / "normalization.npz")},
        **card,
    }
    (out_dir / "card.json").write_text(json.dumps(full, indent=2, default=str) + "\n")


def _lstm_kwargs(policy) -> dict[str, Any]:
    """A recurrent policy's LSTM as built, also where the defaults gave it, so that the
    card says the agent has a memory and how large, and a later sb3-contrib with other
    defaults rebuilds the same network; ``{}`` for a feed-forward policy."""
    lstm = getattr(policy, "lstm_actor", None)
    if lstm is None:
        return {}
    return {"lstm_hidden_size": int(lstm.hidden_size), "n_lstm_layers": int(lstm.num_layers),
            "shared_lstm": bool(policy.shared_lstm),
            "enable_critic_lstm": policy.lstm_critic is not None}


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (int, float, str, bool)) or value is None:
        return value
    return str(value)



def agent_folder(path: str | Path) -> Path:
    """The folder of an exported agent given as a folder or a shipped name."""
    folder = Path(path)
    named = {**SHIPPED, **SHIPPED_MULTI, **ARCHIVED}
    if not folder.is_dir() and str(path) in named:
        folder = AGENTS_DIR / named[str(path)]
    return folder


def warm_start(model, vec_normalize, path: str | Path, count: float = 1e5) -> dict[str, Any]:
    """Initialise a new SB3 ``model`` from an exported agent folder (``path`` or a shipped
    name): the policy weights, and the observation statistics of ``vec_normalize`` (given
    the weight of ``count`` samples, so that training refines them instead of replacing
    them at once). The folder must have the model's algorithm, network and input size;
    anything else is an :class:`AgentLoadError`. Returns the record a run keeps of its
    start: ``from`` (as given), and the source agent's ``name``, ``timesteps`` and
    ``commit``."""
    folder = agent_folder(path)
    source = load_agent_dir(folder)  # verifies the card and the checksums
    card = json.loads((folder / "card.json").read_text())
    obs_dim = int(np.prod(model.observation_space.shape))
    algo = algorithm_of_model(model).name
    if card.get("algo") != algo or int(card["obs_dim"]) != obs_dim:
        raise AgentLoadError(f"{folder}: a {card.get('algo')} agent with inputs of size "
                             f"{card['obs_dim']} cannot start a {algo} model with "
                             f"inputs of size {obs_dim}")
    # the same weights in a one-pass and a two-pass mirror network are other policies
    passes = [bool(getattr(p, "canonical", False)) for p in (source.sb3_policy, model.policy)]
    if passes[0] != passes[1]:
        raise AgentLoadError(f"{folder}: network does not match the model's (canonical "
                             f"{passes[0]}, the model's {passes[1]})")
    try:
        model.policy.load_state_dict(source.sb3_policy.state_dict())
    except RuntimeError as err:  # another architecture
        raise AgentLoadError(f"{folder}: network does not match the model's ({err})") from None
    if vec_normalize is not None and source.obs_mean is not None:
        rms = vec_normalize.obs_rms
        rms.mean = source.obs_mean.copy()
        rms.var = source.obs_std ** 2 - float(vec_normalize.epsilon)
        rms.count = float(count)
    return {"from": str(path), "name": card.get("name"), "timesteps": card.get("timesteps"),
            "commit": card.get("commit")}
