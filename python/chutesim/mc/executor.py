"""Running the chunks of a batch into a sink (shared by Monte Carlo studies and design sweeps):
locally, one chunk flying ahead on a helper thread while the finished one is written, or on
any :class:`concurrent.futures.Executor`; then the check before the merge and the merge."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ThreadPoolExecutor, wait
from pathlib import Path
from typing import Any

from chutesim import _core
from chutesim.errors import DamagedResultsError
from chutesim.mc.store import Sink, open_sink

__all__ = [
    "ChunkJob",
    "close_bar",
    "execute_chunks",
    "progress_bar",
    "run_and_merge",
    "run_into",
    "show_done",
    "verify_before_merge",
]


def _gaps(covered: Iterable[tuple[int, int]], n: int) -> list[tuple[int, int]]:
    """[a, b) ranges of [0, n) not covered by the (start, count) ranges."""
    gaps = []
    pos = 0
    for s, c in sorted(covered):
        if s > pos:
            gaps.append((pos, min(s, n)))
        pos = max(pos, s + c)
        if pos >= n:
            break
    if pos < n:
        gaps.append((pos, n))
    return [(a, b) for a, b in gaps if b > a]


def _chunk_ranges(gaps: Iterable[tuple[int, int]], size: int) -> list[tuple[int, int]]:
    return [(s, min(size, b - s)) for a, b in gaps for s in range(a, b, size)]


#: A chunk's work: ``job(start, count)`` gives a picklable function and its arguments, whose
#: call returns the chunk's columns (as :func:`~chutesim.mc.worker.run_chunk` does).
ChunkJob = Callable[[int, int], tuple[Callable[..., Any], tuple[Any, ...]]]


def execute_chunks(
    sink: Sink,
    n: int,
    job: ChunkJob,
    *,
    chunk_size: int,
    executor: Executor | None = None,
    max_pending: int | None = None,
    bar: Any = None,
    on_chunk: Callable[[int, int], Any] | None = None,
    on_start: Callable[[int, int], Any] | None = None,
) -> int:
    """Runs the chunks of rows [0, n) that ``sink`` lacks (``job(start, count)`` names each
    chunk's call) and adds them to it in order; returns how many rows it ran.
    ``on_start(done, n)`` is called before the first (with the rows already there),
    ``on_chunk(done, n)`` after each. Locally one chunk flies ahead on a helper thread while
    the finished one is written; on an ``executor`` at most ``max_pending`` (default 16) are
    in flight. An interrupt cancels the chunk in flight inside the core."""
    todo = _chunk_ranges(_gaps(sink.covered(), n), chunk_size)
    done = n - sum(c for _, c in todo)
    ran = 0
    if on_start is not None:
        on_start(done, n)
    if bar is not None:
        show_done(bar, done, n)

    def finished(start: int, cols: Mapping[str, Any]) -> None:
        nonlocal done, ran
        sink.add(start, cols)
        k = len(cols["index"])
        done += k
        ran += k
        if bar is not None:
            bar.update(k)
        if on_chunk is not None:
            on_chunk(done, n)

    if executor is None:
        # One chunk ahead: the next chunk flies on a helper thread (the core releases the
        # GIL) while this thread writes the finished one, so the cores never wait for the
        # disk (at the default chunk size a 10^6 run writes 1000 parts). Chunks still
        # finish, and are written, in order.
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="chutesim-mc") as ahead:
            flying: tuple[int, Future[Any]] | None = None
            try:
                for start, count in todo:
                    fn, fargs = job(start, count)
                    nxt = ahead.submit(fn, *fargs)
                    if flying is not None:
                        finished(flying[0], flying[1].result())
                    flying = (start, nxt)
                if flying is not None:
                    finished(flying[0], flying[1].result())
            except BaseException:
                # An interrupt, a raising on_chunk or a failed write: the chunk in flight
                # is cancelled inside the core (its flights stop within one integrator
                # step), waited for and dropped unwritten (a resume re-runs it).
                _core.cancel_batches()
                ahead.shutdown(wait=True, cancel_futures=True)
                raise
        return ran

    limit = max_pending or 16
    pending: dict[Future[Any], int] = {}
    queue = iter(todo)

    def refill() -> None:
        while len(pending) < limit:
            nxt = next(queue, None)
            if nxt is None:
                return
            fn, fargs = job(*nxt)
            pending[executor.submit(fn, *fargs)] = nxt[0]

    try:
        refill()
        while pending:
            ready, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            for fut in sorted(ready, key=lambda f: pending[f]):
                start = pending.pop(fut)
                finished(start, fut.result())
            refill()
    finally:
        for fut in pending:
            fut.cancel()
    return ran


def verify_before_merge(sink: Sink, fill: Callable[[], int]) -> int:
    """Checks the chunks on disk once more before they are merged; damaged ones (deleted,
    with a warning) are run again by ``fill`` once. Returns the rows ``fill`` ran."""
    if not sink.verify():
        return 0
    ran = fill()
    again = sink.verify()
    if again:
        raise DamagedResultsError(
            f"{again[0]} was damaged again right after it was run again: the disk (or "
            "another program) is changing the output folder; check it and run again",
            again[0],
        )
    return ran


def progress_bar(progress: bool, n: int, desc: str) -> Any:
    """A tqdm bar on stderr (None unless ``progress``)."""
    if not progress:
        return None
    from tqdm import tqdm  # type: ignore[import-untyped,unused-ignore]

    return tqdm(
        total=n,
        # " samples", unscaled: "1450.31 samples/s", never "1.45ksamples/s".
        unit=" samples",
        unit_scale=False,
        dynamic_ncols=True,
        smoothing=0.3,
        file=sys.stderr,
        desc=desc,
    )


def show_done(bar: Any, done: int, n: int) -> None:
    """Sets the bar to ``done`` of ``n``, drawing it only if that changes what it shows: to a
    file every draw stays, and a bar created at 0 of ``n`` is drawn already."""
    if (bar.n, bar.total) == (done, n):
        return
    bar.total, bar.n = n, done
    bar.refresh()
    bar.last_print_n = done


def close_bar(bar: Any) -> None:
    """Closes the bar; to a file (not a terminal), without drawing its last state again when
    its last draw already showed it (each draw stays in a file: it would be there twice)."""
    fp = getattr(bar, "fp", None)
    terminal = bool(getattr(fp, "isatty", lambda: False)())
    if fp is None or terminal or bar.disable or bar.last_print_n != bar.n:
        bar.close()
        return
    bar.disable = True  # close() would draw the bar once more
    fp.write("\n")
    fp.flush()


def run_and_merge(sink: Sink, n: int, job: ChunkJob, **options: Any) -> tuple[Any, int, float]:
    """Runs the rows [0, n) that ``sink`` lacks (:func:`execute_chunks`, which takes the
    keyword ``options``), checks the chunks once more (:func:`verify_before_merge`), closes
    the progress bar (``bar``) and merges them. Returns a reader of the ``n`` rows, the rows
    run, and the wall time of the runs (s, without the merge)."""
    t0 = time.perf_counter()
    bar = options.get("bar")
    try:
        ran = execute_chunks(sink, n, job, **options)
        ran += verify_before_merge(sink, lambda: execute_chunks(sink, n, job, **options))
    finally:
        if bar is not None:
            close_bar(bar)
    wall = time.perf_counter() - t0
    return sink.finish(n), ran, wall


def run_into(
    out: str | Path | None,
    fmt: str | None,
    manifest: dict[str, Any],
    resume: bool,
    n: int,
    job: ChunkJob,
    *,
    progress: bool,
    label: str,
    **options: Any,
) -> tuple[Any, int, float, Path | None]:
    """A whole batch run of rows [0, n): opens the sink of ``out`` (:func:`open_sink`: on
    disk it locks the folder, then verifies what a resume reuses, damaged chunks named,
    deleted and so run again, before anything new runs), runs and merges the rows
    (:func:`run_and_merge` with the keyword ``options`` and a progress bar ``label`` if
    ``progress``) and closes the sink. Returns what :func:`run_and_merge` does and the
    sink's path."""
    sink = open_sink(out, fmt, manifest, resume)
    try:
        reader, ran, wall = run_and_merge(
            sink, n, job, bar=progress_bar(progress, n, label), **options
        )
    finally:
        sink.close()
    return reader, ran, wall, sink.path
