"""``python -m ocp``: the ``ocp`` command (see :mod:`ocp.run.cli`)."""

import sys

from ocp.run.cli import main

sys.exit(main())
