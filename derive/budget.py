"""A budget of wall time for symbolic work that does not look at a clock (docs/
architecture.md, Budgets)."""

from __future__ import annotations


def run_budgeted(produce, timeout: float) -> tuple[list, bool]:
    """Run ``produce()`` (a generator of picklable items) in a forked worker process for at
    most ``timeout`` seconds: (the items it yielded by then, whether it finished). sympy's
    long computations do not look at a clock, so the budget is kept by stopping the worker:
    what it had yielded stays, nothing else it did (it writes nothing) survives. An
    exception in the worker is raised here, as the same type where it can be sent."""
    import multiprocessing
    import os
    import pickle
    import time

    from derive.errors import LawError

    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)

    def work():
        recv.close()
        try:
            for item in produce():
                send.send(("item", item))
            send.send(("done", None))
        except BaseException as exc:  # noqa: BLE001  (sent to the parent, raised there)
            try:
                pickle.dumps(exc)
                send.send(("error", exc))
            except Exception:  # noqa: BLE001
                send.send(("error", LawError(f"{type(exc).__name__}: {exc}")))
        finally:
            send.close()
            os._exit(0)

    proc = ctx.Process(target=work, daemon=True)
    deadline = time.monotonic() + timeout
    proc.start()
    send.close()
    items, finished, error = [], False, None
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            if not recv.poll(min(left, 0.25)):
                if not proc.is_alive() and not recv.poll():
                    break
                continue
            try:
                kind, value = recv.recv()
            except (EOFError, OSError):
                break
            if kind == "item":
                items.append(value)
            elif kind == "done":
                finished = True
                break
            else:
                error = value
                break
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        recv.close()
    if error is not None:
        raise error
    return items, finished
