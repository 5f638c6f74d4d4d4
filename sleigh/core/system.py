"""A derived system with its parameters bound: the object every analysis works on."""

from __future__ import annotations

import math
import re
from types import ModuleType

import numpy as np

from sleigh.core import registry
from sleigh.core.errors import ParameterError, SleighError


class System:
    """One law in one form with parameter values bound (scalars or broadcasting arrays).

    ``rhs(t, y)`` and ``jacobian(t, y)`` take ``y`` of shape ``(..., n)``; the leading axes
    broadcast against the parameters' batch shape.
    """

    def __init__(self, entry: registry.Entry, form: str, module: ModuleType, params: dict,
                 *, allow_unphysical: bool = False):
        self.entry = entry
        self.law = entry.name
        self.form = form
        self._np = module
        self._casadi = None
        self.state = tuple(module.STATE)
        self.time = module.TIME
        self.parameters = tuple(module.PARAMETERS)
        self.configuration_names = tuple(module.CONFIGURATION)
        self.values = _check_names(self.law, form, self.parameters, params)
        arrays = [np.asarray(self.values[n], dtype=float) for n in self.parameters]
        try:
            arrays = np.broadcast_arrays(*arrays) if arrays else []
        except ValueError:
            shapes = ", ".join(f"{n}{np.shape(self.values[n])}" for n in self.parameters)
            raise ParameterError(f"parameters of {self.law}: shapes do not broadcast: {shapes}") from None
        shape = arrays[0].shape if arrays else ()
        self.p = np.stack(arrays, axis=-1) if arrays else np.zeros(shape + (0,))
        self.batch_shape = shape
        for n, a in zip(self.parameters, arrays, strict=True):
            if not np.all(np.isfinite(a)):
                raise ParameterError(f"parameter {n} of {self.law}: expected a finite number, got {self.values[n]!r}")
        self.allow_unphysical = allow_unphysical
        if not allow_unphysical:
            _check_region(self.law, form, module, self.p, self.parameters)

    @property
    def dimension(self) -> int:
        return len(self.state)

    def __repr__(self) -> str:
        vals = ", ".join(f"{n}={_fmt(self.values[n])}" for n in self.parameters)
        return f"<sleigh.System {self.law} ({self.form}) {vals}>"

    def __str__(self) -> str:
        return self.description

    @property
    def description(self) -> str:
        """A short readable description for titles and summaries: the law, the form where it
        is not the dimensionless one, and the parameters with their values, named as the
        paper names them, e.g. ``transverse: α=0.5, δ=0.3, μ=0.64, J=0.25``."""
        return self.describe()

    def describe(self, *, greek: bool = True) -> str:
        """:attr:`description`; ``greek=False`` keeps the parameter names as the law file
        spells them (``alpha=0.5``), for plain-ASCII output."""
        name = (lambda n: n) if not greek else greek_name
        vals = ", ".join(f"{name(n)}={_short(self.values[n])}" for n in self.parameters)
        form = "" if self.form == "dimensionless" else f" ({self.form})"
        return f"{self.law}{form}: {vals}" if vals else f"{self.law}{form}"

    # the generated functions with the parameters bound
    def rhs(self, t, y):
        return self._np.rhs(t, y, self.p)

    def jacobian(self, t, y):
        return self._np.jacobian(t, y, self.p)

    def velocities(self, t, y):
        return self._np.velocities(t, y, self.p)

    def divergence(self, t, y):
        return self._np.divergence(t, y, self.p)

    def configuration(self, t, y, q):
        if not hasattr(self._np, "configuration"):
            raise SleighError(f"{self.law} ({self.form}) has no configuration equations")
        return self._np.configuration(t, y, q, self.p)

    @property
    def period(self):
        """The excitation period in this form's time (a float, an array for batched
        parameters, or None for an autonomous law)."""
        per = self._np.period(self.p)
        if per is None:
            return None
        per = np.asarray(per, dtype=float)
        return float(per) if per.ndim == 0 else per

    @property
    def functions(self) -> ModuleType:
        """The generated numpy module of this law and form: ``rhs``, ``jacobian``, ... as
        functions of ``(t, y, p)`` with an explicit parameter array (rows may carry their own
        parameters), and its constants ``STATE``, ``PARAMETERS``, ..."""
        return self._np

    @property
    def casadi(self) -> ModuleType:
        """The generated CasADi module of this law and form (functions of (t, y, p))."""
        if self._casadi is None:
            self._casadi = self.entry.module(self.form, "casadi")
        return self._casadi

    def with_parameters(self, **changes) -> System:
        values = dict(self.values, **changes)
        return System(self.entry, self.form, self._np, values,
                      allow_unphysical=self.allow_unphysical)


def _fmt(v) -> str:
    a = np.asarray(v)
    return f"{float(a):g}" if a.ndim == 0 else f"array{a.shape}"


def _short(v) -> str:
    """A value for :meth:`System.describe`: ``0.64``; a batch as its range and size."""
    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        return f"{float(a):.4g}"
    lo, hi = float(a.min()), float(a.max())
    if lo == hi:
        return f"{lo:.4g} ({a.size} values)"
    return f"{lo:.4g}…{hi:.4g} ({a.size} values)"


#: Greek letters for parameter names spelled out in a law file (alpha -> α, Omega -> Ω).
_GREEK = {
    "alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "epsilon": "ε", "zeta": "ζ",
    "eta": "η", "theta": "θ", "kappa": "κ", "lambda": "λ", "mu": "μ", "nu": "ν", "xi": "ξ",
    "rho": "ρ", "sigma": "σ", "tau": "τ", "phi": "φ", "chi": "χ", "psi": "ψ", "omega": "ω",
    "Gamma": "Γ", "Delta": "Δ", "Theta": "Θ", "Lambda": "Λ", "Xi": "Ξ", "Sigma": "Σ",
    "Phi": "Φ", "Psi": "Ψ", "Omega": "Ω",
}


def greek_name(name: str) -> str:
    """A parameter or time name with its Greek head spelled as a letter: ``alpha`` -> α,
    ``Omega_0`` -> Ω_0; other names unchanged."""
    head, sep, tail = name.partition("_")
    return _GREEK.get(head, head) + sep + tail


def _check_names(law, form, names, params) -> dict:
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(unknown)} for {law} ({form} form); "
            f"expected: {', '.join(names)}")
    missing = [n for n in names if n not in params]
    if missing:
        raise ParameterError(
            f"missing parameter(s) {', '.join(missing)} for {law} ({form} form); "
            f"give {', '.join(f'{n}=...' for n in missing)}")
    out = {}
    for n in names:
        v = params[n]
        try:
            a = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter {n} of {law}: expected a number, got {v!r}") from None
        if isinstance(v, bool):
            raise ParameterError(f"parameter {n} of {law}: expected a number, got {v!r}")
        out[n] = v if a.ndim else float(a)
    return out


def region_conditions(module, p) -> tuple[np.ndarray, np.ndarray]:
    """The generated region functions of ``module`` at the parameter rows ``p`` and whether
    each condition holds (``> 0``, or ``>= 0`` where ``REGION`` says not strict; an
    undefined or infinite value does not: ``1/mu`` at ``mu = 0`` is inf, not a positive
    number): two arrays of shape ``p.shape[:-1] + (conditions,)``."""
    with np.errstate(invalid="ignore", divide="ignore"):
        vals = np.asarray(module.region(p), dtype=float)
        strict = np.array([s for _t, s, _o in module.REGION], dtype=bool)
        ok = np.isfinite(vals) & np.where(strict, vals > 0, vals >= 0)
    return vals, ok


def _check_region(law, form, module, p, names) -> None:
    vals, ok = region_conditions(module, p)
    for j, (text, _strict, origin) in enumerate(module.REGION):
        v, bad = vals[..., j], ~ok[..., j]
        if np.any(bad):
            involved = [n for n in names if re.search(rf"(?<![\w]){re.escape(n)}(?![\w])", text)]
            where = ""
            if p.ndim > 1:
                where = f" at batch index {tuple(int(i) for i in np.argwhere(bad)[0])}"
            value = v[bad].flat[0]
            got = (value if math.isfinite(value) else
                   f"{value} (not a finite number)" if math.isinf(value) else
                   "undefined")
            raise ParameterError(
                f"parameter(s) {', '.join(involved)} of {law} outside the physical region"
                f"{where}: need {text} ({origin}), got {got}"
                "; pass allow_unphysical=True (CLI: --allow-unphysical) to go on")


def load(law: str, *, form: str | None = None, path=None, allow_unphysical: bool = False,
         **params) -> System:
    """A generated law with its parameters bound.

    ``form`` is ``"dimensionless"`` (the default where the law has one) or ``"dimensional"``.
    ``path`` names extra folders written by ``sleigh generate --out`` (SLEIGH_PATH too).
    """
    entry = registry.find(law, path)
    if form is None:
        form = "dimensionless" if "dimensionless" in entry.forms else "dimensional"
    if form not in entry.forms:
        raise SleighError(f"law {law!r} has no {form} form (it has: {', '.join(entry.forms)})")
    return System(entry, form, entry.module(form), params, allow_unphysical=allow_unphysical)
