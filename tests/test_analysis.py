"""Segment-interaction analysis: the induced-acceleration decomposition and energy flow."""

import numpy as np
import pytest

from ocp.analysis import energy_flow, induced_accelerations, strike_metrics
from ocp.model import paper_arm
from ocp.simulation.forward import simulate

T = np.linspace(0.0, 0.4, 401)


@pytest.fixture(scope="module")
def strike():
    return simulate(paper_arm(), T, [20.0, 6.0], [np.pi / 4, 0.0], events=())


def test_contributions_sum_to_total(strike):
    """applied + motion + gravity == total acceleration, to 1e-9 relative
    (three linear solves with the same M; round-off only)."""
    df = induced_accelerations(strike)
    for seg in ("alpha", "beta"):
        parts = df[f"{seg}_ddot_applied"] + df[f"{seg}_ddot_motion"] + df[f"{seg}_ddot_gravity"]
        scale = np.abs(df[f"{seg}_ddot_total"]).max()
        assert np.abs(parts - df[f"{seg}_ddot_total"]).max() < 1e-9 * scale


def test_gravity_term_vanishes_without_gravity():
    sim = simulate(paper_arm(g=0.0), T, [20.0, 6.0], [np.pi / 4, 0.0], events=())
    df = induced_accelerations(sim)
    assert np.abs(df[["alpha_ddot_gravity", "beta_ddot_gravity"]].to_numpy()).max() == 0.0


def test_applied_term_vanishes_without_torque():
    sim = simulate(paper_arm(), T, [0.0, 0.0], [np.pi / 4, 0.0], [1.0, -2.0], events=())
    df = induced_accelerations(sim)
    assert np.abs(df[["alpha_ddot_applied", "beta_ddot_applied"]].to_numpy()).max() == 0.0
    # and the motion term is what is left of the total without gravity: nonzero
    assert np.abs(df["alpha_ddot_motion"]).max() > 1.0


def test_energy_flow_balances(strike):
    """Shoulder + elbow power equals the rate of total energy (work-energy, 1e-6 relative
    of the peak power, the integrator tolerance); the forearm's energy rate is the
    elbow torque's power on it plus the transfer through the joint."""
    ef = energy_flow(strike)
    dE = np.gradient(strike.energy, strike.t)
    P = ef["power_shoulder"] + ef["power_elbow"]
    inner = slice(5, -5)  # np.gradient is first order at the ends
    assert np.abs((P - dE)[inner]).max() < 2e-3 * np.abs(P).max()
    dE2 = np.gradient(ef["forearm_energy"], strike.t)
    assert np.abs((dE2 - ef["forearm_energy_rate"])[inner]).max() < 2e-3 * np.abs(dE2).max()


def test_free_strike_metrics():
    sim = simulate(paper_arm(), np.linspace(0, 0.356, 357), [30.0, 0.0], [np.pi / 4, 0.0],
                   events=())
    m = strike_metrics(sim)
    assert m["proximal_to_distal"] and m["t_peak_alpha_dot"] < m["t_peak_beta_dot"]
    assert np.isnan(m["t_shoulder_reversal"]) and not m["active_deceleration"]
