"""Study files: TOML text of a study's resolved tables (``study.toml`` of a run)."""

from __future__ import annotations

import math
import re

__all__ = ["dump_toml"]


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def _toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml_value(k)


def _is_table_array(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _dump_table(lines: list, prefix: str, d: dict, array: bool = False):
    lines.append(f"[[{prefix}]]" if array else f"[{prefix}]")
    subs = []
    for k, v in d.items():
        if v is None:
            continue
        if (isinstance(v, dict) and k in ("quick", "search")) or (_is_table_array(v) and k in
                                                                  ("segments", "point_masses")):
            subs.append((k, v))
        else:
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    lines.append("")
    for k, v in subs:
        if isinstance(v, dict):
            _dump_table(lines, f"{prefix}.{k}", v)
        else:
            for row in v:
                _dump_table(lines, f"{prefix}.{k}", row, array=True)


def dump_toml(data: dict) -> str:
    """TOML text of a study's resolved tables (``None`` values left out).

    Parameters
    ----------
    data : dict
        Table name -> dict of keys (``scenarios``: a list of tables).

    Returns
    -------
    str
    """
    lines: list[str] = []
    for table, d in data.items():
        if isinstance(d, list):
            for row in d:
                _dump_table(lines, table, row, array=True)
        else:
            _dump_table(lines, table, d)
    return "\n".join(lines).rstrip() + "\n"
