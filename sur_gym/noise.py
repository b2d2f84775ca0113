"""Counter-based random streams, one per robot, for noise drawn inside numba kernels.

Each robot owns a 64-bit splitmix64 state seeded at reset from its environment's
``np_random``. A robot's noise therefore depends only on its own seed and step count, not
on how many robots share the batch: N single envs and one N-robot vector env with the
same seeds produce the same numbers, bit for bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_TWO_POW_M53 = 1.0 / 9007199254740992.0


@numba.njit(cache=True, inline="always")
def next_u64(streams, i):
    z = streams[i] + _GOLDEN
    streams[i] = z
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@numba.njit(cache=True, inline="always")
def uniform(streams, i):
    """Uniform in [0, 1)."""
    return float(next_u64(streams, i) >> _S11) * _TWO_POW_M53


@numba.njit(cache=True, inline="always")
def normal(streams, i):
    """Standard normal (Box-Muller, one value of the pair)."""
    u1 = 1.0 - uniform(streams, i)  # (0, 1]
    u2 = uniform(streams, i)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def seed_stream(rng: np.random.Generator) -> np.uint64:
    """Draw a robot's stream seed from its environment's generator."""
    return np.uint64(rng.integers(0, 2**63 - 1, dtype=np.int64))
