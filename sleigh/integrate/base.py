"""The one vocabulary of the integrators: status codes and their messages, :class:`Solution`,
the batch and period helpers, the whole-number check, the default method and tolerances.

Every integrator (:mod:`sleigh.integrate.adaptive`, :mod:`sleigh.integrate.ensemble`,
:mod:`sleigh.integrate.flow`) and every analysis takes these from here; see
docs/architecture.md.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from sleigh.core.errors import ParameterError, SleighError


class Status(enum.IntEnum):
    """The outcome of one trajectory, one vocabulary for every integrator and every result
    object. Arrays of statuses hold these values as integers (``Solution.status``);
    :data:`STATUS_NAMES` and :attr:`label` give the names, :func:`_message` the messages."""

    OK = 0
    BLOWUP = 1
    NAN = 2
    FAILED = 3

    @property
    def label(self) -> str:
        return STATUS_NAMES[self]


OK, BLOWUP, NAN, FAILED = Status.OK, Status.BLOWUP, Status.NAN, Status.FAILED
STATUS_NAMES = {OK: "ok", BLOWUP: "blowup", NAN: "nan", FAILED: "failed"}
#: scipy methods: the implicit ones take the generated Jacobian and integrate the state alone
IMPLICIT = ("Radau", "BDF", "LSODA")
EXPLICIT = ("DOP853", "RK45", "RK23")
#: default method and tolerances of the adaptive integrators
METHOD = "DOP853"
RTOL = 1e-10
ATOL = 1e-12
DEFAULT_BLOWUP = 1e8


@dataclass
class Solution:
    """Trajectories on a common time grid.

    ``t``: shape ``(n_t,)``; ``y``: ``batch + (n_t, n)``; ``status``: ``batch`` integers
    (``OK``, ``BLOWUP``, ``NAN``, ``FAILED``); ``message``: ``batch`` strings (a ``str`` for
    one trajectory);
    ``t_final``: ``batch``, the last time each trajectory reached with a finite state below
    the blow-up threshold. ``sol`` is scipy's dense output (one trajectory, ``dense=True``).
    ``q``: ``batch + (n_t, 3)``, the configuration ``(phi, X, Y)`` where it was integrated.
    """

    t: np.ndarray
    y: np.ndarray
    status: np.ndarray
    message: np.ndarray
    t_final: np.ndarray
    method: str = ""
    nfev: np.ndarray | None = None
    sol: object | None = None
    q: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if isinstance(self.message, np.ndarray) and self.message.ndim == 0:
            self.message = str(self.message.item())

    @property
    def ok(self) -> np.ndarray:
        """Boolean mask of the trajectories that reached the end of the interval."""
        return self.status == OK

    @property
    def success(self) -> bool:
        return bool(np.all(self.ok))

    @property
    def status_names(self) -> np.ndarray:
        return np.vectorize(STATUS_NAMES.get, otypes=[object])(self.status)

    def summary(self) -> dict:
        """Counts of each status (for a human or JSON summary)."""
        names, counts = np.unique(self.status, return_counts=True)
        return {STATUS_NAMES[int(k)]: int(c) for k, c in zip(names, counts, strict=True)}


# ------------------------------------------------------------------ helpers
def module_of(system):
    """The generated numpy module of a system (functions of ``(t, y, p)``)."""
    return system.functions


def batch_of(system, y0) -> tuple[np.ndarray, np.ndarray, tuple]:
    """``y0`` and the parameter array broadcast to a common batch shape."""
    n = system.dimension
    y0 = np.asarray(y0, dtype=float)
    if y0.ndim == 0 or y0.shape[-1] != n:
        raise SleighError(f"initial state: expected {n} components ({', '.join(system.state)}) in "
                          f"the last axis, got shape {y0.shape}")
    p = np.asarray(system.p, dtype=float)
    try:
        shape = np.broadcast_shapes(y0.shape[:-1], p.shape[:-1])
    except ValueError:
        raise SleighError(f"initial states of shape {y0.shape} do not broadcast with the "
                          f"parameters' batch shape {p.shape[:-1]}") from None
    y0 = np.broadcast_to(y0, shape + (n,))
    p = np.broadcast_to(p, shape + p.shape[-1:])
    return y0, p, shape


def time_dependent_without_period(system) -> bool:
    """Whether the law's right-hand side depends on time (the generated ``AUTONOMOUS`` is
    False) while the law declares no period: no time-T map of it is a map to iterate."""
    return getattr(module_of(system), "AUTONOMOUS", True) is False and system.period is None


def check_period_map(system) -> None:
    """Refuse a law without a period map (:func:`time_dependent_without_period`): one line,
    :class:`ParameterError`. Every map-based analysis gets it through :func:`period_of`."""
    if time_dependent_without_period(system):
        raise ParameterError(
            f"{system.law} ({system.form}) is time-dependent without a period: its right-hand "
            f"side depends on {system.time} and the law declares no period ([law] period), so "
            "it has no period map (poincare, growth, lyapunov, diffusion, scattering, chart "
            "need one); simulate or solve it instead")


def period_of(system, period=None, *, batch: bool = False, map_based: bool = True):
    """The excitation period, or ``period`` where given (required for an autonomous law).

    ``map_based`` (the default): the caller iterates the period map, so a law that is
    time-dependent without a period is refused (:func:`check_period_map`), ``period``
    given or not; ``map_based=False`` (a plain integration that only counts its steps or
    samples in periods) takes ``period`` as a time unit for such a law.

    ``batch=False``: one positive float (a batch whose periods differ is an error);
    ``batch=True``: the period of each member of the batch (a float or an array).
    """
    if map_based:
        check_period_map(system)
    if period is not None:
        per = np.asarray(period, dtype=float)
        if not np.all(np.isfinite(per) & (per > 0)):
            raise SleighError(f"period: expected a positive number, got {period!r}")
    else:
        if system.period is None:
            what = ("it is autonomous" if not time_dependent_without_period(system) else
                    "it is time-dependent without a period")
            raise SleighError(f"{system.law} ({system.form}) has no excitation period "
                              f"({what}); give the time unit explicitly "
                              "(period=..., CLI --period-length T)")
        per = np.asarray(system.period, dtype=float)
    if batch:
        return per if per.ndim else float(per)
    if per.ndim and not np.allclose(per, per.flat[0]):
        raise SleighError("parameters in a batch have different excitation periods; "
                          "use the dimensionless form or one period at a time")
    return float(per.flat[0])


def whole_number(v, name: str, *, zero: bool = False) -> int:
    """``v`` as a positive (``zero=True``: non-negative) whole number, or an error naming it."""
    try:
        i = int(v)
    except (TypeError, ValueError):
        raise SleighError(f"{name}: expected a whole number, got {v!r}") from None
    if i != v or i < (0 if zero else 1):
        raise SleighError(f"{name}: expected a {'non-negative' if zero else 'positive'} "
                          f"whole number, got {v!r}")
    return i


def check_method(method: str) -> str:
    """``method`` if it is one of scipy's (:data:`EXPLICIT`, :data:`IMPLICIT`), else an error."""
    if method not in EXPLICIT + IMPLICIT:
        raise SleighError(f"method {method!r}: expected one of {', '.join(EXPLICIT + IMPLICIT)}")
    return method


def check_finite(y, blowup):
    """Per-trajectory status of states ``y`` (last axis the state): OK, NAN or BLOWUP."""
    y = np.asarray(y)
    nan = ~np.all(np.isfinite(y), axis=-1)
    with np.errstate(invalid="ignore"):
        big = np.any(np.abs(y) > blowup, axis=-1) & ~nan
    return np.where(nan, NAN, np.where(big, BLOWUP, OK))


def _message(status, t, blowup):
    if status == OK:
        return "ok"
    if status == BLOWUP:
        return f"blow-up: |y| > {blowup:g} at t = {t:.6g}"
    if status == NAN:
        return f"NaN or infinity in the state or right-hand side near t = {t:.6g}"
    return f"integrator failed near t = {t:.6g}"
