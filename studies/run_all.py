"""Run every study with its embedded defaults: ``make run``.

Two lanes run at the same time (:func:`ocp.run.lanes.run_lanes`): the paper's forward case,
the free-versus-optimised comparison and the sweeps in one; the human-arm strikes and the
pitching validation in the other. On two cores each lane's serial phases (delay searches,
reports, figures, the pitch's single-process solves) leave a core that the other lane's
solves use. Each study writes only its own folder under ``results/`` and its numbers do not
depend on the load, so the results are the same as the studies run one by one. Every output
line carries its study's name.

Usage::

    python studies/run_all.py [--quick] [--serial]

``--quick`` passes ``--quick`` to every study (results under ``results/quick/``: a smoke
test); ``--serial`` runs the studies one after another in one lane. Ctrl-C stops every
running study (each leaves its results as they were) and exits with status 130.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ocp.run.lanes import Command, run_lanes

HERE = Path(__file__).resolve().parent

#: the lanes: each a list of study scripts run one after another
LANES = (("paper_forward", "free_vs_optimal", "sweeps"), ("human_strike", "pitching"))
#: studies left out of make run, with the reason (tests/test_lanes.py checks that every other
#: study in this folder is in a lane)
NOT_RUN: dict[str, str] = {}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="every study in --quick mode (a smoke test)")
    ap.add_argument("--serial", action="store_true", help="one lane: the studies one after another")
    args = ap.parse_args(argv)
    extra = ["--quick"] if args.quick else []
    lanes = [[Command(s, [sys.executable, str(HERE / f"{s}.py"), *extra]) for s in lane] for lane in LANES]
    if args.serial:
        lanes = [[c for lane in lanes for c in lane]]
    return run_lanes(lanes)


if __name__ == "__main__":
    sys.exit(main())
