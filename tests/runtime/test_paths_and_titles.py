"""Where the registry looks (``~`` in ``path=`` and ``SLEIGH_PATH``, its error lines), the
short description of a System, and plot titles that use it and are never cut off."""

from __future__ import annotations

import shutil
from types import SimpleNamespace

import numpy as np
import pytest

import sleigh
from sleigh import SleighError
from sleigh.core import registry

PAPER = dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25)
DIMENSIONAL = dict(m_s=1.0, I_s=1.0, d1=0.2, m_p=0.5, a=0.1, b=0.3, Omega=4.0)


@pytest.fixture
def home_gen(tmp_path, monkeypatch):
    """A copy of the shipped generated folder at ~/gen, with HOME pointed at tmp_path."""
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.delenv("SLEIGH_PATH", raising=False)
    gen = tmp_path / "gen"
    shutil.copytree(registry.shipped_folder(), gen,
                    ignore=shutil.ignore_patterns("__pycache__"))
    return gen


def test_load_expands_tilde_in_path(home_gen):
    """The README's own example, sleigh.load(name, path="~/gen")."""
    s = sleigh.load("transverse", path="~/gen", **PAPER)
    assert s.entry.folder == home_gen
    assert s.entry.folder != registry.shipped_folder()
    ref = sleigh.load("transverse", **PAPER)
    y = np.array([0.1, 0.3])
    np.testing.assert_array_equal(s.rhs(0.5, y), ref.rhs(0.5, y))
    assert registry.entries(["~/gen"])["transverse"].folder == home_gen


def test_sleigh_path_expands_tilde(home_gen, monkeypatch):
    monkeypatch.setenv("SLEIGH_PATH", "~/gen")
    assert registry.find("transverse").folder == home_gen


@pytest.mark.parametrize("where", ["argument", "environment"])
def test_folder_without_registry_names_the_folder(tmp_path, monkeypatch, where):
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.delenv("SLEIGH_PATH", raising=False)
    kw = {}
    if where == "argument":
        kw["path"] = empty
    else:
        monkeypatch.setenv("SLEIGH_PATH", str(empty))
    with pytest.raises(SleighError) as info:
        sleigh.load("transverse", **kw, **PAPER)
    msg = str(info.value)
    assert "{folder}" not in msg and "\n" not in msg
    assert msg.count(str(empty)) == 2 and "no registry.py" in msg  # the folder and the command


def test_missing_folder_is_said_to_be_missing(tmp_path):
    with pytest.raises(SleighError, match="no such folder") as info:
        sleigh.load("transverse", path=tmp_path / "nope", **PAPER)
    assert str(tmp_path / "nope") in str(info.value)


# ---------------------------------------------------------------------- descriptions
def test_description_names_parameters_as_the_paper_does():
    s = sleigh.load("transverse", **PAPER)
    assert str(s) == s.description == "transverse: α=0.5, δ=0.3, μ=0.64, J=0.25"
    assert s.describe(greek=False) == "transverse: alpha=0.5, delta=0.3, mu=0.64, J=0.25"
    assert repr(s).startswith("<sleigh.System")  # the repr stays the debugging form


def test_description_of_the_dimensional_form_and_of_a_batch():
    d = sleigh.load("transverse", form="dimensional", **DIMENSIONAL)
    assert str(d) == ("transverse (dimensional): m_s=1, I_s=1, d1=0.2, m_p=0.5, a=0.1, "
                      "b=0.3, Ω=4")
    b = sleigh.load("transverse", **dict(PAPER, alpha=np.linspace(0.1, 0.4, 7)))
    assert str(b) == "transverse: α=0.1…0.4 (7 values), δ=0.3, μ=0.64, J=0.25"


# ---------------------------------------------------------------------- plot titles
@pytest.fixture
def captured(monkeypatch):
    """The figures the plotting functions would save, kept open for inspection."""
    from sleigh.plotting import analyses

    figs = []
    monkeypatch.setattr(analyses, "save_figure", lambda fig, path: figs.append(fig))
    monkeypatch.setattr(analyses.pyplot(), "close", lambda fig=None: None)
    yield figs
    for fig in figs:
        fig.clf()


def _titles(fig):
    texts = [t for t in fig.texts if t.get_text()]
    texts += [ax.title for ax in fig.axes if ax.title.get_text()]
    return texts


def _assert_titles_fit(fig, fragment):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    width = fig.bbox.width
    texts = _titles(fig)
    assert any(fragment in t.get_text().replace("\n", " ") for t in texts), \
        [t.get_text() for t in texts]
    for t in texts:
        assert "<sleigh.System" not in t.get_text()
        box = t.get_window_extent(renderer)
        # inside the canvas, to the pixel: nothing cut off at either edge
        assert box.x0 >= -1 and box.x1 <= width + 1, (t.get_text(), box, width)


def test_lyapunov_title_wraps_a_long_description(captured):
    pytest.importorskip("matplotlib")
    from sleigh.plotting import analyses

    d = sleigh.load("transverse", form="dimensional", **DIMENSIONAL)
    r = SimpleNamespace(blocks=np.zeros((4, 3)), exponents=np.zeros(3), stderr=np.ones(3),
                        periods=40, converged=True)
    analyses.plot_lyapunov("x.png", d, r)
    (fig,) = captured
    _assert_titles_fit(fig, str(d))
    title = fig.axes[0].title.get_text()
    assert "\n" in title  # too long for one line at this width: wrapped, not cut


@pytest.mark.parametrize("system", [dict(PAPER), dict(DIMENSIONAL, form="dimensional")])
def test_simulation_and_orbit_titles_fit(captured, system):
    pytest.importorskip("matplotlib")
    from sleigh.plotting import analyses

    s = sleigh.load("transverse", **system)
    y = np.cumsum(np.full((20, 2), 0.1), axis=0)
    q = np.cumsum(np.full((20, 3), 0.1), axis=0)
    analyses.plot_simulation("x.png", s, y, q, {"periods": 3, "status": "ok"})
    orbits = SimpleNamespace(points=y[:, None, :])
    analyses.plot_orbits("x.png", s, orbits, {})
    growth = SimpleNamespace(tau=np.arange(1.0, 21.0), y=y, component=s.state[0],
                             exponent=1.0, fit_from=10.0, prefactor=0.1, interval=(0.9, 1.1),
                             converged=True)
    analyses.plot_growth("x.png", s, growth)
    assert len(captured) == 3
    for fig in captured:
        _assert_titles_fit(fig, str(s))
