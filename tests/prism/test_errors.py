"""A table of bad PRISM inputs: each must fail with a precise, located message."""

import pytest

from pmc_kit.errors import ModelError, PrismSyntaxError, UnsupportedError
from pmc_kit.prism import build_model, parse_prism

OK_MODULE = """
module m
  x : [0..2] init 0;
  [] x<2 -> 0.5:(x'=x+1) + 0.5:true;
endmodule
"""

# (name, text, constants, exception, message fragment, line or None, column or None)
BAD = [
    ("missing semicolon", "dtmc\nmodule m\n  x : [0..2] init 0\n  [] true -> true;\nendmodule\n",
     None, PrismSyntaxError, "unexpected '['", 4, 3),
    ("unknown character", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] x#1 -> true;\nendmodule\n",
     None, PrismSyntaxError, "unexpected character '#'", 4, 7),
    ("unterminated module", "dtmc\nmodule m\n  x : [0..2] init 0;\n", None, PrismSyntaxError,
     "unexpected end of input", None, None),
    ("unknown function", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> (x'=foo(x));\nendmodule\n",
     None, PrismSyntaxError, "unknown function 'foo'", 4, 18),
    ("wrong arity", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> (x'=pow(x));\nendmodule\n",
     None, PrismSyntaxError, "function pow takes 2 arguments, not 1", 4, 18),
    ("unknown identifier in guard", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] z>0 -> true;\nendmodule\n",
     None, PrismSyntaxError, "unknown identifier 'z'", 4, 6),
    ("type error guard", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] x+1 -> true;\nendmodule\n",
     None, PrismSyntaxError, "guard of a command must be Boolean, not int", 4, 7),
    ("type error and", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] x & true -> true;\nendmodule\n",
     None, PrismSyntaxError, "operator & needs Boolean operands, not int and bool", 4, 8),
    ("bool assigned int", "dtmc\nmodule m\n  b : bool init false;\n  [] true -> (b'=1);\nendmodule\n",
     None, PrismSyntaxError, "cannot assign a value of type int to bool variable 'b'", 4, 18),
    ("double assigned to int", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> (x'=x/2);\nendmodule\n",
     None, PrismSyntaxError, "cannot assign a value of type double to int variable 'x'", 4, 19),
    ("probabilities do not sum to one",
     "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] x<2 -> 0.5:(x'=x+1) + 0.4:true;\n  [] x=2 -> true;\nendmodule\n",
     None, PrismSyntaxError, "command [] of module m at line 4 sum to 0.9, not 1, in state (x=0)", 4, 3),
    ("probability sum depends on state",
     "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> x/4:(x'=min(x+1,2)) + 0.5:true;\nendmodule\n",
     None, PrismSyntaxError, "sum to 0.5, not 1, in state (x=0)", 4, 3),
    ("negative probability",
     "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> -0.5:(x'=1) + 1.5:true;\nendmodule\n",
     None, PrismSyntaxError, "has an update probability -0.5 in state (x=0)", 4, 3),
    ("update out of range",
     "mdp\nmodule m\n  x : [0..2] init 0;\n  [go] true -> (x'=x+1);\nendmodule\n",
     None, PrismSyntaxError, "command [go] of module m at line 4 sets x to 3, outside its range [0..2], "
     "in state (x=2)", 4, 3),
    ("undefined constants listed", "dtmc\nconst int N;\nconst double p;\nconst int K = 2;\n"
     "module m\n  x : [0..N] init 0;\n  [] true -> p:true + 1-p:true;\nendmodule\n",
     None, ModelError, "bad.prism: undefined constants N, p (give values with --const N=...,p=...)", None, None),
    ("one constant still undefined", "dtmc\nconst int N;\nconst double p;\n"
     "module m\n  x : [0..N] init 0;\n  [] true -> p:true + 1-p:true;\nendmodule\n",
     {"N": 3}, ModelError, "bad.prism: undefined constant p (give a value with --const p=...)", None, None),
    ("unknown constant given", "dtmc" + OK_MODULE, {"M": 3}, ModelError, "--const: unknown constant M (undefined constants: bad.prism: none)",
     None, None),
    ("constant of wrong type given", "dtmc\nconst int N;\nmodule m\n  x : [0..N] init 0;\n"
     "  [] true -> true;\nendmodule\n", {"N": 0.5}, ModelError, "constant N is int, but was given 0.5",
     None, None),
    ("cyclic constants", "dtmc\nconst int a = b + 1;\nconst int b = a;\n" + OK_MODULE, None,
     PrismSyntaxError, "defined in terms of itself", None, None),
    ("int constant with double value", "dtmc\nconst int a = 1/2;\n" + OK_MODULE, None,
     PrismSyntaxError, "constant 'a' is int but its value has type double", 2, 16),
    ("duplicate variable", "dtmc\nglobal x : [0..1];\n" + OK_MODULE, None, PrismSyntaxError,
     "variable 'x' is declared twice", 5, 3),
    ("empty range", "dtmc\nmodule m\n  x : [3..2] init 3;\n  [] true -> true;\nendmodule\n",
     None, PrismSyntaxError, "variable 'x' has an empty range [3..2]", 3, 3),
    ("init outside range", "dtmc\nmodule m\n  x : [0..2] init 5;\n  [] true -> true;\nendmodule\n",
     None, PrismSyntaxError, "the initial value 5 of 'x' is outside [0..2]", 3, 19),
    ("bound not constant", "dtmc\nmodule m\n  x : [0..2] init 0;\n  y : [0..x] init 0;\n"
     "  [] true -> true;\nendmodule\n", None, PrismSyntaxError, "the upper bound of 'y' must be constant", 4, 11),
    ("other module's variable", "mdp\nmodule a\n  x : [0..1] init 0;\n  [] true -> true;\nendmodule\n"
     "module b\n  y : [0..1] init 0;\n  [] true -> (x'=1);\nendmodule\n", None, PrismSyntaxError,
     "module b cannot update variable 'x' of module a", 8, 15),
    ("variable assigned twice", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> (x'=1)&(x'=2);\nendmodule\n",
     None, PrismSyntaxError, "variable 'x' is updated twice in one update", 4, 22),
    ("unknown updated variable", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> (z'=1);\nendmodule\n",
     None, PrismSyntaxError, "update of unknown variable 'z'", 4, 15),
    ("renaming unknown module", "dtmc" + OK_MODULE + "module m2 = q [x=y] endmodule\n", None,
     PrismSyntaxError, "unknown module 'q'", 6, 8),
    ("renaming misses a variable", "dtmc" + OK_MODULE + "module m2 = m [] endmodule\n", None,
     PrismSyntaxError, "unexpected ']'", 6, 16),
    ("label must be Boolean", "dtmc" + OK_MODULE + 'label "l" = x+1;\n', None, PrismSyntaxError,
     "label 'l' must be Boolean, not int", 6, 14),
    ("reserved label", "dtmc" + OK_MODULE + 'label "init" = x=1;\n', None, PrismSyntaxError,
     "label name 'init' is reserved", 6, 7),
    ("deadlock not allowed", "dtmc" + OK_MODULE, "nofix", ModelError, "deadlock in state (x=2)", None, None),
    ("ctmc unsupported", "ctmc" + OK_MODULE, None, UnsupportedError, "model type 'ctmc'", None, None),
    ("synchronised write of a global", "mdp\nglobal g : [0..1] init 0;\nmodule a\n  x : [0..1] init 0;\n"
     "  [s] true -> (g'=1);\nendmodule\nmodule b\n  y : [0..1] init 0;\n  [s] true -> (g'=0);\nendmodule\n",
     None, PrismSyntaxError, "variable 'g' is updated by more than one of the modules synchronising on [s]", 9, 3),
    ("untyped constant is int", "dtmc\nconst p = 0.5;\n" + OK_MODULE, None, PrismSyntaxError,
     "constant 'p' is int but its value has type double", 2, 11),
    ("negative integer power", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> (x'=pow(2, x-1));\nendmodule\n",
     None, PrismSyntaxError, "pow of integers with a negative exponent", 4, 18),
    ("modulo by zero", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] true -> (x'=mod(2, x));\nendmodule\n",
     None, PrismSyntaxError, "mod(a, 0): modulo by zero", 4, 18),
    ("ite branch types", "dtmc\nmodule m\n  x : [0..2] init 0;\n  [] (x>0 ? true : 1) -> true;\nendmodule\n",
     None, PrismSyntaxError, "the branches of ? : have types bool and int", 4, 11),
]


@pytest.mark.parametrize("name,text,consts,exc,fragment,line,col", BAD, ids=[b[0] for b in BAD])
def test_bad_input(name, text, consts, exc, fragment, line, col):
    fix = True
    if consts == "nofix":
        consts, fix = None, False
    with pytest.raises(exc) as info:
        build_model(parse_prism(text, source="bad.prism"), consts, fix_deadlocks=fix)
    err = info.value
    assert fragment in str(err), str(err)
    if line is not None:
        assert (err.line, err.column) == (line, col), str(err)
        assert "bad.prism:" in str(err)
        # the caret context shows the offending line
        assert err.context.splitlines()[0].strip() == text.splitlines()[line - 1].strip()
        assert err.context.splitlines()[1].index("^") == col - 1 + 2


def test_table_is_large_enough():
    assert len(BAD) >= 15


def test_syntax_error_caret_is_under_token():
    text = "mdp\nmodule m\n  x : [0..2] init 0;\n  [a] x<2 -> (x'=x+1) (x'=0);\nendmodule\n"
    with pytest.raises(PrismSyntaxError) as info:
        parse_prism(text)
    e = info.value
    assert (e.line, e.column) == (4, 23)
    assert e.context == "    [a] x<2 -> (x'=x+1) (x'=0);\n" + " " * 24 + "^"


def test_crlf_errors_have_right_position():
    text = "dtmc\r\nmodule m\r\n  x : [0..2] init 0;\r\n  [] y>0 -> true;\r\nendmodule\r\n"
    with pytest.raises(PrismSyntaxError) as info:
        build_model(parse_prism(text))
    assert (info.value.line, info.value.column) == (4, 6)
