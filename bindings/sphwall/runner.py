"""Running a case into an output folder: series.csv, VTK snapshots, checkpoints.

Output folder layout:
    case.toml            the case as run, every solver field explicit
    series.csv           one row every `every` steps and at the end (flushed as it goes):
                         SERIES_COLUMNS, then the case's sensors (p_*, u_*/v_*, eta_*)
    particles.pvd        ParaView collection of the snapshots, with their times
    snapshots/step_NNNNNNNNN.vtp   particles: velocity, pressure, density, fluid (1) / wall (0)
    checkpoint.npz       the latest checkpoint, if checkpoints were asked for

Output happens at global step numbers (multiples of the intervals), so a run
resumed from a checkpoint writes the same rows and snapshots as one that was
never interrupted.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy

from .driver import Bar, CsvRows, Outcome, Plan, Snapshots, Start, drive
from .probes import probe_columns, read_probes
from .vtk import read_pvd, write_pvd, write_vtp

# Columns of series.csv and their units.
SERIES_COLUMNS = {
    "step": "",
    "t": "s",
    "dt": "s",
    "front": "m, largest fluid x from probes.origin_x (the upstream wall)",
    "height": "m, highest fluid y (3D: z) at probes.height_x (the upstream wall)",
    "mass": "kg (per unit depth)",
    "kinetic": "J",
    "potential": "J",
    "internal": "J",
    "max_speed": "m/s",
    "behind_walls": "fluid particles behind a wall line (in front of the wall particles' first row)",
    "deepest": "m, the deepest of them behind the line",
}
CHECKPOINT_NAME = "checkpoint.npz"
PVD_NAME = "particles.pvd"
SERIES_NAME = "series.csv"


def series_columns(case) -> dict[str, str]:
    """The columns of a case's series.csv: SERIES_COLUMNS, then its sensors' (sphwall.probes)."""
    return {**SERIES_COLUMNS, **probe_columns(case)}


def series_row(sim) -> dict:
    d = sim.diagnostics()
    front, height = sim.probes()
    return {"step": sim.step_count, "t": sim.time, "dt": sim.last_dt, "front": front, "height": height,
            "mass": d.mass, "kinetic": d.kinetic, "potential": d.potential, "internal": d.internal,
            "max_speed": d.max_speed, "behind_walls": d.behind_walls, "deepest": d.deepest,
            **read_probes(sim.case, sim)}


def write_snapshot(sim, path: Path) -> None:
    n, nf = sim.particle_count, sim.fluid_count
    zeros = numpy.zeros(n)
    points = numpy.column_stack([sim.x, sim.y, sim.field("z") if sim.dim == 3 else zeros])
    velocity = numpy.column_stack([sim.vx, sim.vy, sim.field("vz") if sim.dim == 3 else zeros])
    fluid = numpy.zeros(n, dtype=numpy.uint8)
    fluid[:nf] = 1
    write_vtp(path, points, {"velocity": velocity, "pressure": sim.p, "density": sim.rho, "fluid": fluid},
              time=sim.time)


class VtkSnapshots(Snapshots):
    """snapshots/step_NNNNNNNNN.vtp every `every` steps, at the start, at the
    end and at a failure, listed with their times in particles.pvd; the list
    (with each file's step) goes into the checkpoints."""

    def __init__(self, out: Path, every: int):
        self.out = out
        self.every = every

    def step_interval(self):
        return self.every

    def begin(self, sim, progress, last):
        start_step = sim.step_count
        (self.out / "snapshots").mkdir(parents=True, exist_ok=True)
        # What the earlier run wrote before the checkpoint's step is kept (resumed
        # into another folder, those files are not there to list); from that step
        # on it is redone, and a snapshot it wrote only because it ended there goes.
        kept = [s for s in (progress or {}).get("snapshots", [])
                if int(s["step"]) < start_step and (self.out / s["file"]).exists()]
        self.entries = [(float(s["t"]), s["file"]) for s in kept]
        self.steps = {s["file"]: int(s["step"]) for s in kept}
        for path in (self.out / "snapshots").glob("step_*.vtp"):
            if f"snapshots/{path.name}" not in self.steps:
                path.unlink()
        if progress is None or start_step % self.every == 0 or last:
            self._write(sim)

    def after_chunk(self, sim, row, last):
        if last or sim.step_count % self.every == 0:
            self._write(sim)

    def failed(self, sim):
        self._write(sim)

    def progress(self):
        return {"snapshots": [{"t": t, "file": name, "step": self.steps[name]} for t, name in self.entries]}

    def _write(self, sim) -> None:
        name = f"snapshots/step_{sim.step_count:09d}.vtp"
        write_snapshot(sim, self.out / name)
        if name not in self.steps:
            self.entries.append((sim.time, name))
        self.steps[name] = sim.step_count
        write_pvd(self.out / PVD_NAME, self.entries)


def run_to_folder(start: Start, out: str | os.PathLike, *, progress: bool = True) -> Outcome:
    """Run start.sim as its case's [run] table says (until, every, snapshot_every,
    checkpoint_every, max_steps) into `out`.

    Resumed (start.progress from the checkpoint), the rows and snapshots before
    the checkpoint's step are kept and the rest is written anew. A SphError
    (e.g. a blow-up) ends the run after the failed state was written to the
    series and a snapshot; it is in the outcome's error.
    """
    sim = start.sim
    rc = sim.case.run
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sim.case.resolved().save(out / "case.toml")
    if not start.resumed:
        (out / CHECKPOINT_NAME).unlink(missing_ok=True)  # a stale one would resume another run
    bar = Bar(postfix=lambda s, row: f"step {s.step_count}, dt {s.last_dt:.3g} s") if progress else None
    return drive(start, Plan.of(rc), row=series_row, rows=CsvRows(out / SERIES_NAME, series_columns(sim.case)),
                 snapshots=VtkSnapshots(out, rc.snapshot_every or rc.every), checkpoint=out / CHECKPOINT_NAME,
                 write_failed_state=True, bar=bar)


def snapshot_entries(out: str | os.PathLike) -> list[tuple[float, str]]:
    """The (time, file) entries of a run folder's particles.pvd."""
    return read_pvd(Path(out) / PVD_NAME)
