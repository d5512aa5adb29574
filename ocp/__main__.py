"""``python -m ocp``: the ``ocp`` command (see :mod:`ocp.cli`)."""

import sys

from .cli import main

sys.exit(main())
