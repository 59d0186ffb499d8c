"""The warning for a DTMC whose commands overlap.

In a DTMC, several commands (or synchronised combinations of commands) may be
enabled in one state; PRISM, Storm and pmc_kit then merge them uniformly, each
taken with probability 1/k.  That is rarely what the modeller meant, so the builder
warns once, with the first such state (in state order), where the commands are,
and how many other states overlap.
"""

from __future__ import annotations

import numpy as np

from ..errors import ModelWarning
from .semantics import Semantics
from .transitions import expand

__all__ = ["overlap_warning"]


def overlap_warning(sem: Semantics, code: int, others: int) -> ModelWarning:
    """The warning for the state with code ``code``, where several choices are enabled,
    and ``others`` more states like it."""
    codes = np.array([code], dtype=np.int64)
    S = sem.decode(codes)
    choices = expand(sem, S, codes)
    ch_gen, ch_key = choices.group, choices.key
    order = np.lexsort((ch_key, ch_gen))
    where = []
    for gi, key in zip(ch_gen[order].tolist(), ch_key[order].tolist()):
        ai, per_module = sem.groups[gi]
        cmds = []
        for mod_cmds in reversed(per_module):  # the key is mixed radix over the modules
            key, ci = divmod(key, len(mod_cmds))
            cmds.append(mod_cmds[ci])
        locs = " with ".join(f"line {c.line}, column {c.column} (module {sem.module_names[c.module]})"
                             for c in reversed(cmds))
        label = f"[{sem.action_names[ai]}] " if ai else ""
        where.append(f"{label}{locs}")
    k = len(where)
    more = f" (and in {others} other state{'s' if others != 1 else ''})" if others else ""
    source = sem.program.source
    src = f"{source}: " if source else ""
    return ModelWarning(
        f"{src}DTMC with overlapping commands: {k} commands are enabled in state "
        f"{sem.state_name(S, 0)}{more}, at {'; '.join(where)}; they are merged uniformly "
        f"(each taken with probability 1/{k}), as PRISM does")
