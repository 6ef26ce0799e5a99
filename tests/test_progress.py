"""Progress and status lines: rewritten in place on a terminal, whole and sparse in a log."""

import io

from aim_mav.progress import Percent, StatusLine


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_percent_in_a_log_writes_whole_lines_every_ten_percent():
    log = io.StringIO()
    show = Percent("tracking", stream=log)
    for i in range(1001):
        show(i / 1000)
    show.done()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    assert lines == [f"tracking: {p:3d}%" for p in range(0, 101, 10)]


def test_percent_on_a_terminal_rewrites_one_line_and_ends_it():
    tty = _Tty()
    show = Percent("rendering", stream=tty)
    for i in range(201):
        show(i / 200)
    show.done()
    text = tty.getvalue()
    assert text.count("\r") == 101 and text.endswith("rendering: 100%\n")


def test_quiet_percent_writes_nothing():
    log = io.StringIO()
    show = Percent("x", stream=log, quiet=True)
    show(0.5)
    show.done()
    assert log.getvalue() == ""


def test_status_in_a_log_keeps_notices_and_thins_periodic_lines():
    log = io.StringIO()
    status = StatusLine(stream=log, log_every_s=3600.0)
    status("identified the drone as dji_mini2")
    for k in range(50):
        status(f"t={k} s tracking", periodic=True)
    status("no autopilot answered")
    assert log.getvalue().splitlines() == ["identified the drone as dji_mini2", "t=0 s tracking", "no autopilot answered"]


def test_status_on_a_terminal_ends_the_live_line_before_a_notice():
    tty = _Tty()
    status = StatusLine(stream=tty)
    status("t=1 s", periodic=True)
    status("device a1 came back")
    status("t=2 s", periodic=True)
    status.done()
    assert tty.getvalue() == "\rt=1 s\ndevice a1 came back\n\rt=2 s\n"
