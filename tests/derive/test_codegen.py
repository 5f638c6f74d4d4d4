"""Generated code: numpy, CasADi and sympy's lambdify of the derivation agree; the Jacobian
agrees with finite differences; batches broadcast; regeneration is byte-identical."""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import sleigh
from derive import pipeline
from sleigh.core import registry

from ..conftest import FRESH_DERIVE, FRESH_RENDER_LAW, SHIPPED

FORMS = [(name, form) for name in SHIPPED for form in registry.find(name).forms]
REPO = Path(__file__).resolve().parents[2]


def _system(models, name, form):
    return models(name).form(form)


def _points(system, rng, n=5):
    """Random (t, y, q, p) with parameters near 1 (positive where assumed)."""
    t = rng.uniform(-3, 3, n)
    y = rng.uniform(-1.5, 1.5, (n, len(system.state)))
    q = rng.uniform(-3, 3, (n, 3))
    p = np.empty((n, len(system.parameters)))
    for j, s in enumerate(system.parameters):
        v = rng.uniform(0.2, 0.6, n)
        p[:, j] = v if (s.is_positive or rng.random() < 0.5) else -v
    if system.form == "dimensional":   # keep the inertia about the centre of mass positive
        for j, s in enumerate(system.parameters):
            if str(s) == "I_s":
                p[:, j] += 5.0
    return t, y, q, p


def _lambdified(system, exprs):
    args = [system.time, list(system.state), list(system.parameters)]
    phi = system.configuration_state[0] if system.configuration_state else sp.Symbol("phi")
    return sp.lambdify([*args, phi], exprs, modules="mpmath")


def _reference(system, exprs, t, y, q, p):
    f = _lambdified(system, exprs)
    out = []
    for i in range(len(t)):
        vals = f(t[i], list(y[i]), list(p[i]), q[i, 0])
        out.append([float(v) for v in np.ravel(np.array(vals, dtype=object))])
    return np.array(out)


@pytest.mark.parametrize("name,form", FORMS)
def test_numpy_casadi_and_lambdify_agree(models, name, form):
    sym = _system(models, name, form)
    entry = registry.find(name)
    npm, cam = entry.module(form, "numpy"), entry.module(form, "casadi")
    rng = np.random.default_rng(zlib.crc32(f"{name}:{form}".encode()))  # the same points every run
    t, y, q, p = _points(sym, rng)
    checks = [("rhs", list(sym.rhs), npm.rhs(t, y, p)),
              ("jacobian", list(sym.jacobian()), npm.jacobian(t, y, p).reshape(len(t), -1)),
              ("divergence", [sym.divergence], npm.divergence(t, y, p).reshape(len(t), 1))]
    if sym.configuration:
        checks.append(("configuration", list(sym.configuration), npm.configuration(t, y, q, p)))
    for fname, exprs, got in checks:
        want = _reference(sym, exprs, t, y, q, p)
        scale = np.maximum(np.abs(want), 1.0)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * scale.max(), err_msg=fname)
        fun = getattr(cam, fname)()
        for i in range(len(t)):
            args = (t[i], y[i], q[i], p[i]) if fname == "configuration" else (t[i], y[i], p[i])
            ca = np.array(fun(*args)).ravel()
            np.testing.assert_allclose(ca, want[i], rtol=1e-12, atol=1e-12 * scale.max(),
                                       err_msg=f"casadi {fname}")


@pytest.mark.parametrize("name,form", FORMS)
def test_jacobian_matches_finite_differences(models, name, form):
    sym = _system(models, name, form)
    npm = registry.find(name).module(form)
    rng = np.random.default_rng(7)
    t, y, _, p = _points(sym, rng, n=3)
    J = npm.jacobian(t, y, p)
    h = 1e-6
    for j in range(len(sym.state)):
        e = np.zeros(len(sym.state))
        e[j] = h
        fd = (npm.rhs(t, y + e, p) - npm.rhs(t, y - e, p)) / (2 * h)
        np.testing.assert_allclose(J[..., :, j], fd, rtol=1e-6, atol=1e-7)


def test_batches_broadcast():
    s = sleigh.load("transverse", alpha=np.array([0.3, 0.4, 0.5])[:, None], delta=0.3,
                    mu=0.64, J=0.25)
    y = np.stack([np.linspace(-1, 1, 4), np.linspace(0.1, 0.4, 4)], axis=-1)   # (4, 2)
    out = s.rhs(0.7, y)
    assert out.shape == (3, 4, 2)
    jac = s.jacobian(np.linspace(0, 1, 4), y)
    assert jac.shape == (3, 4, 2, 2)
    assert s.divergence(0.7, y).shape == (3, 4)
    for i, a in enumerate([0.3, 0.4, 0.5]):
        one = sleigh.load("transverse", alpha=a, delta=0.3, mu=0.64, J=0.25)
        for k in range(4):
            np.testing.assert_array_equal(out[i, k], one.rhs(0.7, y[k]))
            np.testing.assert_array_equal(jac[i, k], one.jacobian(np.linspace(0, 1, 4)[k], y[k]))
    assert s.period.shape == (3, 1)


def test_generated_is_up_to_date_and_regeneration_is_byte_identical(regenerated):
    # check() regenerates every law in memory: the renderings are the session's (conftest)
    assert pipeline.check() == [], "generated/ is stale: run make generate"
    # a second derivation and rendering from scratch, byte for byte the session's
    # (with the search result stored in generated/, as the regeneration renders it)
    from derive.search import store as search_store

    law = pipeline.load_law("transverse")
    stored = search_store.read(pipeline.GENERATED_DIR, law.name)
    a, _ = FRESH_RENDER_LAW(law, FRESH_DERIVE(law), stored_search=stored)
    b, _ = pipeline.render_law(law, stored_search=stored)
    assert a == b
    assert {rel: data for rel, data in regenerated.items() if rel.startswith("transverse/")} == a


def test_regeneration_does_not_depend_on_the_hash_seed(hash_seed_generation):
    """sympy orders some sets by hash, and its integers are gmpy2's when gmpy2 is installed:
    generate in a fresh process with another seed and sympy's pure-Python integers
    (`sleigh generate transverse --out DIR`, PYTHONHASHSEED=12345, SYMPY_GROUND_TYPES=python;
    started by conftest as soon as this test is collected, so that it runs beside the other
    tests)."""
    rc, err, out = hash_seed_generation
    assert rc == 0, err
    for rel in ("transverse/dimensionless_numpy.py", "transverse/dimensional_casadi.py"):
        assert (out / rel).read_bytes() == (REPO / "generated" / rel).read_bytes()


def test_header_states_inputs_and_orders():
    text = (REPO / "generated/transverse/dimensionless_numpy.py").read_text()
    head = text.split('"""')[1]
    assert "Generated by `sleigh generate` from derive/laws/transverse.toml" in head
    assert f"sympy: {sp.__version__}" in head
    assert "state order: Z1, Z2" in head
    assert "parameter order: alpha, delta, mu, J" in head
    assert "inputs sha256: " in head
    law = pipeline.load_law("transverse")
    assert pipeline.inputs_digest(law) in head


def test_stale_generated_folder_is_reported(tmp_path, regenerated):
    """A folder written as generate writes it, then one file edited, one missing and one
    stray: check() reports each (it regenerates every law: the session's renderings)."""
    folder = tmp_path / "gen"
    files = {rel: data for rel, data in regenerated.items()
             if rel != "transverse/dimensionless_numpy.py"}
    pipeline.write_files(folder, files, prune=True)
    assert (folder / "classic/dimensional_numpy.py").read_bytes() == files[
        "classic/dimensional_numpy.py"]
    target = folder / "classic/dimensional_numpy.py"
    target.write_text(target.read_text().replace("numpy.stack", "numpy.hstack"))
    (folder / "stray.py").write_text("")
    problems = pipeline.check(folder)
    joined = "\n".join(problems)
    assert "classic/dimensional_numpy.py (committed)" in joined
    assert "stray.py: not generated" in joined
    assert "transverse/dimensionless_numpy.py: missing" in joined


def test_generated_code_grows_linearly_with_points(models):
    """bytes of the generated rhs module: 1 -> 2 points adds about as much as 2 -> 3."""
    sizes = []
    for n in (1, 2, 3):
        law = _n_point_law(n)
        files, _ = pipeline.render_law(law)
        sizes.append(sum(len(v) for v in files.values()))
    d1, d2 = sizes[1] - sizes[0], sizes[2] - sizes[1]
    assert d2 < 1.5 * d1


def _n_point_law(n):
    import tempfile

    lines = ['[law]', f'name = "n{n}"', 'summary = "n points"', 'period = "2*pi/Omega"',
             '[parameters]', 'm_s = { positive = true }', 'I_s = { positive = true }',
             'd1 = { real = true }', 'd2 = { real = true }', 'Omega = { positive = true }']
    for i in range(n):
        lines += [f"m_{i} = {{ positive = true }}", f"a_{i} = {{ real = true }}",
                  f"b_{i} = {{ real = true }}"]
    for i in range(n):
        lines += ["[[points]]", f'mass = "m_{i}"',
                  f'rho = ["a_{i} + b_{i}*cos({i + 1}*Omega*t)", "b_{i}*sin(Omega*t)"]']
    d = Path(tempfile.mkdtemp())
    (d / f"n{n}.toml").write_text("\n".join(lines) + "\n")
    return pipeline.load_law(d / f"n{n}.toml")
