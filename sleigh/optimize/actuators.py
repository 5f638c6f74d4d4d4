"""What the optimiser asks of the actuators: limits on the platform's velocities and on the
prescribed motions, and the actuator effort, all read from the generated ``velocities`` and
``actuators`` functions (``ACTUATORS`` names their outputs ``<part>.<quantity>``,
derive.mechanics.equations.actuators; docs/optimize.md).

A limit is ``{name: bound}``:

* ``v1``, ``omega``: ``|v1|``, ``|omega|`` of the platform;
* ``<part>.speed``, ``<part>.acceleration``: ``|rho'|``, ``|rho''|`` of a point (or of a
  rotor's or body's centre of mass) relative to the platform;
* ``<part>.angle``, ``<part>.rate``: ``|angle|``, ``|angle'|`` of a rotor or body relative to
  the platform;
* ``<part>.torque``: ``|inertia (omega' + angle'')|``, the torque a rotor's motor exerts.

The effort of a motion is ``integral of sum_parts (m |rho''|^2 + J angle''^2) dt``: the
squared drive force over the mass plus the squared drive torque over the moment of inertia,
one unit (kg m^2 / s^3) for points and rotors alike.
"""

from __future__ import annotations

import math

import numpy as np

from sleigh.core.errors import ParameterError

#: limit quantity -> (the ACTUATORS columns it reads, is it the norm of a vector)
QUANTITIES = {
    "speed": (("drho1", "drho2"), True),
    "acceleration": (("ddrho1", "ddrho2"), True),
    "angle": (("angle",), False),
    "rate": (("rate",), False),
    "torque": (("torque",), False),
}
VELOCITIES = ("v1", "omega")


def columns(system) -> dict[str, int]:
    """``<part>.<quantity>`` -> column of the generated ``actuators`` output."""
    return {n: i for i, n in enumerate(getattr(system.casadi, "ACTUATORS", ()))}


def parts(system) -> list[str]:
    """The law's moving parts (points, rotors, bodies), in the generated order."""
    out = []
    for name in columns(system):
        part = name.split(".")[0]
        if part not in out:
            out.append(part)
    return out


def available(system) -> list[str]:
    """Every limit name this law and form offers."""
    col = columns(system)
    out = list(VELOCITIES)
    for part in parts(system):
        for q, (cols, _) in QUANTITIES.items():
            if all(f"{part}.{c}" in col for c in cols):
                out.append(f"{part}.{q}")
    return out


def check_limits(system, limits) -> dict[str, float]:
    """``limits`` checked against what the generated code offers: positive finite bounds."""
    names = available(system)
    out = {}
    for key, value in (limits or {}).items():
        if key not in names:
            hint = "" if columns(system) else (
                f" (the {system.form} form generates no actuators: use the dimensional form)"
                if system.form != "dimensional" else " (the law has no moving parts)")
            raise ParameterError(f"limits {key}: expected one of {', '.join(names)}{hint}")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"limits {key}: expected a number, got {value!r}") from None
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"limits {key}: expected a positive number, got {value!r}")
        out[key] = v
    return out


def _quantity(key, vel, act, col):
    """(value, is_norm_squared) of one limit from the velocity and actuator vectors."""
    if key in VELOCITIES:
        return vel[VELOCITIES.index(key)], False
    part, q = key.split(".")
    cols, norm = QUANTITIES[q]
    vals = [act[col[f"{part}.{c}"]] for c in cols]
    if norm:
        return sum(v * v for v in vals), True
    return vals[0], False


def limit_function(system, limits):
    """``(f, lower, upper)``: the CasADi function ``f(t, y, p)`` of the limited quantities
    and their bounds (squared norms below the squared limit; signed values within ±limit)."""
    import casadi as ca

    mod = system.casadi
    t, y = ca.SX.sym("t"), ca.SX.sym("y", system.dimension)
    p = ca.SX.sym("p", len(system.parameters))
    vel = mod.velocities()(t, y, p)
    col = columns(system)
    act = mod.actuators()(t, y, p) if col else None
    rows, lo, hi = [], [], []
    for key, bound in limits.items():
        v, norm = _quantity(key, vel, act, col)
        rows.append(v)
        lo.append(-np.inf if norm else -bound)
        hi.append(bound**2 if norm else bound)
    return ca.Function("limits", [t, y, p], [ca.vertcat(*rows)]), np.array(lo), np.array(hi)


def largest(system, limits, t, y, p=None) -> dict[str, float]:
    """The largest value of each limited quantity (``|.|``) along a run ``(t, y)`` of the
    numpy modules (the re-simulation's check of the limits)."""
    p = system.p if p is None else p
    fns = system.functions
    vel = np.asarray(fns.velocities(t, y, p))
    col = columns(system)
    act = np.asarray(fns.actuators(t, y, p)) if col else None
    out = {}
    for key in limits:
        v, norm = _quantity(key, np.moveaxis(vel, -1, 0),
                            None if act is None else np.moveaxis(act, -1, 0), col)
        v = np.sqrt(v) if norm else np.abs(v)
        out[key] = float(np.max(v))
    return out


def effort_function(system):
    """CasADi ``e(t, y, p)``: the effort rate ``sum (m |rho''|^2 + J angle''^2)``; raises
    ParameterError for a form without actuators."""
    import casadi as ca

    col = columns(system)
    if not col:
        why = (f"the {system.form} form generates no actuators; use --form dimensional"
               if system.form != "dimensional" else "it has no moving points, rotors or bodies")
        raise ParameterError(f"{system.law}: no actuator effort to minimise: {why}")
    mod = system.casadi
    t, y = ca.SX.sym("t"), ca.SX.sym("y", system.dimension)
    p = ca.SX.sym("p", len(system.parameters))
    a = mod.actuators()(t, y, p)
    e = 0
    for part in parts(system):
        m = a[col[f"{part}.mass"]]
        e += m * (a[col[f"{part}.ddrho1"]] ** 2 + a[col[f"{part}.ddrho2"]] ** 2)
        if f"{part}.angular_acceleration" in col:
            e += a[col[f"{part}.inertia"]] * a[col[f"{part}.angular_acceleration"]] ** 2
    return ca.Function("effort", [t, y, p], [e])


def placement(system):
    """CasADi ``r(p)``: the positions and angles of every part at t = 0 (a piecewise gait
    keeps them continuous where the parameters change, :mod:`sleigh.optimize.steer`)."""
    import casadi as ca

    col = columns(system)
    mod = system.casadi
    y = ca.SX.zeros(system.dimension)
    p = ca.SX.sym("p", len(system.parameters))
    a = mod.actuators()(0.0, y, p)
    rows = [a[i] for name, i in col.items()
            if name.split(".")[1] in ("rho1", "rho2", "angle")]
    return ca.Function("placement", [p], [ca.vertcat(*rows) if rows else ca.SX.zeros(0)])


__all__ = ["available", "check_limits", "effort_function", "largest", "limit_function",
           "placement"]
