"""Study files: reading a TOML file and checking every table and key against the schema."""

from __future__ import annotations

import tomllib
from pathlib import Path

from ocp.studyfile.checks import REQUIRED, StudyFileError, _Bad, _Ctx
from ocp.studyfile.schema import _ALTERNATIVES, _MISSING_HINT, _REQUIRED_TABLES, SCHEMA, TABLES_OF_KIND
from ocp.studyfile.study import Study

__all__ = ["load_study", "loads_study"]


def _check_table(ctx: _Ctx, table: str, raw, schema_name: str | None = None, *, label=None,
                 subtables=()) -> dict:
    """Check one table against its schema: types, allowed values, required and unknown keys."""
    label = label or table
    schema = SCHEMA[schema_name or table]
    if not isinstance(raw, dict):
        ctx.fail(label, None, f"expected a table, got {raw!r}")
    unknown = [k for k in raw if k not in schema and k not in subtables]
    if unknown:
        ctx.fail(label, unknown[0], f"unknown key; allowed keys: {', '.join(schema)}"
                 + (f" and sub-tables {', '.join(subtables)}" if subtables else ""))
    out = {}
    for k, key in schema.items():
        if k in raw:
            try:
                out[k] = key.check(raw[k])
            except _Bad as exc:
                unit = "" if key.unit in ("-", "") else f" (unit: {key.unit})"
                ctx.fail(label, k, f"{exc}{unit}")
        elif key.default is REQUIRED:
            ctx.fail(label, k, f"missing (required): {key.doc}")
        elif key.default is not None and key.fill:
            out[k] = list(key.default) if isinstance(key.default, list) else key.default
    for group in _ALTERNATIVES:
        given = [g for g in group if g in raw]
        if len(given) > 1:
            ctx.fail(label, given[1], f"give only one of {' or '.join(group)}, not both")
    return out


def _toml(text: str, file: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(f"{file}: not valid TOML: {exc}") from None


def load_study(path: str | Path) -> Study:
    """Read, check and build a study file.

    Parameters
    ----------
    path : str or Path
        A TOML study file (schema: :data:`SCHEMA`, docs/study_files.md).

    Returns
    -------
    Study
        The resolved study: every table with its defaults, the chain, actuators,
        strike problems, reference strike and sweep points built (so that a file that
        loads is a file that runs).

    Raises
    ------
    StudyFileError
        On a missing or unreadable file, invalid TOML, an unknown table or key, a bad
        value (the message names the file, the table, the key and what is allowed), or a
        problem the library refuses (its message, with the table and key it came from).
    """
    path = Path(path)
    if not path.exists():
        raise StudyFileError(f"{path}: no such file")
    if path.is_dir():
        raise StudyFileError(f"{path}: is a directory, expected a study file (.toml)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise StudyFileError(f"{path}: is not a text file: a study file is TOML text "
                             "(docs/study_files.md)") from None
    except OSError as exc:
        raise StudyFileError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return loads_study(text, file=str(path))


def loads_study(text: str, file: str = "<string>") -> Study:
    """As :func:`load_study`, from the text of a file (``file`` names it in messages)."""
    ctx = _Ctx(file)
    raw = _toml(text, file)
    if "study" not in raw:
        raise StudyFileError(f"{file}: [study]: missing table (required): name and kind")
    study = _check_table(ctx, "study", raw["study"])
    kind = study["kind"]
    allowed = TABLES_OF_KIND[kind]
    a_kind = f"{'an' if kind[0] in 'aeiou' else 'a'} {kind!r} study"
    for t in raw:
        if t not in allowed:
            what = "unknown table" if t not in SCHEMA else f"not used by {a_kind}"
            raise StudyFileError(f"{file}: [{t}]: {what}; tables of {a_kind}: "
                                 f"{', '.join(allowed)}")
    for t in ("model",) + _REQUIRED_TABLES[kind]:
        if t not in raw:
            raise StudyFileError(f"{file}: [{t}]: missing table (required for {a_kind}); add it with "
                                 f"{_MISSING_HINT[t]} (docs/study_files.md)")
    data = {"study": study}
    m = raw["model"]
    data["model"] = _check_table(ctx, "model", m, subtables=("segments", "point_masses"))
    for sub in ("segments", "point_masses"):
        if sub in m:
            if not isinstance(m[sub], list) or not all(isinstance(r, dict) for r in m[sub]):
                ctx.fail(f"model.{sub}", None, f"expected an array of tables [[model.{sub}]]")
            data["model"][sub] = [
                _check_table(ctx, f"model.{sub}", r, label=f"[[model.{sub}]] #{i + 1}")
                for i, r in enumerate(m[sub])]
    for t in ("actuators", "task", "simulation", "reference", "outputs", "sweep"):
        if t in raw or t == "outputs" and t in allowed:
            data[t] = _check_table(ctx, t, raw.get(t, {}))
    if "search" in allowed:
        s = raw.get("search", {})
        data["search"] = _check_table(ctx, "search", s, subtables=("quick",))
        if "quick" in s:
            data["search"]["quick"] = _check_table(ctx, "search.quick", s["quick"])
    if kind == "scenarios":
        sc = raw["scenarios"]
        if not isinstance(sc, list) or not sc or not all(isinstance(r, dict) for r in sc):
            ctx.fail("scenarios", None, "expected an array of tables [[scenarios]], at least one")
        rows = []
        for i, r in enumerate(sc):
            label = f"[scenarios] #{i + 1}" + (f" ({r['name']})" if isinstance(r.get("name"), str) else "")
            row = _check_table(ctx, "scenarios", r, label=label, subtables=("search",))
            if "search" in r:
                srch = r["search"]
                row["search"] = _check_table(ctx, "scenarios.search", srch, label=f"{label} search",
                                             subtables=("quick",))
                if "quick" in srch:
                    row["search"]["quick"] = _check_table(ctx, "scenarios.search.quick",
                                                          srch["quick"], label=f"{label} search.quick")
            rows.append(row)
        data["scenarios"] = rows
    return Study(file, data)
