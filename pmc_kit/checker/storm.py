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

Storm's default engine (value iteration) is precise to a relative 1e-6 only, so a
small difference may be Storm's.  When our value and the default engine's differ by
more than :data:`AGREE`, :func:`cross_check` runs Storm again in exact mode
(rational arithmetic: ``build_model[Rational]`` (``build_sparse_exact_model`` in older
stormpy) and ``model_checking``, in a subprocess with the same timeout) and reports
the difference against the exact value; only a disagreement with the exact value
beyond our stated precision is a mismatch.  Without an exact answer (timeout), a
mismatch is a difference beyond Storm's stated precision plus ours.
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
           "storm_check_drn", "cross_check", "settle", "write_explicit", "write_drn", "describe",
           "AGREE", "STORM_RELATIVE_PRECISION"]

DEFAULT_TIMEOUT = 300.0
#: values closer than this agree without a second, exact run of Storm
AGREE = 1e-9
#: the relative precision of Storm's default engine (its value iteration stops there)
STORM_RELATIVE_PRECISION = 1e-6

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
        if job.get("exact"):
            build = getattr(stormpy, "build_sparse_exact_model", None)
            if build is None:
                build = stormpy.build_model[stormpy.Rational]
            model = build(prog, props)
        else:
            model = stormpy.build_model(prog, props)
    elif job["kind"] == "drn":
        model = stormpy.build_model_from_drn[stormpy.Rational](job["drn"])
        props = stormpy.parse_properties(";".join(job["properties"]))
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
                      timeout: float = DEFAULT_TIMEOUT, exact: bool = False) -> StormAnswer:
    """Build a PRISM file in Storm and check properties (strings in PRISM syntax);
    ``exact=True`` uses Storm's exact mode (rational arithmetic)."""
    return _run({"kind": "prism", "path": os.fspath(path), "properties": list(properties),
                 "constants": constants or "", "exact": bool(exact)}, timeout)


def storm_check_drn(drn: str, properties: list[str], *,
                    timeout: float = DEFAULT_TIMEOUT) -> StormAnswer:
    """Check properties in exact mode on a model in Storm's DRN format (path)."""
    return _run({"kind": "drn", "drn": os.fspath(drn), "properties": list(properties)}, timeout)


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


def write_drn(mdp, labels: dict[str, np.ndarray], path: str) -> None:
    """Write a SparseMDP in Storm's DRN format with the given labels (for exact mode:
    Storm reads each probability's decimal text as a rational)."""
    n = mdp.num_states
    init = np.zeros(n, bool)
    init[np.asarray(mdp.initial)] = True
    all_labels = {"init": init, **labels}
    per_state: list[list[str]] = [[] for _ in range(n)]
    for name, mask in all_labels.items():
        for s in np.flatnonzero(mask).tolist():
            per_state[s].append(name)
    rg, rs = mdp.row_group_start.tolist(), mdp.row_start.tolist()
    col, prob = mdp.col.tolist(), mdp.prob.tolist()
    out = [f"@type: {mdp.kind.upper()}", "@parameters", "", "@reward_models", "",
           "@nr_states", str(n), "@nr_choices", str(mdp.num_choices), "@model"]
    for s in range(n):
        out.append(f"state {s}" + "".join(f" {x}" for x in per_state[s]))
        for k, c in enumerate(range(rg[s], rg[s + 1])):
            out.append(f"\taction {k}")
            out.extend(f"\t\t{col[e]} : {prob[e]!r}" for e in range(rs[c], rs[c + 1]))
    with open(path, "w", encoding="ascii") as fh:
        fh.write("\n".join(out) + "\n")


def settle(out: dict, result, exact_run) -> dict:
    """Compare our value with Storm's (``out``, from the default engine); re-run Storm in
    exact mode (``exact_run()``, giving values at the initial states or an error) when
    they differ by more than :data:`AGREE`, and decide whether they disagree."""
    ours_lo = result.value
    ours_hi = getattr(result, "value_max", ours_lo)
    out["difference"] = max(abs(out["value"] - ours_lo), abs(out["value_max"] - ours_hi))
    out["mode"] = "default"
    if out["difference"] > AGREE:
        vals, err, secs = exact_run()
        if err is None and vals:
            out.update({"value_default": out["value"], "value": min(vals),
                        "value_max": max(vals), "mode": "exact", "seconds_exact": secs,
                        "difference": max(abs(min(vals) - ours_lo), abs(max(vals) - ours_hi))})
        else:
            out["exact_error"] = err or "Storm returned no value"
    ours_tol = max(float(getattr(result, "bound", 0.0) or 0.0), AGREE)
    if out["mode"] == "exact":
        out["mismatch"] = out["difference"] > ours_tol
    else:
        scale = max(abs(out["value_max"]), abs(ours_hi))
        out["mismatch"] = out["difference"] > ours_tol + STORM_RELATIVE_PRECISION * scale
    return out


def _values(ans: StormAnswer, complement: bool = False):
    """(values at the initial states, error, seconds) of a Storm answer."""
    if ans.error is not None or not ans.values:
        return None, ans.error or "Storm returned no value", ans.seconds
    vals = [float(v) for v in ans.values[0]]
    return ([1.0 - v for v in vals] if complement else vals), None, ans.seconds


def describe(st: dict) -> str:
    """One line for the result of :func:`cross_check`: Storm's value, the mode compared
    (exact or default engine), the difference, and whether it is a mismatch."""
    if st.get("value") is None:
        return f"not available: {st.get('error')}"
    if st.get("mode") == "exact":
        mode = f"exact mode (default engine: {st['value_default']:.10g})"
    else:
        mode = "default engine" + (f"; exact mode failed: {st['exact_error']}"
                                   if st.get("exact_error") else "")
    flag = ", MISMATCH" if st.get("mismatch") else ""
    secs = f", Storm's build+check {st['seconds']:.3f} s" if st.get("seconds") is not None else ""
    return (f"{st['value']:.10g} (difference {st['difference']:.1e}{flag}, {st['method']}, "
            f"{mode}{secs})")


def cross_check(result, *, prism_path: str | None = None, constants: str | None = None,
                prop: str | None = None, timeout: float = DEFAULT_TIMEOUT) -> dict:
    """Storm's value for the same question as a :class:`~pmc_kit.checker.ltl_check.CheckResult`.

    With ``prism_path`` and ``prop`` (the property in PRISM syntax), Storm builds and
    checks the PRISM file itself; if that fails in Storm's LTL path, or when there is
    no PRISM file, the product's reachability is checked instead (a step-bounded
    result, which has no product, gets Storm's error).  Returns a dict with
    ``value``, ``difference``, ``seconds``, ``method`` (``"ltl"`` or
    ``"product-reachability"``), ``mode`` (``"exact"`` when Storm was re-run in exact
    mode to settle a difference, then ``value_default`` is the default engine's value;
    else ``"default"``), ``mismatch`` and ``error`` (None on success).
    """
    ours = result.value
    first_error = None
    if prism_path is not None and prop is not None:
        ans = storm_check_prism(prism_path, [prop], constants, timeout=timeout)
        if ans.error is None and ans.values:
            vals = [float(v) for v in ans.values[0]]
            v = min(vals)
            out = {"value": v, "value_max": max(vals), "difference": abs(v - ours),
                   "seconds": ans.seconds, "method": "ltl", "error": None}
            return settle(out, result, lambda: _values(storm_check_prism(
                prism_path, [prop], constants, timeout=timeout, exact=True)))
        first_error = ans.error
        if ans.error and "not installed" in ans.error:
            return {"value": None, "difference": None, "seconds": None, "method": None,
                    "error": ans.error}
    prod = getattr(result, "product", None)
    if prod is None:  # a step-bounded result: Storm answers the property itself or nothing
        err = first_error or "no property text for Storm (propositions given with --ap)"
        return {"value": None, "difference": None, "seconds": None, "method": None,
                "error": err}
    query = ['Pmax=? [F "acc"]']
    with tempfile.TemporaryDirectory(prefix="pmckit-storm-") as d:
        tra, lab = os.path.join(d, "product.tra"), os.path.join(d, "product.lab")
        write_explicit(prod.mdp, {"acc": result.accepting}, tra, lab)
        ans = storm_check_explicit(tra, lab, query, timeout=timeout)
        vals, err, secs = _values(ans, complement=not result.maximize)
        if err is not None:
            if first_error:
                err = f"{first_error}; product check: {err}"
            return {"value": None, "difference": None, "seconds": None, "method": None,
                    "error": err}

        def exact_run():
            drn = os.path.join(d, "product.drn")
            write_drn(prod.mdp, {"acc": result.accepting}, drn)
            return _values(storm_check_drn(drn, query, timeout=timeout),
                           complement=not result.maximize)

        v = min(vals)
        out = {"value": v, "value_max": max(vals), "difference": abs(v - ours),
               "seconds": secs, "method": "product-reachability", "error": None,
               "ltl_error": first_error}
        return settle(out, result, exact_run)
