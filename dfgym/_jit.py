"""numba's ``njit`` with an on-disk cache that also works from a read-only install.

Compiled functions are cached (``cache=True``) so that a new process, a spawned worker of
``dfgym eval --jobs`` or a SubprocVecEnv, loads machine code instead of compiling it again.
numba keeps the cache in ``__pycache__`` next to the source where it can write there, else in
the user's cache folder. Where neither is writable (a read-only site-packages and HOME, as
in some containers) it could not cache at all, so dfgym then points it to
``<temp dir>/dfgym-numba-<user>`` (numba has one cache setting per process, so other numba
users of that process cache there too). ``NUMBA_CACHE_DIR``, when set, always wins.

numba invalidates a cached kernel when its own source file changes, not when a kernel or
constant it uses from another file does: after editing such a file in a development checkout
(e.g. ``rotations.py``, used by ``policies/attractive.py``; ``policies/attractive.py`` and
``policies/base.py``, used by the controllers' laws; ``_field_kernel.py``), remove the
``__pycache__/*.nbi`` files (or the cache folder) once. Installed packages are not affected.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numba
from numba import prange  # noqa: F401  (re-exported for the kernels)

__all__ = ["cache_dir", "njit", "prange"]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK | os.X_OK)


def _choose_cache_dir() -> str | None:
    """The folder to hand numba, or None where numba's own choice works."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    if _writable(Path(__file__).parent / "__pycache__"):
        return None
    home_cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "numba"
    if _writable(home_cache):
        return None
    user = os.getuid() if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    return str(Path(tempfile.gettempdir()) / f"dfgym-numba-{user}")


_fallback = _choose_cache_dir()
if _fallback is not None:
    numba.config.CACHE_DIR = _fallback


def cache_dir() -> str | None:
    """The cache folder dfgym chose for numba, or None where numba uses its default."""
    return _fallback


def njit(*args, **kwargs):
    """``numba.njit`` with ``cache=True`` unless told otherwise."""
    kwargs.setdefault("cache", True)
    return numba.njit(*args, **kwargs)
