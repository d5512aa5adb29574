"""Study outputs: atomic result directories and provenance metadata."""

from __future__ import annotations

import contextlib
import json
import platform
import shutil
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np

__all__ = ["atomic_output_dir", "versions", "write_json"]


@contextlib.contextmanager
def atomic_output_dir(out: str | Path):
    """Yield a temporary directory that replaces ``out`` only if the block succeeds.

    The temporary directory is a sibling of ``out`` (same file system), so the
    final move is a rename; on any exception it is deleted and ``out`` is left
    as it was.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{out.name}-", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = out.with_name(f".old-{out.name}-{tmp.name[-8:]}")
        out.rename(old)
    tmp.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def versions() -> dict:
    """Versions of Python and the packages a result depends on."""
    out = {"python": platform.python_version()}
    for pkg in ("ocp", "casadi", "numpy", "pandas", "matplotlib", "scipy"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return out


def _default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_json(path: str | Path, data: dict) -> None:
    """Write ``data`` as indented JSON (numpy values converted)."""
    Path(path).write_text(json.dumps(data, indent=2, default=_default) + "\n")
