"""The reserved names of every law, one sympy Symbol each (docs/laws.md): time t, the
momenta P and M, the platform velocities v1 v2 omega, the configuration x y phi, and the
mass-geometry functions m c1 c2 I k."""

from __future__ import annotations

import sympy as sp

# Reserved names, one sympy Symbol each, shared by every law.
t = sp.Symbol("t", real=True)
P, M = sp.symbols("P M", real=True)
v1, v2, omega = sp.symbols("v1 v2 omega", real=True)
x, y, phi = sp.symbols("x y phi", real=True)
m = sp.Symbol("m", positive=True)
c1, c2, k = sp.symbols("c1 c2 k", real=True)
I = sp.Symbol("I", positive=True)

RESERVED = {
    "t": t, "m": m, "c1": c1, "c2": c2, "I": I, "k": k, "P": P, "M": M,
    "v1": v1, "omega": omega, "x": x, "y": y, "phi": phi,
}
