"""Allocator tuning for large models (process-wide, opt-in; the CLI turns it on).

The checker works on arrays of tens of millions of entries and frees many large
temporaries.  glibc's ``malloc`` serves every block above 32 MiB with its own
``mmap`` and gives it back to the kernel on ``free``, so the next temporary of the
same size is faulted in page by page again; on virtual machines whose memory is
backed lazily by the host (and reclaimed with free-page reporting), that first touch
costs up to several nanoseconds per byte, often more than the computation itself.
:func:`keep_freed_memory` asks ``malloc`` to serve large blocks from its heap and to
keep freed memory for reuse (``mallopt(M_MMAP_MAX, 0)``, a high ``M_TRIM_THRESHOLD``),
so each page is faulted once per process.  The price: the process keeps its peak
memory until it exits.  ``pmckit`` calls it at start-up unless the environment sets
``PMC_KIT_MALLOC=default``; library users may call it themselves.
"""

from __future__ import annotations

import os
import sys

__all__ = ["keep_freed_memory"]

_M_TRIM_THRESHOLD = -1
_M_MMAP_MAX = -4
_applied: bool | None = None


def keep_freed_memory() -> bool:
    """Tune glibc's ``malloc`` to keep freed memory (see the module docstring).

    Returns True when the tuning is in effect, False where it does not apply
    (not Linux/glibc, or ``PMC_KIT_MALLOC=default``).  Calling it again is harmless.
    """
    global _applied
    if _applied is not None:
        return _applied
    _applied = False
    if os.environ.get("PMC_KIT_MALLOC", "") == "default" or not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc (e.g. musl has no mallopt)
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    ok = mallopt(_M_MMAP_MAX, 0) == 1
    ok = mallopt(_M_TRIM_THRESHOLD, 2**31 - 1) == 1 and ok
    _applied = ok
    return ok
