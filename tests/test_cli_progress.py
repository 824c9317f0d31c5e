"""The one progress display of the batch commands (issue 13): in place on a terminal, plain
periodic lines when redirected, with the share done and an ETA."""

from __future__ import annotations

import io

from sprayavoid.cli.common import ProgressLine


def test_redirected_progress_is_plain_lines_at_most_every_tenth():
    buf = io.StringIO()
    bar = ProgressLine("runs", stream=buf, tty=False)
    for i in range(1, 1001):
        bar(i, 1000)
    text = buf.getvalue()
    assert "\r" not in text
    lines = text.strip().splitlines()
    assert 10 <= len(lines) <= 12  # one per 10 % (and the last), not one per run
    assert lines[-1].strip().startswith("1000/1000 runs (100 %)") and "ETA" not in lines[-1]
    assert "ETA" in lines[0] and "elapsed" in lines[0]


def test_terminal_progress_rewrites_one_line_and_ends_it():
    buf = io.StringIO()
    bar = ProgressLine("missions", stream=buf, tty=True)
    bar(1, 4, "sparse")
    bar(4, 4, "sparse")
    text = buf.getvalue()
    assert text.startswith("\r  1/4 missions (25 %)") and "(sparse)" in text
    assert text.endswith("\n") and text.count("\n") == 1


def test_an_interrupted_terminal_line_is_closed():
    buf = io.StringIO()
    bar = ProgressLine("runs", stream=buf, tty=True)
    bar(1, 10)
    bar.close()
    assert buf.getvalue().endswith("\n")
    disabled = io.StringIO()
    off = ProgressLine("runs", enabled=False, stream=disabled, tty=True)
    off(1, 2)
    off.close()
    assert disabled.getvalue() == ""
