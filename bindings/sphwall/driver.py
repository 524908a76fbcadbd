"""The one loop every run goes through: the CLI's, the sweeps' and the experiments'.

    start = resume_or_start(case, folder / "checkpoint.npz")
    rows = CsvRows(folder / "series.csv", SERIES_COLUMNS)
    outcome = drive(start, Plan(until=0.4, every=100, checkpoint_every=4000), rows=rows,
                    snapshots=AtTimes(...), checkpoint=folder / "checkpoint.npz")

A run advances in chunks that end at its output events: rows every `every`
steps, snapshots, checkpoints every `checkpoint_every` steps, all at global
step numbers (multiples of the intervals, counted from step 0). So a run
resumed from a checkpoint writes the same rows and snapshots as one that was
never interrupted, bitwise: the library's state restores exactly, and the
chunks do not change the steps (sph_world_advance never shortens a step to
land on a time).

The rows (a dict a row, `row(sim)`) go to a Rows sink: a CSV file (CsvRows)
or columns in memory (Columns), kept in the checkpoint. Snapshots are a
Snapshots sink: none (the base class), the CLI's VTK files
(runner.VtkSnapshots), or one file at each of a few times (AtTimes). A blow-up
(any SphError of the library) ends the run as a result: status "failed" and
the library's message. `stop(row)` ends a run early when it returns a reason.
"""
from __future__ import annotations

import csv
from abc import ABC, abstractmethod
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Callable, Iterable, Mapping, Sequence

from tqdm import tqdm

from .cases import Case, Run
from .checkpoint import read_checkpoint, write_checkpoint
from .errors import SphError
from .files import atomic_write
from .simulation import Simulation


@dataclass(frozen=True)
class Plan:
    until: float  # end time [s]: the run ends at the first step at or past it
    every: int  # steps between rows (and between chunks when nothing else is due)
    checkpoint_every: int = 0  # steps between checkpoints; 0 = none
    max_steps: int = 0  # end after this many steps in all; 0 = no limit

    @classmethod
    def of(cls, run: Run) -> Plan:
        """The plan of a case's [run] table (its snapshot_every is the snapshots' business)."""
        return cls(run.until, run.every, run.checkpoint_every, run.max_steps)


@dataclass
class Start:
    """Where a run starts: a fresh simulation, or one loaded from a checkpoint
    with the progress table saved beside its state."""

    sim: Simulation
    progress: dict | None = None  # None: a fresh start

    @property
    def resumed(self) -> bool:
        return self.progress is not None


def resume_or_start(case: Case, checkpoint: str | os.PathLike | None = None, *,
                    n_threads: int | None = None) -> Start:
    """Go on from `checkpoint` if that file exists, else start `case` afresh."""
    if checkpoint is not None and Path(checkpoint).exists():
        sim, progress = read_checkpoint(checkpoint, n_threads=n_threads)
        return Start(sim, progress)
    return Start(Simulation(case, n_threads=n_threads))


@dataclass(frozen=True)
class Spent:
    """Wall-clock and CPU seconds of this call of drive() so far."""

    wall_s: float
    cpu_s: float


@dataclass
class Outcome:
    status: str  # "finished", or "failed" when the library raised (a blow-up)
    message: str  # the library's message when failed, else ""
    stop: str  # the stop hook's reason when it ended the run, else ""
    error: SphError | None
    steps: int  # taken by this call
    spent: Spent


# ----------------------------------------------------------------------------
# rows


class Rows(ABC):
    """Where the rows go. `begin` is called once before the first row, with
    the step the run starts at (None: a fresh start) and the checkpoint's
    progress table; `progress` is saved in each checkpoint."""

    @abstractmethod
    def begin(self, start_step: int | None, progress: dict | None) -> None: ...

    @abstractmethod
    def write(self, row: dict) -> None: ...

    def progress(self) -> dict:
        return {}

    def close(self) -> None:
        pass


class CsvRows(Rows):
    """A CSV file with a header, flushed row by row: a killed run loses nothing
    it wrote. Resumed, it keeps the rows before the start step (and stops at a
    row a kill cut short); the rest is written anew. Floats are written with
    `float_format` (None: Python's shortest exact repr)."""

    def __init__(self, path: str | os.PathLike, columns: Sequence[str], *, float_format: str | None = None,
                 line_end: str = "\r\n"):
        self.path = Path(path)
        self.columns = list(columns)
        self.float_format = float_format
        self.line_end = line_end
        self._file: IO | None = None

    def begin(self, start_step, progress):
        kept = []
        if start_step is not None and self.path.exists():
            with open(self.path, newline="") as f:
                for r in list(csv.reader(f))[1:]:
                    if len(r) != len(self.columns) or int(r[0]) >= start_step:
                        break
                    kept.append(r)
        self._file = open(self.path, "w", newline="")
        self._writer = csv.writer(self._file, lineterminator=self.line_end)
        self._writer.writerow(self.columns)
        self._writer.writerows(kept)
        self._file.flush()

    def write(self, row):
        fmt = self.float_format
        self._writer.writerow([format(row[c], fmt) if fmt and isinstance(row[c], float) else row[c]
                               for c in self.columns])
        self._file.flush()

    def close(self):
        if self._file is not None:
            self._file.close()


class Columns(Rows):
    """Rows as columns in memory (`data`: name -> list), saved in each
    checkpoint's progress table under their names and restored from it.
    `columns` maps a column's name to the row key it takes ("step" must be one)."""

    def __init__(self, columns: Mapping[str, str]):
        self.columns = dict(columns)
        self.data: dict[str, list] = {name: [] for name in self.columns}

    def begin(self, start_step, progress):
        if start_step is None:
            return
        steps = progress[next(n for n, key in self.columns.items() if key == "step")]
        keep = [i for i, s in enumerate(steps) if s < start_step]
        self.data = {name: [progress[name][i] for i in keep] for name in self.columns}

    def write(self, row):
        for name, key in self.columns.items():
            self.data[name].append(row[key])

    def progress(self):
        return self.data


# ----------------------------------------------------------------------------
# snapshots


class Snapshots:
    """What a run writes of its particles besides the rows. This base class writes nothing."""

    def begin(self, sim: Simulation, progress: dict | None, last: bool) -> None:
        """Before the first chunk; `progress` is the checkpoint's table (None: a fresh start),
        `last`: the run ends where it starts (resumed from its final checkpoint)."""

    def step_interval(self) -> int:
        """Steps between snapshots, at global multiples (0: not by steps)."""
        return 0

    def next_time(self, sim: Simulation) -> float:
        """The next time [s] the run must stop at, on its first step at or past it (inf: none)."""
        return math.inf

    def after_chunk(self, sim: Simulation, row: dict | None, last: bool) -> None:
        """After each chunk; `row` is the row written at this step (None if none), `last` the end of the run."""

    def failed(self, sim: Simulation) -> None:
        """After a blow-up, when the run writes the state it left."""

    def progress(self) -> dict:
        return {}


class AtTimes(Snapshots):
    """A file at each of `times`: taken at the first step at or past the time
    (at_rows: at the first row at or past it, without stopping the run there),
    written atomically by write(sim, file). A file already there is kept: a
    resumed run passes that time again in the same state. A time t is reached
    when sim.time * scale >= t (scale: the times' unit per second)."""

    def __init__(self, times: Iterable[float], path_of: Callable[[float], Path],
                 write: Callable[[Simulation, IO], None], *, scale: float = 1.0, at_rows: bool = False):
        self.times = tuple(times)
        self.path_of = path_of
        self.write = write
        self.scale = scale
        self.at_rows = at_rows

    def next_time(self, sim):
        if self.at_rows:
            return math.inf
        return min((t / self.scale for t in self.times if t / self.scale > sim.time), default=math.inf)

    def after_chunk(self, sim, row, last):
        if self.at_rows and row is None:
            return
        for t in self.times:
            path = self.path_of(t)
            if sim.time * self.scale >= t and not path.exists():
                with atomic_write(path) as f:
                    self.write(sim, f)


# ----------------------------------------------------------------------------
# the loop


@dataclass(frozen=True)
class Bar:
    """A tqdm progress bar over simulated time, shown in `unit` (`scale` of them a second)."""

    desc: str = ""
    unit: str = "s"
    scale: float = 1.0
    position: int = 0
    leave: bool = True
    postfix: Callable[[Simulation, dict | None], str] | None = None

    def open(self, sim: Simulation, until: float):
        return tqdm(total=until * self.scale, initial=sim.time * self.scale, desc=self.desc or None, unit=self.unit,
                    position=self.position, leave=self.leave, dynamic_ncols=True, mininterval=0.5,
                    bar_format="{desc}{percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} " + self.unit
                    + " [{elapsed}<{remaining}{postfix}]")


def drive(start: Start, plan: Plan, *, row: Callable[[Simulation], dict] | None = None, rows: Rows | None = None,
          snapshots: Snapshots | None = None, checkpoint: str | os.PathLike | None = None,
          checkpoint_extra: Callable[[Spent], dict] | None = None, stop: Callable[[dict], str] | None = None,
          write_failed_state: bool = False, bar: Bar | None = None) -> Outcome:
    """Run start.sim to plan.until (or plan.max_steps).

    rows: row(sim) goes to `rows` at the start of a fresh run (of a resumed one
    when it starts on a row step), every plan.every steps and at the end.
    snapshots: see Snapshots. checkpoint: the file written every
    plan.checkpoint_every steps and at the end (not after a failure or an early
    stop), with the rows' and the snapshots' progress and checkpoint_extra(spent).
    stop(row), after each row: a reason ("" to go on) ends the run there.
    write_failed_state: after a blow-up, a row and a snapshot of the state it left.
    """
    if rows is not None and row is None:
        raise ValueError("rows need a row function")
    sim = start.sim
    snapshots = snapshots or Snapshots()
    first_step = sim.step_count
    t0, c0 = time.perf_counter(), time.process_time()
    last_row = [-1]

    def spent() -> Spent:
        return Spent(time.perf_counter() - t0, time.process_time() - c0)

    def record() -> dict | None:
        if rows is None:
            return None
        r = row(sim)
        rows.write(r)
        last_row[0] = sim.step_count
        return r

    def done() -> bool:
        return sim.time >= plan.until or (plan.max_steps > 0 and sim.step_count >= plan.max_steps)

    def save_checkpoint() -> None:
        extra = checkpoint_extra(spent()) if checkpoint_extra is not None else {}
        write_checkpoint(checkpoint, sim, **(rows.progress() if rows else {}), **snapshots.progress(), **extra)

    intervals = [k for k in (plan.every, plan.checkpoint_every if checkpoint else 0, snapshots.step_interval()) if k]
    status, message, reason, error = "finished", "", "", None
    progress_bar = bar.open(sim, plan.until) if bar is not None else None
    try:
        # A resumed run redoes what was written at its first step and after;
        # at the start that is a row on a row step, or the last row when it ends there.
        last = done()
        if rows is not None:
            rows.begin(first_step if start.resumed else None, start.progress)
            if not start.resumed or first_step % plan.every == 0 or last:
                record()
        snapshots.begin(sim, start.progress, last)
        while not done():
            s = sim.step_count
            # steps to the next output event, at global multiples of each interval
            chunk = min(k - s % k for k in intervals)
            if plan.max_steps > 0:
                chunk = min(chunk, plan.max_steps - s)
            try:
                sim.advance(min(plan.until, snapshots.next_time(sim)), chunk)
            except SphError as e:
                status, message, error = "failed", e.message, e
                if write_failed_state:  # the world keeps the state at the failure
                    if sim.step_count != last_row[0]:
                        record()
                    snapshots.failed(sim)
                break
            s = sim.step_count
            last = done()
            r = record() if last or s % plan.every == 0 else None
            snapshots.after_chunk(sim, r, last)
            if progress_bar is not None:
                if bar.postfix is not None:
                    progress_bar.set_postfix_str(bar.postfix(sim, r), refresh=False)
                progress_bar.update(min(sim.time, plan.until) * bar.scale - progress_bar.n)
            if not last and stop is not None and r is not None:
                reason = stop(r)
                if reason:
                    break
            if checkpoint and plan.checkpoint_every and (last or s % plan.checkpoint_every == 0):
                save_checkpoint()
    finally:
        if progress_bar is not None:
            progress_bar.close()
        if rows is not None:
            rows.close()
    return Outcome(status, message, reason, error, sim.step_count - first_step, spent())
