"""``python -m ocp``: the ``ocp`` command (see :mod:`ocp.run.cli`)."""

from ocp.run.cli import entry

entry()
