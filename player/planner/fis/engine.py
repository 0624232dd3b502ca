"""Fuzzy inference (Mamdani and Sugeno) with MATLAB evalfis semantics, vectorised over input rows (report Sec. 5.2).

Per row of inputs:
1. fuzzify: each input's MF degrees at its value (NOT: 1 - degree);
2. fire: a rule's strength is AndMethod (connection 1) or OrMethod (connection 2) over its
   antecedents, a don't-care antecedent counting as 1 in an AND and 0 in an OR, times its weight;
3. Mamdani: each rule's output set is ImpMethod(strength, output MF) sampled at `num_points`
   points over the output range (MATLAB's default 101), the sets are combined by AggMethod and
   defuzzified (defuzz.py); Sugeno: the output is the strength-weighted average (wtaver) or sum
   (wtsum) of the rules' constant or linear outputs.
An output that no firing rule names (every strength 0, or a Mamdani set of zero area) is the middle
of its range, as MATLAB documents. Only rules naming an output (index not 0) count for it: a
Sugeno average divides by their strengths alone (the toolbox's old C engine, fis.c, divided by the
strengths of all rules, which pulls an output towards 0 when other rules leave it out).

Inputs outside their Range: MATLAB evaluates the MFs at the value as given and warns
("Input 1 expects a value in range ..."); so does `evaluate` by default (the caller can list the
offenders with `out_of_range`). `clip=True` clips each input to its Range first, which a controller
usually wants (a ball further away than the range ends is still "far").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from player.planner.fis import defuzz
from player.planner.fis.membership import evaluate as evaluate_mf
from player.planner.fis.membership import evaluate_many, sugeno_output
from player.planner.fis.model import AND, MAMDANI, FuzzySystem
from player.planner.fis.parser import load_fis

if TYPE_CHECKING:
    from player.planner.fis.compiled import CompiledMamdani

DEFAULT_POINTS = 101  # evalfis NumSamplePoints default
BLOCK_ELEMENTS = 1 << 20  # largest rows x sets x points array built at once (8 MB of float64)


@dataclass(frozen=True)
class _MamdaniOutput:
    """Precomputed tables of one Mamdani output: its sample points and the sets its rules can produce."""

    points: np.ndarray  # (P,)
    rules: np.ndarray  # (R_o,) indices of the rules that name this output (max aggregation: sorted by set)
    starts: np.ndarray  # max aggregation: where each distinct set's rules start in `rules`
    sets: np.ndarray  # (S, P) samples of the output MF (or its NOT) each rule, or each group of rules, produces
    midpoint: float


@dataclass(frozen=True)
class _SugenoOutput:
    """Precomputed tables of one Sugeno output."""

    rules: np.ndarray  # (R_o,)
    mf_index: np.ndarray  # (R_o,) 0-based output MF of each rule
    mfs: tuple[tuple[str, tuple[float, ...]], ...]
    midpoint: float


class FisEngine:
    """Evaluates a FuzzySystem: `evaluate(inputs)` for one row of inputs or many (rows x inputs)."""

    def __init__(self, system: FuzzySystem, num_points: int = DEFAULT_POINTS, compiled: bool = True) -> None:
        """`num_points`: samples of each Mamdani output range (evalfis's NumSamplePoints, 101 by default);
        `compiled`: `evaluate` with the compiled kernel where it covers the system (fis/compiled.py), else with
        numpy; False: always with numpy (the reference the kernel is tested against)."""
        if isinstance(num_points, bool) or not isinstance(num_points, int) or num_points < 2:
            raise ValueError(f"num_points must be a whole number >= 2, got {num_points!r}")
        self.system = system
        self.num_points = num_points
        self._ranges = np.array([v.range for v in system.inputs], dtype=np.float64).reshape(-1, 2)
        self._columns, self._offsets = self._antecedent_columns()
        self._mf_groups = self._input_mf_groups()
        self._weights = np.array([r.weight for r in system.rules], dtype=np.float64)
        connections = np.array([r.connection for r in system.rules], dtype=np.int64)
        self._and_rules = np.flatnonzero(connections == AND)
        self._or_rules = np.flatnonzero(connections != AND)
        if system.type == MAMDANI:
            self._mamdani = tuple(self._mamdani_output(o) for o in range(len(system.outputs)))
        self._compiled: CompiledMamdani | None = None
        if compiled and system.type == MAMDANI:
            from player.planner.fis.compiled import CompiledMamdani  # here: numba's import, for the engines using it

            self._compiled = CompiledMamdani.of(system, self._offsets, self._columns, self._weights, self._mamdani)
        if system.type != MAMDANI:
            self._sugeno = tuple(self._sugeno_output(o) for o in range(len(system.outputs)))

    @classmethod
    def from_file(cls, path: str, num_points: int = DEFAULT_POINTS) -> FisEngine:
        """An engine for the .fis file at `path` (FisError naming the file and line if it is malformed)."""
        return cls(load_fis(path), num_points)

    @property
    def input_names(self) -> tuple[str, ...]:
        return self.system.input_names

    @property
    def output_names(self) -> tuple[str, ...]:
        return self.system.output_names

    # --- tables built once ---------------------------------------------------------

    def _antecedent_columns(self) -> tuple[np.ndarray, np.ndarray]:
        """Per rule and input, a column of the fuzzified table: [1, 0, mf_1..mf_K, NOT mf_1..NOT mf_K] per input."""
        offsets = np.zeros(len(self.system.inputs) + 1, dtype=np.int64)
        for i, variable in enumerate(self.system.inputs):
            offsets[i + 1] = offsets[i] + 2 + 2 * len(variable.mfs)
        columns = np.zeros((len(self.system.rules), len(self.system.inputs)), dtype=np.int64)
        for r, rule in enumerate(self.system.rules):
            for i, index in enumerate(rule.antecedent):
                k = len(self.system.inputs[i].mfs)
                if index == 0:
                    local = 0 if rule.connection == AND else 1  # don't care: 1 in an AND, 0 in an OR
                else:
                    local = 1 + index if index > 0 else 1 + k - index
                columns[r, i] = offsets[i] + local
        return columns, offsets

    def _input_mf_groups(self) -> tuple[tuple[int, str, np.ndarray, np.ndarray], ...]:
        """(input, MF type, parameters K x n, table columns of their degrees) per type used on each input."""
        groups = []
        for i, variable in enumerate(self.system.inputs):
            for mf_type in dict.fromkeys(m.type for m in variable.mfs):
                members = [j for j, m in enumerate(variable.mfs) if m.type == mf_type]
                params = np.array([variable.mfs[j].params for j in members], dtype=np.float64)
                columns = int(self._offsets[i]) + 2 + np.array(members, dtype=np.int64)
                groups.append((i, mf_type, params, columns))
        return tuple(groups)

    def _mamdani_output(self, o: int) -> _MamdaniOutput:
        variable = self.system.outputs[o]
        points = defuzz.sample_points(*variable.range, self.num_points)
        k = len(variable.mfs)
        samples = np.array([evaluate_mf(mf.type, mf.params, points) for mf in variable.mfs]).reshape(k, -1)
        table = np.concatenate([samples, 1.0 - samples])  # rows 0..k-1: MF j+1, k..2k-1: NOT MF j+1
        rules = np.array([r for r, rule in enumerate(self.system.rules) if rule.consequent[o] != 0], dtype=np.int64)
        index = np.array([self.system.rules[r].consequent[o] for r in rules], dtype=np.int64)
        row = np.where(index > 0, index - 1, k - index - 1)
        if self.system.agg_method == "max":
            # max_r imp(w_r, f) == imp(max_r w_r, f) for min and prod: one set per distinct output MF.
            order = np.argsort(row, kind="stable")
            rules, row = rules[order], row[order]
            distinct, starts = np.unique(row, return_index=True)
            sets = table[distinct]
        else:
            starts, sets = np.arange(len(rules)), table[row]
        return _MamdaniOutput(points, rules, starts.astype(np.int64), np.ascontiguousarray(sets), variable.midpoint)

    def _sugeno_output(self, o: int) -> _SugenoOutput:
        variable = self.system.outputs[o]
        rules = np.array([r for r, rule in enumerate(self.system.rules) if rule.consequent[o] != 0], dtype=np.int64)
        mf_index = np.array([self.system.rules[r].consequent[o] - 1 for r in rules], dtype=np.int64)
        mfs = tuple((mf.type, mf.params) for mf in variable.mfs)
        return _SugenoOutput(rules, mf_index, mfs, variable.midpoint)

    # --- evaluation ------------------------------------------------------------------

    def _rows(self, inputs: object, clip: bool) -> tuple[np.ndarray, bool]:
        """Inputs as a (rows x N) float64 array, and whether a single row was given."""
        n = len(self.system.inputs)
        x = np.asarray(inputs, dtype=np.float64)
        single = x.ndim <= 1
        if x.ndim == 0:
            x = x.reshape(1)
        if single:
            x = x.reshape(1, -1)
        if x.ndim != 2 or x.shape[1] != n:
            names = ", ".join(self.system.input_names)
            raise ValueError(f"{self.system.name}: expected {n} inputs ({names}) per row, got shape {np.shape(inputs)}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{self.system.name}: inputs must be finite numbers")
        if clip:
            x = np.clip(x, self._ranges[:, 0], self._ranges[:, 1])
        return x, single

    def out_of_range(self, inputs: object) -> list[str]:
        """MATLAB's warnings for the inputs outside their Range ('Input 1 expects a value in range ...')."""
        x, _ = self._rows(inputs, clip=False)
        found = []
        for i, (lo, hi) in enumerate(self._ranges):
            for value in x[(x[:, i] < lo) | (x[:, i] > hi), i]:
                found.append(f"Input {i + 1} ({self.system.inputs[i].name}) expects a value in range "
                             f"[{lo:g} {hi:g}], but has a value of {value:g}")
        return found

    def _fuzzified(self, x: np.ndarray) -> np.ndarray:
        """(rows x columns) table of antecedent degrees, laid out as in _antecedent_columns."""
        table = np.empty((x.shape[0], int(self._offsets[-1])), dtype=np.float64)
        table[:, self._offsets[:-1]] = 1.0  # don't care in an AND
        table[:, self._offsets[:-1] + 1] = 0.0  # don't care in an OR
        for i, mf_type, params, columns in self._mf_groups:
            degrees = evaluate_many(mf_type, params, x[:, i])
            table[:, columns] = degrees
            table[:, columns + len(self.system.inputs[i].mfs)] = 1.0 - degrees  # NOT
        return table

    def firing_strengths(self, inputs: object, clip: bool = False) -> np.ndarray:
        """Each rule's weighted firing strength per row (rows x rules, or rules for one row)."""
        x, single = self._rows(inputs, clip)
        w = self._firing(x)
        return w[0] if single else w

    def _firing(self, x: np.ndarray) -> np.ndarray:
        degrees = self._fuzzified(x)[:, self._columns]  # rows x rules x inputs
        w = np.empty((x.shape[0], len(self.system.rules)), dtype=np.float64)
        if self._and_rules.size:
            d = degrees[:, self._and_rules]
            w[:, self._and_rules] = d.min(axis=2) if self.system.and_method == "min" else d.prod(axis=2)
        if self._or_rules.size:
            d = degrees[:, self._or_rules]
            w[:, self._or_rules] = d.max(axis=2) if self.system.or_method == "max" else 1.0 - (1.0 - d).prod(axis=2)
        return w * self._weights

    def evaluate(self, inputs: object, clip: bool = False) -> np.ndarray:
        """The crisp outputs: shape (outputs,) for one row of inputs, (rows x outputs) for many.

        ValueError if the shape is wrong or a value is not finite; inputs outside their Range are used
        as given (MATLAB) unless `clip`.
        """
        x, single = self._rows(inputs, clip)
        out = np.empty((x.shape[0], len(self.system.outputs)), dtype=np.float64)
        block = max(1, BLOCK_ELEMENTS // self._block_cost())
        for start in range(0, x.shape[0], block):
            rows = slice(start, start + block)
            if self._compiled is not None:  # the same blocks: numpy's defuzzification then sees the same arrays
                sets = self._compiled.output_sets(x[rows])
                for o, table in enumerate(self._mamdani):
                    out[rows, o] = self._defuzzified(table, sets[o])
                continue
            w = self._firing(x[rows])
            if self.system.type == MAMDANI:
                for o, table in enumerate(self._mamdani):
                    out[rows, o] = self._defuzzified(table, self._aggregate(table, w))
            else:
                for o, sugeno in enumerate(self._sugeno):
                    out[rows, o] = self._weighted(sugeno, w, x[rows])
        return out[0] if single else out

    def evaluate_named(self, **inputs: float) -> dict[str, float]:
        """One evaluation with inputs by name; the outputs by name."""
        missing = [n for n in self.system.input_names if n not in inputs]
        extra = [n for n in inputs if n not in self.system.input_names]
        if missing or extra:
            raise ValueError(f"{self.system.name}: inputs are {', '.join(self.system.input_names)}; "
                             f"missing {missing}, unknown {extra}")
        values = self.evaluate([inputs[n] for n in self.system.input_names])
        return dict(zip(self.system.output_names, (float(v) for v in values)))

    def output_sets(self, inputs: object, clip: bool = False) -> list[tuple[np.ndarray, np.ndarray]]:
        """Mamdani only: per output, (sample points, aggregated set rows x points) before defuzzification."""
        if self.system.type != MAMDANI:
            raise ValueError(f"{self.system.name}: output sets exist for Mamdani systems only")
        x, single = self._rows(inputs, clip)
        w = self._firing(x)
        sets = [(t.points, self._aggregate(t, w)) for t in self._mamdani]
        return [(p, mu[0]) for p, mu in sets] if single else sets

    def _block_cost(self) -> int:
        if self.system.type != MAMDANI:
            return max(1, len(self.system.rules))
        return max([1] + [t.sets.shape[0] * self.num_points for t in self._mamdani])

    def _aggregate(self, table: _MamdaniOutput, w: np.ndarray) -> np.ndarray:
        """The aggregated output set (rows x points) from the rules' strengths (rows x rules)."""
        if table.rules.size == 0:
            return np.zeros((w.shape[0], table.points.size))
        strengths = w[:, table.rules]
        if self.system.agg_method == "max":
            strengths = np.maximum.reduceat(strengths, table.starts, axis=1)  # one per distinct set
        s = strengths[:, :, None]
        implied = np.minimum(s, table.sets) if self.system.imp_method == "min" else s * table.sets
        if self.system.agg_method == "max":
            return implied.max(axis=1)
        if self.system.agg_method == "sum":
            return implied.sum(axis=1)
        return 1.0 - (1.0 - implied).prod(axis=1)  # probor over rules: a + b - ab, repeated

    def _defuzzified(self, table: _MamdaniOutput, mu: np.ndarray) -> np.ndarray:
        value = defuzz.METHODS[self.system.defuzz_method](table.points, mu)
        empty = ~(mu.max(axis=1) > 0)  # no firing rule names this output, or its set has no area on the samples
        return np.where(empty | np.isnan(value), table.midpoint, value)

    def _weighted(self, sugeno: _SugenoOutput, w: np.ndarray, x: np.ndarray) -> np.ndarray:
        if sugeno.rules.size == 0:
            return np.full(x.shape[0], sugeno.midpoint)
        z = np.stack([sugeno_output(t, p, x) for t, p in sugeno.mfs], axis=1)  # rows x MFs
        strengths = w[:, sugeno.rules]
        total = strengths.sum(axis=1)
        weighted = (strengths * z[:, sugeno.mf_index]).sum(axis=1)
        if self.system.defuzz_method == "wtaver":
            value = weighted / np.where(total > 0, total, 1.0)
        else:
            value = weighted
        return np.where(total > 0, value, sugeno.midpoint)
