"""The derivative check shared by the optimiser's tests: CasADi's gradient of the NLP's
objective and Jacobian of its constraints against central finite differences, along random
directions at a perturbed initial guess."""

from __future__ import annotations

import numpy as np
import pytest


def check_nlp_derivatives(prob, *, seed: int, directions: int = 4, h: float = 1e-6) -> None:
    import casadi as ca

    f, g, x = prob.nlp_functions()
    x0 = np.array(prob.opti.debug.value(x, prob.opti.initial())).ravel()
    df = ca.Function("df", [x], [ca.gradient(f(x), x)])
    dg = ca.Function("dg", [x], [ca.jacobian(g(x), x)])
    rng = np.random.default_rng(seed)
    x0 = x0 + 1e-3 * rng.standard_normal(x0.size) * (1 + np.abs(x0))
    grad, jac = np.array(df(x0)).ravel(), np.array(dg(x0))
    for _ in range(directions):
        d = rng.standard_normal(x0.size)
        fd_f = (float(f(x0 + h * d)) - float(f(x0 - h * d))) / (2 * h)
        fd_g = (np.array(g(x0 + h * d)) - np.array(g(x0 - h * d))).ravel() / (2 * h)
        assert fd_f == pytest.approx(grad @ d, rel=1e-6, abs=1e-7)
        np.testing.assert_allclose(fd_g, jac @ d, rtol=1e-5,
                                   atol=1e-6 * (1 + np.max(np.abs(fd_g))))
