"""The one progress reporter of the long commands (simulate, lyapunov, the analyses, chart,
reproduce, the invariant search), built on tqdm.

Three modes, chosen from the stream (stderr unless told) when it is first written to:

- **bar**: the stream is a terminal: a tqdm bar redrawn in place (a status line when there
  is no total), with the events of :meth:`Reporter.note` printed above it;
- **lines**: anything else (a log file, a pipe, CI): plain lines, at most one every
  ``every`` seconds (10 s by default) and none before the first ``every`` seconds, so a
  short run writes nothing and a long one leaves a readable log; a last line at
  :meth:`Reporter.close` when any was written; the events of :meth:`Reporter.note` always;
- **silent**: ``quiet=True``: nothing at all.

Why here, in ``sleigh.core``: it is the lowest layer of the runtime, so every layer above
(integrate ... cli) may use it (docs/architecture.md, the layers; tests/runtime/test_layers.py
enforces them). derive/ may not import it: derive uses sympy and the standard library only
and never imports sleigh. The invariant search in derive therefore reports through a
duck-typed object, ``derive.progress.PROGRESS`` (``say(text)``, ``done()``); its
default writes a plain status line on a terminal and nothing otherwise, and a command of the
CLI may hand it a :class:`Reporter` of this module (``PROGRESS.use(Reporter(label=...))``,
inside a function, as the CLI's derive commands import derive). One reporter, one
behaviour, and the layering stays one way.
"""

from __future__ import annotations

import sys
import time

__all__ = ["Reporter", "format_seconds"]


def format_seconds(s: float) -> str:
    """``42 s``, ``3.5 min``, ``?`` for an unknown (NaN) duration."""
    if s != s:
        return "?"
    if s < 90:
        return f"{s:.0f} s"
    return f"{s / 60:.1f} min"


class Reporter:
    """Progress of one job: ``update(done)`` (the position), ``advance(n)`` (``n`` more),
    ``say(text)`` (what it is doing now), ``note(text)`` (an event worth a line of its own)
    and ``close()``. Also a context manager (closes on exit).

    ``total``: the count at the end (None: unknown, no percentage or ETA); ``label``: the
    name shown first; ``done``: the position it starts at (a resumed chart); ``stream``:
    where to write (default: ``sys.stderr`` as it is when first written to); ``quiet``:
    write nothing; ``every``: seconds between two plain lines; ``unit``: what is counted;
    ``clock``: a ``time.monotonic`` stand-in (tests)."""

    def __init__(self, total: int | None = None, label: str = "", *, done: int = 0,
                 stream=None, quiet: bool = False, every: float = 10.0, unit: str = "",
                 clock=time.monotonic):
        self.total = max(int(total), 1) if total is not None else None
        self.label = label
        self.n = self.start = int(done)
        self.text = ""
        self.quiet = quiet
        self.every = float(every)
        self.unit = unit
        self._stream = stream
        self._clock = clock
        self.t0 = clock()
        self._mode: str | None = None
        self._bar = None
        self._last_line: float | None = None
        self._closed = False

    # ------------------------------------------------------------ where and how
    @property
    def stream(self):
        return self._stream if self._stream is not None else sys.stderr

    @property
    def mode(self) -> str:
        """``"silent"``, ``"bar"`` or ``"lines"`` (fixed at the first write)."""
        if self._mode is None:
            if self.quiet:
                self._mode = "silent"
            else:
                tty = getattr(self.stream, "isatty", None)
                try:
                    self._mode = "bar" if tty is not None and tty() else "lines"
                except (ValueError, OSError):   # a closed stream
                    self._mode = "silent"
        return self._mode

    def _tqdm(self):
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, initial=self.n, desc=self.label or None,
                             file=self.stream, leave=True, mininterval=0.2,
                             unit=f" {self.unit}" if self.unit else "it", dynamic_ncols=True)
        return self._bar

    # ------------------------------------------------------------ the calls
    def update(self, done: int) -> None:
        """The position is now ``done`` (of ``total``); reaching ``total`` closes."""
        if self._closed:
            return
        done = int(done)
        if self.total is not None:
            done = min(done, self.total)
        bar = self._tqdm() if self.mode == "bar" else None   # opened at the old position
        step, self.n = done - self.n, done
        if bar is not None:
            if step >= 0:
                bar.update(step)
            else:
                bar.n = done
                bar.refresh()
        elif self.mode == "lines":
            self._maybe_line()
        if self.total is not None and self.n >= self.total:
            self.close()

    def advance(self, n: int = 1) -> None:
        """``n`` more done."""
        self.update(self.n + int(n))

    __call__ = advance

    def say(self, text: str) -> None:
        """What the job is doing now (replaces the last ``say``)."""
        if self._closed:
            return
        self.text = str(text)
        if self.mode == "bar":
            self._tqdm().set_postfix_str(self.text[:100], refresh=True)
        elif self.mode == "lines":
            self._maybe_line()

    def note(self, text: str) -> None:
        """An event with a line of its own (written in every mode but silent)."""
        if self.mode == "silent":
            return
        if self.mode == "bar" and self._bar is not None:
            self._bar.write(str(text), file=self.stream)
        else:
            self._write(str(text))

    def close(self) -> None:
        """The end: the bar's last state; a last plain line if any was written."""
        if self._closed:
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()
        elif self._mode == "lines" and self._last_line is not None:
            self._write(self.line(final=True))

    def done(self) -> None:
        """The end of one job (derive.progress.PROGRESS's word): :meth:`close`, and
        ready for the next, from zero (a command that searches law after law)."""
        self.close()
        self.n = self.start = 0
        self.text = ""
        self.t0 = self._clock()
        self._bar = self._last_line = None
        self._closed = False

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------ plain lines
    def line(self, final: bool = False) -> str:
        """The plain line of the present state."""
        dt = self._clock() - self.t0
        unit = f" {self.unit}" if self.unit else ""
        parts = []
        if self.total is not None:
            parts.append(f"{self.n}/{self.total}{unit} ({100 * self.n / self.total:.0f}%)")
        elif self.n:
            parts.append(f"{self.n}{unit}")
        parts.append(f"{dt:.0f} s")
        if self.total is not None and not final:
            rate = (self.n - self.start) / dt if dt > 0 else 0.0
            left = (self.total - self.n) / rate if rate > 0 else float("nan")
            parts.append(f"ETA {format_seconds(left)}")
        if final:
            parts.append("done")
        head = f"{self.label}: " if self.label else ""
        tail = f"; {self.text}" if self.text and not final else ""
        return head + ", ".join(parts) + tail

    def _maybe_line(self) -> None:
        now = self._clock()
        since = now - (self._last_line if self._last_line is not None else self.t0)
        if since >= self.every:
            self._last_line = now
            self._write(self.line())

    def _write(self, text: str) -> None:
        try:
            print(text, file=self.stream, flush=True)
        except (ValueError, OSError):   # the reader went away: progress is not worth failing
            self._mode = "silent"
