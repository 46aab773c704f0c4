"""Run a batch description: every chunk, locally or on a Dask cluster, resumable; then the summary.

``run_batch(description, out)`` evaluates the chunks the folder's manifest does not list yet
(``store``), each into its own Parquet file, with a tqdm progress bar (rate and ETA) per pass:
the human side first, then, with ``description.robot``, the slower robot pass. When every chunk is
done it writes ``summary.csv`` and the figures and marks the manifest complete.

With ``scheduler`` (``tcp://host:8786``) or ``client`` the same chunk function runs on Dask
workers; results come back to this process, which alone writes files, so a worker that dies
costs the chunk it was computing: the scheduler gives it to another worker and its file is written
once, when it arrives. Chunks are submitted a few per worker at a time, so memory stays bounded.
"""

from __future__ import annotations

import contextlib
import enum
import logging
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from transfer_planner.batch.description import BatchDescription
from transfer_planner.batch.store import BatchStore, table_bytes

__all__ = ["BatchResult", "BatchStatus", "run_batch"]

log = logging.getLogger(__name__)


class BatchStatus(enum.Enum):
    COMPLETE = "complete"
    """Every chunk evaluated; summary and figures written."""


@dataclass(frozen=True, slots=True)
class BatchResult:
    """Outcome of a run: where the files are, how fast each pass ran (rows evaluated now / wall s)."""

    status: BatchStatus
    message: str
    path: Path
    n_rows: int
    chunks_computed: dict
    """Pass → chunks evaluated by this call (the others were done before: resumed)."""
    rate_rows_per_s: dict
    """Pass → placements per second of this call (``None`` when nothing was left to do)."""
    feasible_fraction: float

    @property
    def success(self) -> bool:
        return self.status is BatchStatus.COMPLETE


def chunk_table_bytes(description: BatchDescription, kind: str, start: int, columns: dict) -> bytes:
    """The Parquet bytes of a chunk's columns, with ``patient_id`` after ``patient`` and the
    chunk's self-description in the file metadata (``store.chunk_metadata``)."""
    from transfer_planner.batch.evaluate import column_units
    from transfer_planner.batch.store import chunk_metadata, patient_id_column

    cols = {}
    for name, values in columns.items():
        cols[name] = values
        if name == "patient":
            cols["patient_id"] = patient_id_column(description, values)
    stop = start + len(columns["row"])
    return table_bytes(cols, chunk_metadata(description, kind, start, stop, column_units(cols)))


def human_chunk(description: BatchDescription, k: int, threads: int = 1) -> tuple[int, bytes, int]:
    """Evaluate human chunk ``k``: ``(k, parquet bytes, rows)`` (module level: runs on Dask workers)."""
    from transfer_planner.batch.evaluate import evaluate_rows

    start, stop = description.chunk_rows(k)
    with single_blas_thread():
        return k, chunk_table_bytes(description, "human", start, evaluate_rows(description, start, stop, threads=threads)), stop - start


def robot_chunk(description: BatchDescription, k: int, threads: int = 1) -> tuple[int, bytes, int]:
    """Evaluate robot chunk ``k`` (see ``human_chunk``)."""
    from transfer_planner.batch.robot_pass import evaluate_robot_rows

    start, stop = description.chunk_rows(k)
    return k, chunk_table_bytes(description, "robot", start, evaluate_robot_rows(description, start, stop)), stop - start


def plan_chunk(description: BatchDescription, k: int, threads: int = 1) -> tuple[int, bytes, int]:
    """Plan patient ``k``: ``(k, JSON record bytes, 1)`` (``batch.plans``)."""
    from transfer_planner.batch.plans import plan_record_bytes

    return k, plan_record_bytes(description, k), 1


_TASKS = {"human": human_chunk, "robot": robot_chunk, "plan": plan_chunk}


_BLAS_LIMIT = {"depth": 0, "lock": threading.Lock(), "context": None}


@contextlib.contextmanager
def single_blas_thread():
    """Context: one BLAS thread while chunks are evaluated. The network's GEMMs are small (64 × 65
    by 65 × 4096 per block) and the parallelism is over blocks and chunks, so BLAS threads only
    compete with it: on this shared 2-core machine an 81 × 81 × 6 × 48-patient run took 18.4 s with
    OpenBLAS's default threads against 5.7 s with one (``--threads 2``). Uses ``threadpoolctl``
    (the ``cluster`` extra) when installed; without it, set ``OMP_NUM_THREADS=1`` before Python
    starts (warned once).

    The limit is process-wide, and setting it costs about 3 ms (threadpoolctl inspects the loaded
    libraries), so nested or concurrent uses inside an active one cost nothing: ``run_batch``
    enters it once per run, not once per chunk."""
    with _BLAS_LIMIT["lock"]:
        outer = _BLAS_LIMIT["depth"] == 0
        _BLAS_LIMIT["depth"] += 1
        if outer:
            _BLAS_LIMIT["context"] = _blas_limit_context()
            _BLAS_LIMIT["context"].__enter__()
    try:
        yield
    finally:
        with _BLAS_LIMIT["lock"]:
            _BLAS_LIMIT["depth"] -= 1
            if _BLAS_LIMIT["depth"] == 0:
                context, _BLAS_LIMIT["context"] = _BLAS_LIMIT["context"], None
                context.__exit__(None, None, None)


def _blas_limit_context():
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        if not getattr(single_blas_thread, "warned", False):
            single_blas_thread.warned = True
            log.warning("threadpoolctl is not installed: BLAS threads are not limited; set OMP_NUM_THREADS=1 (or install the cluster extra)")
        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")


def run_batch(
    description: BatchDescription,
    out,
    *,
    scheduler: str | None = None,
    client=None,
    threads: int = 1,
    progress: bool = True,
    on_chunk=None,
    figures: bool = True,
) -> BatchResult:
    """Evaluate every chunk not yet done in ``out``, then write the summary and figures.

    Parameters
    ----------
    description : BatchDescription
    out : path or BatchStore
        Output folder (new, empty, or holding this run: resumed).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``); ``client``: an existing
        ``dask.distributed.Client`` instead.
    threads : int
        Local runs: chunks evaluated concurrently (one thread each; a run of a single chunk
        evaluates its blocks on ``threads`` threads instead). Results do not depend on it.
    progress : bool
        Show tqdm bars (stderr).
    on_chunk : callable, optional
        ``on_chunk(kind, k)`` after chunk ``k`` of pass ``kind`` is recorded (progress hooks, tests).
    figures : bool
        Write the PNG figures.
    """
    store = out if isinstance(out, BatchStore) else BatchStore.check(out, description)
    store.open()
    own_client = None
    if client is None and scheduler is not None:
        from dask.distributed import Client

        client = own_client = Client(scheduler)
    passes = ("plan",) if description.plan else ("human", "robot") if description.robot else ("human",)
    try:
        computed, rates = {}, {}
        with single_blas_thread() if client is None else contextlib.nullcontext():  # once per run (3 ms each time)
            for kind in passes:
                computed[kind], rates[kind] = _run_pass(store, kind, client, threads, progress, on_chunk)
    finally:
        if own_client is not None:
            own_client.close()
    if description.plan:
        records = _finish_plans(store, figures, computed)
        n_feasible = sum(bool(r["feasible"]) for r in records)
        msg = (f"{len(records)} patients planned, {n_feasible} feasible; plan: {computed['plan']} now"
               + (f" at {rates['plan']:.3g} patients/s" if rates["plan"] else " (all done before)"))
        return BatchResult(BatchStatus.COMPLETE, msg, store.path, len(records), computed, rates, n_feasible / max(len(records), 1))
    summary = _finish(store, figures, computed)
    total = int(summary.n_rows.sum())
    frac = float(summary.n_feasible.sum() / max(total, 1))
    msg = f"{total} combinations, {100 * frac:.1f} % feasible; " + ", ".join(
        f"{k}: {computed[k]} chunks now" + (f" at {rates[k]:.3g} placements/s" if rates[k] else " (all done before)") for k in computed
    )
    return BatchResult(BatchStatus.COMPLETE, msg, store.path, description.n_rows, computed, rates, frac)


def _run_pass(store: BatchStore, kind: str, client, threads: int, progress: bool, on_chunk) -> tuple[int, float | None]:
    from tqdm import tqdm

    d = store.description
    done = store.done(kind)
    pending = [k for k in range(store.n_items(kind)) if k not in done]
    rows_done = sum(store.item_rows(kind, k)[1] - store.item_rows(kind, k)[0] for k in done)
    if pending and client is None and kind != "plan":
        from transfer_planner.batch.evaluate import patient_context

        patient_context(d, d.chunk_rows(pending[0])[0] // d.rows_per_patient)  # models, weights, robot: once, before the clock
    total = len(d.patients) if kind == "plan" else d.n_rows
    bar = tqdm(total=total, initial=rows_done, unit="patient" if kind == "plan" else "placement", unit_scale=kind != "plan",
               desc=kind, disable=not progress, smoothing=0.1, dynamic_ncols=True)
    t0 = time.perf_counter()
    rows_now = 0
    try:
        for k, data, n in _results(d, kind, pending, client, threads):
            store.write_chunk(kind, k, data, n)
            rows_now += n
            bar.update(n)
            if on_chunk is not None:
                on_chunk(kind, k)
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    return len(pending), (rows_now / wall if rows_now and wall > 0 else None)


def _windowed(pool, task, d: BatchDescription, pending: list[int], width: int):
    """Results of ``task(d, k, 1)`` for ``k`` in ``pending``, in order, at most ``width`` in flight."""
    queue = list(pending)
    window = [pool.submit(task, d, queue.pop(0), 1) for _ in range(min(width, len(queue)))]
    while window:
        result = window.pop(0).result()
        if queue:
            window.append(pool.submit(task, d, queue.pop(0), 1))
        yield result


def _results(d: BatchDescription, kind: str, pending: list[int], client, threads: int):
    task = _TASKS[kind]
    if client is None and kind == "plan" and threads > 1 and len(pending) > 1:
        # IPOPT solves hold the GIL for long stretches: one process per concurrent patient
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(threads, mp_context=multiprocessing.get_context("spawn")) as pool:
            yield from _windowed(pool, task, d, pending, threads + 1)
        return
    if client is None:
        if threads <= 1 or len(pending) <= 1:
            for k in pending:
                yield task(d, k, threads)
            return
        # several chunks at once, one thread each (evaluation and Parquet encoding release the
        # GIL): the file work of one chunk overlaps the evaluation of the next; at most
        # ``threads + 1`` chunks are in memory
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(threads) as pool:  # run_batch holds the one-BLAS-thread limit
            yield from _windowed(pool, task, d, pending, threads + 1)
        return
    from dask.distributed import as_completed

    n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    window = 2 * n_workers
    [d_future] = client.scatter([d], broadcast=True, hash=False)
    queue = list(pending)
    running = as_completed()
    for _ in range(min(window, len(queue))):
        k = queue.pop(0)
        running.add(client.submit(task, d_future, k, key=f"batch-{kind}-{d.sha256()[:12]}-{k}", retries=2))
    for future in running:
        k, data, n = future.result()
        future.release()
        yield k, data, n
        if queue:
            k = queue.pop(0)
            running.add(client.submit(task, d_future, k, key=f"batch-{kind}-{d.sha256()[:12]}-{k}", retries=2))


def _finish_plans(store: BatchStore, figures: bool, computed: dict) -> list[dict]:
    """``plans.csv`` (and ``figures/population_plans.png``) from the per-patient records."""
    import json

    import numpy as np

    from transfer_planner.batch.plans import plans_csv
    from transfer_planner.io import write_text_atomic

    d = store.description
    records = [json.loads(f.read_text()) for f in store.chunk_files("plan")]
    write_text_atomic(store.path / "plans.csv", plans_csv(records))
    written = ["plans.csv"]
    if figures and len(records) > 1:
        from types import SimpleNamespace

        from transfer_planner.batch.figures import population_figure

        ok = np.array([bool(r["feasible"]) for r in records])
        best = {c: np.array([r.get(c) if r.get(c) is not None else np.nan for r in records], dtype=float)
                for c in ("d_back_m", "d_thigh_m", "peak_back_kPa")}
        view = SimpleNamespace(best=best, best_row=np.where(ok, 0, -1))
        (store.path / "figures").mkdir(exist_ok=True)
        written.append(str(population_figure(store.path / "figures" / "population_plans.png", d, view,
                                             title="per-patient plans (planner optimum)").relative_to(store.path)))
    store.mark_complete({"outputs": written})
    return records


def _finish(store: BatchStore, figures: bool, computed: dict):
    """Summary table and figures (kept as they are when nothing was computed and they exist)."""
    from transfer_planner.batch.figures import heatmap_figure, population_figure
    from transfer_planner.batch.summary import reduce_run, summary_csv
    from transfer_planner.io import write_text_atomic

    d = store.description
    summary = reduce_run(store)
    manifest = store.manifest()
    if manifest.get("complete") and not any(computed.values()) and all((store.path / f).is_file() for f in manifest.get("outputs", ())):
        if not figures or any(f.startswith("figures/") for f in manifest["outputs"]):
            return summary
    write_text_atomic(store.path / "summary.csv", summary_csv(store, summary))
    written = ["summary.csv"]
    if figures:
        fig_dir = store.path / "figures"
        fig_dir.mkdir(exist_ok=True)
        for p in summary.heatmaps:
            pid = d.patients[p].patient_id
            written.append(str(heatmap_figure(fig_dir / f"heatmap_back_pressure_{pid}.png", d, summary, p).relative_to(store.path)))
        if len(d.patients) > 1:
            import numpy as np

            from transfer_planner.batch.summary import grid_edges

            at_edge = np.array([bool(grid_edges(d, int(r))) for r in summary.best_row])
            written.append(str(population_figure(fig_dir / "population.png", d, summary, at_edge=at_edge).relative_to(store.path)))
    store.mark_complete({"outputs": written})
    return summary
