"""Switching a set of actuators between activation modes, and the drive form's excitation.

:func:`with_activation` gives a copy of an :class:`~ocp.actuators.arm.ArmActuators` whose torque
generators all have one activation mode (``"dynamics"``, ``"direct"`` or ``"drive"``,
:class:`~ocp.actuators.generator.TorqueGenerator`); :func:`equivalent_excitation` turns a drive
form's activations and drives into the excitations of the sharp first-order model that give the
same rates (:func:`~ocp.actuators.curves.drive_excitation`), and :func:`trajectory_excitation`
does it for a trajectory's columns. See docs/activation_drive.md.
"""

from __future__ import annotations

import numpy as np

from ocp.actuators.arm import ArmActuators
from ocp.actuators.curves import drive_excitation, smoothed_excitation
from ocp.actuators.generator import _ACTIVATION_MODES, TorqueGenerator

__all__ = ["with_activation", "equivalent_excitation", "trajectory_excitation", "state_generators"]


def with_activation(actuators: ArmActuators, activation: str) -> ArmActuators:
    """A copy of ``actuators`` whose torque generators all have activation mode ``activation``
    (``"dynamics"``, ``"direct"`` or ``"drive"``); other joints (ideal, passive) unchanged.

    The values (strengths, time constants, bounds) are kept; the controls, states and parameter
    names change with the mode (e.g. ``elbow.extension.u`` becomes ``elbow.extension.v``).

    Raises
    ------
    TypeError
        If ``actuators`` is not an ArmActuators.
    ValueError
        For an unknown mode, naming the field ``activation``.
    """
    if not isinstance(actuators, ArmActuators):
        raise TypeError(f"actuators: expected an ocp.actuators.ArmActuators, got {type(actuators).__name__}")
    if activation not in _ACTIVATION_MODES:
        raise ValueError(f"activation must be one of {_ACTIVATION_MODES}, got {activation!r}")
    return actuators.with_generators(activation=activation)


def state_generators(actuators: ArmActuators) -> list[tuple[str, TorqueGenerator]]:
    """Per activation state of ``actuators`` (in :attr:`ArmActuators.state_names` order) its name
    and its generator."""
    out = []
    for j in actuators.joints:
        for _, label, g in getattr(j, "generators", ()):
            if g.has_state:
                out.append((f"{j.name}.{label}.a", g))
    if [nm for nm, _ in out] != list(actuators.state_names):
        raise ValueError("actuators: the activation states are not those of TorqueGenerators "
                         f"({list(actuators.state_names)})")
    return out


def equivalent_excitation(actuators: ArmActuators, x, u, p=None) -> np.ndarray:
    """The excitations of the sharp first-order activation model that give the actuators' rates.

    For each activation state: a drive generator's ``a + tau_act a'`` where ``a' >= 0``, else
    ``a + tau_deact a'`` (``a'`` its drive-form rate; :func:`~ocp.actuators.curves.drive_excitation`),
    in [a_min, a_max]; a generator with ``activation="dynamics"`` its own excitation control.

    Parameters
    ----------
    actuators : ArmActuators
    x : array (n_t, n_states)
        Activations (activation units).
    u : array (n_t, n_controls)
        The actuators' controls (drives, excitations, ...).
    p : array (n_params,), optional
        Parameter vector (default the construction values).

    Returns
    -------
    ndarray (n_t, n_states)
        Excitations (activation units), one column per state (``<joint>.<label>.u``).
    """
    p = actuators.default_params() if p is None else np.asarray(p, float).reshape(-1)
    x = np.atleast_2d(np.asarray(x, float))
    u = np.atleast_2d(np.asarray(u, float))
    gens = state_generators(actuators)
    if x.shape[1] != len(gens) or u.shape[1] != actuators.n_controls or u.shape[0] != x.shape[0]:
        raise ValueError(f"x, u: expected shapes (n_t, {len(gens)}) and (n_t, {actuators.n_controls}), "
                         f"got {x.shape} and {u.shape}")
    n_t = x.shape[0]
    xdot = np.asarray(actuators.state_derivative.map(n_t)(x.T, u.T, np.repeat(p[:, None], n_t, 1))).T
    vals = actuators.unpack(p)
    out = np.empty_like(x)
    controls = list(actuators.control_names)
    for i, (nm, g) in enumerate(gens):
        base = nm[:-2]
        if g.activation == "dynamics":
            out[:, i] = u[:, controls.index(f"{base}.u")]
        elif g.activation == "drive_smoothed":  # the smoothed model's excitation of the same rate
            out[:, i] = smoothed_excitation(x[:, i], xdot[:, i], vals[f"{base}.tau_act"],
                                            vals[f"{base}.tau_deact"], vals[f"{base}.act_smoothing"],
                                            g.a_min, g.a_max)
        else:
            out[:, i] = drive_excitation(x[:, i], xdot[:, i], vals[f"{base}.tau_act"],
                                         vals[f"{base}.tau_deact"])
    return out


def trajectory_excitation(traj, actuators: ArmActuators, p=None) -> dict[str, np.ndarray]:
    """:func:`equivalent_excitation` of a trajectory whose ``extra`` holds the actuators'
    controls and states by name (a :class:`~ocp.optimal.results.StrikeResult`'s ``trajectory``
    or ``resim``): ``{"<joint>.<label>.u": (n_t,) excitations}``."""
    missing = [nm for nm in actuators.control_names + actuators.state_names if nm not in traj.extra]
    if missing:
        raise ValueError(f"traj: the trajectory has no columns {missing}")
    x = np.column_stack([traj.extra[nm] for nm in actuators.state_names])
    u = np.column_stack([traj.extra[nm] for nm in actuators.control_names])
    U = equivalent_excitation(actuators, x, u, p)
    return {nm[:-2] + ".u": U[:, i] for i, nm in enumerate(actuators.state_names)}
