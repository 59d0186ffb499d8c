"""The warning for a DTMC whose commands overlap.

In a DTMC, several commands (or synchronised combinations of commands) may be
enabled in one state; PRISM, Storm and pmc_kit then merge them uniformly, each
taken with probability 1/k.  That is rarely what the modeller meant, so the builder
warns once, with the first such state (in state order), where the commands are,
and how many other states overlap.
"""

from __future__ import annotations

import numpy as np

__all__ = ["overlap_message"]


def overlap_message(groups, action_names, module_names, ch_gen: np.ndarray, ch_key: np.ndarray,
                    state: str, others: int, source: str | None) -> str:
    """The message: ``ch_gen``/``ch_key`` are the choice groups and combination keys of
    the state's choices (as the builder numbers them), ``state`` its name."""
    order = np.lexsort((ch_key, ch_gen))
    where = []
    for gi, key in zip(ch_gen[order].tolist(), ch_key[order].tolist()):
        ai, per_module = groups[gi]
        cmds = []
        for mod_cmds in reversed(per_module):  # the key is mixed radix over the modules
            key, ci = divmod(key, len(mod_cmds))
            cmds.append(mod_cmds[ci])
        locs = " with ".join(f"line {c.line}, column {c.column} (module {module_names[c.module]})"
                             for c in reversed(cmds))
        label = f"[{action_names[ai]}] " if ai else ""
        where.append(f"{label}{locs}")
    k = len(where)
    more = f" (and in {others} other state{'s' if others != 1 else ''})" if others else ""
    src = f"{source}: " if source else ""
    return (f"{src}DTMC with overlapping commands: {k} commands are enabled in state "
            f"{state}{more}, at {'; '.join(where)}; they are merged uniformly (each taken "
            f"with probability 1/{k}), as PRISM does")
