"""Interruptions (issue 13): Ctrl-C stops a command promptly with exit 130 and keeps what was
finished; a resume after SIGINT or SIGKILL gives the same results as an uninterrupted run, and
no temporary file is left behind."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

CLI = [sys.executable, "-c", "from sprayavoid.cli.main import main; main()"]

#: a test process started with SIGINT ignored (a background job of a shell without job control)
#: hands that to its children: Ctrl-C cannot reach them, and these tests cannot run there
pytestmark = pytest.mark.skipif(
    signal.getsignal(signal.SIGINT) == signal.SIG_IGN, reason="SIGINT is ignored in this process (and so in its children)"
)
SWEEP = 'scenario = "demo"\nrepeats = 2\n[grid]\nliquid_level = [0.1, 0.25, 0.5, 0.75, 0.9, 1.0]\n'


def start(*args) -> subprocess.Popen:
    return subprocess.Popen([*CLI, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(cond, timeout_s: float = 120.0) -> None:
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout_s:
            raise AssertionError("timed out waiting")
        time.sleep(0.05)


def records(out: Path) -> list[Path]:
    return list(out.rglob("record.json"))


def results(out: Path) -> list[tuple]:
    t = pq.read_table(out / "results.parquet").to_pylist()
    keep = ("run_id", "liquid_level", "seed", "status", "mission_time_s", "coverage_pct", "min_clearance_m")
    return sorted(tuple(r.get(k) for k in keep) for r in t)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The sweep flown without interruption."""
    d = tmp_path_factory.mktemp("ref")
    (d / "sweep.toml").write_text(SWEEP)
    p = start("sweep", d / "sweep.toml", "--out", d / "out", "--quiet")
    assert p.wait(timeout=300) == 0, p.stderr.read()
    return results(d / "out")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_an_interrupted_sweep_resumes_to_the_same_results(tmp_path, reference, sig):
    (tmp_path / "sweep.toml").write_text(SWEEP)
    out = tmp_path / "out"
    p = start("sweep", tmp_path / "sweep.toml", "--out", out, "--quiet")
    wait_for(lambda: len(records(out)) >= 2 or p.poll() is not None)
    assert p.poll() is None, "the sweep ended before it could be interrupted"
    t0 = time.monotonic()
    p.send_signal(sig)
    rc = p.wait(timeout=60)
    stopped_s = time.monotonic() - t0
    _, err = p.communicate(timeout=30)  # EOF only once the pool workers are gone too
    if sig == signal.SIGINT:
        assert rc == 130 and "interrupted" in err and "Traceback" not in err, err
        assert stopped_s < 15.0  # not after every queued run
    else:
        assert rc == -signal.SIGKILL
    kept = {r: r.stat().st_mtime_ns for r in records(out)}
    assert 2 <= len(kept) < 12  # finished runs kept, the rest not flown
    again = start("sweep", tmp_path / "sweep.toml", "--out", out, "--quiet", "--resume")
    assert again.wait(timeout=300) == 0, again.stderr.read()
    assert results(out) == reference
    assert all(r.stat().st_mtime_ns == m for r, m in kept.items())  # the finished runs were reused
    assert not list(out.rglob("*.tmp")) and not (out / ".sprayavoid.lock").exists()


def test_an_interrupted_run_exits_130_and_leaves_no_temporary(tmp_path):
    out = tmp_path / "o"
    # the heaviest paper mission with its patch route: ≈ 3 s of flight and metrics after the lock
    # is taken on a fast machine (session 12: the lines alone end ≈ 0.8 s after it; a 1 s wait
    # here once let the run finish first)
    p = start("run", "paper/segment3_gap2", "--out", out, "--liquid", "1.0", "--set", 'mission.patch="end"')
    wait_for(lambda: (out / ".sprayavoid.lock").exists() or p.poll() is not None)
    time.sleep(0.3)  # in flight
    assert p.poll() is None, "the run ended before it could be interrupted"
    p.send_signal(signal.SIGINT)
    rc = p.wait(timeout=60)
    _, err = p.communicate(timeout=30)
    assert rc == 130 and "interrupted" in err and "Traceback" not in err, err
    assert not list(out.rglob("*.tmp")) and not (out / ".sprayavoid.lock").exists()
    assert not (out / "summary.json").exists()  # nothing half-done presented as a result
    again = start("run", "demo", "--out", out, "--no-figures", "--quiet")
    assert again.wait(timeout=120) == 0, again.stderr.read()


@pytest.mark.skipif(os.name != "posix", reason="signals")
def test_a_killed_runs_lock_and_temporaries_are_cleaned_by_the_next_run(tmp_path):
    out = tmp_path / "o"
    p = start("run", "paper/segment3_gap2", "--out", out, "--liquid", "1.0")
    wait_for(lambda: (out / ".sprayavoid.lock").exists() or p.poll() is not None)
    p.kill()
    p.communicate(timeout=30)
    (out / ".summary.json.x1.tmp").write_text("half")  # as a kill during a write leaves it
    again = start("run", "demo", "--out", out, "--no-figures", "--quiet", "--force")
    assert again.wait(timeout=120) == 0, again.stderr.read()
    assert not list(out.rglob("*.tmp")) and not (out / ".sprayavoid.lock").exists()


def _rows(out: Path) -> list:
    import json

    doc = json.loads((out / "segment2.json").read_text())
    return [(r["params"], {k: v for k, v in r["ours"].items() if "wall" not in k}) for r in doc["rows"]]


def test_an_interrupted_reproduction_resumes_to_the_same_tables(tmp_path):
    ref = start("reproduce", "--segment", "2", "--out", tmp_path / "ref", "--no-figures", "--quiet")
    assert ref.wait(timeout=300) == 0, ref.stderr.read()
    out = tmp_path / "out"
    p = start("reproduce", "--segment", "2", "--out", out, "--no-figures", "--quiet")
    wait_for(lambda: len(records(out)) >= 10 or p.poll() is not None)
    assert p.poll() is None, "the reproduction ended before it could be interrupted"
    p.send_signal(signal.SIGINT)
    rc = p.wait(timeout=60)
    _, err = p.communicate(timeout=30)
    assert rc == 130 and "interrupted" in err and "Traceback" not in err, err
    assert 10 <= len(records(out)) < 105 and not (out / "segment2.json").exists()
    again = start("reproduce", "--segment", "2", "--out", out, "--no-figures", "--quiet", "--resume")
    assert again.wait(timeout=300) == 0, again.stderr.read()
    assert _rows(out) == _rows(tmp_path / "ref")
    assert not list(out.rglob("*.tmp")) and not (out / ".sprayavoid.lock").exists()


def test_two_runs_into_one_folder_one_refuses(tmp_path):
    """Two real processes: the second is kept out of the folder the first is writing."""
    out = tmp_path / "o"
    # a long flight (full tank, with the patch route: ≈ 1000 s simulated), so it still holds the
    # folder while the second starts up, on a fast machine too
    first = start("run", "paper/segment3_gap2", "--out", out, "--liquid", "1.0", "--set", 'mission.patch="end"',
                  "--no-figures", "--quiet")
    try:
        wait_for(lambda: (out / ".sprayavoid.lock").exists() or first.poll() is not None)
        assert first.poll() is None
        second = start("run", "demo", "--out", out, "--no-figures", "--quiet")
        _, err = second.communicate(timeout=120)
        assert second.returncode == 2 and f"pid {first.pid}" in err and len(err.strip().splitlines()) == 1, err
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=60)
    # The first may have finished before the signal reached it (a fast machine): then the folder
    # holds its summary, never the second's; interrupted, it holds no summary at all. A signal
    # that lands while the finished process is shutting down ends it by the signal itself (-2,
    # seen once): its work was done and written by then.
    if first.returncode == 130:
        assert not (out / "summary.json").exists()
    else:
        assert first.returncode in (0, -signal.SIGINT)
        assert json.loads((out / "summary.json").read_text())["scenario"]["name"] == "paper-segment3-gap2"
    assert not (out / ".sprayavoid.lock").exists()


def test_an_interrupt_that_numba_wraps_still_exits_130(capsys):
    """A Ctrl-C that lands while numba loads a cached compiled function surfaces as a SystemError
    caused by the KeyboardInterrupt (CI, session 12); the command still reports an interruption."""
    import click

    from sprayavoid.cli.main import Cli, interrupted

    def wrapped() -> SystemError:
        try:
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as ki:
                raise SystemError("CPUDispatcher(<function estimate>) returned a result with an exception set") from ki
        except SystemError as exc:
            return exc

    assert interrupted(wrapped()) and interrupted(KeyboardInterrupt())
    assert not interrupted(SystemError("no interrupt")) and not interrupted(ValueError("x"))

    @click.group(cls=Cli)
    def group() -> None:
        pass

    @group.command()
    def fly() -> None:
        raise wrapped()

    @group.command()
    def fail() -> None:
        raise SystemError("a real fault")

    with pytest.raises(SystemExit) as stop:
        group.main(["fly"], prog_name="sprayavoid")
    assert stop.value.code == 130 and "interrupted" in capsys.readouterr().err
    with pytest.raises(SystemError, match="a real fault"):  # any other fault is not hidden
        group.main(["fail"], prog_name="sprayavoid")
