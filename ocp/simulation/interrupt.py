"""Interrupts during CasADi calls: Ctrl-C and SIGTERM surface as their own exceptions.

:func:`casadi_call` is the one way an optimiser is called (IPOPT through ``nlpsol``): a
Ctrl-C or SIGTERM that arrives while IPOPT iterates is caught inside CasADi, which stops
IPOPT and returns a failed solve instead of raising; without this wrapper a study would
take the interrupted solve for a failed start and go on computing.
"""

from __future__ import annotations

import signal
import threading

__all__ = ["casadi_call"]


class _Interruptible:
    """Context in which a Ctrl-C (or SIGTERM) inside CasADi surfaces as its own exception.

    On SIGINT, CasADi's interrupt check (``PyErr_CheckSignals`` from inside the
    integrator) runs Python's handler, whose ``KeyboardInterrupt`` CasADi catches
    as a C++ ``KeyboardInterruptException``: CVODES's right-hand side then fails,
    the traceback is lost, and the call raises a plain ``RuntimeError``
    (``CVode returned "CV_RHSFUNC_FAIL"``, with "rhs failed: KeyboardInterrupt"
    printed to stderr; ``CV_LSETUP_FAIL`` when it happens in the Jacobian). A Python
    SIGTERM handler that raises (a study's clean shutdown) meets the same fate. In the
    main thread this context wraps the current Python-level SIGINT and SIGTERM handlers
    to record the exception they raise, and :meth:`reraise` (or leaving the context
    with a ``RuntimeError``) raises that exception instead. Ignored or default (C-level)
    handlers are left alone.
    """

    _SIGNALS = tuple(getattr(signal, nm) for nm in ("SIGINT", "SIGTERM") if hasattr(signal, nm))

    def __init__(self):
        self.caught: BaseException | None = None
        self._previous: dict = {}

    def __enter__(self):
        if threading.current_thread() is not threading.main_thread():
            return self  # signals are delivered to the main thread only
        for sig in self._SIGNALS:
            previous = signal.getsignal(sig)
            if callable(previous):
                signal.signal(sig, self._wrap(previous))
                self._previous[sig] = previous
        return self

    def _wrap(self, previous):
        def handler(signum, frame):
            try:
                previous(signum, frame)
            except BaseException as exc:
                self.caught = exc
                raise

        return handler

    def reraise(self):
        """Raise the recorded interrupt, if any (call from an ``except RuntimeError``)."""
        if self.caught is not None:
            raise self.caught.with_traceback(None) from None

    def __exit__(self, exc_type, exc, tb):
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)
        self._previous = {}
        if exc_type is not None and issubclass(exc_type, RuntimeError):
            self.reraise()
        return False


def casadi_call(fn, *args, **kwargs):
    """Call a CasADi function (an ``nlpsol`` solver, an integrator) so that a Ctrl-C or
    SIGTERM during the call raises its exception after it, instead of being swallowed.

    Parameters
    ----------
    fn : casadi.Function
        The function to call.
    *args, **kwargs
        Its arguments (as for ``fn(...)``).

    Returns
    -------
    The call's result.

    Raises
    ------
    KeyboardInterrupt, or the exception a study's SIGTERM handler raises
        When the signal arrived during the call, whether CasADi then returned (IPOPT
        stopped early: ``User_Requested_Stop`` or a failed status) or raised a
        ``RuntimeError``.
    """
    with _Interruptible() as interrupt:
        out = fn(*args, **kwargs)
        interrupt.reraise()
    return out
