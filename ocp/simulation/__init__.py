"""The forward path: inputs, the adaptive integrator and trajectories.

``inputs`` (torque inputs: constants, piecewise profiles, functions of time),
``forward`` (:func:`simulate`: CVODES/IDAS on the Lagrangian ODE, events,
locked joints, actuators; its parts: ``ode`` the ODE and its cached integrators,
``events`` the event functions and their location, ``arguments`` the argument checks,
``interrupt`` Ctrl-C inside CasADi), ``trajectory`` (:class:`Trajectory`, the common
record of a strike from simulation or collocation).
"""

from ocp.simulation.forward import SimulationResult, simulate
from ocp.simulation.inputs import Constant, Piecewise, TimeFunction, as_input
from ocp.simulation.trajectory import Trajectory

__all__ = ["simulate", "SimulationResult", "Trajectory", "Constant", "Piecewise", "TimeFunction",
           "as_input"]
