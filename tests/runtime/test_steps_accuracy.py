"""The steps per period chosen for a Lyapunov spectrum meet the one-period map promise
(1e-9 in the norm max(1, |y|), sleigh.tangent.accuracy) on the ensemble passed, and the
vectorised statistics of lyapunov_spectrum give the numbers of a per-trajectory loop."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import sleigh
from sleigh.analysis import lyapunov as ly
from sleigh.analysis.lyapunov import lyapunov_spectrum
from sleigh.analysis.stats import drift_test
from sleigh.integrate import BLOWUP, NAN, OK
from sleigh.tangent import accuracy, compiled, period_map

HAVE_COMPILED = compiled.unavailable_reason() is None
BACKEND = "compiled" if HAVE_COMPILED else "numpy"
PAPER = {"fig22": (dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25), (0.0, 0.3)),
         "fig50": (dict(alpha=0.5, delta=0.3, mu=0.25, J=0.25), (0.0, 0.4)),
         "fig55": (dict(alpha=0.95, delta=0.3, mu=0.1, J=0.25), (0.0, 1.0)),
         "fig07": (dict(alpha=1 / 3, delta=0.0, J=1 / 16, mu=1 / 4), (0.0, 0.5)),
         "scatt": (dict(alpha=0.0, delta=0.3, mu=0.6, J=0.7), (-2.0, 0.1))}


def random_ensemble(n, seed=3):
    rng = np.random.default_rng(seed)
    return sleigh.load("transverse", alpha=rng.uniform(0, 0.8, n), delta=0.3,
                       mu=rng.uniform(0.05, 0.95, n), J=0.25, allow_unphysical=True)


def true_errors(system, y, steps, p=None):
    """The one-period map error of ``steps`` steps at each state against 4x the steps
    (whose own error is 4**8 = 65536 times smaller), in the norm max(1, |y|)."""
    y = np.atleast_2d(y)
    N = y.shape[0]
    p = np.broadcast_to(system.p, (N, system.p.shape[-1])) if p is None else p
    p = np.ascontiguousarray(p, dtype=float)
    out = []
    for k in (steps, 4 * steps):
        pm = period_map(system, steps=k, backend=BACKEND)
        Q = np.broadcast_to(np.eye(pm.m), (N, pm.m, pm.m)).copy()
        out.append(pm.advance(y, Q, np.zeros(N), p, np.full(N, 2 * np.pi / k), 1, 1e8,
                              block=-1)[0])
    a, b = out
    return np.max(np.abs(a - b), axis=-1) / np.maximum(1.0, np.max(np.abs(b), axis=-1))


def test_auto_steps_meet_the_promise_on_a_random_ensemble():
    """mu ~ U[0.05, 0.95], alpha ~ U[0, 0.8] from (5, 0): the steps chosen keep the map error
    of every member below 1e-9 at its start and at the end of the run (a reference at 4x
    the steps); a coarser explicit setting misses it, and the estimator flags it with a
    warning."""
    N = 400 if HAVE_COMPILED else 40
    s = random_ensemble(N)
    p = s.p.reshape(N, -1)
    y0 = np.array([5.0, 0.0])
    r = lyapunov_spectrum(s, y0, periods=4, transient=12, backend=BACKEND)
    assert r.steps.source == "auto" and r.steps.meets
    assert r.steps_per_period == r.steps.steps in accuracy.LADDER
    assert r.map_error * accuracy.SAFETY <= accuracy.MAP_ERROR
    ok = r.status == OK
    assert ok.all()
    # every member at its start and at its end
    states = np.concatenate([np.broadcast_to(y0, (N, 2)), r.y_final])
    pp = np.concatenate([p, p])
    e = true_errors(s, states, r.steps_per_period, pp)
    assert e.max() <= accuracy.MAP_ERROR, e.max()
    d = r.to_dict()["steps_choice"]
    assert d["source"] == "auto" and d["steps"] == r.steps_per_period
    # coarser: 32 steps miss the promise on this ensemble, and the estimator says so
    assert true_errors(s, states, 32, pp).max() > accuracy.MAP_ERROR
    with pytest.warns(RuntimeWarning, match="steps_per_period: 32 RK8 steps per period"):
        c = lyapunov_spectrum(s, y0, periods=4, transient=12, backend=BACKEND,
                              steps_per_period=32)
    assert c.steps_per_period == 32 and c.steps.source == "given" and not c.steps.meets
    assert c.map_error * accuracy.SAFETY > accuracy.MAP_ERROR


@pytest.mark.parametrize("name", sorted(PAPER))
def test_auto_steps_meet_the_promise_on_the_paper_sets(name):
    """Each parameter set of the paper from its initial point: the map error at the chosen
    steps, at the states of 16 periods after the run (4x-steps reference), is within the
    promise."""
    params, y0 = PAPER[name]
    s = sleigh.load("transverse", **params)
    r = lyapunov_spectrum(s, y0, periods=10, transient=40, backend=BACKEND)
    assert r.steps.meets, r.steps.line()
    pm = period_map(s, steps=r.steps_per_period, backend=BACKEND)
    yf = np.asarray(r.y_final)[None, :]
    out = pm.advance(yf, np.eye(2)[None].copy(), np.zeros(1), s.p.reshape(1, -1),
                     np.full(1, 2 * np.pi / r.steps_per_period), 16, 1e8, block=1, trace=True)
    states = np.concatenate([yf, out[5][0]])
    e = true_errors(s, states, r.steps_per_period)
    assert e.max() <= accuracy.MAP_ERROR, (name, e.max(), r.steps.line())


@pytest.mark.parametrize("follow", [20, 32])
def test_pilot_maps_are_those_of_a_call_of_one_period(follow, monkeypatch):
    """Every map the pilot makes has the bits a call of one period from each pilot state
    gives: those of PILOT_STEPS steps it reads off its trace (the next traced state; at
    follow = KMAX too, its last state being the trace's last but one), and the others, made
    by restarts that share one time/parameter table for all the states of a trajectory."""
    N = 100
    s = random_ensemble(N)
    maps = {}

    def make_map(k):
        if k not in maps:
            maps[k] = period_map(s, steps=k, backend=BACKEND)
        return maps[k]

    seen = {}
    real = accuracy.map_errors

    def spy(make_map_, Y, P, PER, T0, steps, blowup, cache, *rest):
        if accuracy.PILOT_STEPS in cache and "img" not in seen:
            seen.update(img=cache[accuracy.PILOT_STEPS].copy())
        seen.update(at=(Y, P, PER, T0), cache=cache)
        return real(make_map_, Y, P, PER, T0, steps, blowup, cache, *rest)

    monkeypatch.setattr(accuracy, "map_errors", spy)
    y = np.tile([5.0, 0.0], (N, 1))
    accuracy.choose_steps(make_map, y, np.ascontiguousarray(s.p.reshape(N, -1)),
                          np.full(N, 2 * np.pi), np.zeros(N), blowup=1e8, follow=follow)
    Y, P, PER, T0 = seen["at"]
    assert len(Y) > 4 * accuracy.PILOT_TRAJECTORIES and len(seen["cache"]) >= 2
    for k, mapped in seen["cache"].items():
        fresh = accuracy.one_period(make_map, k, Y, P, PER, T0, 1e8)
        assert np.isfinite(fresh).all()
        np.testing.assert_array_equal(mapped, fresh, err_msg=f"{k} steps")
    np.testing.assert_array_equal(seen["img"], seen["cache"][accuracy.PILOT_STEPS])


@pytest.mark.parametrize("backend", sorted({"numpy", BACKEND}))
def test_restarts_are_calls_of_one_period(backend):
    """A map's restarts give, state by state, the bits of a call of one period (NaN where it
    fails: not finite, or beyond the blow-up bound), on an ensemble whose size is no
    multiple of a block of lanes (the compiled map: one table per block for all states)."""
    N, R = 37, 9
    s = random_ensemble(N, seed=3)
    pm = period_map(s, steps=40, backend=backend)
    rng = np.random.default_rng(2)
    starts = np.c_[rng.uniform(-2, 5, N * R), rng.uniform(-1, 1, N * R)].reshape(N, R, 2)
    starts[3, 4] = np.nan
    starts[5, 2, 0] = 1e9
    p = np.ascontiguousarray(s.p.reshape(N, -1))
    t0, h = rng.uniform(0, 1, N), np.full(N, 2 * np.pi / 40)
    got = pm.restarts(starts, t0, p, h, 1e8)
    assert np.isnan(got[3, 4]).all() and np.isnan(got[5, 2]).all()
    assert np.isfinite(np.delete(got.reshape(N * R, 2), [3 * R + 4, 5 * R + 2], 0)).all()
    for r in range(R):
        out = pm.advance(starts[:, r].copy(), np.broadcast_to(np.eye(2), (N, 2, 2)).copy(),
                         t0, p, h, 1, 1e8, block=-1)
        want = np.where((out[4] < 0)[:, None], out[0], np.nan)
        np.testing.assert_array_equal(got[:, r], want)
    if backend == "compiled":
        with pytest.raises(sleigh.SleighError, match="restarts per call"):
            pm.restarts(np.zeros((2, 33, 2)), t0[:2], p[:2], h[:2], 1e8)


def test_estimator_follows_the_error():
    """The step-doubling estimate at k steps tracks the error against 4x the steps (order
    8: both fall by about 2**8 from k to 2k), and a setting it flags truly misses."""
    N = 64
    s = random_ensemble(N, seed=5)
    p = np.ascontiguousarray(s.p.reshape(N, -1))
    rng = np.random.default_rng(0)
    y = np.c_[rng.uniform(-1.5, 1.0, N), rng.uniform(-0.5, 0.5, N)]
    per, t0 = np.full(N, 2 * np.pi), np.zeros(N)

    def make_map(k):
        return period_map(s, steps=k, backend=BACKEND)

    for k in (24, 48):
        est = accuracy.map_errors(make_map, y, p, per, t0, k, 1e8, {})
        true = true_errors(s, y, k, p)
        big = true > 1e-12  # above the rounding of the reference
        ratio = est[big] / true[big]
        assert np.median(ratio) == pytest.approx(1.0, rel=0.3), np.median(ratio)
        assert est.max() == pytest.approx(true.max(), rel=0.5)
    # a finer map already made (48 for 32) is the reference instead of 2 N, and gives the
    # same estimate up to the finer map's own error ((32/48)^8 = 4 %) and what is left of
    # the terms beyond order 8 at 32 steps (a few % per state; the states' worst within 5 %)
    cache: dict = {}
    accuracy.map_errors(make_map, y, p, per, t0, 24, 1e8, cache)
    reused = accuracy.map_errors(make_map, y, p, per, t0, 32, 1e8, cache)
    assert 64 not in cache and 48 in cache
    doubled = accuracy.map_errors(make_map, y, p, per, t0, 32, 1e8, {})
    big = doubled > 1e-11
    assert big.sum() >= 10
    ratio = reused[big] / doubled[big]
    assert np.median(ratio) == pytest.approx(1.0, abs=0.03)
    assert np.all(np.abs(ratio - 1) < 0.2)
    assert reused.max() == pytest.approx(doubled.max(), rel=0.05)
    low = accuracy.choose_steps(make_map, y, p, per, t0, steps=24, blowup=1e8)
    assert not low.meets and low.error > accuracy.MAP_ERROR
    auto = accuracy.choose_steps(make_map, y, p, per, t0, blowup=1e8)
    assert auto.meets and auto.steps > 24 and auto.source == "auto"


def test_steps_argument_errors_and_opt_out():
    s = sleigh.load("transverse", **PAPER["fig50"][0])
    with pytest.raises(sleigh.SleighError, match="steps_per_period: expected 'auto'"):
        lyapunov_spectrum(s, [0.0, 0.2], periods=2, steps_per_period="fast")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no estimate, so no warning even at 16 steps
        r = lyapunov_spectrum(s, [0.0, 0.2], periods=2, transient=0, steps_per_period=16,
                              check_steps=False)
    assert r.steps is None and np.isnan(r.map_error) and r.steps_per_period == 16


# ---------------------------------------------------------------- the statistics
def liouville_loop(block_logs, block_div, divint, lam, per, T):
    """The per-trajectory replacement of the smallest exponent (as it was written before)."""
    jmin = np.argmin(lam, axis=-1)
    spread = (lam.min(axis=-1) - lam.max(axis=-1)) * per
    floored = np.isfinite(spread) & (spread < ly.FLOOR_LOG)
    for i in np.flatnonzero(floored):
        j = jmin[i]
        others = np.delete(block_logs[i], j, axis=-1).sum(axis=-1)
        if np.all(np.isfinite(block_div[i])):
            block_logs[i, :, j] = block_div[i] - others
            lam[i, j] = block_logs[i].sum(axis=0)[j] / T[i]
        else:
            block_logs[i, :, j] = np.nan
            lam[i, j] = (divint[i] - others.sum()) / T[i]
    return floored


def message_loop(status, converged, floored, drift, fail_period, blowup, transient):
    """The per-trajectory messages (as they were written before)."""
    out = []
    for i in range(status.shape[0]):
        if status[i] != OK:
            out.append(f"{'blow-up' if status[i] == BLOWUP else 'NaN or infinity'} in period "
                       f"{int(fail_period[i]) + 1} (|y| > {blowup:g} or not finite)")
        elif not converged[i]:
            parts = [f"lambda{j + 1} from {drift['first'][i, j]:.4g} to "
                     f"{drift['last'][i, j]:.4g} (t = {drift['t'][i, j]:.3g})"
                     for j in np.flatnonzero(drift["drifting"][i])]
            out.append(f"not converged: the block estimates drift beyond their scatter over "
                       f"{drift['blocks']} blocks ({'; '.join(parts)}; |t| > "
                       f"{drift['threshold']:.3g}, {100 * drift['confidence']:g}%); try a "
                       f"longer transient than {transient} periods, or, where the orbit "
                       "approaches a periodic point of the map, --find-periodic "
                       "(poincare.find_periodic_point) gives the exact exponents "
                       "log|multiplier|/(k T)")
        elif floored[i]:
            out.append("ok; the smallest exponent is the mean divergence minus the others "
                       "(Liouville): the contraction over one period is below double precision")
        elif not drift["tested"]:
            out.append("ok (drift not tested: fewer than 4 blocks)")
        else:
            out.append("ok")
    return out


@pytest.mark.parametrize("full", [True, False])
@pytest.mark.parametrize("K", [6, 12])
def test_vectorised_liouville_matches_the_loop(full, K):
    """The replacement on the column layout (blocks, exponents, trajectories) of
    lyapunov_spectrum gives the numbers of the per-trajectory loop on rows."""
    rng = np.random.default_rng(4 + full)
    N, m = 300, 3
    block_logs = rng.normal(size=(N, K, m))
    block_logs[::3, :, 1] -= 200.0  # a third of the rows contract below the floor
    block_div = rng.normal(size=(N, K)) if full else np.full((N, K), np.nan)
    divint = rng.normal(size=N)
    per = np.full(N, 2 * np.pi)
    T = per * 10
    lam = block_logs.sum(axis=1) / T[:, None]
    cols = (np.ascontiguousarray(block_logs.transpose(1, 2, 0)), np.ascontiguousarray(lam.T))
    rows = (block_logs.copy(), lam.copy())
    fa = ly._liouville_last(cols[0], np.ascontiguousarray(block_div.T), divint, cols[1], per, T)
    fb = liouville_loop(rows[0], block_div, divint, rows[1], per, T)
    assert fa.sum() == 100 and np.array_equal(fa, fb)
    # the same sums in another order: equal to rounding (the block sums are of order 1 to 200)
    np.testing.assert_allclose(cols[0].transpose(2, 0, 1), rows[0], rtol=1e-14, atol=1e-13)
    np.testing.assert_allclose(cols[1].T, rows[1], rtol=1e-14, atol=1e-15)
    changed = ~np.isclose(block_logs, rows[0], equal_nan=False)
    assert changed[::3, :, 1].all() and not changed[1::3].any()


def test_column_sorts_match_a_sort_of_each_trajectory():
    """The spectrum's order on the column layout (one order for all where it can, the zero
    of the time direction inserted where a stable sort puts it) equals a stable descending
    sort of each trajectory's state exponents and the zero, with mixed signs, exact zeros,
    ties and failed columns."""
    rng = np.random.default_rng(12)
    m, K, N = 3, 5, 400
    lam = rng.normal(size=(m, N))
    lam[:, ::7] = np.abs(lam[:, ::7])  # all positive: the zero goes last
    lam[:, 1::7] = -np.abs(lam[:, 1::7])  # all negative: first
    lam[1, 2::9] = 0.0  # an exact zero ties with the inserted one
    lam[0, 3::11] = lam[2, 3::11]  # a tie between two state exponents
    bad = np.zeros(N, dtype=bool)
    bad[5::13] = True
    lam[:, 5::13] = np.nan
    est = rng.normal(size=(K, m, N))
    order = ly._descending(lam, bad)
    s_lam, s_est = ly._permuted(lam, order), ly._permuted(est, order)
    at = np.sum(s_lam >= 0, axis=0)
    got, got_est = ly._with_zero(s_lam, at), ly._with_zero(s_est, at)
    for c in np.flatnonzero(~bad):
        own = np.argsort(-lam[:, c], kind="stable")
        full = np.append(lam[own, c], 0.0)
        where = np.argsort(-full, kind="stable")
        np.testing.assert_array_equal(got[:, c], full[where])
        np.testing.assert_array_equal(got_est[:, :, c], np.append(est[:, own, c], np.zeros((K, 1)),
                                                                  axis=1)[:, where])
    # one order for every column, the usual case: the fast index, the same numbers
    same = np.sort(rng.normal(size=(m, N)), axis=0)[::-1]
    o = ly._descending(same, np.zeros(N, dtype=bool))
    assert (o == np.arange(m)[:, None]).all() and ly._permuted(est, o) is est


def test_vectorised_messages_match_the_loop():
    rng = np.random.default_rng(8)
    N, K, m = 500, 10, 3
    est = rng.normal(size=(N, K, m))
    est[::7, :, 0] += np.linspace(0, 5, K)  # drifting lambda1
    est[::11, :, 2] -= np.linspace(0, 5, K)  # drifting lambda3 (some rows: both)
    drift = drift_test(est, axis=1)
    status = np.full(N, OK)
    status[5::50], status[9::50] = BLOWUP, NAN
    converged = (status == OK) & ~np.any(drift["drifting"], axis=-1)
    floored = rng.random(N) < 0.2
    fail = rng.integers(0, 30, N)
    got = ly._messages(status, converged, floored, drift, fail, 1e8, 100)
    want = message_loop(status, converged, floored, drift, fail, 1e8, 100)
    assert list(got) == want
    assert sum("not converged" in w for w in want) > 50 and any("; lambda3" in w for w in want)
    short = drift_test(est[:, :3], axis=1)
    conv = np.ones(N, bool)
    assert list(ly._messages(np.full(N, OK), conv, floored, short, fail, 1e8, 0)) == \
        message_loop(np.full(N, OK), conv, floored, short, fail, 1e8, 0)


def test_spectrum_statistics_match_a_per_trajectory_computation():
    """A batch with failures, drifting and converged rows: exponents, errors, messages and
    drift statistics equal those computed trajectory by trajectory from the same blocks."""
    s = sleigh.load("transverse", **PAPER["fig55"][0])
    y0 = np.array([[0.0, 1.0], [0.0, 0.3], [np.nan, 0.0], [0.2, 0.5]])
    periods = 40 if HAVE_COMPILED else 12
    r = lyapunov_spectrum(s, y0, periods=periods, transient=5, backend=BACKEND)
    assert list(r.status[:3]) == [OK, OK, NAN]
    for i in range(4):
        one = lyapunov_spectrum(s, y0[i], periods=periods, transient=5, backend=BACKEND,
                                steps_per_period=r.steps_per_period, check_steps=False)
        np.testing.assert_allclose(one.exponents, r.exponents[i], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(one.stderr, r.stderr[i], rtol=1e-10, atol=1e-14)
        assert one.message == r.message[i] and one.converged == r.converged[i]


@pytest.mark.parametrize("periods, transient, checked", [(20, 0, False), (20, 10, False),
                                                         (40, 0, True), (40, 100, True)])
def test_the_end_is_checked_where_the_pilot_did_not_reach_it(periods, transient, checked,
                                                              monkeypatch):
    """The steps are checked again on the final states (a pilot of follow=0) only where the
    last pilot did not follow its sample to within its sampling of the run's end."""
    N = 16
    s = random_ensemble(N)
    calls = []
    real = ly.choose_steps

    def spy(*a, **k):
        calls.append(k.get("follow"))
        return real(*a, **k)

    monkeypatch.setattr(ly, "choose_steps", spy)
    r = lyapunov_spectrum(s, np.array([5.0, 0.0]), periods=periods, transient=transient,
                          backend=BACKEND)
    assert (0 in calls) == checked, calls
    assert len(calls) == 1 + (transient > 0) + checked
    assert r.steps.meets and r.steps.states > 0
