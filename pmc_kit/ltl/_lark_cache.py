"""Where lark may cache its analysed LALR parsers between processes.

Building an LALR parser from a grammar (the PRISM grammar, the LTL grammar)
takes tens of milliseconds, which every command-line call would pay again;
lark's ``cache=`` option saves the analysed parser and loads it in a few
milliseconds.  :func:`lark_cache` returns the value to pass as ``cache=``: a
file in a private per-user directory whose name carries a digest of the
grammar, the options, and the lark and Python versions (lark checks its own
digest of the same data when loading, and rebuilds and rewrites the file on a
mismatch or on a damaged file), or ``False`` when no cache directory is
usable.

The directory is ``$PMC_KIT_CACHE_DIR`` if set (set it to the empty string
to disable the cache), else ``$XDG_CACHE_HOME/pmc_kit`` or
``~/.cache/pmc_kit``.  The parsers are the same whether they come from the
cache or not, so results never depend on it.

Loading (or building) a parser allocates many small objects, which may
start several full garbage collections; with numpy and scipy loaded those
cost more than the load itself, so :func:`paused_gc` pauses the collector
meanwhile.

This module does not import lark.
"""

from __future__ import annotations

import contextlib
import gc
import hashlib
import os
import sys
from pathlib import Path

__all__ = ["lark_cache", "cache_dir", "paused_gc"]

_dir_checked: dict[str, bool] = {}

#: options whose values are objects (only their class enters the file name)
_OBJECTS = ("transformer", "postlex", "lexer_callbacks", "edit_terminals")


def cache_dir() -> Path | None:
    """The cache directory (created with mode 0700), or None if unusable/disabled."""
    env = os.environ.get("PMC_KIT_CACHE_DIR")
    if env is not None:
        if not env.strip():
            return None
        base = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
        base = root / "pmc_kit"
    key = str(base)
    ok = _dir_checked.get(key)
    if ok is None:
        try:
            base.mkdir(mode=0o700, parents=True, exist_ok=True)
            st = base.stat()
            # only a directory of ours that nobody else may write into
            ok = (os.access(base, os.W_OK | os.X_OK)
                  and (not hasattr(os, "getuid") or st.st_uid == os.getuid())
                  and not st.st_mode & 0o022)
        except (OSError, RuntimeError):
            ok = False
        _dir_checked[key] = ok
    return base if ok else None


def lark_cache(tag: str, grammar: str, **options) -> str | bool:
    """The ``cache=`` argument for ``Lark(grammar, **options)`` (see the module doc)."""
    d = cache_dir()
    if d is None:
        return False
    lark_version = getattr(sys.modules.get("lark"), "__version__", "?")
    opts = "".join(f"{k}={type(v).__qualname__ if k in _OBJECTS else repr(v)};"
                   for k, v in sorted(options.items()))
    digest = hashlib.sha256((grammar + "\0" + opts + "\0" + lark_version + "\0"
                             + str(sys.version_info[:2])).encode("utf-8")).hexdigest()[:24]
    return str(d / f"lark-{tag}-{digest}.cache")


@contextlib.contextmanager
def paused_gc():
    """Pause the cyclic garbage collector (if enabled) for the duration of the block."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
