"""Ctrl-C stops a Monte Carlo batch within a sample: the core's batch runs on a thread of its
own while the calling thread watches for signals; on SIGINT every flight in progress stops at
its next integrator step and KeyboardInterrupt is raised in Python."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import pytest

# A batch of 10^6 samples in one call: minutes of work on this machine, so a prompt return
# after SIGINT can only come from the cancel.
_SCRIPT = textwrap.dedent(
    """
    import sys
    import chutesim
    from chutesim import _core
    from chutesim.mc.dispersions import Dispersions
    s = Dispersions.default().prepare(chutesim.Scenario.default())
    print("start", flush=True)
    try:
        _core.run_batch(s.to_json(), Dispersions.default().to_json(), 1, 0, 1_000_000, threads=2)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(7)
    print("finished", flush=True)
    """
)


def _as_at_a_terminal() -> None:
    """The child's Ctrl-C as at a terminal. Where this suite runs as a background job (`bash
    .ci/run &` from a script) SIGINT is ignored and children inherit that: Python then never
    turns it into KeyboardInterrupt, and the batch would run on to the end."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt(proc: subprocess.Popen, after_s: float) -> tuple[str, str]:
    """Sends SIGINT to ``proc`` after ``after_s`` s (or when it has ended) and returns its
    output; a process that outlives the interrupt by 60 s is killed (and fails the test)."""
    try:
        try:
            proc.wait(timeout=after_s)
        except subprocess.TimeoutExpired:
            pass
        proc.send_signal(signal.SIGINT)
        return proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        # A killed process's pipes are not closed by communicate(): close them here, or
        # their ResourceWarning surfaces in whichever test the collector runs next.
        for pipe in (proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigint_cancels_a_running_batch() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-c", _SCRIPT],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_as_at_a_terminal,
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "start"
    out, err = _interrupt(proc, 2.0)  # let it get going inside the core first
    assert proc.returncode == 7, (out, err)
    assert "interrupted" in out and "finished" not in out


def test_a_batch_after_a_cancel_runs_normally(default_scenario) -> None:
    """The cancel request is cleared: the next batch in the same process completes."""
    from chutesim import _core

    s = default_scenario
    raw = _core.run_batch(s.to_json(), '{"dispersions": []}', 1, 0, 3, threads=2)
    assert list(raw["status"]) == [0, 0, 0]


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_cli_interrupt_stops_the_chunk_in_flight(tmp_path) -> None:
    """chutesim mc flies the next chunk on a helper thread, where Python delivers no signal:
    the main thread cancels it in the core (a chunk of 5*10^5 samples would take minutes)."""
    proc = subprocess.Popen(
        [
            *(sys.executable, "-m", "chutesim", "mc", "-n", "1000000"),
            *("--chunk-size", "500000", "--threads", "2", "--out", str(tmp_path / "run")),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_as_at_a_terminal,
    )
    # Interrupt once the study has started (its manifest written), not while Python is still
    # importing: on a loaded machine that can take seconds.
    deadline = time.monotonic() + 120.0
    while proc.poll() is None and time.monotonic() < deadline:
        if list((tmp_path / "run").rglob("manifest.json")):
            break
        time.sleep(0.05)
    _, err = _interrupt(proc, 2.0)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    # It says what it kept and how to go on.
    assert f"0 of 1000000 samples kept in {tmp_path / 'run'}" in err, err
    assert "run the same command again to resume" in err
    assert not list((tmp_path / "run").glob("chunk-*"))  # the chunk in flight is dropped
