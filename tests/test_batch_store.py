"""Batch output store: resume after kills at every point, temporary files, layout, self-describing chunks.

Reference for every resumed run: the same description run once without interruption; resumed
results must be bit-identical (every column, every row once, in order) and give the same summary.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_batch import _desc, _table  # noqa: E402

import transfer_planner.batch.store as store_mod  # noqa: E402
from transfer_planner.batch import run_batch  # noqa: E402
from transfer_planner.batch.store import LOG, BatchStore, read_chunk_metadata  # noqa: E402

SRC = str(Path(__file__).resolve().parents[1] / "src")


class Killed(Exception):
    pass


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = _desc(64 * 2)  # 3 patients, 1215 rows, 10 chunks
    out = tmp_path_factory.mktemp("ref") / "ref"
    run_batch(d, out, progress=False, figures=False)
    return d, out


def _same_as_reference(out: Path, reference) -> None:
    d, ref = reference
    assert _table(out).equals(_table(ref))
    assert (out / "summary.csv").read_bytes() == (ref / "summary.csv").read_bytes()
    assert not list(out.rglob("*.tmp")) and not (out / LOG).exists()


def test_resume_after_kills_at_every_point_of_a_chunk(tmp_path, monkeypatch, reference):
    d, _ = reference
    out = tmp_path / "run"

    def kill_after(n):
        def hook(kind, k):
            if hook.seen == n:
                raise Killed
            hook.seen += 1
        hook.seen = 0
        return hook

    # 1. killed between chunks: three chunks logged
    with pytest.raises(Killed):
        run_batch(d, out, progress=False, figures=False, on_chunk=kill_after(2))
    store = BatchStore.check(out, d)
    assert store.done("human") == {0, 1, 2}
    assert not (out / "summary.csv").exists()
    # 2. killed after chunk 3's file is in place, before its log line: not done, recomputed later
    real_append = BatchStore._append_log

    def no_append(self, line):
        raise Killed

    monkeypatch.setattr(BatchStore, "_append_log", no_append)
    with pytest.raises(Killed):
        run_batch(d, out, progress=False, figures=False)
    assert store.chunk_path("human", 3).is_file() and store.done("human") == {0, 1, 2}
    # 3. killed in the middle of the log append: half a line at the end of the log
    def half_append(self, line):
        real_append(self, line[: len(line) // 2])
        raise Killed

    monkeypatch.setattr(BatchStore, "_append_log", half_append)
    with pytest.raises(Killed):
        run_batch(d, out, progress=False, figures=False)
    assert not (out / LOG).read_bytes().endswith(b"\n")
    assert store.done("human") == {0, 1, 2}  # the cut line does not count
    monkeypatch.setattr(BatchStore, "_append_log", real_append)
    # 4. a killed atomic write leaves its temporary file (planted here, named as io.write_bytes_atomic names them)
    planted = [out / "human" / ".chunk-000005.parquet.k3j2_x.tmp", out / ".manifest.json.a1b2.tmp"]
    for f in planted:
        f.write_bytes(b"PAR1 half a file")
    result = run_batch(d, out, progress=False, figures=False)
    assert result.success and result.chunks_computed["human"] == d.n_chunks - 3
    assert not any(f.exists() for f in planted)
    _same_as_reference(out, reference)
    again = run_batch(d, out, progress=False, figures=False)  # nothing left: nothing recomputed
    assert again.chunks_computed["human"] == 0
    _same_as_reference(out, reference)


def test_manifest_is_written_a_fixed_number_of_times_whatever_the_chunk_count(tmp_path, monkeypatch):
    """Per chunk: one file and one log line; the manifest is written at the start and at the end
    only (twice, whether 1 or 19 chunks), so the cost per chunk does not grow with the run."""
    calls = []
    real = store_mod.write_json_atomic
    monkeypatch.setattr(store_mod, "write_json_atomic", lambda path, payload, **kw: (calls.append(Path(path).name), real(path, payload, **kw))[1])
    real_append = BatchStore._append_log
    for chunk, n_chunks in ((64 * 20, 1), (64, 19)):
        calls.clear()
        appended = []
        monkeypatch.setattr(BatchStore, "_append_log", lambda self, line: (appended.append(line), real_append(self, line))[1])
        d = _desc(chunk)
        assert d.n_chunks == n_chunks
        run_batch(d, tmp_path / f"c{chunk}", progress=False, figures=False)
        assert calls == ["description.json", "manifest.json", "manifest.json"]
        assert len(appended) == n_chunks and max(map(len, appended)) < 400
        m = json.loads((tmp_path / f"c{chunk}" / "manifest.json").read_text())
        assert m["complete"] and sorted(map(int, m["chunks"]["human"])) == list(range(n_chunks))


_KILLER = """
import os, signal, sys
import transfer_planner.batch.store as store_mod
sys.path.insert(0, {tests!r})
from test_batch import _desc
from transfer_planner.batch import run_batch
real = store_mod.write_bytes_atomic
def dying_write(path, data):
    if path.name == "chunk-000004.parquet":  # SIGKILL halfway through this chunk's temporary file
        import tempfile
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".", suffix=".tmp")
        os.write(fd, data[: len(data) // 2])
        os.kill(os.getpid(), signal.SIGKILL)
    return real(path, data)
store_mod.write_bytes_atomic = dying_write
run_batch(_desc(64 * 2), {out!r}, progress=False, figures=False)
"""


def test_sigkill_during_a_chunk_write_then_resume(tmp_path, reference):
    d, _ = reference
    out = tmp_path / "killed"
    code = _KILLER.format(tests=str(Path(__file__).parent), out=str(out))
    env = os.environ | {"PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), "OMP_NUM_THREADS": "1"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    left = list((out / "human").glob(".chunk-000004.parquet.*.tmp"))
    assert len(left) == 1  # what the issue saw: the killed write's temporary file
    assert BatchStore.check(out, d).done("human") == {0, 1, 2, 3}
    result = run_batch(d, out, progress=False, figures=False)
    assert result.chunks_computed["human"] == d.n_chunks - 4
    assert not left[0].exists()
    _same_as_reference(out, reference)


def test_human_only_run_creates_only_its_folders(reference):
    d, ref = reference
    assert sorted(p.name for p in ref.iterdir()) == ["description.json", "human", "manifest.json", "summary.csv"]


def test_a_chunk_file_read_alone_describes_itself(reference):
    """One chunk file, no manifest: its rows carry the patient id, its metadata the run's axes with
    units, its patients and each column's unit; the grid values decode from the flat row index."""
    d, ref = reference
    f = ref / "human" / "chunk-000003.parquet"  # rows 384..511: patients 0 and 1 (405 rows each)
    meta = read_chunk_metadata(f)
    t = pq.read_table(f)
    assert meta["rows"] == [384, 512] and meta["pass"] == "human" and meta["description_sha256"] == d.sha256()
    rows = t.column("row").to_numpy()
    assert np.array_equal(rows, np.arange(384, 512))
    axes = meta["axes"]
    assert meta["flat_order"] == ["patient", *(a["name"] for a in axes)]
    per_patient = int(np.prod([a["n"] for a in axes]))
    ids = {p["index"]: p["patient_id"] for p in meta["patients"]}
    assert sorted(ids) == [0, 1]
    assert t.column("patient_id").to_pylist() == [ids[r // per_patient] for r in rows]
    # grid values from the metadata's axes alone (evenly spaced, ends included) and the flat C order
    local = np.unravel_index(rows % per_patient, [a["n"] for a in axes])
    for j, a in enumerate(axes):
        column = {"trunk": "trunk_deg", "hip": "hip_deg", "knee": "knee_deg", "neck": "neck_deg", "mu": "mu"}.get(a["name"])
        if column is not None:
            assert np.array_equal(t.column(column).to_numpy(), np.linspace(a["low"], a["high"], a["n"])[local[j]])
            assert meta["units"][column] == a["unit"]
    hip = next(a for a in axes if a["name"] == "hip")
    assert (hip["unit"], hip["n"]) == ("deg", 5)
    frac = next(a for a in axes if a["name"] == "d_b_frac")  # a fraction axis: the column holds metres
    assert frac["unit"] == "1" and meta["units"]["d_back_m"] == "m"
    for p in meta["patients"]:
        assert d.patients[p["index"]].to_dict() == {k: v for k, v in p.items() if k != "index"}
    assert meta["units"]["peak_back_kPa"] == "kPa" and meta["units"]["ok:contact/back/pressure"] == "bool"
    assert set(meta["units"]) == set(t.column_names)
