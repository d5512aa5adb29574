"""The drive form of the smoothed activation dynamics (``activation="drive_smoothed"``).

``a' = v R(a_max; a) + (1 - v) R(a_min; a)`` with ``R(u; a)`` the smoothed rate of
``activation="dynamics"`` (:func:`ocp.actuators.activation_rate`): for fixed ``a`` the drive
``v`` in [0, 1] sweeps exactly the rates the excitations in [a_min, a_max] reach, because ``R``
increases strictly with ``u`` (while ``tau_deact / tau_act < 11.03``). So both forms describe the
same trajectories, and their optima agree to the discretisation (v, not u, is constant per
interval). Rates are read through the wired path (``ArmActuators.state_derivative``), with
activation bounds away from 0 and 1 and unequal time constants, so that a formula swapping the
bounds or the constants fails.
"""

import numpy as np
import pytest

from ocp.actuators import (
    ArmActuators,
    activation_rate,
    default_arm_actuators,
    default_joint_actuator,
    equivalent_excitation,
    excitation_drive_smoothed,
    smoothed_excitation,
)
from ocp.model import de_leva_arm, human_rom
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.strike import StrikeOCP
from ocp.simulation.forward import simulate
from ocp.simulation.inputs import Constant

TA, TD, B, LO, HI = 0.015, 0.060, 0.05, 0.1, 0.9
#: rates up to (HI - LO)/TA = 53 1/s, sums of two products: float rounding ~1e-13 1/s
ATOL = 1e-11


def _acts(mode):
    return ArmActuators([default_joint_actuator("elbow", activation=mode, tau_act=TA, tau_deact=TD,
                                                act_smoothing=B, a_min=LO, a_max=HI)])


def _rates(acts, a, ctrl):
    n_t = a.shape[0]
    p = np.repeat(acts.default_params()[:, None], n_t, 1)
    return np.asarray(acts.state_derivative.map(n_t)(a.T, ctrl.T, p)).T


def _R(u, a, ta=TA, td=TD, b=B):
    return np.array([float(activation_rate(ui, ai, ta, td, b)) for ui, ai in zip(np.ravel(u), np.ravel(a))])


def test_drive_bounds_are_the_excitation_bounds():
    """v = 1 gives the smoothed rate of u = a_max, v = 0 that of u = a_min (both generators).
    Catches swapped ends, a sharp instead of smoothed rate, a dropped a_min or a_max."""
    rng = np.random.default_rng(1)
    a = rng.uniform(LO, HI, (50, 2))
    drive, dyn = _acts("drive_smoothed"), _acts("dynamics")
    for v, u in ((1.0, HI), (0.0, LO)):
        np.testing.assert_allclose(_rates(drive, a, np.full_like(a, v)), _rates(dyn, a, np.full_like(a, u)),
                                   rtol=0, atol=ATOL)


def test_the_drive_reaches_exactly_the_rates_of_the_excitations():
    """For random (a, u): v = excitation_drive_smoothed(u, a) is in [0, 1] and gives the
    smoothed model's rate at u; smoothed_excitation and equivalent_excitation recover u (to
    the bisection's 2^-60 of the interval, and the rate's rounding through its slope, at
    least 1/TD - 0.0997 (1/TA - 1/TD) = 11.7 1/s: 1e-11 / 11.7 ~ 1e-12)."""
    rng = np.random.default_rng(2)
    a = rng.uniform(LO, HI, (200, 2))
    u = rng.uniform(LO, HI, (200, 2))
    v = excitation_drive_smoothed(u, a, TA, TD, B, LO, HI)
    assert np.all((v >= 0) & (v <= 1))
    rate = _rates(_acts("drive_smoothed"), a, v)
    np.testing.assert_allclose(rate, _rates(_acts("dynamics"), a, u), rtol=0, atol=ATOL)
    np.testing.assert_allclose(smoothed_excitation(a, rate, TA, TD, B, LO, HI), u, rtol=0, atol=1e-11)
    np.testing.assert_allclose(equivalent_excitation(_acts("drive_smoothed"), a, v), u, rtol=0, atol=1e-11)


@pytest.mark.parametrize("ratio, increasing", [(4.0, True), (11.0, True), (11.1, False), (20.0, False)])
def test_the_rate_increases_with_the_excitation_below_the_stated_ratio(ratio, increasing):
    """The documented condition tau_deact / tau_act < 11.03 (the smallest slope of R in u is
    1/tau_deact - 0.0997 (1/tau_act - 1/tau_deact)): on a fine grid of u, R is increasing for
    ratios below it and decreases somewhere above it. Catches a wrong constant in the
    documented condition on which the equivalence rests."""
    ta = 0.01
    a = np.full(40001, 0.5)
    u = np.linspace(0.0, 1.0, a.size)
    d = np.diff(_R(u, a, ta, ratio * ta))
    assert bool(np.all(d > 0)) is increasing


def test_simulated_same_as_the_excitation_form():
    """A forward simulation of the elbow's drive at v = 1 (extensors) and v = 0 (flexors)
    equals that of the excitation form at u = 1 and u = 0: the same ODE (CVODES rtol 1e-10:
    agreement to 1e-8). Catches a generator wired to the wrong drive end in the simulation."""
    x0 = (np.pi / 4, 0.5)
    out = {}
    for mode, ctrl in (("dynamics", (1.0, 0.0)), ("drive_smoothed", (1.0, 0.0))):
        act = default_arm_actuators(activation=mode)
        names = list(act.control_names)
        c = np.zeros(act.n_controls)
        c[names.index(next(n for n in names if n.startswith("elbow.extension")))] = ctrl[0]
        out[mode] = simulate(de_leva_arm(), np.linspace(0.0, 0.2, 21), Constant(c), x0, (0.0, 0.0),
                             actuators=act, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(out["drive_smoothed"].q, out["dynamics"].q, rtol=0, atol=1e-8)


def test_two_segment_strike_has_the_excitation_forms_optimum():
    """The two-segment hand strike (N = 20) in both forms from the default guess: both verify
    and their optima agree to 2e-4 (the forms' discretisations differ: v, not u, is constant
    per interval; 1e-5 measured at N = 50). The iterations are benchmarks/drive_probe.py's
    (at N = 20 both forms take 70-90; the drive form's gain shows at N = 50). Catches a drive
    form that is another model (its optimum moves: the sharp drive's is 0.3 % lower) or that
    the NLP, the simulation or the verification does not carry."""
    res = {}
    for mode in ("dynamics", "drive_smoothed"):
        act = default_arm_actuators(activation=mode)
        prob = StrikeProblem(de_leva_arm(), horizon=0.25, actuators=act, objective="hand_speed",
                             x0=(np.pi / 4, 0.5, 0.0, 0.0), rom={"elbow": human_rom(2)[1]})
        ocp = StrikeOCP(N=20, n_segments=2, actuators=act, solver_options={"max_iter": 2000})
        res[mode] = ocp.solve(prob)
        assert res[mode].status == "verified", (mode, res[mode].message)
    s_dyn, s_drv = res["dynamics"].speed_final, res["drive_smoothed"].speed_final
    assert abs(s_drv / s_dyn - 1) < 2e-4, (s_dyn, s_drv)


def test_onsets_read_the_equivalent_excitation_of_a_drive():
    """ocp.analysis.timing.onset_times of a drive-form trajectory: the first time the agonist's
    equivalent excitation (not its drive v) reaches half its bound. With the elbow's excitation
    a ramp u = t / 0.2 s and its activation lagging, the onset is 0.1 s (to the 1 ms grid);
    the drive reaches 0.5 at another time. Catches onsets read from the drive."""
    from types import SimpleNamespace

    from ocp.analysis.timing import onset_times

    act = default_arm_actuators(activation="drive_smoothed")
    vals = act.unpack(act.default_params())
    t = np.linspace(0.0, 0.2, 201)
    u, a = t / 0.2, 0.5 * (t / 0.2) ** 2
    extra = {nm: np.zeros_like(t) for nm in act.control_names + act.state_names}
    ext = next(n for n in act.control_names if n.startswith("elbow.extension"))
    base = ext[:-2]
    extra[base + ".a"] = a
    extra[ext] = excitation_drive_smoothed(u, a, vals[base + ".tau_act"], vals[base + ".tau_deact"],
                                           vals[base + ".act_smoothing"])
    onset = onset_times(SimpleNamespace(t=t, extra=extra), act)[1]
    assert abs(onset - 0.1) <= 1e-3 + 1e-12
    v_half = t[np.flatnonzero(extra[ext] >= 0.5)[0]]
    assert abs(v_half - 0.1) > 5e-3  # the drive's own half-way time is elsewhere


def test_time_constants_beyond_the_monotone_ratio_are_refused():
    """tau_deact / tau_act >= 11.03: the smoothed rate is not monotone in u there (the test
    above), so the drive would be another model; the generator refuses it, naming tau_deact."""
    from ocp.actuators import default_generator

    with pytest.raises(ValueError, match=r"tau_deact / tau_act = 12 >= 11.03"):
        default_generator("elbow", "extension", activation="drive_smoothed", tau_act=0.01, tau_deact=0.12)
    g = default_generator("elbow", "extension", activation="drive_smoothed", tau_act=0.01, tau_deact=0.11)
    assert g.tau_deact == 0.11
    default_generator("elbow", "extension", activation="dynamics", tau_act=0.01, tau_deact=0.12)
