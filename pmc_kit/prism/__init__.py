"""The PRISM front end: parse PRISM models and build them into explicit models.

The modules, each using only those listed before it:

* ``ast``, ``property_ast``: syntax trees of models and of properties;
* ``expressions``: type checking and compilation of expressions to numpy;
* ``steps``: step-bounded path formulas;
* ``parse``: the parsers (text -> syntax trees);
* ``constants``: the constants of models and properties files;
* ``semantics``: modules, the variable table and the compiled commands of a program;
* ``path_ltl``, ``props``: properties as LTL (:class:`PropertySpec`);
* ``labels``: state predicates and property propositions on a built model;
* ``transitions``, ``explore``, ``overlap``, ``build``: the explicit-state builder;
* ``rewards``: reward structures on a built model.

>>> from pmc_kit.prism import parse_prism, build_model
>>> prog = parse_prism("dtmc module m x : [0..1] init 0; [] x=0 -> 0.5:(x'=1) + 0.5:true; "
...                    "[] x=1 -> true; endmodule")
>>> build_model(prog).num_states
2
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

from .._io import read_text
from ..errors import UnsupportedPropertyError
from ..explicit.mdp import SparseMDP
from .ast import Program
from .build import BuildResult, build, build_model
from .constants import ConstantSweep, constant_sweep, parse_constants, resolve_constants
from .explore import ExploreOptions
from .labels import label_mask, property_labels
from .parse import parse_expression, parse_prism
from .props import PropertySpec, is_property, parse_properties, parse_property
from .rewards import Rewards, build_rewards
from .steps import StepBounded

__all__ = ["parse_prism", "parse_expression", "build_model", "build", "BuildResult",
           "load_prism", "resolve_constants", "parse_constants", "info_dict", "Program",
           "build_rewards", "Rewards", "label_mask", "parse_properties", "parse_property",
           "PropertySpec", "property_labels", "is_property", "UnsupportedPropertyError",
           "constant_sweep", "ConstantSweep", "StepBounded", "ExploreOptions"]


def load_prism(path: str | Path, constants: str | Mapping[str, object] | None = None, *,
               fix_deadlocks: bool = True, options: ExploreOptions | None = None) -> SparseMDP:
    """Read, parse and build a PRISM file. ``constants`` as a dict or ``"N=10,p=0.3"``;
    ``options`` as for :func:`build_model`."""
    path = Path(path)
    prog = parse_prism(read_text(path), source=str(path))
    return build_model(prog, constants, fix_deadlocks=fix_deadlocks, options=options)


def info_dict(model: SparseMDP, seconds: float | None = None) -> dict:
    """Summary for ``pmckit info``: type, states, choices, transitions, initial,
    labels (name -> number of states) and seconds (build time, if given)."""
    return {
        "type": model.kind,
        "states": model.num_states,
        "choices": model.num_choices,
        "transitions": model.num_transitions,
        "initial": [int(s) for s in model.initial],
        "labels": {name: int(model.labels[name].sum()) for name in sorted(model.labels)},
        "seconds": None if seconds is None else float(seconds),
    }
