"""The strike figures say what they show: objective and value, joint names and conventions,
range-of-motion limits, the actuators' controls."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from ocp import StrikeOCP, StrikeProblem, paper_arm  # noqa: E402
from ocp.figures import plotting  # noqa: E402
from ocp.figures.strike_plots import controls_figure, objective_label  # noqa: E402
from ocp.model import Chain, PointMass, de_leva_arm  # noqa: E402
from ocp.simulation.forward import simulate  # noqa: E402
from ocp.simulation.trajectory import Trajectory  # noqa: E402


@pytest.fixture(scope="module")
def throw():
    """A ball thrown by a 2-segment human-sized arm (0.6 m reach), its objective the ball's
    speed, within an elbow range of motion."""
    base = de_leva_arm("male", segments=2)
    arm = Chain(base.segments, g=base.g,
                point_masses=(PointMass(1, float(base.lengths[1]), 0.145, "ball"),))
    prob = StrikeProblem(arm, horizon=0.25, tau_max=(60.0, 30.0), objective="point_speed",
                         point="ball", rom={"elbow": (0.0, 2.5)},
                         x0=(np.pi / 2, np.pi / 2 - 1.5, 0.0, 0.0))
    r = StrikeOCP(N=12).solve(prob)
    assert r.success, r.message
    return r


def test_sticks_title_the_objective_and_scale_to_the_arm(throw):
    """The title gives the objective's name and value (not the distal CM speed); the axes
    are 1.1 x the arm's reach (0.6 m here), not the paper arm's 2.2 m."""
    fig = plotting.stick_figures_side_by_side({"throw": throw.resim},
                                              labels={"throw": objective_label(throw)})
    try:
        ax = fig.axes[0]
        assert f"ball speed {throw.speed_final:.2f} m/s" in ax.get_title()
        assert throw.speed_final != pytest.approx(throw.resim.cm_speed[-1], abs=0.01)
        reach = float(np.sum(throw.problem.chain.lengths))
        assert ax.get_xlim() == pytest.approx((-1.1 * reach, 1.1 * reach))
        assert ax.get_ylim() == pytest.approx((-1.1 * reach, 1.1 * reach))
    finally:
        plt.close(fig)


def test_objective_labels():
    class R:  # the fields objective_label reads
        horizon, speed_final, cost = 0.2134, 8.901, 1.0

    R.problem = StrikeProblem(paper_arm(), horizon=0.3, tau_max=(30, 15), direction=(2.0, 0.0))
    assert objective_label(R) == "distal CM velocity along (1, 0) 8.90 m/s"
    R.problem = StrikeProblem(paper_arm(), horizon=(0.1, 0.3), tau_max=(30, 15),
                              objective="min_time", final_speed=5.0)
    assert objective_label(R) == "min time 0.213 s"
    R.problem = StrikeProblem(paper_arm(), horizon=0.3, tau_max=(30, 15), objective="hand_speed")
    assert objective_label(R) == "hand speed 8.90 m/s"


def test_histories_plot_named_flexion_with_the_range_of_motion(throw):
    """The joint panel is the elbow's flexion alpha - beta in degrees (the ranges' convention:
    0 = straight) with the range's limits drawn at 0 and 2.5 rad = 143.2 deg (1e-9 deg)."""
    tr = throw.resim
    fig = plotting.overlay_histories({"throw": tr}, "throw", "h", rom=throw.problem.rom)
    try:
        ax = fig.axes[2 * 2]  # third row, first panel
        assert ax.get_ylabel() == "elbow flexion, 0 = straight (deg)"
        assert "elbow flexion alpha - beta" in ax.get_title()
        np.testing.assert_allclose(ax.lines[0].get_ydata(), np.degrees(tr.q[:, 0] - tr.q[:, 1]))
        limits = sorted(ln.get_ydata()[0] for ln in ax.lines
                        if ln.get_label() == "range of motion" or ln.get_color() == "tab:red")
        assert limits == pytest.approx([0.0, np.degrees(2.5)], abs=1e-9)
        # the optimum stays within it (the path constraint at the collocation points, 0.5 deg
        # between them in the re-simulation)
        flex = np.degrees(tr.q[:, 0] - tr.q[:, 1])
        assert flex.min() > -0.5 and flex.max() < np.degrees(2.5) + 0.5
    finally:
        plt.close(fig)


def test_controls_figure_draws_excitation_and_activation_per_generator():
    arm = paper_arm()
    t = np.linspace(0.0, 0.2, 41)
    sim = simulate(arm, t, [30.0, 5.0], [np.pi / 4, 0.0], events=())
    u = (t > 0.05).astype(float)
    a = 1 - np.exp(-np.maximum(t - 0.05, 0) / 0.02)
    tr = Trajectory.from_states(arm, t, sim.q, sim.qd, sim.tau,
                                extra={"elbow.flexion.u": u, "elbow.flexion.a": a,
                                       "elbow.extension.u": 0 * u, "elbow.extension.a": 0 * a})
    fig = controls_figure({"s": tr, "ideal": sim}, "controls")
    try:
        axs = [ax for ax in fig.axes if ax.has_data()]
        assert [ax.get_title() for ax in axs] == ["s: elbow.flexion", "s: elbow.extension"]
        assert axs[0].get_ylabel() == "u, a (0-1, dimensionless)"
        assert all(ax.get_xlabel() == "t (s)" for ax in axs)
        lines = {ln.get_label(): ln for ln in axs[0].lines}
        np.testing.assert_array_equal(lines["excitation u"].get_ydata(), u)
        np.testing.assert_array_equal(lines["activation a"].get_ydata(), a)
    finally:
        plt.close(fig)
    with pytest.raises(ValueError, match="no trajectory has actuator controls"):
        controls_figure({"ideal": sim}, "controls")
