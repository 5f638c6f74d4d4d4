"""What a long symbolic step is doing, for whoever shows it (docs/architecture.md)."""

from __future__ import annotations

import sys


class Progress:
    """What the search is doing, for whoever shows it. By default one plain line on stderr,
    rewritten in place, only when stderr is a terminal (nothing otherwise). A caller may
    hand it a reporter for a while (:meth:`use`): any object with ``say(text)`` and
    ``done()``, such as the runtime's one progress reporter (sleigh.core.progress; derive
    does not import it, it is given one: docs/architecture.md, the layers)."""

    def __init__(self, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.on = bool(getattr(self.stream, "isatty", lambda: False)())
        self._len = 0
        self.reporter = None

    def use(self, reporter):
        """``with PROGRESS.use(reporter):`` the search's progress goes to ``reporter``
        (None: nowhere) instead of the default line, and back afterwards."""
        return _Using(self, reporter)

    def say(self, text: str) -> None:
        if self.reporter is not None:
            self.reporter.say(text)
            return
        if not self.on:
            return
        text = text[:100]
        self.stream.write("\r" + text + " " * max(0, self._len - len(text)))
        self.stream.flush()
        self._len = len(text)

    def done(self) -> None:
        if self.reporter is not None:
            self.reporter.done()
            return
        if self.on and self._len:
            self.stream.write("\r" + " " * self._len + "\r")
            self.stream.flush()
            self._len = 0


class _Silent:
    def say(self, text: str) -> None:
        pass

    def done(self) -> None:
        pass


_SILENT = _Silent()


class _Using:
    """The context of :meth:`Progress.use`."""

    def __init__(self, progress: Progress, reporter):
        self.progress, self.reporter = progress, reporter if reporter is not None else _SILENT

    def __enter__(self):
        self.before = self.progress.reporter
        self.progress.reporter = self.reporter
        return self.reporter

    def __exit__(self, *exc) -> None:
        self.progress.reporter = self.before


PROGRESS = Progress()
