"""A compiled (numba) Mamdani evaluation for the systems most FIS controllers are: one call instead of dozens
of small numpy operations, which cost more than the arithmetic on one row of inputs (the head tracker's).

It takes the engine's own tables (antecedent columns, output sets sampled at the sample points) and does, row by
row, what engine.FisEngine.evaluate does with numpy up to defuzzification: the same degrees, strengths and
aggregated output sets, bit for bit (min, max and the products and sums over rules in the same order). The
engine defuzzifies them with numpy as before, so its outputs are the numpy evaluation's exactly. It covers
input MFs trimf and trapmf (their formulas as membership.py's), every AND, OR and implication method and max
aggregation (MATLAB's default); `CompiledMamdani.of` gives None for anything else (sum and probor aggregation:
numpy's sums and products over the rules are not sequential, so not the same bits), which the engine
evaluates with numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numba
import numpy as np

from player.planner.fis.model import AND, MAMDANI, FuzzySystem

INPUT_SHAPES = {"trimf": 0, "trapmf": 1}  # MF type -> code in the kernel
INPUT_PARAMS = {"trimf": 3, "trapmf": 4}  # MF type -> how many parameters it takes
AND_CODES = {"min": 0, "prod": 1}
OR_CODES = {"max": 0, "probor": 1}
IMP_CODES = {"min": 0, "prod": 1}
AGG_CODES = {"max": 0, "sum": 1, "probor": 2}


class MamdaniTable(Protocol):
    """What the kernel needs of one of the engine's Mamdani outputs (engine._MamdaniOutput)."""

    points: np.ndarray
    rules: np.ndarray
    starts: np.ndarray
    sets: np.ndarray
    midpoint: float


@dataclass(frozen=True)
class CompiledMamdani:
    """The engine's tables flattened for the kernel; `evaluate(x)` for input rows already checked and clipped."""

    methods: np.ndarray  # and, or, imp, agg codes
    offsets: np.ndarray  # (N + 1,) columns of each input in the fuzzified table, as engine._antecedent_columns
    mf_input: np.ndarray  # (M,) input of each input MF
    mf_column: np.ndarray  # (M,) its column in the table (its NOT: + the input's MF count)
    mf_count: np.ndarray  # (M,) its input's MF count
    mf_shape: np.ndarray  # (M,) INPUT_SHAPES code
    mf_params: np.ndarray  # (M, 4)
    columns: np.ndarray  # (R, N) table column of each rule's antecedent
    is_and: np.ndarray  # (R,) bool
    weights: np.ndarray  # (R,)
    rule_offsets: np.ndarray  # (O + 1,) each output's slice of `rules`
    rules: np.ndarray  # rules naming each output, grouped by set (engine._MamdaniOutput.rules)
    group_offsets: np.ndarray  # (O + 1,) each output's slice of `starts` and `sets`
    starts: np.ndarray  # where each group's rules start, within its output's rules
    sets: np.ndarray  # (groups, P) each group's output set
    points: np.ndarray  # (O, P)
    midpoints: np.ndarray  # (O,)

    @classmethod
    def of(
        cls,
        system: FuzzySystem,
        offsets: np.ndarray,
        columns: np.ndarray,
        weights: np.ndarray,
        outputs: Sequence[MamdaniTable],
    ) -> CompiledMamdani | None:
        """The compiled evaluation of `system` with the engine's tables, or None if it needs one not covered."""
        mfs = [(i, j, mf) for i, v in enumerate(system.inputs) for j, mf in enumerate(v.mfs)]
        if (
            system.type != MAMDANI
            or not system.inputs
            or system.agg_method != "max"  # numpy's sum and product over the rules are not sequential: other bits
            or not outputs
            or any(mf.type not in INPUT_SHAPES for _, _, mf in mfs)
            or any(len(mf.params) != INPUT_PARAMS[mf.type] for _, _, mf in mfs)
            or system.and_method not in AND_CODES
            or system.or_method not in OR_CODES
            or system.imp_method not in IMP_CODES
        ):
            return None  # not a system the kernel covers as numpy evaluates it: numpy evaluates it
        params = np.zeros((len(mfs), 4))
        for m, (_, _, mf) in enumerate(mfs):
            params[m, : len(mf.params)] = mf.params
        methods = (
            AND_CODES[system.and_method],
            OR_CODES[system.or_method],
            IMP_CODES[system.imp_method],
            AGG_CODES[system.agg_method],
        )
        return cls(
            methods=np.array(methods, dtype=np.int64),
            offsets=np.asarray(offsets, dtype=np.int64),
            mf_input=np.array([i for i, _, _ in mfs], dtype=np.int64),
            mf_column=np.array([offsets[i] + 2 + j for i, j, _ in mfs], dtype=np.int64),
            mf_count=np.array([len(system.inputs[i].mfs) for i, _, _ in mfs], dtype=np.int64),
            mf_shape=np.array([INPUT_SHAPES[mf.type] for _, _, mf in mfs], dtype=np.int64),
            mf_params=params,
            columns=np.ascontiguousarray(columns, dtype=np.int64),
            is_and=np.array([r.connection == AND for r in system.rules], dtype=np.bool_),
            weights=np.asarray(weights, dtype=np.float64),
            rule_offsets=np.cumsum([0] + [t.rules.size for t in outputs]).astype(np.int64),
            rules=np.concatenate([t.rules for t in outputs]).astype(np.int64),
            group_offsets=np.cumsum([0] + [t.starts.size for t in outputs]).astype(np.int64),
            starts=np.concatenate([t.starts for t in outputs]).astype(np.int64),
            sets=np.ascontiguousarray(np.concatenate([t.sets.reshape(-1, t.points.size) for t in outputs])),
            points=np.ascontiguousarray(np.stack([t.points for t in outputs])),
            midpoints=np.array([t.midpoint for t in outputs], dtype=np.float64),
        )

    def output_sets(self, x: np.ndarray) -> np.ndarray:
        """The aggregated output sets (outputs x rows x points) for input rows x (rows x inputs, float64): each
        output's rows x points C-contiguous, as the engine's numpy aggregation gives them."""
        tables = (self.methods, self.offsets, self.mf_input, self.mf_column, self.mf_count, self.mf_shape)
        rules = (self.mf_params, self.columns, self.is_and, self.weights, self.rule_offsets, self.rules)
        outputs = (self.group_offsets, self.starts, self.sets, self.points, self.midpoints)
        return _evaluate(np.ascontiguousarray(x), *tables, *rules, *outputs)  # type: ignore[no-any-return]


@numba.njit(cache=True)
def _degree(shape: int, p: np.ndarray, x: float) -> float:
    """trimf (0) or trapmf (1) at x, as membership.trimf / trapmf compute it."""
    if shape == 0:
        a, b, c = p[0], p[1], p[2]
        if x == b:
            return 1.0
        if b < x < c:
            return (c - x) / (c - b)
        if a < x < b:
            return (x - a) / (b - a)
        return 0.0
    a, b, c, d = p[0], p[1], p[2], p[3]
    rise = 1.0 if x >= b else (0.0 if x < a else (x - a) / (b - a))
    fall = 1.0 if x <= c else (0.0 if x > d else (d - x) / (d - c))
    return min(rise, fall)


@numba.njit(cache=True)
def _evaluate(  # the arguments: CompiledMamdani's fields, in order
    x: np.ndarray,
    methods: np.ndarray,
    offsets: np.ndarray,
    mf_input: np.ndarray,
    mf_column: np.ndarray,
    mf_count: np.ndarray,
    mf_shape: np.ndarray,
    mf_params: np.ndarray,
    columns: np.ndarray,
    is_and: np.ndarray,
    weights: np.ndarray,
    rule_offsets: np.ndarray,
    rules: np.ndarray,
    group_offsets: np.ndarray,
    starts: np.ndarray,
    sets: np.ndarray,
    points: np.ndarray,
    midpoints: np.ndarray,
) -> np.ndarray:
    and_method, or_method, imp_method, agg_method = methods[0], methods[1], methods[2], methods[3]
    n_rules, n_inputs = columns.shape
    n_outputs, n_points = points.shape
    out = np.empty((n_outputs, x.shape[0], n_points))
    table = np.empty(offsets[-1])
    w = np.empty(n_rules)
    mu = np.empty(n_points)
    for row in range(x.shape[0]):
        for i in range(n_inputs):
            table[offsets[i]] = 1.0  # don't care in an AND
            table[offsets[i] + 1] = 0.0  # don't care in an OR
        for m in range(mf_column.size):
            degree = _degree(mf_shape[m], mf_params[m], x[row, mf_input[m]])
            table[mf_column[m]] = degree
            table[mf_column[m] + mf_count[m]] = 1.0 - degree  # NOT
        for r in range(n_rules):
            strength = table[columns[r, 0]]
            if is_and[r]:
                for i in range(1, n_inputs):
                    d = table[columns[r, i]]
                    strength = min(strength, d) if and_method == 0 else strength * d
            elif or_method == 0:
                for i in range(1, n_inputs):
                    strength = max(strength, table[columns[r, i]])
            else:
                keep = 1.0 - strength
                for i in range(1, n_inputs):
                    keep *= 1.0 - table[columns[r, i]]
                strength = 1.0 - keep
            w[r] = strength * weights[r]
        for o in range(n_outputs):
            first, last = rule_offsets[o], rule_offsets[o + 1]
            g0, g1 = group_offsets[o], group_offsets[o + 1]
            for p in range(n_points):
                mu[p] = 0.0 if agg_method == 1 else (1.0 if agg_method == 2 else -np.inf)
            for g in range(g0, g1):
                begin = first + starts[g]
                end = first + starts[g + 1] if g + 1 < g1 else last
                s = w[rules[begin]]
                if agg_method == 0:  # max: one set per group of rules, at their strongest
                    for k in range(begin + 1, end):
                        s = max(s, w[rules[k]])
                for p in range(n_points):
                    implied = min(s, sets[g, p]) if imp_method == 0 else s * sets[g, p]
                    if agg_method == 0:
                        mu[p] = max(mu[p], implied)
                    elif agg_method == 1:
                        mu[p] += implied
                    else:
                        mu[p] *= 1.0 - implied
            if agg_method == 2:
                for p in range(n_points):
                    mu[p] = 1.0 - mu[p]
            if g1 == g0:  # no rule names this output: an empty set
                for p in range(n_points):
                    mu[p] = 0.0
            out[o, row, :] = mu
    return out
