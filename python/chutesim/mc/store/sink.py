"""Sinks: where a run's chunks go. :class:`MemorySink` keeps them in memory;
:class:`DiskSink` writes chunk files and a manifest (checksums, row ranges), verifies them on
resume and before the merge, and merges them into one file at the end."""

from __future__ import annotations

import json
import os
import uuid
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Union

import numpy as np

from chutesim.errors import ChutesimError, DamagedResultsError, DamagedResultsWarning
from chutesim.mc.store.files import (
    CHUNK_RE,
    FORMATS,
    MemoryReader,
    Part,
    PartsReader,
    contiguous,
    format_module,
    gather,
    index_problem,
    range_problem,
    record_problem,
    resolve_fmt,
    run_tag,
    sha256_file,
    tmp_path,
    write_file,
)
from chutesim.mc.store.lock import FolderLock
from chutesim.mc.worker import data_columns


class MemorySink:
    """A run's chunks held in memory (no ``out``)."""

    #: No file holds the results.
    path: Path | None = None

    def __init__(self) -> None:
        self._parts: dict[int, dict[str, Any]] = {}

    def covered(self) -> list[tuple[int, int]]:
        return [(s, len(c["index"])) for s, c in self._parts.items()]

    def add(self, start: int, cols: Mapping[str, Any]) -> None:
        self._parts[start] = data_columns(cols)

    def column(self, name: str, n: int) -> np.ndarray:
        pieces = [self._parts[s][name] for s in sorted(self._parts)]
        return np.concatenate(pieces)[:n] if pieces else np.zeros(0)

    def verify(self) -> list[str]:
        return []

    def close(self) -> None:
        pass

    def finish(self, n: int) -> MemoryReader:
        starts = sorted(self._parts)
        names = list(self._parts[starts[0]]) if starts else []
        cols = {name: np.concatenate([self._parts[s][name] for s in starts]) for name in names}
        return MemoryReader(cols, n)


class _Damaged:
    """An existing manifest that cannot be used: the file and why."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        self.reason = reason


class DiskSink:
    """Chunk files + manifest in a parts directory, merged into one file at the end.

    The folder is locked for the sink's life (:class:`FolderLock`; :meth:`close` lets go).
    Each chunk's SHA-256 and row range are recorded in ``manifest.json`` (key ``chunks``)
    before the chunk is renamed into place; on resume (at construction, before anything
    runs) and before the merge, :meth:`verify` checks every chunk and the merged file
    against their records and their ``index`` column, and deletes the damaged ones with a
    :class:`~chutesim.errors.DamagedResultsWarning` naming each, so that they run again.
    Temporary files carry this sink's tag; only those are ever cleaned up."""

    def __init__(self, out: str | Path, fmt: str | None, manifest: dict[str, Any], resume: bool):
        out = Path(out)
        if out.suffix in (".parquet", ".npz"):
            self.final = out
            self.parts_dir = out.with_name(out.name + ".parts")
            self.fmt = resolve_fmt(out.suffix[1:] if fmt is None else fmt)
            if self.fmt != out.suffix[1:]:
                raise ValueError(f"out={str(out)!r} does not match fmt={fmt!r}")
            self.dir_mode = False
        else:
            self.parts_dir = out
            # Resuming without a format keeps the one already there (merged file or chunks).
            existing = [out / f"results.{f}" for f in FORMATS if (out / f"results.{f}").exists()]
            existing += [p.path for p in self._chunk_files()]
            self.fmt = resolve_fmt(fmt) if not existing or fmt else existing[0].suffix[1:]
            self.final = out / f"results.{self.fmt}"
            self.dir_mode = True
        self.tag = run_tag()
        self.manifest: dict[str, Any] = {**manifest, "chunks": {}, "final": None}
        self.manifest_path = self.parts_dir / "manifest.json"
        self._finished = False
        self.parts_dir.mkdir(parents=True, exist_ok=True)
        self.lock = FolderLock(self.parts_dir)
        self.lock.acquire()
        try:
            self._open(out, resume)
        except BaseException:
            self.close()
            raise

    def _open(self, out: Path, resume: bool) -> None:
        old = self._existing_manifest()
        if isinstance(old, _Damaged):
            if resume:
                raise DamagedResultsError(
                    f"{old.path}: {old.reason}, so the results in {out} cannot be verified "
                    f"and resumed. To start over, run with --no-resume (resume=False) or "
                    f"delete {self.parts_dir if self.dir_mode else out}",
                    str(old.path),
                )
            self._clear()
        elif old is not None and old.get("hash") != self.manifest["hash"]:
            if resume:
                raise ChutesimError(
                    f"{out} holds results of a different study (scenario, dispersions, seed, "
                    "integrator settings or chutesim version differ): run with --no-resume "
                    "(resume=False) to overwrite them, or give another output"
                )
            self._clear()
        elif not resume:
            self._clear()
        elif old is not None:
            chunks = old.get("chunks")
            self.manifest["chunks"] = dict(chunks) if isinstance(chunks, Mapping) else {}
            final = old.get("final")
            self.manifest["final"] = dict(final) if isinstance(final, Mapping) else None
        self._write_manifest()
        self.verify()

    @property
    def path(self) -> Path:
        """The file the results are merged into."""
        return self.final

    # -- manifest ---------------------------------------------------------------------------

    def _existing_manifest(self) -> dict[str, Any] | _Damaged | None:
        if self.manifest_path.exists():
            try:
                m = json.loads(self.manifest_path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                return _Damaged(self.manifest_path, f"the manifest is unreadable ({exc})")
            if not isinstance(m, dict) or not isinstance(m.get("hash"), str):
                return _Damaged(self.manifest_path, "the manifest is damaged (no study hash)")
            return m
        for f in self._finals():
            m = Part(f, 0).manifest()
            if m is None or not isinstance(m.get("hash"), str):
                return _Damaged(f, "its embedded manifest is missing or unreadable")
            return m
        chunks = self._chunk_files()
        if chunks:
            return _Damaged(
                self.manifest_path,
                f"the manifest is missing beside {len(chunks)} chunk file(s) "
                f"(e.g. {chunks[0].path.name})",
            )
        return None

    def _write_manifest(self) -> None:
        tmp = tmp_path(self.manifest_path, self.tag)
        tmp.write_text(json.dumps(self.manifest, indent=1), encoding="utf-8")
        os.replace(tmp, self.manifest_path)

    def _embedded_manifest(self) -> str:
        """The manifest stored inside the merged file (without the file records)."""
        return json.dumps({k: v for k, v in self.manifest.items() if k not in ("chunks", "final")})

    def _finals(self) -> list[Path]:
        if self.dir_mode:
            return [p for p in (self.parts_dir / f"results.{f}" for f in FORMATS) if p.exists()]
        return [self.final] if self.final.exists() else []

    def _chunk_files(self) -> list[Part]:
        if not self.parts_dir.is_dir():
            return []
        parts = []
        for p in self.parts_dir.iterdir():
            m = CHUNK_RE.match(p.name)
            if m:
                parts.append(Part(p, int(m.group(1)), int(m.group(2))))
        return parts

    def _clear(self) -> None:
        for f in self._finals():
            f.unlink()
        for p in self._chunk_files():
            p.path.unlink()
        if self.manifest_path.exists():
            self.manifest_path.unlink()
        self.manifest["chunks"] = {}
        self.manifest["final"] = None

    # -- verification -----------------------------------------------------------------------

    def verify(self) -> list[str]:
        """Checks every chunk (checksum and range against its manifest record, its ``index``
        column against its name) and the merged file; deletes each damaged one with a
        :class:`~chutesim.errors.DamagedResultsWarning` naming it (its rows then run again)
        and returns their paths. Records of files that are gone are dropped."""
        records: dict[str, Any] = self.manifest["chunks"]
        damaged: list[tuple[Part, str]] = []
        present = set()
        for part in sorted(self._chunk_files(), key=lambda p: p.start):
            present.add(part.path.name)
            reason = record_problem(part, records.get(part.path.name))
            if reason is not None:
                damaged.append((part, reason))
        changed = False
        for name in [k for k in records if k not in present]:
            del records[name]  # lost (e.g. the run died before renaming it): rows run again
            changed = True
        finals = self._finals()
        for f in finals:
            rec = self.manifest["final"]
            part = Part(f, 0, rec.get("count") if rec and rec.get("file") == f.name else None)
            try:
                count = part.count
            except Exception as exc:  # unreadable footer / header
                damaged.append((Part(f, 0, 0), f"unreadable ({type(exc).__name__}: {exc})"))
                continue
            if rec is not None and rec.get("file") == f.name:
                reason = record_problem(part, {"start": 0, **rec})
            else:  # a merged single file carries no checksum of itself: check its rows
                reason = index_problem(part, 0, count)
            if reason is not None:
                damaged.append((part, reason))
        for part, reason in damaged:
            rows = f"rows {part.start}..{part.end - 1}" if part.count else "its rows"
            warnings.warn(
                f"damaged Monte Carlo results file {part.path}: {reason}; deleted, {rows} "
                "will be run again",
                DamagedResultsWarning,
                stacklevel=4,
            )
            part.path.unlink()
            records.pop(part.path.name, None)
            if part.path in finals:
                self.manifest["final"] = None
            changed = True
        if changed:
            self._write_manifest()
        return [str(p.path) for p, _ in damaged]

    # -- rows -------------------------------------------------------------------------------

    def _parts(self) -> list[Part]:
        return [Part(f, 0) for f in self._finals()] + self._chunk_files()

    def covered(self) -> list[tuple[int, int]]:
        return [(p.start, p.count) for p in self._parts()]

    def add(self, start: int, cols: Mapping[str, Any]) -> None:
        """Writes one chunk: temp file, its checksum recorded in the manifest, then renamed
        into place (a chunk file on disk always has its record)."""
        count = len(cols["index"])
        problem = range_problem(np.asarray(cols["index"]), start, count)
        if problem is not None:  # the core's rows are its index: never expected
            raise ChutesimError(f"chunk at sample {start}: {problem}")
        path = self.parts_dir / f"chunk-{start:012d}-{count:09d}.{self.fmt}"
        tmp = tmp_path(path, self.tag)
        try:
            write_file(tmp, path.suffix, data_columns(cols))
            self.manifest["chunks"][path.name] = {
                "start": start,
                "count": count,
                "sha256": sha256_file(tmp),
            }
            self._write_manifest()
            os.replace(tmp, path)
        finally:
            if tmp.exists():
                tmp.unlink()

    def column(self, name: str, n: int) -> np.ndarray:
        parts, _ = contiguous(self._parts())
        return gather(parts, name, n)

    def finish(self, n: int) -> PartsReader:
        """Merges the contiguous rows into the final file (streamed, atomic; its checksum is
        recorded in the manifest in directory mode); returns a reader of its first ``n``
        rows. Call :meth:`verify` first."""
        parts, end = contiguous(self._parts())
        chunks = [p for p in parts if p.path != self.final]
        if chunks or not self.final.exists():
            self._merge(parts, end)
            merged = {p.path for p in chunks}
            for p in self._chunk_files():
                if p.path in merged:
                    p.path.unlink()
                    self.manifest["chunks"].pop(p.path.name, None)
            for f in self._finals():
                if f != self.final:
                    f.unlink()
        if self.dir_mode:
            self._write_manifest()
        elif self.manifest_path.exists() and not self._chunk_files():
            self.manifest_path.unlink()  # the merged file carries it
        self._finished = True
        return PartsReader([Part(self.final, 0, end)], min(n, end))

    def close(self) -> None:
        """Removes this run's temporary files, lets go of the folder lock and, for a
        single-file output whose merge is done, removes the emptied parts directory."""
        if self.parts_dir.is_dir():
            for tmp in self.parts_dir.glob(f".*.tmp-{self.tag}-*"):
                tmp.unlink()
        self.lock.release()
        if not self.dir_mode and self._finished and self.parts_dir.is_dir():
            if not any(self.parts_dir.iterdir()):
                self.parts_dir.rmdir()

    def _merge(self, parts: Sequence[Part], end: int) -> str:
        """Writes the merged file; returns its SHA-256."""
        manifest = self._embedded_manifest()
        tmp = tmp_path(self.final, self.tag)

        def pieces() -> Iterator[dict[str, Any]]:
            pos = 0
            for p in parts:
                cols = p.columns()
                problem = range_problem(np.asarray(cols["index"]), p.start, p.count)
                if problem is not None:
                    raise DamagedResultsError(
                        f"{p.path} changed while the run was merging it ({problem}): run the "
                        "same command again, the resume will find it and run it again",
                        str(p.path),
                    )
                lo = pos - p.start
                if lo:
                    cols = {k: v[lo:] for k, v in cols.items()}
                pos = p.end
                yield cols

        try:
            scratch = self.parts_dir / f".merge-{self.tag}-{uuid.uuid4().hex[:8]}"
            format_module(self.final.suffix).merge(pieces(), end, tmp, manifest, scratch)
            digest = sha256_file(tmp)
            if self.dir_mode:
                self.manifest["final"] = {"file": self.final.name, "count": end, "sha256": digest}
                self._write_manifest()
            os.replace(tmp, self.final)
        finally:
            if tmp.exists():
                tmp.unlink()
        return digest


#: Either sink.
Sink = Union[MemorySink, DiskSink]


def open_sink(
    out: str | Path | None, fmt: str | None, manifest: dict[str, Any], resume: bool
) -> Sink:
    """The sink of a run: in memory when ``out`` is None (``fmt`` is still checked), else a
    :class:`DiskSink` in ``out`` (locked, and verified when it resumes)."""
    if out is None:
        if fmt is not None:
            resolve_fmt(fmt)
        return MemorySink()
    return DiskSink(out, fmt, manifest, resume)
