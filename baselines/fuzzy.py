"""A small vectorised Mamdani fuzzy inference engine (numpy).

Why not a fuzzy library: scikit-fuzzy evaluates one crisp input vector per call through
Python objects (about a millisecond per system and robot); the baselines run hundreds of
robots per step, so the few rule bases of the FC controller are evaluated here for the
whole batch in one numba loop, skipping the rules that do not fire. The method is the textbook one:

- memberships: triangles and shoulders (trapezoids open to one side) on each input;
- rule strength: the minimum of the antecedent memberships (AND);
- implication: the output set clipped at the rule strength (min);
- aggregation: the maximum over the rules;
- defuzzification: the centroid of the aggregated set on a discretised output universe.

Shapes: inputs [n]; per robot, rule strengths [R] and the aggregated set [G].
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numba
import numpy as np


@dataclasses.dataclass(frozen=True)
class Term:
    """A membership function: a triangle (a, b, c) with its peak at b; ``a = -inf`` or
    ``c = +inf`` makes it a left or right shoulder (1 beyond the peak)."""

    name: str
    a: float
    b: float
    c: float

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        left = np.ones_like(x) if np.isinf(self.a) else np.clip((x - self.a) / (self.b - self.a),
                                                              0.0, 1.0)
        right = np.ones_like(x) if np.isinf(self.c) else np.clip((self.c - x) / (self.c - self.b),
                                                               0.0, 1.0)
        mu = np.where(x <= self.b, left, right)
        return mu


def five_terms(span: float, names: Sequence[str] = ("NB", "NS", "Z", "PS", "PB")) -> list[Term]:
    """Five evenly spread terms on [-span, span] with shoulders at the ends."""
    h = span / 2.0
    nb, ns, z, ps, pb = names
    inf = np.inf
    return [Term(nb, -inf, -span, -h), Term(ns, -span, -h, 0.0), Term(z, -h, 0.0, h),
            Term(ps, 0.0, h, span), Term(pb, h, span, inf)]


class MamdaniSystem:
    """Rules ``(input term names..., output term name)`` over named inputs; ``evaluate``
    maps a batch of crisp inputs to the crisp output (centroid)."""

    def __init__(self, inputs: dict[str, list[Term]], output: list[Term],
                 rules: Sequence[tuple[str, ...]], universe: tuple[float, float],
                 resolution: int = 101):
        self.inputs = inputs
        self.input_names = list(inputs)
        self.output = {t.name: t for t in output}
        self.grid = np.linspace(universe[0], universe[1], resolution)
        names = {k: {t.name: i for i, t in enumerate(v)} for k, v in inputs.items()}
        problems = []
        self.rule_index = []
        for r, rule in enumerate(rules):
            if len(rule) != len(self.input_names) + 1:
                problems.append(f"rule {r} {rule}: expected {len(self.input_names)} inputs"
                                " and an output")
                continue
            idx = []
            for name, term in zip(self.input_names, rule[:-1], strict=True):
                if term not in names[name]:
                    problems.append(f"rule {r}: unknown term {term!r} of input {name!r}")
                idx.append(names[name].get(term, 0))
            if rule[-1] not in self.output:
                problems.append(f"rule {r}: unknown output term {rule[-1]!r}")
            self.rule_index.append((idx, rule[-1]))
        if problems:
            raise ValueError("invalid fuzzy rule base: " + "; ".join(problems))
        # output set of each rule on the grid [R, G]
        self.rule_sets = np.stack([self.output[o](self.grid) for _, o in self.rule_index])
        self.rule_terms = np.array([idx for idx, _ in self.rule_index])  # [R, n_inputs]
        # the input terms packed for the kernel: [n_inputs, max_terms, (a, b, c)]
        width = max(len(v) for v in inputs.values())
        self.term_params = np.full((len(self.input_names), width, 3), np.nan)
        for j, name in enumerate(self.input_names):
            for t, term in enumerate(inputs[name]):
                self.term_params[j, t] = (term.a, term.b, term.c)

    def evaluate(self, **crisp: np.ndarray) -> np.ndarray:
        """Crisp output [n] for the inputs given as keyword arrays [n]."""
        x = np.stack([np.asarray(crisp[name], dtype=float) for name in self.input_names],
                     axis=1)
        out = np.empty(x.shape[0])
        _mamdani(x, self.term_params, self.rule_terms, self.rule_sets, self.grid, out)
        return out


@numba.njit(cache=True, inline="always")
def _membership(x: float, a: float, b: float, c: float) -> float:
    """:class:`Term` at x (a triangle, or a shoulder where a or c is infinite)."""
    if x <= b:
        return 1.0 if np.isinf(a) else min(max((x - a) / (b - a), 0.0), 1.0)
    return 1.0 if np.isinf(c) else min(max((c - x) / (c - b), 0.0), 1.0)


@numba.njit(cache=True)
def _mamdani(x, terms, rule_terms, rule_sets, grid, out):
    """min AND, min implication, max aggregation, centroid; rules of zero strength (most
    of them: each input is in at most two terms) are skipped."""
    n_in, width = terms.shape[0], terms.shape[1]
    mu = np.zeros((n_in, width))
    agg = np.zeros(grid.shape[0])
    for i in range(x.shape[0]):
        for j in range(n_in):
            for t in range(width):
                if not np.isnan(terms[j, t, 1]):
                    mu[j, t] = _membership(x[i, j], terms[j, t, 0], terms[j, t, 1],
                                           terms[j, t, 2])
        agg[:] = 0.0
        for r in range(rule_terms.shape[0]):
            strength = 1.0
            for j in range(n_in):
                strength = min(strength, mu[j, rule_terms[r, j]])
            if strength <= 0.0:
                continue
            for g in range(grid.shape[0]):
                agg[g] = max(agg[g], min(strength, rule_sets[r, g]))
        mass, moment = 0.0, 0.0
        for g in range(grid.shape[0]):
            mass += agg[g]
            moment += agg[g] * grid[g]
        out[i] = moment / mass if mass > 1e-9 else 0.0
