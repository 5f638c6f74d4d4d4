"""The one progress reporter (sleigh.core.progress): periodic plain lines on a stream that
is not a terminal, a tqdm bar on one that is, nothing when quiet; the search's reporter in
derive takes it by injection."""

from __future__ import annotations

import io

from sleigh.core.progress import Reporter, format_seconds


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_plain_lines_come_every_few_seconds_and_a_last_one_at_the_end():
    out, clock = io.StringIO(), Clock()
    rep = Reporter(100, "simulate", stream=out, every=10, clock=clock)
    assert rep.mode == "lines"
    for k in range(1, 101):          # one step a second
        clock.t += 1
        rep.update(k)
    rep.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 11                     # at 10 s, 20 s ... 100 s, and the last one
    assert lines[0].startswith("simulate: 10/100 (10%), 10 s, ETA 1.5 min")
    assert lines[4].startswith("simulate: 50/100 (50%), 50 s, ETA 50 s")
    assert lines[-1] == "simulate: 100/100 (100%), 100 s, done"
    assert all("\r" not in line for line in lines)


def test_a_short_run_writes_no_line():
    out, clock = io.StringIO(), Clock()
    with Reporter(5, "lyapunov", stream=out, every=10, clock=clock) as rep:
        for k in range(5):
            clock.t += 1
            rep.update(k + 1)
    assert out.getvalue() == ""


def test_quiet_writes_nothing_even_on_a_terminal():
    for stream in (io.StringIO(), Tty()):
        clock = Clock()
        rep = Reporter(10, "chart", stream=stream, quiet=True, every=0, clock=clock)
        for _ in range(10):
            clock.t += 60
            rep.advance()
            rep.say("working")
            rep.note("an event")
        rep.close()
        assert rep.mode == "silent" and stream.getvalue() == ""


def test_status_text_and_counts_without_a_total():
    out, clock = io.StringIO(), Clock()
    rep = Reporter(label="search", stream=out, every=5, clock=clock)
    rep.say("dimensionless: preparing the search")
    clock.t += 6
    rep.say("dimensionless: first integrals, degree <= 2: branch 3")
    clock.t += 1
    rep.say("dimensionless: densities, branch 1")    # within 5 s of the last line: none
    rep.done()
    lines = out.getvalue().splitlines()
    assert lines == ["search: 6 s; dimensionless: first integrals, degree <= 2: branch 3",
                     "search: 7 s, done"]
    # done() makes it ready for the next job, from zero
    clock.t += 6
    rep.say("dimensional: preparing the search")
    assert out.getvalue().splitlines()[-1] == "search: 6 s; dimensional: preparing the search"


def test_notes_are_lines_of_their_own():
    out = io.StringIO()
    rep = Reporter(3, "reproduce", stream=out, every=1e9)
    rep.note("[1/3] fig07: ok in 2.0 s")
    rep.advance()
    rep.note("[2/3] fig20: failed in 0.1 s: ValueError: x")
    rep.close()
    assert out.getvalue() == "[1/3] fig07: ok in 2.0 s\n[2/3] fig20: failed in 0.1 s: ValueError: x\n"


def test_a_terminal_gets_a_tqdm_bar():
    tty, clock = Tty(), Clock()
    rep = Reporter(4, "chart", stream=tty, unit="cells", clock=clock)
    assert rep.mode == "bar"
    for _ in range(4):
        rep.advance()
    rep.note("an event")
    rep.close()
    text = tty.getvalue()
    assert "\r" in text and "chart" in text and "4/4" in text and "100%" in text
    assert "an event\n" in text


def test_the_stream_is_read_when_first_written(capsys):
    rep = Reporter(2, "late", every=0)
    rep.update(1)     # sys.stderr is the one capsys put in place, not the one at import
    assert "late: 1/2 (50%)" in capsys.readouterr().err


def test_format_seconds():
    assert format_seconds(42.4) == "42 s"
    assert format_seconds(210) == "3.5 min"
    assert format_seconds(float("nan")) == "?"


def test_the_search_reports_through_an_injected_reporter():
    from derive.progress import Progress

    out, clock = io.StringIO(), Clock()
    prog = Progress(stream=io.StringIO())          # not a terminal: silent by default
    prog.say("nothing shown")
    prog.done()
    rep = Reporter(label="invariants", stream=out, every=0, clock=clock)
    with prog.use(rep):
        clock.t += 3
        prog.say("dimensionless: densities, branch 1")
        prog.done()
    prog.say("after: not shown")
    assert out.getvalue().splitlines() == ["invariants: 3 s; dimensionless: densities, branch 1",
                                           "invariants: 3 s, done"]
