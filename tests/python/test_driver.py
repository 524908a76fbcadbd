"""sphwall.driver: a run stopped at any point and resumed from its checkpoint
writes bitwise what the uninterrupted run writes (rows in a file and in
memory, snapshots at times, the final state); blow-ups and stop hooks end a
run as a result."""
import numpy as np
import pytest

from sphwall.checkpoint import read_checkpoint
from sphwall.driver import AtTimes, Columns, CsvRows, Plan, Rows, drive, resume_or_start
from sphwall.runner import SERIES_COLUMNS, series_row

from conftest import small_column

# rows every 20 steps, checkpoints every 30: the checkpoints fall between rows
PLAN = Plan(until=1.0, every=20, checkpoint_every=30, max_steps=130)
TIMES = (0.002, 0.005, 0.0071)  # [s]


class Killed(Exception):
    pass


def _run(folder, start, kill_at=None):
    """One call of drive() into `folder`; raises Killed at the first row at or past step kill_at."""
    folder.mkdir(exist_ok=True)

    def row(sim):
        if kill_at is not None and sim.step_count >= kill_at:
            raise Killed
        return series_row(sim)

    def positions(sim, f):
        np.savez(f, x=sim.x, y=sim.y, step=sim.step_count)

    columns = Columns({"t": "t", "step": "step", "front": "front"})
    outcome = drive(start, PLAN, row=row, rows=_Both(CsvRows(folder / "series.csv", SERIES_COLUMNS), columns), checkpoint=folder / "checkpoint.npz",
                    snapshots=AtTimes(TIMES, lambda t: folder / f"snap_{t:g}.npz", positions))
    return outcome, columns


class _Both(Rows):
    """The rows to a file and to columns in memory at once."""

    def __init__(self, *sinks):
        self.sinks = sinks

    def begin(self, start_step, progress):
        for s in self.sinks:
            s.begin(start_step, progress)

    def write(self, row):
        for s in self.sinks:
            s.write(row)

    def progress(self):
        return {k: v for s in self.sinks for k, v in s.progress().items()}

    def close(self):
        for s in self.sinks:
            s.close()


def _snapshots(folder):
    out = {}
    for t in TIMES:
        with np.load(folder / f"snap_{t:g}.npz") as d:
            out[t] = {k: d[k].tobytes() for k in d.files}
    return out


@pytest.mark.parametrize("kill_at", [50, 95, 130])
def test_a_killed_run_resumed_writes_what_the_whole_run_writes(tmp_path, kill_at):
    case = small_column()
    whole_dir, part_dir = tmp_path / "whole", tmp_path / "part"
    whole, whole_columns = _run(whole_dir, resume_or_start(case))
    assert whole.status == "finished" and whole.steps == PLAN.max_steps

    with pytest.raises(Killed):
        _run(part_dir, resume_or_start(case, part_dir / "checkpoint.npz"), kill_at=kill_at)
    start = resume_or_start(case, part_dir / "checkpoint.npz", n_threads=2)  # on other threads
    assert start.resumed and 0 < start.sim.step_count < kill_at
    resumed, resumed_columns = _run(part_dir, start)
    assert resumed.status == "finished"

    assert (part_dir / "series.csv").read_text() == (whole_dir / "series.csv").read_text()
    assert resumed_columns.data == whole_columns.data
    assert resumed_columns.data["step"][:2] == [0, 20]  # the rows before the checkpoint came back from it
    assert _snapshots(part_dir) == _snapshots(whole_dir)
    a, _ = read_checkpoint(whole_dir / "checkpoint.npz")
    b, _ = read_checkpoint(part_dir / "checkpoint.npz")
    assert a.step_count == b.step_count == PLAN.max_steps
    assert bytes(a.save_state()) == bytes(b.save_state())

    # resumed from its final checkpoint, the run ends where it starts with the same rows
    again, again_columns = _run(part_dir, resume_or_start(case, part_dir / "checkpoint.npz"))
    assert again.steps == 0 and again_columns.data == whole_columns.data
    assert (part_dir / "series.csv").read_text() == (whole_dir / "series.csv").read_text()


def test_rows_and_snapshots_fall_on_global_steps_and_times(tmp_path):
    _, columns = _run(tmp_path, resume_or_start(small_column()))
    steps = columns.data["step"]
    assert steps == list(range(0, PLAN.max_steps, PLAN.every)) + [PLAN.max_steps]
    for t in TIMES:
        with np.load(tmp_path / f"snap_{t:g}.npz") as d:
            step = int(d["step"])
        sim = resume_or_start(small_column()).sim
        sim.advance(t)  # the first step at or past t
        assert step == sim.step_count


def test_a_blowup_is_a_result_and_a_stop_hook_ends_the_run(tmp_path):
    blowing = small_column(dt_fixed=0.001)
    columns = Columns({"step": "step"})
    out = drive(resume_or_start(blowing), Plan(until=1.0, every=10), row=series_row, rows=columns)
    assert out.status == "failed" and out.message and out.error is not None
    assert columns.data["step"][0] == 0

    columns = Columns({"step": "step", "front": "front"})
    out = drive(resume_or_start(small_column()), Plan(until=1.0, every=10), row=series_row, rows=columns,
                stop=lambda row: "far enough" if row["step"] >= 40 else "")
    assert out.status == "finished" and out.stop == "far enough" and columns.data["step"] == [0, 10, 20, 30, 40]
