"""Study files: the key tables of docs/study_files.md, generated from :data:`SCHEMA`.

Each table of the schema is documented by rows ``| `key` | unit | default | meaning |``
made here (:func:`schema_rows`); tests/test_studyfile.py checks that the docs hold every
row as generated, so the documented defaults and meanings are the schema's.
"""

from __future__ import annotations

from ocp.studyfile.checks import REQUIRED
from ocp.studyfile.schema import SCHEMA
from ocp.studyfile.toml_writer import _toml_value

__all__ = ["schema_rows", "schema_table"]


def _default(key) -> str:
    if key.default is REQUIRED:
        return "required"
    if key.default is None:
        return "-"
    return f"`{_toml_value(key.default)}`"


def schema_rows(table: str) -> list[str]:
    """The Markdown rows documenting the keys of ``table`` (a :data:`SCHEMA` name such as
    ``"search"`` or ``"model.segments"``): key, unit, default (``required``, ``-`` for none),
    meaning."""
    return [f"| `{k}` | {key.unit} | {_default(key)} | {key.doc.replace('|', '/')} |"
            for k, key in SCHEMA[table].items()]


def schema_table(table: str) -> str:
    """:func:`schema_rows` of ``table`` under the table's header row."""
    return "\n".join(["| key | unit | default | meaning |", "|---|---|---|---|", *schema_rows(table)])
