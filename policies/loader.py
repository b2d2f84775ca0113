"""Resolve ``--policy NAME_OR_PATH`` to a :class:`baselines.base.Policy`.

In this order:

1. a baseline name registered with :func:`baselines.base.register_policy` (every module of
   the ``baselines`` package is imported first, so its registrations run);
2. a shipped agent name, through :func:`policies.agents.load_agent` (a name in
   ``shipped_agents()`` or ``shipped_multi_agents()``, the shared-parameter multi-robot
   agents such as ``ppo-multi``); a known agent name whose folder is not in this
   checkout is an error that says so;
3. an existing file or folder: a trained model, through
   :func:`policies.agents.load_agent_file` (an exported agent folder, or with
   ``trust=True`` formats that unpickle code, e.g. SB3 ``.zip`` files);
4. ``module:attribute``, a Policy class or factory importable from the Python path (how
   to evaluate your own policy without registering it; see docs/evaluation.md).

An unknown name raises :class:`PolicyError` listing the known ones. Agents that are not a
``Policy`` but have an SB3-style ``predict(obs, deterministic=True)`` are wrapped in
:class:`PredictPolicy`.
"""

from __future__ import annotations

import importlib
import inspect
import logging
import pkgutil
import re
from pathlib import Path
from typing import Any

import numpy as np

import baselines
from baselines.base import Policy, known_policies, make_policy
from policies import agents

log = logging.getLogger(__name__)
_IMPORT_SPEC = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")
_discovered = False


class PolicyError(ValueError):
    """A policy name or file that cannot be resolved or loaded."""


def discover_baselines() -> list[str]:
    """Import every module of ``baselines`` (their ``register_policy`` calls run) and return
    the registered names. A module that fails to import is logged and skipped."""
    global _discovered
    if not _discovered:
        for info in pkgutil.iter_modules(baselines.__path__):
            try:
                importlib.import_module(f"baselines.{info.name}")
            except Exception as e:  # a broken module must not hide the working ones
                log.warning("baselines.%s could not be imported: %s", info.name, e)
        _discovered = True
    return known_policies()


def shipped_agents() -> list[str]:
    """Names of the shipped single-robot learned agents in this checkout."""
    return sorted(agents.shipped_agents())


def shipped_multi_agents() -> list[str]:
    """Names of the shipped multi-robot agents in this checkout. They are evaluated in the
    leaderboard's multi-robot section only."""
    return sorted(agents.shipped_multi_agents())


def agent_names() -> set[str]:
    """Every agent name :mod:`policies.agents` knows, shipped in this checkout or not."""
    return {*agents.SHIPPED, *agents.SHIPPED_MULTI, *agents.ARCHIVED}


def agents_status() -> str:
    """One sentence on where learned agents come from (for reports)."""
    names = shipped_agents()
    text = (f"shipped agents: {', '.join(names)}" if names
            else "no shipped single-robot agents in this checkout")
    multi = shipped_multi_agents()
    missing = sorted(set(agents.SHIPPED_MULTI) - set(multi))
    if multi:
        text += f"; multi-robot agents (multi-robot section only): {', '.join(multi)}"
    if missing:
        text += f"; multi-robot agents not shipped in this checkout: {', '.join(missing)}"
    return text


class PredictPolicy(Policy):
    """Adapter: an object with ``predict(obs, deterministic=True) -> (actions, state)``
    (a Stable-Baselines3 model) acting through the Policy interface."""

    def __init__(self, model: Any, name: str = "agent", deterministic: bool = True):
        super().__init__()
        self.model = model
        self.name = name
        self.deterministic = deterministic

    def act(self, obs: np.ndarray) -> np.ndarray:
        actions, _ = self.model.predict(self.check_obs(obs).astype(np.float32),
                                        deterministic=self.deterministic)
        return np.asarray(actions, dtype=np.float64).reshape(-1, 3)


def as_policy(obj: Any, name: str) -> Policy:
    """``obj`` as a Policy: a Policy as is, a ``predict`` model wrapped."""
    if isinstance(obj, Policy):
        return obj
    if callable(getattr(obj, "predict", None)):
        return PredictPolicy(obj, name)
    raise PolicyError(f"policy {name!r}: loaded a {type(obj).__name__}, which is neither a "
                      f"baselines.base.Policy nor has predict(obs, deterministic=...)")


def _from_import(spec: str) -> Policy:
    module, _, attr = spec.partition(":")
    try:
        obj: Any = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as e:
        raise PolicyError(f"policy {spec!r}: cannot import it: {e}") from None
    is_model = isinstance(obj, Policy) or callable(getattr(obj, "predict", None))
    if isinstance(obj, type) or (callable(obj) and not is_model):
        # a class or a factory written for this: a Policy (or predict) class, or a Python
        # function; not any callable (``os:system`` would be run with no argument)
        maker = isinstance(obj, type) and (issubclass(obj, Policy) or callable(
            getattr(obj, "predict", None)))
        if not (maker or inspect.isfunction(obj)):
            raise PolicyError(f"policy {spec!r}: {spec.partition(':')[2]} is a "
                              f"{type(obj).__name__}, not a Policy class, an object with "
                              f"predict(obs, deterministic=...) or a factory function")
        try:
            obj = obj()
        except Exception as e:  # the user's code: any error, reported as theirs
            raise PolicyError(f"policy {spec!r}: calling it failed: {type(e).__name__}: "
                              f"{e}") from None
    return as_policy(obj, spec)


def known_names() -> list[str]:
    return [*discover_baselines(), *shipped_agents(), *shipped_multi_agents()]


def load_policy(name_or_path: str, trust: bool = False, **kwargs: Any) -> Policy:
    """A ready Policy for a baseline name, a shipped agent, a model file or an import
    spec (see the module docstring); ``kwargs`` go to a baseline's constructor."""
    spec = str(name_or_path)
    if spec in discover_baselines():
        return make_policy(spec, **kwargs)
    shipped = (spec in shipped_agents() or spec in shipped_multi_agents()
               or spec in agents.ARCHIVED)
    if shipped or (spec in agent_names() and not Path(spec).exists()):
        try:  # a known agent that is not shipped here: load_agent says so
            agent = agents.load_agent(spec)
        except Exception as e:
            raise PolicyError(f"policy {spec!r}: {e}") from e
        return as_policy(agent, spec)
    if Path(spec).exists():
        try:
            agent = agents.load_agent_file(spec, trust=trust)
        except PolicyError:
            raise
        except Exception as e:
            raise PolicyError(f"policy file {spec!r} could not be loaded: {e}") from e
        return as_policy(agent, Path(spec).name)
    if _IMPORT_SPEC.match(spec):
        return _from_import(spec)
    known = ", ".join(known_names()) or "(none registered)"
    raise PolicyError(f"unknown policy {spec!r}; known policies: {known}; or a path to a "
                      f"trained model file, or module:Class")
