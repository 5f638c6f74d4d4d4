"""The paper's figures that the runtime can redraw, by the label the paper gives them.

    from sleigh.figures import make_figure
    fig = make_figure("fig22", periods=200)     # a matplotlib Figure
    fig.savefig("fig22.png")

Parameters and initial conditions come from the captions (overridable with ``params``);
``periods`` sets the length of the contact-point runs, ``points`` the number of ``Z1^-``
values of the scattering figures.
"""

from __future__ import annotations

from . import contact, scattering
from .errors import SleighError

#: name -> (function, what it shows, caption parameters, size argument)
FIGURES = {
    "fig20": (contact.fig20, "contact-point paths for alpha = delta = 0: Omega_0 irrational, "
              "even, rational, odd", contact.FIG20, "periods"),
    "fig07": (contact.fig07, "contact-point paths for alpha = 1/3, delta = 0 (acceleration)",
              contact.FIG07, "periods"),
    "fig25": (contact.fig25, "sqrt(X^2 + Y^2) against tau for alpha = 1/3, delta = 0",
              contact.FIG07, "periods"),
    "fig50": (contact.fig50, "a chaotic and a quasi-periodic orbit and their contact paths",
              contact.FIG50, "periods"),
    "fig22": (contact.fig22, "strange attractor and the diffusive contact path",
              contact.FIG22, "periods"),
    "fig55": (contact.fig55, "approach to a stable fixed point of the map and its drift",
              contact.FIG55, "periods"),
    "fig16": (scattering.fig16, "scattering map Z1^+(Z1^-) for tau0 = 0 and pi/5",
              scattering.SCATT, "points"),
    "Scatt": (scattering.fig_scatt, "deviation Delta Z(Z1^-) of the scattering map",
              scattering.SCATT, "points"),
}


def make_figure(name: str, *, periods: int | None = None, points: int | None = None,
                params: dict | None = None, progress=None):
    """Draw the figure ``name`` (a key of :data:`FIGURES`) and return it."""
    if name not in FIGURES:
        raise SleighError(f"figure {name!r}: expected one of {', '.join(FIGURES)}")
    func, _what, _params, size = FIGURES[name]
    kw = {"params": params, "progress": progress}
    if size == "periods" and periods is not None:
        kw["periods"] = periods
    if size == "points" and points is not None:
        kw["points"] = points
    return func(**kw)
