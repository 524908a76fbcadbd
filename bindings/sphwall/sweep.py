"""Sweeps: a grid of runs in parallel, each result stored the moment it finishes.

    from sphwall.sweep import ResultStore, grid, run_sweep
    points = grid(np=[2500, 5000, 10000], b=[0.003, 0.01, 0.03])
    store = ResultStore("runs/calibration.sqlite")
    run_sweep(my_task, points, store)                               # local processes
    run_sweep(my_task, points, store, scheduler="tcp://host:8786")  # a Dask cluster

A task is a module-level function `task(params, n_threads, workdir) -> dict`
whose result (anything JSON can hold) depends on `params` alone, never on
`n_threads`: the library gives bitwise the same run on any thread count.
`workdir` is a folder of the point's own where the task may keep checkpoints,
so that a run cut off midway resumes; the runner removes it once the result
is stored.

Each point's key is a hash of the task's name, its parameters and the library
version. A key already in the store is not run again: a sweep that was killed
is resumed by running it again, and loses only the runs that were in flight
(and not even those when the task checkpoints into its workdir). A task that
raises is recorded in the store's errors table and retried by the next call;
`run_sweep` raises SweepError naming them once the rest has finished.

The store is one SQLite file (the results table `runs`, one row a point: the
parameters, the result, when and where it ran), written only by the process
that calls run_sweep, one transaction a result.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import multiprocessing
import os
import shutil
import socket
import sqlite3
import sys
import threading
import time
import traceback
import uuid
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from tqdm import tqdm

from .cases import Case, set_field
from .driver import Columns, Plan, drive, resume_or_start
from .library import version
from .runner import series_columns, series_row

Task = Callable[[dict, int, "str | None"], dict]


def grid(**axes: Sequence[Any]) -> list[dict]:
    """Every combination of the axes' values: grid(np=[1, 2], b=[0.1]) ->
    [{'np': 1, 'b': 0.1}, {'np': 2, 'b': 0.1}] (the first axis varies slowest)."""
    for name, values in axes.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise ValueError(f"grid axis {name!r} must be a list of values, got {values!r}")
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*(list(axes[n]) for n in names))]


def task_name(task: Task) -> str:
    """module.qualname; a task of a module run as `python -m module` is named
    after the module, not `__main__`, so its keys do not depend on how it runs."""
    module = task.__module__
    if module == "__main__":
        spec = getattr(sys.modules["__main__"], "__spec__", None)
        module = spec.name if spec is not None else module
    return f"{module}.{task.__qualname__}"


def _canonical(params: dict) -> str:
    """params as JSON with sorted keys; values must be JSON scalars or lists of them."""
    try:
        return json.dumps(params, sort_keys=True, allow_nan=False, separators=(",", ":"))
    except (TypeError, ValueError) as e:
        raise ValueError(f"sweep parameters must be JSON numbers, strings, booleans or lists: {params!r} ({e})") from None


def point_key(task: Task | str, params: dict, library: str | None = None) -> str:
    """The store's key of one run: sha256 of the task, its parameters and the library version."""
    if library is None:
        library = version()
    name = task if isinstance(task, str) else task_name(task)
    return hashlib.sha256(f"{name}\0{_canonical(params)}\0{library}".encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------
# the store


_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    key      TEXT PRIMARY KEY,
    task     TEXT NOT NULL,
    params   TEXT NOT NULL,   -- JSON
    library  TEXT NOT NULL,
    status   TEXT NOT NULL,   -- the result's "status" (a blow-up is a result too), else "finished"
    result   TEXT NOT NULL,   -- JSON
    session  TEXT NOT NULL,   -- the run_sweep call that ran it
    worker   TEXT NOT NULL,
    n_threads INTEGER NOT NULL,
    started  REAL NOT NULL,   -- unix time
    finished REAL NOT NULL,
    wall_s   REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS errors (
    key TEXT NOT NULL, task TEXT NOT NULL, params TEXT NOT NULL, session TEXT NOT NULL,
    at REAL NOT NULL, error TEXT NOT NULL
);
"""


class ResultStore:
    """One SQLite file of results, keyed by point_key()."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, timeout=60.0)
        self._db.execute("PRAGMA journal_mode=WAL")  # readers (a report) never block the sweep
        self._db.executescript(_SCHEMA)
        self._db.commit()

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def keys(self) -> set[str]:
        return {k for (k,) in self._db.execute("SELECT key FROM runs")}

    def __contains__(self, key: str) -> bool:
        return self._db.execute("SELECT 1 FROM runs WHERE key = ?", (key,)).fetchone() is not None

    def __len__(self) -> int:
        return self._db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]

    def get(self, key: str) -> dict | None:
        """The stored row of `key` (params and result decoded), or None."""
        cur = self._db.execute("SELECT * FROM runs WHERE key = ?", (key,))
        row = cur.fetchone()
        return None if row is None else self._decode(cur.description, row)

    def rows(self, task: Task | str | None = None, library: str | None = None) -> list[dict]:
        """The stored runs, oldest first; of one task and one library version if given."""
        where, args = [], []
        if task is not None:
            where.append("task = ?")
            args.append(task if isinstance(task, str) else task_name(task))
        if library is not None:
            where.append("library = ?")
            args.append(library)
        sql = "SELECT * FROM runs" + (" WHERE " + " AND ".join(where) if where else "")
        cur = self._db.execute(sql + " ORDER BY finished", args)
        return [self._decode(cur.description, r) for r in cur.fetchall()]

    def errors(self) -> list[dict]:
        cur = self._db.execute("SELECT * FROM errors ORDER BY at")
        return [dict(zip([c[0] for c in cur.description], r)) for r in cur.fetchall()]

    def frame(self, task: Task | str | None = None, library: str | None = None):
        """A pandas DataFrame: a row a run, the scalar parameters and results as columns."""
        import pandas

        out = []
        def scalars(d):
            return {k: v for k, v in d.items() if v is None or isinstance(v, (int, float, str, bool))}

        for r in self.rows(task, library):
            out.append({"key": r["key"], **scalars(r["params"]), **scalars(r["result"]), "status": r["status"],
                        "wall_s": r["wall_s"], "session": r["session"]})
        return pandas.DataFrame(out)

    def put(self, key: str, task: str, params: dict, library: str, result: dict, *, session: str, worker: str,
            n_threads: int, started: float, finished: float) -> None:
        status = str(result.get("status", "finished"))
        with self._db:  # one transaction: the row is there whole or not at all
            self._db.execute(
                "INSERT OR REPLACE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (key, task, _canonical(params), library, status, json.dumps(result, allow_nan=True), session,
                 worker, n_threads, started, finished, finished - started))

    def put_error(self, key: str, task: str, params: dict, session: str, error: str) -> None:
        with self._db:
            self._db.execute("INSERT INTO errors VALUES (?, ?, ?, ?, ?, ?)",
                             (key, task, _canonical(params), session, time.time(), error))

    @staticmethod
    def _decode(description, row) -> dict:
        d = dict(zip([c[0] for c in description], row))
        d["params"] = json.loads(d["params"])
        d["result"] = json.loads(d["result"])
        return d


# ----------------------------------------------------------------------------
# running


class SweepError(RuntimeError):
    """Some runs raised; the others are stored. `failures` is [(params, traceback text)]."""

    def __init__(self, failures: list[tuple[dict, str]]):
        self.failures = failures
        lines = [f"{len(failures)} run(s) of the sweep raised (recorded in the store's errors table):"]
        lines += [f"  {p}: {tb.strip().splitlines()[-1]}" for p, tb in failures[:10]]
        super().__init__("\n".join(lines))


@dataclass
class SweepSummary:
    total: int  # points asked for
    skipped: int  # already in the store
    ran: int  # run and stored by this call
    failed: int  # raised (not stored)
    session: str
    n_threads: int
    jobs: int
    keys: list[str] = field(default_factory=list)  # the points' keys, in order


def plan_threads(todo: int, cores: int, jobs: int | None, threads: int | None) -> tuple[int, int]:
    """(runs at a time, OpenMP threads per run) that do not oversubscribe `cores`:
    the jobs default to one a core, and threads fill the cores the jobs leave
    (fewer runs to do than cores: each gets more threads). Planned once, when
    the sweep starts."""
    cores = max(1, cores)
    for name, v in (("jobs", jobs), ("threads", threads)):
        if v is not None and (not isinstance(v, int) or v < 1):
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    if jobs is None:
        jobs = max(1, cores // (threads or 1))
    jobs = max(1, min(jobs, todo)) if todo else jobs
    if threads is None:
        threads = max(1, cores // jobs)
    return jobs, threads


def _call(task: Task, params: dict, n_threads: int, workdir: str | None) -> tuple[dict, float, float, str]:
    """Runs one point where it is sent (a pool process or a Dask worker)."""
    started = time.time()
    if workdir is not None:
        Path(workdir).mkdir(parents=True, exist_ok=True)
    result = task(dict(params), n_threads, workdir)
    if not isinstance(result, dict):
        raise TypeError(f"a sweep task must return a dict, {task_name(task)} returned {type(result).__name__}")
    return result, started, time.time(), f"{socket.gethostname()}:{os.getpid()}"


def exit_with_parent() -> None:
    """In a pool worker: stop when the parent dies (killed), rather than run on
    beside the next sweep; the run resumes from its workdir next time."""
    parent = os.getppid()

    def watch():
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def run_sweep(task: Task, points: Sequence[dict], store: ResultStore, *, jobs: int | None = None,
              threads: int | None = None, scheduler: str | None = None, workdir: str | os.PathLike | None = None,
              progress: bool = True, desc: str = "runs") -> SweepSummary:
    """Run every point of `points` not yet in `store`, in parallel, storing each
    result as it arrives. Local processes by default (`jobs` at a time, each
    with `threads` OpenMP threads; by default as many runs as cores, one thread
    each, or more threads each when there are fewer runs to do than cores); with
    `scheduler` (a Dask scheduler address such as "tcp://10.0.0.1:8786"), the
    runs go to that cluster, `threads` OpenMP threads each (default 1).
    `workdir`: the root of the per-point folders (default: next to the store)."""
    library = version()
    name = task_name(task)
    if "<locals>" in name or "<lambda>" in name:
        raise ValueError(f"a sweep task must be a module-level function (it is sent to other processes), got {name}")
    points = [dict(p) for p in points]
    keys = [point_key(name, p, library) for p in points]
    unique: dict[str, dict] = {}
    for k, p in zip(keys, points):
        unique.setdefault(k, p)
    done = store.keys()
    todo = [(k, p) for k, p in unique.items() if k not in done]
    root = Path(workdir) if workdir is not None else store.path.with_name(store.path.name + ".work")
    session = f"{time.strftime('%Y%m%dT%H%M%S')}-{uuid.uuid4().hex[:6]}"
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if scheduler is None:
        jobs, threads = plan_threads(len(todo), cores, jobs, threads)
    else:
        threads = threads or 1
        jobs = jobs or 0  # the cluster decides
    summary = SweepSummary(total=len(unique), skipped=len(unique) - len(todo), ran=0, failed=0, session=session,
                           n_threads=threads, jobs=jobs, keys=keys)
    failures: list[tuple[dict, str]] = []
    bar = tqdm(total=len(unique), initial=summary.skipped, desc=desc, unit="run", disable=not progress,
               dynamic_ncols=True)

    def store_one(key, params, outcome, error):
        if error is not None:
            text = error if isinstance(error, str) else "".join(traceback.format_exception(error))
            store.put_error(key, name, params, session, text)
            failures.append((params, text))
            summary.failed += 1
            bar.write(f"run {params} raised: {text.strip().splitlines()[-1]}")
        else:
            result, started, finished, worker = outcome
            store.put(key, name, params, library, result, session=session, worker=worker, n_threads=threads,
                      started=started, finished=finished)
            summary.ran += 1
            shutil.rmtree(root / key, ignore_errors=True)
        bar.update(1)

    try:
        if todo and scheduler is None:
            _run_local(task, todo, root, jobs, threads, store_one)
        elif todo:
            _run_dask(task, todo, root, threads, scheduler, store_one)
    finally:
        bar.close()
    if failures:
        raise SweepError(failures)
    return summary


def _run_local(task, todo, root, jobs, threads, store_one) -> None:
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # inherited: spinning OpenMP threads on shared cores
    ctx = multiprocessing.get_context("spawn")  # fresh processes: no OpenMP state forked from this one
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=exit_with_parent) as pool:
        futures = {pool.submit(_call, task, p, threads, str(root / k)): (k, p) for k, p in todo}
        for f in as_completed(futures):
            k, p = futures[f]
            err = f.exception()
            store_one(k, p, None if err else f.result(), err)


def _run_dask(task, todo, root, threads, scheduler, store_one) -> None:
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError as e:
        raise ImportError("--scheduler needs Dask: pip install 'dask[distributed]'") from e
    with Client(scheduler) as client:
        futures = {client.submit(_call, task, p, threads, str(root / k), key=f"sphwall-{k}", pure=False): (k, p)
                   for k, p in todo}
        for f in dask_completed(list(futures)):
            k, p = futures[f]
            if f.status == "error":
                store_one(k, p, None, "".join(traceback.format_exception(f.exception())))
            else:
                store_one(k, p, f.result(), None)
            f.release()



# ----------------------------------------------------------------------------
# a sweep over the fields of any case (`sphwall sweep`)


def case_points(case, axes: dict[str, Sequence[Any]]) -> list[dict]:
    """The points of a sweep over `case`'s fields: one a combination of the
    axes' values ({"solver.wall_method": [...], "walls.roughness": [...]}),
    each holding the varied values and the whole case, validated here so that
    bad input is refused before anything runs. The thread count is not part
    of a point (it does not change the results)."""
    out = []
    for combo in grid(**axes):
        data = case.to_dict()
        data.get("solver", {}).pop("n_threads", None)
        for dotted, value in combo.items():
            set_field(data, dotted, value)
        try:
            Case.from_dict(data)
        except ValueError as e:
            raise ValueError(f"sweep point {combo}: {e}") from None
        out.append({**combo, "case": data})
    return out


def case_task(params: dict, n_threads: int, workdir: str | None) -> dict:
    """Run a point of case_points: the series of runner.series_row every
    run.every steps to run.until (and run.max_steps); checkpoints into
    `workdir` every run.checkpoint_every steps when that is set, and goes on
    from the latest one."""
    case = Case.from_dict(params["case"])
    ckpt = Path(workdir) / "checkpoint.npz" if workdir and case.run.checkpoint_every else None
    start = resume_or_start(case, ckpt, n_threads=n_threads)
    sim = start.sim
    rows = Columns({k: k for k in series_columns(case)})
    outcome = drive(start, Plan.of(case.run), row=series_row, rows=rows, checkpoint=ckpt)
    return {"status": outcome.status, "message": outcome.message, "steps": sim.step_count, "t": sim.time,
            "fluid_particles": sim.fluid_count, "series": rows.data}
