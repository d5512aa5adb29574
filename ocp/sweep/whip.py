"""The whip-share columns of a sweep's table (``whip_share``, ``distal_transfer_J``,
``distal_energy_gain_J``), from the energy budget of a point's verification re-simulation.

Kept apart so that the sweep's whip share can be switched to the package's single
definition (:mod:`ocp.analysis`) in one place.
"""

from __future__ import annotations

from ocp.optimal.results import StrikeResult


def _whip(result: StrikeResult) -> dict:
    from ocp.analysis import energy_budget

    nan = float("nan")
    if result.resim is None:
        return {"whip_share": nan, "distal_transfer_J": nan, "distal_energy_gain_J": nan}
    n = result.problem.n
    b = energy_budget(result.resim)
    if n == 2:
        return {"whip_share": b["transfer_share"], "distal_transfer_J": b["transfer_to_forearm_J"],
                "distal_energy_gain_J": b["forearm_energy_gain_J"]}
    return {"whip_share": b[f"transfer_share_joint{n}"], "distal_transfer_J": b[f"transfer_joint{n}_J"],
            "distal_energy_gain_J": b[f"subchain{n}_energy_gain_J"]}
