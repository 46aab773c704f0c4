"""Resumable output of a batch run: one Parquet file per chunk, a manifest and a completion log.

Layout of the output folder::

    description.json            what the run is: scenario, axes, patients, chunking (written once)
    manifest.json               the description's SHA-256; when the run is complete, every chunk
    chunks.log                  while the run is going on: one JSON line per finished chunk
    human/chunk-000000.parquet  rows [0, chunk_size) of the human-side pass, ...
    robot/chunk-000000.parquet  the robot pass of the same rows (``--robot`` only)
    plan/patient-000000.json    per-patient planning (``--plan`` only): one record per patient
    summary.csv, figures/       written when every chunk is done

Every file is written atomically (temporary file + ``os.replace``): a reader never sees half a
file. A chunk counts as done once its line is in ``chunks.log`` (file name, rows, bytes,
SHA-256), appended after its file is in place: the cost per chunk is one file write and one
short append, whatever the number of chunks (the manifest is not rewritten per chunk). When the
last chunk is done the log is compacted into ``manifest.json`` (with ``complete: true``) and
removed. A run killed at any point and started again with the same description (and folder)
recomputes exactly the chunks not logged — a chunk written but not yet logged is recomputed and
replaced by identical content; a half-written last log line (killed mid-append) is dropped; the
temporary files of a write that was killed are removed — so nothing is lost or duplicated.

Each Parquet file describes itself: a ``patient_id`` column, and in the file's key-value metadata
(key ``transfer_planner.batch``, JSON) the run's SHA-256, the chunk's rows, the grid axes (name,
unit, low, high, points), the chunk's patients (id, sex, height, mass, age group) and every
column's unit (``chunk_metadata``; read it with ``read_chunk_metadata``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path

from transfer_planner.batch.description import BatchDescription
from transfer_planner.errors import InputError
from transfer_planner.io import OutputDir, write_bytes_atomic, write_json_atomic

__all__ = ["FORMAT", "KINDS", "LOG", "METADATA_KEY", "BatchStore", "chunk_metadata", "read_chunk_metadata", "table_bytes"]

FORMAT = "transfer_planner.batch/1"
KINDS = ("human", "robot", "plan")
LOG = "chunks.log"
METADATA_KEY = b"transfer_planner.batch"


def table_bytes(columns: dict, metadata: dict | None = None) -> bytes:
    """A Parquet file of ``columns`` (name → numpy or pyarrow array), as bytes.

    zstd without dictionary encoding: measured on a 203 391-row chunk, 0.10 s and 8.8 MB (43 bytes
    per row) against 0.93 s and 14.1 MB with pyarrow's default dictionary pages (float columns
    have almost no repeated values, so the dictionary attempt only costs time); text columns
    (``patient_id``) are dictionary-encoded. ``metadata``: stored as JSON under
    ``METADATA_KEY`` in the file's key-value metadata.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({k: v if isinstance(v, pa.Array) else pa.array(v) for k, v in columns.items()})
    if metadata is not None:
        table = table.replace_schema_metadata({METADATA_KEY: json.dumps(metadata, allow_nan=False, separators=(",", ":"))})
    dictionary = [f.name for f in table.schema if pa.types.is_string(f.type)]
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd", use_dictionary=dictionary or False)
    return buf.getvalue()


def patient_id_column(description: BatchDescription, patient_index):
    """``patient_id`` of each row (pyarrow string array) from the rows' patient index."""
    import numpy as np
    import pyarrow as pa

    idx = np.asarray(patient_index, dtype=np.int32)
    lo, hi = (int(idx.min()), int(idx.max())) if idx.size else (0, -1)
    ids = pa.array([p.patient_id for p in description.patients[lo : hi + 1]], type=pa.string())
    return pa.DictionaryArray.from_arrays(pa.array(idx - lo, type=pa.int32()), ids).dictionary_decode()


def chunk_metadata(description: BatchDescription, kind: str, start: int, stop: int, units: dict[str, str]) -> dict:
    """What makes one chunk file readable alone: run, rows, axes with units, its patients, column units."""
    per = description.rows_per_patient
    first, last = start // per, (max(stop, start + 1) - 1) // per
    return {
        "format": FORMAT,
        "pass": kind,
        "description_sha256": description.sha256(),
        "rows": [start, stop],
        "flat_order": ["patient", *(a.name for a in description.axes)],
        "axes": [a.to_dict() for a in description.axes],
        "patients": [{"index": i, **description.patients[i].to_dict()} for i in range(first, last + 1)],
        "units": units,
        "dtype": description.dtype,
        "device": description.device,
    }


def read_chunk_metadata(path) -> dict:
    """The ``chunk_metadata`` stored in one chunk file (reads only its footer)."""
    import pyarrow.parquet as pq

    return json.loads(pq.read_schema(path).metadata[METADATA_KEY])


@dataclass(frozen=True, slots=True)
class BatchStore:
    """The output folder of one run (see the module docstring). Build it with ``open``."""

    path: Path
    description: BatchDescription

    @classmethod
    def check(cls, path, description: BatchDescription) -> "BatchStore":
        """Fail now (one line) unless ``path`` is new, empty, or holds this very run; creates nothing."""
        out = OutputDir.check(path)
        p = out.path
        manifest = p / "manifest.json"
        if p.is_dir() and any(p.iterdir()):
            if not manifest.is_file():
                raise InputError("--out", str(p), "exists, is not empty and holds no batch manifest; use a new or empty folder")
            try:
                data = json.loads(manifest.read_text())
            except (OSError, ValueError) as exc:
                raise InputError("--out", str(p), f"manifest.json is unreadable ({exc.__class__.__name__}); use a new folder") from None
            if data.get("format") != FORMAT or data.get("description_sha256") != description.sha256():
                raise InputError(
                    "--out", str(p),
                    "holds a different batch run (scenario, grid, population, chunking, precision or --robot differ); "
                    "rerun with the same arguments to resume it, or use another folder",
                )
        return cls(p, description)

    @property
    def kinds(self) -> tuple[str, ...]:
        """The passes of this run, in order (only their folders are created)."""
        d = self.description
        return ("plan",) if d.plan else ("human", "robot") if d.robot else ("human",)

    def open(self) -> "BatchStore":
        """Create the folder and the manifest if new (the run's description is recorded first);
        on a resumed run, remove what a killed write left (temporary files, a half log line)."""
        self.path.mkdir(parents=True, exist_ok=True)
        for kind in self.kinds:
            (self.path / kind).mkdir(exist_ok=True)
        if not (self.path / "manifest.json").is_file():
            write_json_atomic(self.path / "description.json", self.description.to_dict() | {"sha256": self.description.sha256()})
            write_json_atomic(self.path / "manifest.json", self._new_manifest())
        self.remove_temporary_files()
        self._repair_log()
        return self

    def remove_temporary_files(self) -> list[Path]:
        """Delete the temporary files of atomic writes that were killed (``.NAME.XXXX.tmp``, from
        ``io.write_bytes_atomic``) in the folder, the pass folders and ``figures/``. Only the
        process running the batch writes into the folder, so none of them is in use."""
        removed = []
        for folder in (self.path, *(self.path / k for k in KINDS), self.path / "figures"):
            if folder.is_dir():
                for f in folder.glob(".*.tmp"):
                    if f.is_file():
                        f.unlink(missing_ok=True)
                        removed.append(f)
        return removed

    def _repair_log(self) -> None:
        """Cut a last line without its newline (a kill mid-append) so the next append starts a line."""
        log_path = self.path / LOG
        if not log_path.is_file():
            return
        data = log_path.read_bytes()
        if data and not data.endswith(b"\n"):
            with open(log_path, "r+b") as fh:
                fh.truncate(data.rfind(b"\n") + 1)

    def _new_manifest(self) -> dict:
        d = self.description
        return {
            "format": FORMAT,
            "description_sha256": d.sha256(),
            "n_rows": d.n_rows,
            "n_chunks": d.n_chunks,
            "chunks": {kind: {} for kind in self.kinds},
            "complete": False,
        }

    def manifest(self) -> dict:
        return json.loads((self.path / "manifest.json").read_text())

    def entries(self, kind: str) -> dict[str, dict]:
        """Chunk ``k`` (as text) → its record: those in the manifest (compacted) and in the log."""
        out = dict(self.manifest()["chunks"].get(kind, {}))
        log_path = self.path / LOG
        if log_path.is_file():
            for line in log_path.read_bytes().split(b"\n"):
                try:
                    entry = json.loads(line)
                except ValueError:
                    continue  # empty, or a line cut by a kill
                if isinstance(entry, dict) and entry.get("pass") == kind:
                    out[str(entry["chunk"])] = {k: v for k, v in entry.items() if k not in ("pass", "chunk")}
        return out

    def chunk_path(self, kind: str, k: int) -> Path:
        if kind == "plan":
            return self.path / kind / f"patient-{k:06d}.json"
        return self.path / kind / f"chunk-{k:06d}.parquet"

    def n_items(self, kind: str) -> int:
        """Chunks of a pass (patients for ``plan``)."""
        return len(self.description.patients) if kind == "plan" else self.description.n_chunks

    def item_rows(self, kind: str, k: int) -> tuple[int, int]:
        return (k, k + 1) if kind == "plan" else self.description.chunk_rows(k)

    def done(self, kind: str) -> set[int]:
        """Chunks of ``kind`` recorded (manifest or log) whose file is present with the recorded size."""
        out = set()
        for key, entry in self.entries(kind).items():
            f = self.path / entry["file"]
            if f.is_file() and f.stat().st_size == entry["bytes"]:
                out.add(int(key))
        return out

    def write_chunk(self, kind: str, k: int, data: bytes, n_rows: int) -> None:
        """Put chunk ``k``'s file in place (atomic), then append its line to the log.

        Constant cost per chunk: the file (one write, one fsync, one rename) and one append of
        about 200 bytes (a single ``write`` on an ``O_APPEND`` descriptor).
        """
        start, stop = self.item_rows(kind, k)
        if n_rows != stop - start:
            raise RuntimeError(f"{kind} chunk {k}: {n_rows} rows, expected {stop - start}")
        path = self.chunk_path(kind, k)
        write_bytes_atomic(path, data)
        entry = {
            "pass": kind, "chunk": k, "file": str(path.relative_to(self.path)), "start": start, "stop": stop,
            "n_rows": n_rows, "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest(),
        }
        self._append_log((json.dumps(entry, separators=(",", ":")) + "\n").encode())

    def _append_log(self, line: bytes) -> None:
        fd = os.open(self.path / LOG, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        try:
            os.write(fd, line)
        finally:
            os.close(fd)

    def mark_complete(self, extra: dict) -> None:
        """Compact the log into the manifest (every chunk, ``complete: true``), then drop the log."""
        manifest = self.manifest()
        manifest["chunks"] = {kind: dict(sorted(self.entries(kind).items(), key=lambda e: int(e[0]))) for kind in self.kinds}
        write_json_atomic(self.path / "manifest.json", manifest | {"complete": True} | extra)
        (self.path / LOG).unlink(missing_ok=True)

    def chunk_files(self, kind: str) -> list[Path]:
        """Files of every chunk of ``kind`` in row order (all must be done)."""
        entries = self.entries(kind)
        missing = [k for k in range(self.n_items(kind)) if str(k) not in entries]
        if missing:
            raise RuntimeError(f"{kind} chunks not done: {missing[:5]}{'...' if len(missing) > 5 else ''}")
        return [self.path / entries[str(k)]["file"] for k in range(self.n_items(kind))]
