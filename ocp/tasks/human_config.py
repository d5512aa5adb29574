"""The human strike study's settings: its presets and their checks.

``studies/human_strike.py`` runs one of :data:`PRESETS` (``"full"``, ``"quick"``,
``"thorough"``), possibly with fields overridden from its command line;
:func:`study_config` returns the checked copy. The fields (docs/human_strike.md):

* ``N``, ``starts``, ``screen`` (two segments) and ``N_3seg``, ``starts_3seg``, ``screen_3seg``
  (three): the optimised strategy's collocation mesh (intervals), seeded starts and screened
  profiles; ``n_verify`` candidates verified, mesh refined up to ``max_N``.
* ``activation``: the form of the muscle generators' activation dynamics
  (:data:`ocp.tasks.human.ACTIVATIONS`; the same model, docs/activation_drive.md).
* ``window_start``: how the release-window re-solves of the active-bounds section start
  (``"cold"`` from the optimum's controls, ``"warm"`` at the optimum itself;
  :func:`ocp.tasks.bounds_report.human_bounds_section`).
* the forward strategies' grids (``delay_grid``, ``delay_maxiter``, ``search_points``,
  ``n_out``), Alexander's model (``alex_*``), the counterfactuals (``cf_*``, ``fact_*``).
"""

from __future__ import annotations

import numbers

from ocp.errors import FieldError
from ocp.tasks.human import ACTIVATIONS, ARMS

__all__ = ["PRESETS", "WINDOW_STARTS", "study_config"]

#: How the active-bounds section's release-window re-solves start.
WINDOW_STARTS = ("cold", "warm")

_FULL = dict(arms=ARMS, N=24, starts=10, screen=150, n_verify=2, max_N=120, delay_grid=33,
             delay_maxiter=20, search_points=601, n_out=1001, alex_N=40, alex_starts=6, alex_grid=30,
             N_3seg=24, starts_3seg=4, screen_3seg=60, cf_groups=("male_2seg_ball",),
             cf_modes=("relaxed", "locked"), cf_N=20, cf_starts=2, cf_screen=20, fact_N=16,
             fact_starts=1, fact_screen=10, alex_range_starts=2, activation="dynamics",
             window_start="cold")

#: The study's presets. ``"thorough"``: the optimised strategy on N = 50 with 16 starts on
#: every case (two and three segments), in the smoothed drive form (3-5 times fewer IPOPT
#: iterations than the excitation form, the same model) and with warm release-window
#: re-solves (measured in docs/human_strike.md).
PRESETS = {
    "full": _FULL,
    "quick": dict(_FULL, arms=("male",), N=20, starts=3, screen=20, n_verify=1, max_N=80, delay_grid=9,
                  delay_maxiter=8, search_points=401, alex_N=30, alex_starts=2, alex_grid=12,
                  N_3seg=16, starts_3seg=2, screen_3seg=10, cf_N=16, cf_starts=1, cf_screen=10,
                  fact_N=12, fact_starts=1, fact_screen=6),
    "thorough": dict(_FULL, N=50, starts=16, N_3seg=50, starts_3seg=16,
                     activation="drive_smoothed", window_start="warm"),
}

_POSITIVE = ("N", "starts", "n_verify", "max_N", "delay_grid", "delay_maxiter", "search_points", "n_out",
             "alex_N", "alex_starts", "alex_grid", "N_3seg", "starts_3seg", "cf_N", "cf_starts", "fact_N",
             "fact_starts", "alex_range_starts")
_NONNEGATIVE = ("screen", "screen_3seg", "cf_screen", "fact_screen")


def study_config(preset: str = "full", **overrides) -> dict:
    """A checked copy of the preset ``preset`` with ``overrides``.

    Parameters
    ----------
    preset : {"full", "quick", "thorough"}
    **overrides
        Fields of :data:`PRESETS` to replace (same names, module docstring).

    Returns
    -------
    dict
        The settings.

    Raises
    ------
    FieldError
        An unknown preset (field ``"preset"``) or field, a count that is not an integer >= 1
        (the screens: >= 0), a ``max_N`` below a mesh, an unknown ``activation``,
        ``window_start`` or arm; the error names the field.
    """
    if preset not in PRESETS:
        raise FieldError("preset", f"preset: expected one of {tuple(PRESETS)}, got {preset!r}")
    cfg = dict(PRESETS[preset])
    for key, value in overrides.items():
        if key not in cfg:
            raise FieldError(key, f"{key}: not a setting of the human study (one of {sorted(cfg)})")
        cfg[key] = value
    for key in _POSITIVE + _NONNEGATIVE:
        v, lo = cfg[key], 0 if key in _NONNEGATIVE else 1
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < lo:
            raise FieldError(key, f"{key}: expected an integer >= {lo}, got {v!r}")
    for key in ("N", "N_3seg"):
        if cfg["max_N"] < cfg[key]:
            raise FieldError("max_N", f"max_N: the verification's largest mesh ({cfg['max_N']}) is "
                                      f"below {key} = {cfg[key]}")
    if cfg["activation"] not in ACTIVATIONS:
        raise FieldError("activation", f"activation: expected one of {ACTIVATIONS}, got {cfg['activation']!r}")
    if cfg["window_start"] not in WINDOW_STARTS:
        raise FieldError("window_start", f"window_start: expected one of {WINDOW_STARTS}, "
                                         f"got {cfg['window_start']!r}")
    arms = tuple(cfg["arms"])
    if not arms or any(a not in ARMS for a in arms):
        raise FieldError("arms", f"arms: expected a non-empty subset of {ARMS}, got {cfg['arms']!r}")
    cfg["arms"] = arms
    return cfg
