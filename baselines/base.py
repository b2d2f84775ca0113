"""The one Policy interface shared by classical controllers and learned agents.

A policy acts on a *batch* of observations ``[n_robots, obs_dim]`` laid out as
:func:`sur_gym.world.observation_layout` documents, and returns actions ``[n_robots, 3]``
in [-1, 1]. ``reset`` starts an episode for some of the robots (``mask``), giving their
first observations, infos and, for planners that are allowed a map, their scenarios.
What each policy may know beyond the observation is stated in ``docs/baselines.md``.
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from sur_gym.world import observation_layout, observation_size


class ObservationLayoutError(ValueError):
    """The observation does not have the layout the policy was built for."""


class Policy(abc.ABC):
    name: str = "policy"
    version: str = "0"
    #: ``reset`` needs each robot's scenario (a planner's map), not only its observation
    needs_scenarios: bool = False
    #: it knows more than a robot can sense (the true map of the scenario): reports put it
    #: on a track of its own, apart from the policies that act on the observation alone
    privileged: bool = False

    def __init__(self, n_beams: int = 1):
        self.n_beams = int(n_beams)
        self.layout = observation_layout(self.n_beams)
        self.obs_dim = observation_size(self.n_beams)

    def check_obs(self, obs: np.ndarray) -> np.ndarray:
        """Return ``obs`` as a float64 batch [n, obs_dim] or raise a clear error."""
        arr = np.asarray(obs, dtype=np.float64)
        if arr.ndim == 1:
            arr = arr[None]
        if arr.ndim != 2 or arr.shape[1] != self.obs_dim:
            raise ObservationLayoutError(
                f"{self.name}: observation has shape {np.shape(obs)}, expected (n, "
                f"{self.obs_dim}) = the SUR-Obstacles-v0 layout with {self.n_beams} sensor "
                f"beam(s); see sur_gym.world.observation_layout")
        return arr

    def field(self, obs: np.ndarray, name: str) -> np.ndarray:
        return obs[:, self.layout[name]]

    def reset(self, obs: np.ndarray, infos: Sequence[dict[str, Any]] | None = None,
              scenarios: Sequence[Any] | None = None, mask: np.ndarray | None = None) -> None:
        """Start an episode for the robots in ``mask`` (default: all)."""
        self.check_obs(obs)

    @abc.abstractmethod
    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions [n, 3] for observations [n, obs_dim]."""

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.act(obs)


_REGISTRY: dict[str, Callable[..., Policy]] = {}


def register_policy(name: str, factory: Callable[..., Policy]) -> None:
    _REGISTRY[name] = factory


def known_policies() -> list[str]:
    return sorted(_REGISTRY)


def make_policy(name: str, **kwargs: Any) -> Policy:
    """A registered policy by name; an unknown name lists the known ones."""
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown policy {name!r}; known policies: "
                       f"{', '.join(known_policies()) or '(none)'}") from None
    return factory(**kwargs)


def _check_scalar(path: str, current: Any, value: Any) -> None:
    """A ``ValueError`` naming ``path`` if ``value`` cannot stand for the scalar
    ``current`` (bool for bool, a number but no bool for a float, an int for an int, a
    str for a str; None where either is None: fields switched off by None)."""
    if current is None or value is None:
        return
    if isinstance(current, bool):
        ok = isinstance(value, bool)
    elif isinstance(current, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(current, float):
        ok = isinstance(value, int | float) and not isinstance(value, bool)
    elif isinstance(current, str):
        ok = isinstance(value, str)
    else:
        return
    if not ok:
        raise ValueError(f"config field {path!r} is a {type(current).__name__}, got "
                         f"{value!r}")


def replace_path(config: Any, path: str, value: Any, _done: str = "") -> Any:
    """``config`` (nested frozen dataclasses) with the field at dotted ``path`` set; an
    unknown field, or a value of the wrong kind for a scalar field
    (:func:`_check_scalar`), is a ``ValueError`` naming it."""
    head, _, rest = path.partition(".")
    if not dataclasses.is_dataclass(config) or head not in {
            f.name for f in dataclasses.fields(config)}:
        raise ValueError(f"no config field {head!r} in {type(config).__name__}")
    if not rest:
        _check_scalar(_done + head, getattr(config, head), value)
        return dataclasses.replace(config, **{head: value})
    return dataclasses.replace(config, **{head: replace_path(getattr(config, head), rest,
                                                             value, f"{_done}{head}.")})


def make_configured(name: str, overrides: dict[str, Any] | None = None) -> Policy:
    """The registered policy ``name`` with its default config changed at the dotted paths
    of ``overrides`` (``{"avoidance.side.whole_echo": False}``)."""
    policy = make_policy(name)
    if not overrides:
        return policy
    config = policy.cfg
    for path, value in overrides.items():
        config = replace_path(config, path, value)
    return make_policy(name, config=config)
