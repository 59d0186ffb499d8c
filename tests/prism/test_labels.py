"""label_mask: PRISM state predicates over built models (used by ``pmckit check --ap``)."""

from pathlib import Path

import numpy as np
import pytest

from pmc_kit.errors import PrismSyntaxError
from pmc_kit.explicit import GridWorld
from pmc_kit.prism import label_mask, load_prism

ROOT = Path(__file__).resolve().parents[2]


def test_variables_and_labels():
    m = GridWorld.paper().build()
    x, y = m.valuations[:, 0], m.valuations[:, 1]
    assert np.array_equal(label_mask(m, "x<=2 & y=7"), (x <= 2) & (y == 7))
    assert np.array_equal(label_mask(m, 'x=y & !"C"'), (x == y) & ~m.labels["C"])
    assert np.array_equal(label_mask(m, '"A" | "T" | max(x, y) >= 9'),
                          m.labels["A"] | m.labels["T"] | (np.maximum(x, y) >= 9))
    assert label_mask(m, "true").all() and not label_mask(m, "false").any()


def test_bool_variables_of_prism_models():
    m = load_prism(ROOT / "tests" / "prism" / "casestudies" / "herman5.prism")
    v = m.valuations.astype(bool)
    assert np.array_equal(label_mask(m, 'x1 & !x2 | "stable"'), (v[:, 0] & ~v[:, 1]) | m.labels["stable"])


def test_the_model_carries_its_variable_types():
    from pmc_kit.errors import ModelError
    from pmc_kit.explicit import SparseMDP
    from pmc_kit.prism import build_model, parse_prism
    m = build_model(parse_prism("dtmc module m b : bool init false; x : [0..2] init 0; "
                                "[] !b -> (b'=true) & (x'=2); [] b -> true; endmodule"))
    assert m.variables == ("b", "x") and m.variable_types == ("bool", "int")
    assert np.array_equal(label_mask(m, "b & x=2"), m.valuations[:, 0] == 1)
    with pytest.raises(PrismSyntaxError, match="must be Boolean, not int"):
        label_mask(m, "x")
    # a copy without the types reads every variable as int: b is then not a predicate
    bare = SparseMDP(m.row_group_start, m.row_start, m.col, m.prob, m.choice_action,
                     m.action_names, m.labels, m.initial, m.kind, m.variables, m.valuations)
    assert bare.variable_types == ()
    with pytest.raises(PrismSyntaxError, match="must be Boolean, not int"):
        label_mask(bare, "b")
    with pytest.raises(ModelError, match="variable_types"):
        SparseMDP(m.row_group_start, m.row_start, m.col, m.prob, m.choice_action,
                  m.action_names, m.labels, m.initial, m.kind, m.variables, m.valuations,
                  ("bool",))


@pytest.mark.parametrize("expr,msg,col", [
    ('x=2 & "nope"', 'unknown label "nope"', 7),
    ("x+1", "must be Boolean, not int", 1),
    ("z=1", "unknown identifier 'z'", 1),
    ("x=", "unexpected end of input", 3),
])
def test_errors(expr, msg, col):
    m = GridWorld.paper().build()
    with pytest.raises(PrismSyntaxError) as info:
        label_mask(m, expr)
    assert msg in str(info.value) and info.value.column == col
