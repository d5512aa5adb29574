"""Study files: a whole study (model, actuators, task, search, outputs, sweep) in one TOML file.

:func:`load_study` reads a file, checks every table and key against :data:`SCHEMA` and
builds what the study needs (the chain, the actuators, the strike problems, the
reference strike, the sweep's points), so that a file that loads is a file that runs.
Every error is a :class:`StudyFileError` whose message names the file, the table and the
key and says what is allowed; unknown tables and keys are errors.

Units are in the key names (``_m``, ``_kg``, ``_kgm2``, ``_s``, ``_Nm``, ``_m_s``) or stated
in :data:`SCHEMA`. Angles are given in **degrees** (``..._deg``, ``..._deg_s``) or in
**radians** (``..._rad``, ``..._rad_s``), never both for one setting; the library itself
takes radians, and degrees are converted with :func:`numpy.radians`.

Example::

    from ocp.studyfile import load_study
    study = load_study("examples/free_vs_optimal.toml")
    study.kind, list(study.problems())           # "scenarios", scenario names
    print(study.to_toml())                       # the resolved file, every default filled in

The schema is documented in docs/study_files.md.
"""

from ocp.studyfile.checks import REQUIRED, Key, StudyFileError
from ocp.studyfile.reading import load_study, loads_study
from ocp.studyfile.schema import KINDS, QUICK_SEARCH, SCHEMA, TABLES_OF_KIND
from ocp.studyfile.study import Study
from ocp.studyfile.toml_writer import dump_toml
from ocp.tasks.reference import Reference

__all__ = ["load_study", "loads_study", "Study", "StudyFileError", "SCHEMA", "KINDS",
           "QUICK_SEARCH", "TABLES_OF_KIND", "dump_toml", "Reference", "Key", "REQUIRED"]
