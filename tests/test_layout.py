"""ocp.model.layout: the named slices agree with the vectors the code packs."""

import numpy as np

from ocp.model import ChainLayout, chain_layout, de_leva_arm, paper_arm
from ocp.optimal.problem import StrikeProblem
from ocp.optimal.strike import StrikeOCP, strike_functions


def test_parameter_slices_name_the_param_vector():
    ch = de_leva_arm(segments=3)
    lay = chain_layout(ch.n)
    p = ch.param_vector()
    assert p.size == lay.n_chain_params == lay.n_params
    np.testing.assert_array_equal(p[lay.lengths], ch.lengths)
    np.testing.assert_array_equal(p[lay.masses], ch.lumped_masses)
    np.testing.assert_array_equal(p[lay.coms], ch.lumped_coms)
    np.testing.assert_array_equal(p[lay.inertias], ch.lumped_inertias)
    assert p[lay.g] == ch.g
    assert p[lay.com(-1)] == ch.lumped_coms[-1] and p[lay.length(ch.n - 1)] == ch.lengths[-1]


def test_state_slices():
    lay = ChainLayout(2, n_activations=3, n_actuator_params=7)
    assert (lay.q, lay.qd, lay.activations) == (slice(0, 2), slice(2, 4), slice(4, 7))
    assert (lay.nx, lay.work, lay.n_sim_states, lay.n_params) == (7, 7, 8, 16)
    assert lay.actuator_params == slice(9, 16)


def test_target_and_terminal_rows_match_the_strike_functions():
    prob = StrikeProblem(paper_arm(), horizon=0.3, tau_max=(30.0, 15.0), hand_target=(0.5, -1.0),
                         direction=(1.0, 0.0))
    lay = prob.layout
    f = strike_functions(2)
    assert f.n_target == lay.n_target and f.terminal.size1_out(0) == lay.n_terminal
    assert strike_functions(2, None, True).terminal.size1_out(0) == lay.term_reach_dot.stop
    assert f.terminal_cost.size1_out(0) == lay.n_cost
    tgt = prob.target_vector()
    np.testing.assert_array_equal(tgt[lay.target_hand], [0.5, -1.0])
    np.testing.assert_array_equal(tgt[lay.target_direction], [1.0, 0.0])
    x = np.array([0.9, 0.3, 4.0, -2.0])
    vals = np.asarray(f.terminal(x, prob.model_params(), tgt)).ravel()
    np.testing.assert_allclose(vals[lay.term_joint_angles], [0.9, 0.6])
    np.testing.assert_allclose(vals[lay.term_segment_angles], [0.9, 0.3])
    speed = np.asarray(f.terminal_cost(x, prob.model_params(), tgt)).ravel()
    assert vals[lay.term_speed_sq] == speed[lay.cost_speed_sq]
    assert vals[lay.term_dir_speed] == speed[lay.cost_dir_speed]


def test_weights():
    ocp = StrikeOCP(N=4)
    prob = StrikeProblem(paper_arm(), horizon=0.3, tau_max=(30.0, 15.0), regularisation=0.5)
    W = prob.layout.weights
    assert ocp.nlp(4).n_weights == W.size == prob.weights.size
    assert prob.weights[W.smoothness] == 0.5 and prob.weights[W.terminal][0] == -1e-2
    assert prob.replace(objective="min_effort").weights[W.effort] == 1e-2
