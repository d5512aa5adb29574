"""Structured errors: a ValueError that names the field it is about.

:class:`FieldError` is raised by the validation of :class:`~ocp.optimal.problem.StrikeProblem`
(and of :class:`~ocp.model.Chain`, :class:`~ocp.model.Segment`, :class:`~ocp.model.PointMass`)
for a bad field value. Its message is the plain human-readable text (``str(exc)``); its
:attr:`~FieldError.field` is the name of the field, so that a caller (the study-file loader)
can point at the offending input without parsing the message.
"""

from __future__ import annotations

__all__ = ["FieldError"]


class FieldError(ValueError):
    """A bad value of one named field.

    Parameters
    ----------
    field : str
        The field the error is about: a :class:`~ocp.optimal.problem.StrikeProblem` field
        (``"horizon"``, ``"rom"``, ``"tau_max"``, ...) or a chain's (``"segments"``,
        ``"length"``, ...).
    message : str
        The message; ``str(exc) == message``.

    Attributes
    ----------
    field : str
    """

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field

    def __reduce__(self):  # picklable (errors travel back from worker processes)
        return type(self), (self.field, str(self))
