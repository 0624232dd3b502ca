"""The fuzzy inference engine (report Sec. 5.2) against MATLAB's documented results and scikit-fuzzy.

scikit-fuzzy is the independent implementation (a test-only dependency). Where it has no
counterpart, the reference is stated in the test: MATLAB's documented tipper outputs, the
aggregated output set rebuilt from scikit-fuzzy's rule firings and membership functions (product
implication, sum and probor aggregation, NOT in a consequent), hand-computed values (Sugeno,
som/lom by magnitude, degenerate shapes).

Defuzzification of Mamdani sets differs by definition between the two: MATLAB sums N samples of
the output range, scikit-fuzzy integrates the piecewise-linear set with its clip points added.
Compared at samples 1e-4 apart (N = 100001 on a range of 10) against scikit-fuzzy universes with
points 5e-4 apart, the two agree far inside 1e-3; at MATLAB's 101 samples they would not, and MATLAB's
own numbers (the tipper test) are what our 101-sample default reproduces.
"""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from player.config_file import CONFIG_DIR
from player.planner.fis import FisEngine, FisError, FuzzySystem, MembershipFunction, format_fis, load_fis, parse_fis
from player.planner.fis import membership as mf
from player.planner.fis.model import AND, OR, Rule
from station import cli

fuzz = pytest.importorskip("skfuzzy")
from skfuzzy_reference import SkSystem, probor, sk_membership  # noqa: E402 (needs skfuzzy)

TOLERANCE = 1e-3
FINE_STEP = 1e-4  # our output sample spacing when compared with scikit-fuzzy (units of the variable)
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning:skfuzzy")  # its np.maximum(a, b, out)

TIPPER = """\
[System]
Name='tipper'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=3
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='service'
Range=[0 10]
NumMFs=3
MF1='poor':'gaussmf',[1.5 0]
MF2='good':'gaussmf',[1.5 5]
MF3='excellent':'gaussmf',[1.5 10]

[Input2]
Name='food'
Range=[0 10]
NumMFs=2
MF1='rancid':'trapmf',[0 0 1 3]
MF2='delicious':'trapmf',[7 9 10 10]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=3
MF1='cheap':'trimf',[0 5 10]
MF2='average':'trimf',[10 15 20]
MF3='generous':'trimf',[20 25 30]

[Rules]
1 1, 1 (1) : 2
2 0, 2 (1) : 1
3 2, 3 (1) : 2
"""

#: Input MFs of every shape, AND and OR rules, NOT and don't-care antecedents (in an AND and in an OR), weights.
INPUT_SHAPES = """\
[System]
Name='input_shapes'
Type='mamdani'
NumInputs=2
NumOutputs=1
NumRules=10

[Input1]
Name='a'
Range=[0 10]
NumMFs=6
MF1='tri':'trimf',[0 2 4.5]
MF2='trap':'trapmf',[3 4 5.5 7]
MF3='gauss':'gaussmf',[1.2 8]
MF4='gauss2':'gauss2mf',[0.8 1 1.1 2.5]
MF5='bell':'gbellmf',[1.5 2.5 6]
MF6='sig':'sigmf',[2 8.5]

[Input2]
Name='b'
Range=[-5 5]
NumMFs=5
MF1='dsig':'dsigmf',[3 -4 3 -1.5]
MF2='psig':'psigmf',[2.5 -1 -2.5 1.5]
MF3='z':'zmf',[-5 -2]
MF4='s':'smf',[1 4.5]
MF5='pi':'pimf',[-1 0.5 1.5 3]

[Output1]
Name='y'
Range=[0 10]
NumMFs=4
MF1='low':'trimf',[0 2 4]
MF2='mid':'trapmf',[3 4.5 5.5 7]
MF3='high':'trimf',[6 8 10]
MF4='wide':'trimf',[0.5 5 9.5]

[Rules]
1 0, 1 (1) : 1
2 -3, 2 (0.8) : 1
3 4, 3 (1) : 1
4 1, 1 (0.6) : 2
5 2, 2 (1) : 1
6 5, 3 (0.9) : 2
0 3, 1 (1) : 1
-1 4, 4 (0.5) : 1
2 5, 4 (1) : 2
0 2, 3 (0.7) : 2
"""

#: Output MFs of every shape over two outputs; one rule names only one output (don't-care consequent).
OUTPUT_SHAPES = """\
[System]
Name='output_shapes'
Type='mamdani'
NumInputs=2
NumOutputs=2
NumRules=7

[Input1]
Name='u'
Range=[0 1]
NumMFs=3
MF1='lo':'trimf',[0 0 0.5]
MF2='md':'trimf',[0 0.5 1]
MF3='hi':'trimf',[0.5 1 1]

[Input2]
Name='v'
Range=[0 1]
NumMFs=2
MF1='lo':'trapmf',[0 0 0.3 0.8]
MF2='hi':'trapmf',[0.2 0.7 1 1]

[Output1]
Name='p'
Range=[0 10]
NumMFs=4
MF1='tri':'trimf',[0.5 2 3.5]
MF2='gauss':'gaussmf',[0.7 5]
MF3='bell':'gbellmf',[1 3 8]
MF4='g2':'gauss2mf',[0.5 3 0.6 4]

[Output2]
Name='q'
Range=[0 10]
NumMFs=6
MF1='trap':'trapmf',[1 2 3 4.5]
MF2='dsig':'dsigmf',[4 4 4 6]
MF3='psig':'psigmf',[5 6.5 -5 8.5]
MF4='pi':'pimf',[1.5 3 4 6]
MF5='s':'smf',[7 9.5]
MF6='z':'zmf',[0.5 3]

[Rules]
1 1, 1 1 (1) : 1
1 2, 4 6 (0.7) : 1
2 0, 2 2 (1) : 1
2 2, 0 4 (1) : 1
3 1, 3 3 (0.9) : 2
3 2, 3 5 (1) : 1
-2 2, 1 0 (0.4) : 1
"""

#: (and, or, defuzz) variants each system is compared in: every method scikit-fuzzy has, each at least once.
VARIANTS = [
    ("min", "max", "centroid"),
    ("prod", "probor", "bisector"),
    ("min", "probor", "mom"),
    ("prod", "max", "som"),
    ("min", "max", "lom"),
    ("prod", "probor", "centroid"),
]


def with_methods(text: str, **methods: str) -> FuzzySystem:
    """`text` parsed, with [System] methods set (AndMethod='prod', ...)."""
    head, _, rest = text.partition("\n\n")
    lines = [line for line in head.splitlines() if line.split("=")[0] not in methods]
    lines += [f"{key}='{value}'" for key, value in methods.items()]
    return parse_fis("\n".join(lines) + "\n\n" + rest, source="<test>")


def fine_points(system: FuzzySystem) -> int:
    """Output samples FINE_STEP apart over the widest output range."""
    return round(max(v.range[1] - v.range[0] for v in system.outputs) / FINE_STEP) + 1


def random_rows(system: FuzzySystem, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(*v.range, count) for v in system.inputs])


# --- MATLAB's own numbers -----------------------------------------------------------


def test_tipper_gives_matlabs_documented_outputs():
    engine = FisEngine(parse_fis(TIPPER))
    # MATLAB documentation, evalfis: tipper at [2 1; 4 5; 7 8] gives 7.0169, 14.4585, 20.3414 (101 samples).
    got = engine.evaluate([[2, 1], [4, 5], [7, 8]])[:, 0]
    assert np.allclose(got, [7.0169, 14.4585, 20.3414], atol=5e-5)
    assert engine.evaluate([2, 1]).shape == (1,)
    assert engine.evaluate_named(service=2, food=1) == {"tip": pytest.approx(7.0169, abs=5e-5)}


def test_parser_reads_every_field_and_writer_round_trips(tmp_path):
    system = parse_fis(TIPPER, source="tipper.fis")
    assert (system.name, system.type, system.version) == ("tipper", "mamdani", "2.0")
    assert (system.and_method, system.or_method, system.imp_method, system.agg_method, system.defuzz_method) == (
        "min",
        "max",
        "min",
        "max",
        "centroid",
    )
    assert system.input_names == ("service", "food") and system.output_names == ("tip",)
    assert system.inputs[1].range == (0.0, 10.0)
    assert [(m.name, m.type, m.params) for m in system.inputs[1].mfs] == [
        ("rancid", "trapmf", (0.0, 0.0, 1.0, 3.0)),
        ("delicious", "trapmf", (7.0, 9.0, 10.0, 10.0)),
    ]
    assert [(r.antecedent, r.consequent, r.weight, r.connection) for r in system.rules] == [
        ((1, 1), (1,), 1.0, 2),
        ((2, 0), (2,), 1.0, 1),
        ((3, 2), (3,), 1.0, 2),
    ]
    assert system.rules[1].line == 39
    assert format_fis(system) == TIPPER, "written as MATLAB writes it"
    for text in (INPUT_SHAPES, OUTPUT_SHAPES):
        parsed = parse_fis(text)
        assert parse_fis(format_fis(parsed)) == parsed
    path = tmp_path / "t.fis"
    path.write_text(TIPPER)
    assert load_fis(path) == system
    path.write_bytes(b"\xef\xbb\xbf" + TIPPER.replace("\n", "\r\n").encode())  # Windows editors
    assert load_fis(path) == system


def test_methods_left_out_take_matlabs_defaults_and_comments_are_skipped():
    system = parse_fis(INPUT_SHAPES.replace("[Input1]", "% a comment line\n\n[Input1]"))
    assert (system.and_method, system.or_method, system.imp_method, system.agg_method, system.defuzz_method) == (
        "min",
        "max",
        "min",
        "max",
        "centroid",
    )
    sugeno = parse_fis(SUGENO)
    assert (sugeno.and_method, sugeno.or_method, sugeno.defuzz_method) == ("prod", "probor", "wtaver")


# --- membership functions -----------------------------------------------------------


SHAPE_CASES = [
    ("trimf", (1.0, 3.0, 7.5)),
    ("trapmf", (-2.0, 0.5, 1.0, 6.0)),
    ("gaussmf", (1.3, 2.0)),
    ("gauss2mf", (0.7, -1.0, 2.1, 3.0)),
    ("gbellmf", (2.0, 3.0, 1.0)),
    ("gbellmf", (1.5, 0.7, -2.0)),
    ("sigmf", (1.7, 2.0)),
    ("sigmf", (-3.0, -1.0)),
    ("dsigmf", (2.0, -3.0, 2.0, 4.0)),
    ("dsigmf", (3.0, 4.0, 1.0, -2.0)),
    ("psigmf", (2.0, -3.0, -1.5, 4.0)),
    ("smf", (-1.0, 5.0)),
    ("zmf", (-4.0, 2.5)),
    ("pimf", (-6.0, -1.0, 2.0, 8.0)),
]


@pytest.mark.parametrize("mf_type,params", SHAPE_CASES)
def test_membership_functions_match_scikit_fuzzy(mf_type, params):
    rng = np.random.default_rng(3)
    x = np.sort(np.concatenate([rng.uniform(-12, 12, 400), params]))  # random points and every breakpoint
    ours = mf.evaluate(mf_type, params, x)
    theirs = sk_membership(x, MembershipFunction("m", mf_type, params))
    assert np.max(np.abs(ours - theirs)) < 1e-12


def test_membership_edge_cases_follow_matlab():
    x = np.array([-1.0, 0.0, 0.5, 1.0, 2.0, 3.0])

    def at(mf_type: str, *params: float) -> list[float]:
        return list(mf.evaluate(mf_type, params, x))

    assert at("trimf", 0, 0, 2) == [0.0, 1.0, 0.75, 0.5, 0.0, 0.0]  # left shoulder: 1 at a == b
    assert at("trimf", 1, 1, 1) == [0, 0, 0, 1, 0, 0]  # a singleton
    assert at("trapmf", 0, 0, 1, 1) == [0, 1, 1, 1, 0, 0]  # a rectangle
    assert at("smf", 2, 1) == [0, 0, 0, 0, 1, 1]  # a >= b: a step at (a + b) / 2
    assert at("zmf", 2, 1) == [1, 1, 1, 1, 0, 0]
    assert at("gbellmf", 2, 0, 1)[3] == 0.5 and at("gbellmf", 2, -1, 1)[3] == 0.0  # at the centre, b <= 0
    # gauss2mf with c1 > c2 (scikit-fuzzy refuses it): the product of both halves, peak below 1.
    assert mf.evaluate("gauss2mf", (1.0, 2.0, 1.0, 1.0), np.array([1.5]))[0] == pytest.approx(np.exp(-0.125) ** 2)


def test_membership_functions_of_one_type_evaluate_together_as_one_by_one():
    """The engine evaluates all MFs of a type on an input in one call (degenerate ones among them)."""
    x = np.linspace(-3, 3, 61)
    cases = {
        "trimf": [(0, 0, 2), (1, 1, 1), (-2, 0, 1), (0, 1, 1)],
        "trapmf": [(0, 0, 1, 1), (-3, -1, 0, 2), (1, 2, 3, 3)],
        "smf": [(2, 1), (-1, 1), (0, 0)],
        "zmf": [(2, 1), (-1, 1)],
        "pimf": [(-2, -1, 1, 2), (0, 0, 0, 0)],
        "gbellmf": [(1, 2, 0), (2, 0, 1), (1, -1, 0.5)],
        "dsigmf": [(2, -1, 2, 1), (1, 0, -3, 2)],
    }
    for mf_type, params in cases.items():
        together = mf.evaluate_many(mf_type, np.array(params, dtype=float), x)
        one_by_one = np.column_stack([mf.evaluate(mf_type, p, x) for p in params])
        assert np.allclose(together, one_by_one, rtol=0, atol=1e-12), mf_type  # pow with array exponents: ulps


# --- whole systems against skfuzzy.control -------------------------------------------


@pytest.mark.parametrize("text", [INPUT_SHAPES, OUTPUT_SHAPES, TIPPER], ids=["input_shapes", "output_shapes", "tipper"])
@pytest.mark.parametrize("and_method,or_method,defuzz_method", VARIANTS)
def test_mamdani_matches_scikit_fuzzy_control_on_random_inputs(text, and_method, or_method, defuzz_method):
    system = with_methods(text, AndMethod=and_method, OrMethod=or_method, DefuzzMethod=defuzz_method)
    engine, sk = FisEngine(system, num_points=fine_points(system)), SkSystem(system)
    rows = random_rows(system, 10, seed=len(text) + len(defuzz_method))
    ours = engine.evaluate(rows)
    compared = 0
    for row, values in zip(rows, ours):
        theirs = sk.run(row)
        assert np.allclose(engine.firing_strengths(row), sk.firing(), atol=TOLERANCE, rtol=0)
        for o, variable in enumerate(system.outputs):
            if variable.name in theirs:
                assert abs(values[o] - theirs[variable.name]) < TOLERANCE, (row, variable.name)
                compared += 1
            else:  # skfuzzy gives nothing when no rule names the output: MATLAB gives the middle of the range
                assert values[o] == variable.midpoint
    assert compared >= len(rows) * len(system.outputs) // 2


@pytest.mark.parametrize("imp_method,agg_method,defuzz_method,negate", [
    ("prod", "max", "centroid", False), ("min", "sum", "centroid", False), ("prod", "sum", "mom", False),
    ("min", "probor", "centroid", False), ("prod", "probor", "lom", False), ("min", "max", "mom", True),
    ("prod", "sum", "som", True),
])
def test_implication_aggregation_and_not_consequents_against_the_rebuilt_output_set(
    imp_method, agg_method, defuzz_method, negate
):
    """What skfuzzy.control lacks (product implication, sum and probor aggregation, NOT in a consequent), at
    MATLAB's 101 samples: the output set rebuilt from skfuzzy's rule firings and its MF generators."""
    text = OUTPUT_SHAPES.replace("1 2, 4 6 (0.7) : 1", "1 2, -4 -6 (0.7) : 1") if negate else OUTPUT_SHAPES
    system = with_methods(text, ImpMethod=imp_method, AggMethod=agg_method, DefuzzMethod=defuzz_method)
    engine = FisEngine(system)
    sk = SkSystem(with_methods(OUTPUT_SHAPES, DefuzzMethod="mom"))  # only its firing strengths are used
    implication = np.minimum if imp_method == "min" else np.multiply
    aggregate = {"max": np.maximum, "sum": np.add, "probor": probor}[agg_method]
    for row in random_rows(system, 10, seed=11):
        sk.run(row)
        strengths = sk.firing()
        ours = engine.evaluate(row)
        for o, ((points, mu), variable) in enumerate(zip(engine.output_sets(row), system.outputs)):
            reference = np.zeros_like(points)
            for rule, w in zip(system.rules, strengths):
                index = rule.consequent[o]
                if index:
                    shape = sk_membership(points, variable.mfs[abs(index) - 1])
                    reference = aggregate(reference, implication(w, 1.0 - shape if index < 0 else shape))
            assert np.max(np.abs(mu - reference)) < TOLERANCE
            if reference.max() == 0:
                expected = variable.midpoint
            elif defuzz_method == "centroid":  # MATLAB's discrete centroid (skfuzzy integrates instead)
                expected = float(reference @ points / reference.sum())
            else:  # the same definitions on a range of positive numbers
                expected = float(fuzz.defuzz(points, reference, defuzz_method))
            assert abs(ours[o] - expected) < TOLERANCE


def test_som_and_lom_pick_by_magnitude_as_matlab():
    """MATLAB's som/lom are the maximising points smallest/largest in |x| (skfuzzy: in x). Hand-computed."""
    text = """[System]\nName='m'\nType='mamdani'\nNumInputs=1\nNumOutputs=1\nNumRules=1\nDefuzzMethod='som'

[Input1]\nName='x'\nRange=[0 1]\nNumMFs=1\nMF1='all':'trapmf',[0 0 1 1]

[Output1]\nName='y'\nRange=[-10 10]\nNumMFs=1\nMF1='plateau':'trapmf',[-6 -4 2 4]

[Rules]\n1, 1 (0.5) : 1
"""
    # The set is 0.5 from -5 to 3: maximising samples -5 ... 3 (step 0.2).
    assert FisEngine(parse_fis(text)).evaluate([0.5])[0] == pytest.approx(0.0, abs=1e-12)
    assert FisEngine(parse_fis(text.replace("'som'", "'lom'"))).evaluate([0.5])[0] == pytest.approx(-5.0)
    assert FisEngine(parse_fis(text.replace("'som'", "'mom'"))).evaluate([0.5])[0] == pytest.approx(-1.0)
    # MATLAB's bisector: the first sample where the running sum reaches half the total. The slopes hold 1.0
    # (0.1 + 0.2 + 0.3 + 0.4 each side), the plateau 41 x 0.5: half of 22.5 is reached at its 21st sample, -1.
    assert FisEngine(parse_fis(text.replace("'som'", "'bisector'"))).evaluate([0.5])[0] == pytest.approx(-1.0)


# --- Sugeno, by hand ------------------------------------------------------------------

SUGENO = """\
[System]
Name='sug'
Type='sugeno'
NumInputs=2
NumOutputs=2
NumRules=4

[Input1]
Name='x1'
Range=[0 4]
NumMFs=2
MF1='low':'trimf',[0 0 4]
MF2='high':'trimf',[0 4 4]

[Input2]
Name='x2'
Range=[0 10]
NumMFs=2
MF1='small':'trapmf',[0 0 2 6]
MF2='big':'trapmf',[2 6 10 10]

[Output1]
Name='z1'
Range=[0 20]
NumMFs=2
MF1='c':'constant',[3]
MF2='l':'linear',[2 -1 5]

[Output2]
Name='z2'
Range=[-1 1]
NumMFs=1
MF1='k':'constant',[0.5]

[Rules]
1 1, 1 1 (1) : 1
2 -1, 2 0 (0.5) : 1
0 2, 2 1 (1) : 1
1 2, 1 0 (0.25) : 2
"""


def test_sugeno_weighted_average_and_sum_by_hand():
    """x1 = 1 (low 0.75, high 0.25), x2 = 3 (small 0.75, big 0.25), AndMethod prod, OrMethod probor."""
    w = [0.75 * 0.75, 0.5 * 0.25 * (1 - 0.75), 1 * 0.25, 0.25 * (0.75 + 0.25 - 0.75 * 0.25)]
    linear = 2 * 1 - 1 * 3 + 5  # 4
    z1 = [3, linear, linear, 3]
    engine = FisEngine(parse_fis(SUGENO))
    assert np.allclose(engine.firing_strengths([1, 3]), w)
    # Output 2: only rules 1 and 3 name it (the others have a don't-care consequent and do not count).
    expected_avg = [np.dot(w, z1) / sum(w), 0.5]
    assert np.allclose(engine.evaluate([1, 3]), expected_avg)
    wtsum = FisEngine(parse_fis(SUGENO.replace("NumRules=4", "NumRules=4\nDefuzzMethod='wtsum'")))
    assert np.allclose(wtsum.evaluate([1, 3]), [np.dot(w, z1), 0.5 * (w[0] + w[2])])
    rows = random_rows(engine.system, 50, seed=2)
    assert np.allclose(engine.evaluate(rows), [engine.evaluate(r) for r in rows])


def test_no_rule_firing_gives_the_middle_of_the_range_and_inputs_are_used_as_given_unless_clipped():
    engine = FisEngine(parse_fis(TIPPER))
    # food = 20 is beyond its range: MATLAB evaluates the MFs there (delicious = 0), it does not clip.
    assert engine.out_of_range([2, 20]) == ["Input 2 (food) expects a value in range [0 10], but has a value of 20"]
    assert engine.evaluate([2, 20])[0] == pytest.approx(engine.evaluate([2, 5])[0])
    assert engine.evaluate([2, 20], clip=True)[0] == pytest.approx(engine.evaluate([2, 10])[0])
    # Nothing fires for x beyond every MF: the middle of the output range (Mamdani and Sugeno).
    lonely = parse_fis(
        SUGENO.replace("MF1='low':'trimf',[0 0 4]", "MF1='low':'trimf',[0 0 1]")
        .replace("MF2='high':'trimf',[0 4 4]", "MF2='high':'trimf',[3 4 4]")
        .replace("0 2, 2 1 (1) : 1", "1 2, 2 1 (1) : 1")
        .replace("2 -1, 2 0", "2 1, 2 0")
    )
    assert list(FisEngine(lonely).evaluate([2, 1])) == [10.0, 0.0]
    empty = parse_fis(TIPPER.replace("NumRules=3", "NumRules=0").split("[Rules]")[0] + "[Rules]\n")
    assert FisEngine(empty).evaluate([5, 5])[0] == 15.0


def test_vectorised_evaluation_equals_row_by_row_and_survives_blocking():
    system = with_methods(INPUT_SHAPES, AggMethod="sum")
    engine = FisEngine(system)
    rows = random_rows(system, 3000, seed=5)  # several blocks of BLOCK_ELEMENTS
    together = engine.evaluate(rows)
    assert together.shape == (3000, 1)
    one_by_one = np.array([engine.evaluate(r) for r in rows[::97]])
    assert np.allclose(together[::97], one_by_one, rtol=1e-12, atol=1e-12)  # the same but for summation order


def test_bad_inputs_to_evaluate_are_refused_clearly():
    engine = FisEngine(parse_fis(TIPPER))
    with pytest.raises(ValueError, match=r"expected 2 inputs \(service, food\)"):
        engine.evaluate([1, 2, 3])
    with pytest.raises(ValueError, match="finite"):
        engine.evaluate([1, float("nan")])
    with pytest.raises(ValueError, match="num_points"):
        FisEngine(engine.system, num_points=1)


# --- broken files ------------------------------------------------------------------------

BROKEN = [
    # (what, replace this, by this, line of the error, words of the message)
    ("unknown section", "[Rules]", "[Rulez]", 37, "unknown section [Rulez]"),
    ("section numbered beyond NumInputs", "[Input2]", "[Input3]", 22, "[Input3] but NumInputs=2"),
    ("section twice", "[Output1]", "[Input1]", 29, "second [Input1] section"),
    ("unknown key", "NumMFs=2\n", "NumMFs=2\nColour='red'\n", 26, "unknown key 'Colour'"),
    ("key twice", "Version=2.0\n", "Version=2.0\nVersion=2.1\n", 5, "Version given twice"),
    ("text before [System]", "[System]\n", "hello\n[System]\n", 1, "outside any section"),
    ("a line without =", "NumRules=3\n", "NumRules=3\nAndMethod\n", 8, "expected Key=value"),
    ("missing [System] key", "NumOutputs=1\n", "", 1, "[System] has no NumOutputs"),
    ("missing section", "NumInputs=2", "NumInputs=3", 5, "NumInputs=3 but there is no [Input3] section"),
    ("NumMFs more than the MFs", "NumMFs=3\nMF1='poor'", "NumMFs=4\nMF1='poor'", 17, "[Input1] has no MF4"),
    ("an MF beyond NumMFs", "MF3='excellent'", "MF4='excellent'", 20, "MF4 in [Input1] but NumMFs=3"),
    ("fewer rules than NumRules", "3 2, 3 (1) : 2\n", "", 7, "NumRules=3 but the [Rules] section has 2"),
    ("more rules than NumRules", "3 2, 3 (1) : 2\n", "3 2, 3 (1) : 2\n1 1, 1 (1) : 1\n", 41, "has 4 rule lines"),
    ("unknown MF type", "'gaussmf',[1.5 5]", "'bellmf',[1.5 5]", 19, "unknown MF type 'bellmf'"),
    ("Sugeno MF in a Mamdani output", "'trimf',[10 15 20]", "'constant',[15]", 34, "for Sugeno outputs only"),
    ("wrong parameter count", "'trimf',[0 5 10]", "'trimf',[0 5]", 33, "trimf takes 3 parameters [a b c]"),
    ("parameters out of order", "'trimf',[20 25 30]", "'trimf',[30 25 20]", 35, "increasing order"),
    ("zero width", "'gaussmf',[1.5 0]", "'gaussmf',[0 0]", 18, "must not be 0"),
    ("malformed MF line", "MF1='cheap':'trimf',[0 5 10]", "MF1='cheap' trimf 0 5 10", 33, "expected MFn="),
    ("rule on a missing MF", "3 2, 3 (1) : 2", "4 2, 3 (1) : 2", 40, "MF 4 of input 'service', which has 3"),
    ("rule on a missing output MF", "2 0, 2 (1) : 1", "2 0, -5 (1) : 1", 39, "MF 5 of output 'tip'"),
    ("rule with too few indices", "2 0, 2 (1) : 1", "2, 2 (1) : 1", 39, "needs 2 input and 1 output indices"),
    ("rule weight above 1", "(1) : 1", "(1.5) : 1", 39, "weight must be in 0..1"),
    ("rule connection 3", "2 0, 2 (1) : 1", "2 0, 2 (1) : 3", 39, "connection must be 1 (AND) or 2 (OR)"),
    ("malformed rule", "2 0, 2 (1) : 1", "if service is good then tip is average", 39, "expected a rule"),
    ("non-numeric rule index", "2 0, 2 (1) : 1", "2 x, 2 (1) : 1", 39, "'x' is not a number"),
    ("fractional rule index", "2 0, 2 (1) : 1", "2 0.5, 2 (1) : 1", 39, "not a whole number"),
    ("non-numeric range", "Range=[0 30]", "Range=[0 thirty]", 31, "'thirty' is not a number"),
    ("empty range", "Range=[0 30]", "Range=[30 0]", 31, "lower < upper"),
    ("non-numeric count", "NumInputs=2", "NumInputs=two", 5, "'two' is not a number"),
    ("negative count", "NumRules=3", "NumRules=-1", 7, "whole number >= 0"),
    ("non-numeric parameter", "[1.5 5]", "[1.5 five]", 19, "'five' is not a number"),
    ("infinite parameter", "[1.5 5]", "[1.5 inf]", 19, "not a finite number"),
    ("unknown type", "Type='mamdani'", "Type='tsk'", 3, "Type must be one of mamdani, sugeno"),
    ("unknown method", "AndMethod='min'", "AndMethod='fmin'", 8, "AndMethod of a mamdani system must be one of"),
    ("Sugeno defuzzification in Mamdani", "'centroid'", "'wtaver'", 12, "DefuzzMethod of a mamdani"),
    ("unbalanced quotes", "Name='tip'", "Name='tip", 30, "unbalanced quotes"),
]


@pytest.mark.parametrize("what,old,new,line,words", BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_files_give_an_error_with_file_and_line(tmp_path, what, old, new, line, words):
    assert TIPPER.count(old) >= 1, what
    path = tmp_path / "broken.fis"
    path.write_text(TIPPER.replace(old, new, 1))
    with pytest.raises(FisError) as info:
        load_fis(path)
    assert isinstance(info.value, ValueError)
    assert str(info.value).startswith(f"{path}:{line}: "), str(info.value)
    assert words in str(info.value)
    assert info.value.line == line and info.value.source == str(path)


def test_broken_sugeno_files_and_unreadable_files(tmp_path):
    cases = [
        (SUGENO.replace("'constant',[3]", "'trimf',[0 1 2]"), "must be constant or linear"),
        (SUGENO.replace("'linear',[2 -1 5]", "'linear',[2 5]"), "linear takes 3 parameters"),
        (SUGENO.replace("0 2, 2 1 (1) : 1", "0 2, -2 1 (1) : 1"), "cannot negate its output"),
        (SUGENO.replace("Name='sug'\n", "Name='sug'\nDefuzzMethod='centroid'\n"), "DefuzzMethod of a sugeno"),
    ]
    for text, words in cases:
        with pytest.raises(FisError, match=words):
            parse_fis(text, source="s.fis")
    with pytest.raises(FisError, match=r"s\.fis: no \[System\] section"):
        parse_fis("[Input1]\nName='x'\n", source="s.fis")
    with pytest.raises(FisError, match=r"missing\.fis: cannot be read"):
        load_fis(tmp_path / "missing.fis")
    (tmp_path / "binary.fis").write_bytes(b"\xff\xfe\x00[System]")
    with pytest.raises(FisError, match="not a text file"):
        load_fis(tmp_path / "binary.fis")


# --- cerberus fis -----------------------------------------------------------------------------


def test_cli_prints_each_output_as_name_equals_value(tmp_path, capsys):
    path = tmp_path / "two.fis"
    path.write_text(OUTPUT_SHAPES)
    assert cli.main(["fis", str(path), "0.3", "0.6"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split("=")[0] for line in out] == ["p", "q"]
    assert all(re.fullmatch(r"[a-z]+=-?\d+(\.\d+)?(e[-+]\d+)?", line) for line in out), out
    expected = FisEngine(parse_fis(OUTPUT_SHAPES)).evaluate([0.3, 0.6])
    assert np.allclose([float(line.split("=")[1]) for line in out], expected, rtol=1e-5)


def test_cli_errors_exit_with_status_2(tmp_path, capsys):
    good, bad = tmp_path / "tipper.fis", tmp_path / "bad.fis"
    good.write_text(TIPPER)
    bad.write_text(TIPPER.replace("3 2, 3 (1) : 2", "3 7, 3 (1) : 2"))
    for args, words in [
        ([str(bad), "1", "2"], f"{bad}:40: rule refers to MF 7 of input 'food'"),
        ([str(good), "1"], "has 2 inputs (service, food), got 1 values"),
        ([str(good), "1", "two"], "input food: 'two' is not a finite number"),
        ([str(tmp_path / "none.fis"), "1"], "none.fis: cannot be read"),
    ]:
        assert cli.main(["fis", *args]) == 2
        captured = capsys.readouterr()
        assert words in captured.err and captured.out == ""
    assert cli.main(["fis", str(good), "12", "-1"]) == 0  # out of range: MATLAB's warnings, then the outputs
    captured = capsys.readouterr()
    assert "warning: Input 1 (service) expects a value in range [0 10], but has a value of 12" in captured.err
    assert captured.out.startswith("tip=")


def test_the_installed_cerberus_command(tmp_path):
    path = tmp_path / "tipper.fis"
    path.write_text(TIPPER)
    exe = Path(sys.executable).parent / "cerberus"
    command = [str(exe)] if exe.exists() else [sys.executable, "-m", "station.cli"]
    done = subprocess.run([*command, "fis", str(path), "2", "1"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout == "tip=7.01688\n"
    done = subprocess.run([*command, "fis", str(path), "2"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "has 2 inputs" in done.stderr


def test_cerberus_fis_loads_neither_the_station_nor_the_simulator(tmp_path):
    """A one-shot evaluation starts in a fraction of a second: only the fis sub-command's module is imported."""
    path = tmp_path / "tipper.fis"
    path.write_text(TIPPER)
    script = (
        "import sys\nfrom station import cli\n"
        f"code = cli.main(['fis', {str(path)!r}, '2', '1'])\n"
        "heavy = sorted(m for m in ('viser', 'pybullet', 'station.app', 'sim', 'numba') if m in sys.modules)\n"
        "print('loaded:', heavy)\nsys.exit(code)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["tip=7.01688", "loaded: []"]


# --- the compiled evaluation ------------------------------------------------------------


def scrambled_rules(system: FuzzySystem, seed: int) -> FuzzySystem:
    """`system` with its rules mixed up: random NOT and don't-care antecedents and consequents, OR rules, weights."""
    rng = np.random.default_rng(seed)

    def index(count: int) -> int:
        return int(rng.integers(-count, count + 1))

    rules = tuple(
        Rule(
            tuple(index(len(v.mfs)) for v in system.inputs),
            tuple(index(len(v.mfs)) for v in system.outputs),
            float(rng.choice([1.0, 0.5, 0.0])),
            int(rng.choice([AND, OR])),
        )
        for _ in system.rules[:40]
    )
    return dataclasses.replace(system, rules=rules)


def assert_compiled_equals_numpy(system: FuzzySystem) -> None:
    """The compiled evaluation of `system` is the numpy one bit for bit, on random rows, some beyond the ranges
    (used as given unless clipped), and on the input MFs' feet and peaks exactly."""
    compiled, reference = FisEngine(system), FisEngine(system, compiled=False)
    assert compiled._compiled is not None and reference._compiled is None
    rows = random_rows(system, 3000, seed=5) * 1.2
    breakpoints = [mf.params for v in system.inputs for mf in v.mfs]
    rows[: len(breakpoints)] = [(p[0], p[-1]) for p in breakpoints]
    for clip in (False, True):
        assert np.array_equal(compiled.evaluate(rows, clip), reference.evaluate(rows, clip))
    assert np.array_equal(compiled.evaluate(rows[7]), reference.evaluate(rows[7]))  # one row


@pytest.mark.parametrize("scrambled", [False, True], ids=["shipped_rules", "scrambled_rules"])
@pytest.mark.parametrize("and_method", ["min", "prod"])
@pytest.mark.parametrize("or_method", ["max", "probor"])
@pytest.mark.parametrize("imp_method", ["min", "prod"])
def test_the_compiled_evaluation_equals_the_numpy_one(scrambled, and_method, or_method, imp_method):
    shipped = load_fis(CONFIG_DIR / "head_tracking.fis")
    methods = {"and_method": and_method, "or_method": or_method, "imp_method": imp_method}
    assert_compiled_equals_numpy(dataclasses.replace(scrambled_rules(shipped, 3) if scrambled else shipped, **methods))


@pytest.mark.parametrize("defuzz_method", ["centroid", "bisector", "mom", "som", "lom"])
def test_the_compiled_evaluation_equals_the_numpy_one_with_every_defuzzification(defuzz_method):
    shipped = load_fis(CONFIG_DIR / "head_tracking.fis")
    assert_compiled_equals_numpy(dataclasses.replace(scrambled_rules(shipped, 4), defuzz_method=defuzz_method))


def test_systems_the_kernel_does_not_cover_are_evaluated_with_numpy():
    assert FisEngine(parse_fis(TIPPER))._compiled is None  # gaussmf inputs
    for agg_method in ("sum", "probor"):
        system = dataclasses.replace(load_fis(CONFIG_DIR / "head_tracking.fis"), agg_method=agg_method)
        assert FisEngine(system)._compiled is None


def test_a_method_or_shape_the_kernel_does_not_know_is_evaluated_with_numpy_not_refused():
    shipped = load_fis(CONFIG_DIR / "head_tracking.fis")
    for odd in ({"and_method": "weird"}, {"or_method": "weird"}, {"imp_method": "weird"}):
        engine = FisEngine(dataclasses.replace(shipped, **odd))  # numpy: any AND but min is prod, and so on
        assert engine._compiled is None
        assert np.isfinite(engine.evaluate(random_rows(shipped, 5, seed=1))).all()
