"""The figure of the reproduction's item ``asymptotics`` (sleigh/paper/asymptotics.py;
docs/asymptotics.md)."""

from __future__ import annotations

from sleigh.plotting.base import pyplot


def reproduction_figure(sides: list, fast: dict, phys: dict, a_as: float, a_33: float):
    """(a) Z1 from large speed at alpha just below and above the derived threshold and
    eq33's (fig55's mu, delta, J); (b) Z1**3 against tau for the runs of the growth law and
    the derived (Z1(0)**3 + 3 c tau). Returns the Figure."""
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.6))
    for x in sides:
        which = "derived threshold" if x["near"] == "derived" else "eq33"
        ax1.plot(x["tau"], x["z"], label=f"alpha = {x['alpha']:.4f} (near {which})",
                 ls="-" if x["near"] == "derived" else "--")
    ax1.set_xlabel("tau")
    ax1.set_ylabel("Z1 (period samples)")
    ax1.set_title(f"(a) from large Z1: derived threshold {a_as:.5f}, eq33 {a_33:.5f}",
                  fontsize=10)
    ax1.legend(fontsize=8)
    for r, tag in ((fast, "alpha=2, mu=0.3"), (phys, "alpha=1.4, mu=0.1")):
        ax2.plot(r["tau"], r["z"] ** 3, label=f"{tag}: run")
        ax2.plot(r["tau"], r["pred"] ** 3, ls=":", color="k",
                 label=f"{tag}: derived Z1(0)^3 + 3c tau, c = {r['c']:.4g}")
    ax2.set_xlabel("tau")
    ax2.set_ylabel("Z1^3")
    ax2.set_title("(b) the derived growth law |Z1|^3 = |Z1(0)|^3 + 3 c tau", fontsize=10)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    return fig


__all__ = ["reproduction_figure"]
