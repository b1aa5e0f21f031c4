"""Locate the files shipped in ``assets/`` (installed as the ``dfgym.assets`` package)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def asset_path(name: str) -> Path:
    """Return the path of the shipped asset ``name`` (e.g. ``"irb140.urdf"``).

    Raises FileNotFoundError naming the file and the directory searched.
    """
    root = Path(str(resources.files("dfgym.assets")))
    path = root / name
    if not path.is_file():
        raise FileNotFoundError(f"asset {name!r} not found in {root}")
    return path
