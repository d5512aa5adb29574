"""Independent derivations of the arm's dynamics, written by hand in numpy.

Nothing here uses CasADi or the package's dynamics: these are the references
the package's symbolic derivation is tested against.
"""

import numpy as np


def arm_closed_form(q, qd, L1, c1, c2, m1, m2, I1, I2, g):
    """M, c, G of the two-segment arm, derived by hand from the paper's T and U.

    With h = m2 L1 c2 and s = sin(a - b):
    M = [[I1 + m1 c1^2 + m2 L1^2, h cos(a-b)], [h cos(a-b), I2 + m2 c2^2]],
    c = [h s b'^2, -h s a'^2], G = [(m1 c1 + m2 L1) g cos a, m2 c2 g cos b].
    """
    a, b = q
    ad, bd = qd
    h = m2 * L1 * c2
    s, co = np.sin(a - b), np.cos(a - b)
    M = np.array([[I1 + m1 * c1**2 + m2 * L1**2, h * co], [h * co, I2 + m2 * c2**2]])
    c = np.array([h * s * bd**2, -h * s * ad**2])
    G = np.array([(m1 * c1 + m2 * L1) * g * np.cos(a), m2 * c2 * g * np.cos(b)])
    return M, c, G


def paper_rhs(Q=(30.0, 0.0), L1=1.0, c1=0.5, c2=0.5, m1=0.5, m2=0.5, I1=0.02, I2=0.02, g=9.81):
    """Right-hand side ``f(t, y)`` for scipy, y = (a, b, a', b'), with generalised forces Q."""
    Q = np.asarray(Q, dtype=float)
    h = m2 * L1 * c2
    M11 = I1 + m1 * c1**2 + m2 * L1**2
    M22 = I2 + m2 * c2**2
    ga = (m1 * c1 + m2 * L1) * g
    gb = m2 * c2 * g

    def f(t, y):
        a, b, ad, bd = y
        s, co = np.sin(a - b), np.cos(a - b)
        M12 = h * co
        r1 = Q[0] - h * s * bd * bd - ga * np.cos(a)
        r2 = Q[1] + h * s * ad * ad - gb * np.cos(b)
        det = M11 * M22 - M12 * M12
        return [ad, bd, (M22 * r1 - M12 * r2) / det, (M11 * r2 - M12 * r1) / det]

    return f


def chain_inverse_dynamics(q, qd, qdd, L, c, m, I, g):
    """Generalised forces of an n-segment chain by d'Alembert's principle (Kane's form).

    Q_i = I_i q''_i + sum_k m_k (a_k - g_vec) . d r_k / d q_i, with r_k the CM
    of segment k, a_k its acceleration from the chain's kinematics, and the
    paper's direction e(q) = (-cos q, sin q).
    """
    q, qd, qdd = (np.asarray(v, dtype=float) for v in (q, qd, qdd))
    n = len(q)
    e = np.stack([-np.cos(q), np.sin(q)], axis=1)          # unit vectors
    de = np.stack([np.sin(q), np.cos(q)], axis=1)           # d e / d q
    # acceleration of a point fixed on segment j at distance d: d (de q'' - e q'^2)
    acc_unit = de * qdd[:, None] - e * qd[:, None] ** 2
    gvec = np.array([0.0, -g])
    Q = np.asarray(I, dtype=float) * qdd
    for k in range(n):
        a_k = sum(L[j] * acc_unit[j] for j in range(k)) + c[k] * acc_unit[k]
        for i in range(k + 1):
            dr = (L[i] if i < k else c[k]) * de[i]
            Q[i] += m[k] * np.dot(a_k - gvec, dr)
    return Q
