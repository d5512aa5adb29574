"""Parameter sweeps: a verified optimum at every point of a grid, resumable and deterministic.

A :class:`Sweep` is a base :class:`~ocp.optimal.problem.StrikeProblem` and the values of some of its
parameters (named as in :mod:`ocp.optimal.parameters`): a grid (the cartesian product of ``axes``)
or an explicit list of ``points``. :func:`run_sweep` finds a verified optimum at every
point and writes one tidy table (``sweep.csv``: one row per point with the parameters,
the optimum, its verification, the search statistics and the whip share), a record and a
trajectory per point, the settings (``sweep.json``) and plots.

How the points are solved (documented in docs/sweeps.md):

* **continuation order**: the points are ordered so that consecutive points are
  neighbours (a grid is traversed in a snake, the last axis fastest; explicit points in
  the order given), and that order is cut into fixed **chunks** of ``chunk_size`` points,
  which are the units of distribution. Neither depends on the executor or the number of
  workers.
* **warm starts**: within a chunk, every point is multi-started with the verified optima
  of its neighbours solved before it in the chunk (up to ``max_warm``) as extra starts,
  plus ``continued_starts`` seeded starts; the first point of a chunk (or one whose
  neighbours failed) gets the full search of ``n_starts`` seeded starts with ``n_screen``
  screened profiles. Point ``i`` always uses the random stream
  ``seed_sequence(seed, i)``.
* **built once per worker**: each worker process builds one :class:`~ocp.optimal.strike.StrikeOCP`
  and re-solves its NLPs for every point of every chunk it gets.
* **records**: each point's record (``points/point_<i>.json``) is written atomically as
  soon as the point is solved, after its trajectory. A warm start only depends on the
  neighbour's mesh, horizon and torques, which the record keeps exactly (JSON round-trips
  floats), so a sweep stopped at any moment and run again computes only the missing points
  and gives the same table as an uninterrupted run.

Executors: ``"serial"`` (this process), ``"local"`` (worker processes, the default) and
``"dask"`` (a ``distributed`` cluster: an existing one at ``scheduler``, or a
``LocalCluster`` of ``workers`` processes). The table is the same, byte for byte,
whatever the executor and the number of workers.

Example::

    from ocp.sweep import Sweep, run_sweep
    sweep = Sweep(base=problem, axes={"tau_max.elbow": [0.0, 5.0, 10.0, 15.0]}, N=40)
    table = run_sweep(sweep, out="sweeps/elbow", executor="local", workers=2)

Modules (one concept each; the public names are re-exported here):

* :mod:`ocp.sweep.spec`: :class:`Sweep`, the specification and its validation;
* :mod:`ocp.sweep.order`: the continuation order, chunks and warm-start neighbours;
* :mod:`ocp.sweep.points`: solving the points of one chunk (warm starts from records);
* :mod:`ocp.sweep.whip`: the whip-share columns of the table;
* :mod:`ocp.sweep.records`: the output directory, atomic writes, the point records;
* :mod:`ocp.sweep.executors`: local worker processes and Dask, with interrupt handling
  (``DASK_CONNECT_TIMEOUT_S``, ``DASK_NO_WORKER_TIMEOUT_S`` are read there);
* :mod:`ocp.sweep.run`: :func:`run_sweep`;
* :mod:`ocp.sweep.table`: the tidy table, :func:`load_sweep`;
* :mod:`ocp.sweep.plots`: :func:`plot_sweep`.
"""

# DASK_*_TIMEOUT_S and _check_dask_workers are importable from here too (tests, docs); a
# monkeypatch of a setting must target the module that reads it, ocp.sweep.executors
from ocp.sweep.executors import (
    DASK_CONNECT_TIMEOUT_S,  # noqa: F401
    DASK_NO_WORKER_TIMEOUT_S,  # noqa: F401
    EXECUTORS,
    _check_dask_workers,  # noqa: F401
)
from ocp.sweep.plots import plot_sweep
from ocp.sweep.run import run_sweep
from ocp.sweep.spec import Sweep
from ocp.sweep.table import TABLE_COLUMNS, load_sweep
from ocp.sweep.whip import _whip  # noqa: F401  (the whip-share columns; see ocp.sweep.whip)

__all__ = ["Sweep", "run_sweep", "load_sweep", "plot_sweep", "EXECUTORS", "TABLE_COLUMNS"]
