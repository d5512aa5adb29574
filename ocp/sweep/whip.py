"""The whip-share columns of a sweep's table (``whip_share``, ``distal_transfer_J``,
``distal_energy_gain_J``), from the energy budget of a point's verification re-simulation.

The share is the package's one definition, :func:`ocp.analysis.energy.whip_share` (energy
that crosses the distal joint over the distal sub-chain's energy gain).
"""

from __future__ import annotations

from ocp.optimal.results import StrikeResult


def _whip(result: StrikeResult) -> dict:
    from ocp.analysis import energy_budget, whip_share

    nan = float("nan")
    if result.resim is None:
        return {"whip_share": nan, "distal_transfer_J": nan, "distal_energy_gain_J": nan}
    n = result.problem.n
    b = energy_budget(result.resim)
    if n == 2:
        return {"whip_share": whip_share(b), "distal_transfer_J": b["transfer_to_forearm_J"],
                "distal_energy_gain_J": b["forearm_energy_gain_J"]}
    return {"whip_share": whip_share(b), "distal_transfer_J": b[f"transfer_joint{n}_J"],
            "distal_energy_gain_J": b[f"subchain{n}_energy_gain_J"]}
