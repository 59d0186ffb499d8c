"""Optional cross-check against Storm (stormpy), always in a subprocess.

stormpy is imported only inside the child process started here: it can crash
(segfault) on some inputs, and it is an optional dependency.  Every call has a
timeout.  A missing stormpy, a crash, a timeout or a Storm error becomes a
:class:`StormAnswer` with ``error`` set, never an exception in pmc_kit.

Storm's own LTL path (Spot inside Storm) fails on some inputs: some formulas give
an HOA ``acc-name ... do not match`` error, and models whose states are all
initial are rejected.  :func:`cross_check` then falls back to checking the
*product's* reachability in Storm: our product MDP, exported in Storm's explicit
format with the accepting end components labelled ``acc``, is checked for
``Pmax=? [F "acc"]``.  That still cross-checks the numerics and the scheduler-free
value, though not our end-component analysis.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["have_stormpy", "StormAnswer", "storm_check_prism", "storm_check_explicit",
           "cross_check", "write_explicit"]

DEFAULT_TIMEOUT = 300.0

_CHILD = r"""
import json, sys, time
job = json.loads(sys.stdin.read())
out = {"values": [], "error": None}
try:
    t0 = time.perf_counter()
    import stormpy
    out["seconds_import"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if job["kind"] == "prism":
        prog = stormpy.parse_prism_program(job["path"])
        props = stormpy.parse_properties(";".join(job["properties"]), prog)
        if job.get("constants"):
            prog, props = stormpy.instantiate_constants(prog, job["constants"], props)
        model = stormpy.build_model(prog, props)
    else:
        model = stormpy.build_model_from_explicit(job["tra"], job["lab"])
        props = stormpy.parse_properties(";".join(job["properties"]))
    out["seconds_build"] = time.perf_counter() - t0
    out["states"] = model.nr_states
    out["transitions"] = model.nr_transitions
    out["choices"] = model.nr_choices
    t0 = time.perf_counter()
    for p in props:
        r = stormpy.model_checking(model, p)
        if hasattr(r, "get_truth_values_vector"):  # a qualitative result (P>=0.9 [...])
            truth = r.get_truth_values_vector()
            vals = [bool(truth[s]) for s in model.initial_states]
        else:
            vals = [float(r.get_value(s)) for s in model.initial_states]
        out["values"].append(vals)
    out["seconds_check"] = time.perf_counter() - t0
except Exception as e:  # report Storm's own error text
    out["error"] = f"{type(e).__name__}: {e}"
print("STORMJSON" + json.dumps(out), flush=True)
"""


def have_stormpy() -> bool:
    """Whether stormpy is installed (checked without importing it)."""
    return importlib.util.find_spec("stormpy") is not None


@dataclass
class StormAnswer:
    """Storm's answer to one run: per property, the values at the initial states."""

    values: list = field(default_factory=list)
    seconds_build: float | None = None
    seconds_check: float | None = None
    seconds_total: float | None = None
    states: int | None = None
    transitions: int | None = None
    choices: int | None = None
    error: str | None = None

    @property
    def seconds(self) -> float | None:
        """Storm's build plus check time (without starting Python and importing stormpy)."""
        if self.seconds_build is None:
            return None
        return self.seconds_build + (self.seconds_check or 0.0)


def _run(job: dict, timeout: float) -> StormAnswer:
    if not have_stormpy():
        return StormAnswer(error="stormpy is not installed (pip install 'pmc_kit[storm]')")
    t0 = time.perf_counter()
    try:
        r = subprocess.run([sys.executable, "-c", _CHILD], input=json.dumps(job),
                           capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return StormAnswer(error=f"Storm did not finish within {timeout:g} s",
                           seconds_total=time.perf_counter() - t0)
    total = time.perf_counter() - t0
    for line in r.stdout.splitlines():
        if line.startswith("STORMJSON"):
            d = json.loads(line[len("STORMJSON"):])
            return StormAnswer(values=d.get("values", []), seconds_build=d.get("seconds_build"),
                               seconds_check=d.get("seconds_check"), seconds_total=total,
                               states=d.get("states"), transitions=d.get("transitions"),
                               choices=d.get("choices"), error=d.get("error"))
    if r.returncode < 0:
        why = f"Storm crashed (signal {-r.returncode})"
    else:
        why = f"Storm failed (exit code {r.returncode})"
    tail = r.stderr.strip().splitlines()[-3:]
    return StormAnswer(error=why + (": " + " | ".join(tail) if tail else ""),
                       seconds_total=total)


def storm_check_prism(path: str, properties: list[str], constants: str | None = None, *,
                      timeout: float = DEFAULT_TIMEOUT) -> StormAnswer:
    """Build a PRISM file in Storm and check properties (strings in PRISM syntax)."""
    return _run({"kind": "prism", "path": os.fspath(path), "properties": list(properties),
                 "constants": constants or ""}, timeout)


def storm_check_explicit(tra: str, lab: str, properties: list[str], *,
                         timeout: float = DEFAULT_TIMEOUT) -> StormAnswer:
    """Check properties on a model in Storm's explicit format (``.tra`` and ``.lab`` paths)."""
    return _run({"kind": "explicit", "tra": os.fspath(tra), "lab": os.fspath(lab),
                 "properties": list(properties)}, timeout)


def write_explicit(mdp, labels: dict[str, np.ndarray], tra: str, lab: str) -> None:
    """Write a SparseMDP in Storm's explicit format (``.tra``: ``mdp``/``dtmc`` header,
    one ``src [choice] dst prob`` line per transition; ``.lab``: declared labels)."""
    n = mdp.num_states
    rg, rs = mdp.row_group_start, mdp.row_start
    counts = np.diff(rg)
    cstate = np.repeat(np.arange(n), counts)
    clocal = np.arange(mdp.num_choices) - rg[cstate]
    ecount = np.diff(rs)
    src = np.repeat(cstate, ecount)
    loc = np.repeat(clocal, ecount)
    with open(tra, "w", encoding="ascii") as fh:
        if mdp.kind == "dtmc":
            fh.write("dtmc\n")
            for s, t, p in zip(src.tolist(), mdp.col.tolist(), mdp.prob.tolist()):
                fh.write(f"{s} {t} {p!r}\n")
        else:
            fh.write("mdp\n")
            for s, a, t, p in zip(src.tolist(), loc.tolist(), mdp.col.tolist(), mdp.prob.tolist()):
                fh.write(f"{s} {a} {t} {p!r}\n")
    init = np.zeros(n, bool)
    init[np.asarray(mdp.initial)] = True
    all_labels = {"init": init, **labels}
    names = list(all_labels)
    per_state: list[list[str]] = [[] for _ in range(n)]
    for name in names:
        for s in np.flatnonzero(all_labels[name]).tolist():
            per_state[s].append(name)
    with open(lab, "w", encoding="ascii") as fh:
        fh.write("#DECLARATION\n" + " ".join(names) + "\n#END\n")
        for s, ls in enumerate(per_state):
            if ls:
                fh.write(f"{s} {' '.join(ls)}\n")


def cross_check(result, *, prism_path: str | None = None, constants: str | None = None,
                prop: str | None = None, timeout: float = DEFAULT_TIMEOUT) -> dict:
    """Storm's value for the same question as a :class:`~pmc_kit.checker.ltl.CheckResult`.

    With ``prism_path`` and ``prop`` (the property in PRISM syntax), Storm builds and
    checks the PRISM file itself; if that fails in Storm's LTL path, or when there is
    no PRISM file, the product's reachability is checked instead (a step-bounded
    result, which has no product, gets Storm's error).  Returns a dict with
    ``value``, ``difference``, ``seconds``, ``method`` (``"ltl"`` or
    ``"product-reachability"``) and ``error`` (None on success).
    """
    ours = result.value
    first_error = None
    if prism_path is not None and prop is not None:
        ans = storm_check_prism(prism_path, [prop], constants, timeout=timeout)
        if ans.error is None and ans.values:
            vals = [float(v) for v in ans.values[0]]
            v = min(vals)
            return {"value": v, "value_max": max(vals), "difference": abs(v - ours),
                    "seconds": ans.seconds, "method": "ltl", "error": None}
        first_error = ans.error
        if ans.error and "not installed" in ans.error:
            return {"value": None, "difference": None, "seconds": None, "method": None,
                    "error": ans.error}
    prod = getattr(result, "product", None)
    if prod is None:  # a step-bounded result: Storm answers the property itself or nothing
        err = first_error or "no property text for Storm (propositions given with --ap)"
        return {"value": None, "difference": None, "seconds": None, "method": None, "error": err}
    with tempfile.TemporaryDirectory(prefix="pmckit-storm-") as d:
        tra, lab = os.path.join(d, "product.tra"), os.path.join(d, "product.lab")
        write_explicit(prod.mdp, {"acc": result.accepting}, tra, lab)
        ans = storm_check_explicit(tra, lab, ['Pmax=? [F "acc"]'], timeout=timeout)
    if ans.error is not None or not ans.values:
        err = ans.error or "Storm returned no value"
        if first_error:
            err = f"{first_error}; product check: {err}"
        return {"value": None, "difference": None, "seconds": None, "method": None, "error": err}
    vals = [float(v) for v in ans.values[0]]
    if not result.maximize:
        vals = [1.0 - v for v in vals]
    v = min(vals)
    return {"value": v, "value_max": max(vals), "difference": abs(v - ours),
            "seconds": ans.seconds, "method": "product-reachability", "error": None,
            "ltl_error": first_error}
