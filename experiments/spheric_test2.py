"""SPHERIC benchmark 2 (Kleefsman et al. 2005) with every wall method that steps
in 3D, at two resolutions (the report: spheric_test2_report.py).

    python -m experiments spheric_test2 [--methods nondiscrete,dynamic,nondiscrete-hl] [--across 25,32]
                                        [--until 2] [--jobs 1] [--threads 2]

The case is the built-in `spheric-test2` (sphwall.builtin3d.spheric_test2):
the MARIN dam break against a box, its sensors P1-P8 on the box and H1-H4
water heights, at d0 = 1 m / across. A run is the folder
runs/spheric_test2/<method>_<across>-<hash>/:

    case.toml        the case as run
    series.csv       sphwall's series with every sensor, a row about every 1 ms (flushed as it goes)
    checkpoint.npz   the state every CHECKPOINT_EVERY steps; removed when the run ends
    at_<t>.npz       the fluid's x, y, z, p at each of SNAPSHOT_TIMES
    result.json      written last: status, message, the case's scores, cost, memory, code

A folder with result.json is never run again; one with a checkpoint goes on
from it (bitwise the same run). The world's memory is measured apart, in a
fresh process (world_memory: the resident memory the world adds, created and
stepped 3 times), into memory.json beside the run; the run itself records its
process's peak RSS (a pool's process may have run others before).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import resource
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy

import sphwall
from sphwall.builtin3d import score_spheric_test2, spheric_test2
from sphwall.cases import Case
from sphwall.driver import AtTimes, Bar, CsvRows, Plan, drive, resume_or_start
from sphwall.runner import series_columns, series_row
from sphwall.suite import WALL_VARIANTS

from .folder_runs import RUNS as ROOT_RUNS
from .folder_runs import extension_sha, read_result, run_job, write_result

RUNS = ROOT_RUNS / "spheric_test2"
# Variants run beside the methods at their defaults, each the option for a wall that its default
# lets a particle through here: the non-discrete wall with the closure of Eq. 13 that stiffens as
# a particle nears the wall (h/l) and with the safety push (the default loses one through the
# box's face beside its edges at 1.09 s at 32 across, pulled in by the tension there), and the
# suite's remedies of issue 14 for Adami's and mDBC's walls (sphwall.suite.WALL_VARIANTS;
# Adami's default loses one through the floor beside the box at 0.64 s at 25 across).
VARIANTS = {"nondiscrete-hl": ("nondiscrete", {"nondiscrete": {"pressure": "joukowsky-hl"}}),
            "nondiscrete-safety": ("nondiscrete", {"nondiscrete": {"safety": 0.01}}),
            **{name: (method, params) for name, (method, params) in WALL_VARIANTS.items()}}
ACROSS = (25, 32)  # particles across the tank's 1 m width: d0 = 0.04 m and 0.03125 m
T_END = 2.0  # [s]: the window the issue scores (the peaks come at 0.4-0.5 s)
CHECKPOINT_EVERY = 2000  # steps (about 0.5 s of flow at 25 across)
SNAPSHOT_TIMES = (0.2, 0.4, 0.6, 1.0, 1.5, 2.0)  # [s]


def walls_3d() -> list[str]:
    """What the study runs by default: methods_3d() and VARIANTS."""
    return methods_3d() + [v for v, (m, _) in VARIANTS.items() if m in methods_3d()]


def methods_3d() -> list[str]:
    """The wall methods whose sph_wall_method_dims has 3, in the library's order."""
    names = sphwall.wall_method_names()
    return [n for i, n in enumerate(names) if sphwall.lib.sph_wall_method_dims(i) & (1 << 3)]


@dataclass(frozen=True)
class Job:
    method: str
    across: int
    until: float = T_END

    @property
    def name(self) -> str:
        return f"{self.method}_{self.across}"

    def case(self, n_threads: int = 1) -> Case:
        method, params = VARIANTS.get(self.method, (self.method, {}))
        case = spheric_test2(wall=method, until=self.until, across=self.across, **params)
        return dataclasses.replace(case, solver=dataclasses.replace(case.solver, n_threads=n_threads))

    def key(self) -> str:
        """A hash of the case (less the thread count, which does not change the results)."""
        return hashlib.sha256(self.case(n_threads=0).to_toml().encode()).hexdigest()[:10]

    def folder(self, root: Path = RUNS) -> Path:
        return Path(root) / f"{self.name}-{self.key()}"

    def cost(self) -> float:
        return float(self.across) ** 4  # particles x steps


def jobs(methods: list[str] | None = None, across: tuple[int, ...] = ACROSS, until: float = T_END) -> list[Job]:
    return [Job(m, n, until) for n in across for m in (methods or walls_3d())]


def load_result(job: Job, root: Path = RUNS) -> dict | None:
    return read_result(job.folder(root))


def snapshot_path(out: Path, t: float) -> Path:
    return out / f"at_{t:.2f}.npz"


def _rss() -> int:
    """The process's resident memory now [bytes] (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize()


def _memory_main(method: str, across: int) -> None:
    """In a fresh process: the resident memory a job's world adds, created and stepped 3 times (the
    cell list and the wall's scratch exist after the first step), as JSON on stdout."""
    case = Job(method, across).case(n_threads=1)
    before = _rss()
    sim = sphwall.Simulation(case, n_threads=1)
    sim.step(3)
    print(json.dumps({"world_bytes": _rss() - before, "particles": sim.particle_count, "fluid": sim.fluid_count}))


def world_memory(job: Job, root: Path = RUNS) -> dict:
    """The world's memory (_memory_main), measured once into the run's folder (memory.json)."""
    path = job.folder(root) / "memory.json"
    if not path.exists():
        code = f"from experiments.spheric_test2 import _memory_main; _memory_main({job.method!r}, {job.across})"
        r = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                           cwd=Path(__file__).resolve().parents[1])
        path.write_text(r.stdout)
    return json.loads(path.read_text())


def run(job: Job, root: Path = RUNS, *, n_threads: int = 1, progress: bool = True, position: int = 0,
        source: dict | None = None) -> dict:
    """Run `job` into its folder, or go on from its checkpoint, or return the finished run's result."""
    return run_job(job, root, load_result, _run, n_threads=n_threads, progress=progress, position=position,
                   source=source)


def _run(job, root, out, n_threads, progress, position, source) -> dict:
    source = {**source, "extension_sha": extension_sha()}
    ckpt = out / "checkpoint.npz"
    case = job.case(n_threads=n_threads)
    start = resume_or_start(case, ckpt, n_threads=n_threads)
    if not start.resumed:
        case.resolved().save(out / "case.toml")
    before = start.progress or {"wall_s": 0.0, "cpu_s": 0.0, "resumes": -1, "steps_run": 0}
    resumes = int(before["resumes"]) + 1
    first_step = start.sim.step_count

    def spent_in_all(spent):
        return {"wall_s": float(before["wall_s"]) + spent.wall_s, "cpu_s": float(before["cpu_s"]) + spent.cpu_s,
                "resumes": resumes, "steps_run": int(before["steps_run"]) + start.sim.step_count - first_step}

    def write_at(sim, f):
        nf = sim.fluid_count
        numpy.savez_compressed(f, t=sim.time, **{k: sim.field(k, copy=True)[:nf] for k in ("x", "y", "z", "p")})

    columns = series_columns(case)
    outcome = drive(start, Plan(job.until, case.run.every, CHECKPOINT_EVERY), row=series_row,
                    rows=CsvRows(out / "series.csv", columns),
                    snapshots=AtTimes([t for t in SNAPSHOT_TIMES if t <= job.until], lambda t: snapshot_path(out, t),
                                      write_at),
                    checkpoint=ckpt, checkpoint_extra=spent_in_all, write_failed_state=True,
                    bar=Bar(job.name, "s", 1.0, position, leave=False) if progress else None)
    sim = start.sim
    nf = sim.fluid_count
    data = numpy.genfromtxt(out / "series.csv", delimiter=",", names=True)
    series = {k: numpy.atleast_1d(data[k]) for k in data.dtype.names}
    scores = score_spheric_test2(case, series, sim)
    spent = spent_in_all(outcome.spent)
    result = {"name": job.name, "method": job.method, "across": job.across, "d0": float(case.d0),
              "key": job.key(), "status": outcome.status, "message": outcome.message, "steps": sim.step_count,
              "t": sim.time, "until": job.until,
              "scores": {s.metric: {"value": s.value, "reference": s.reference, "status": s.status, "unit": s.unit}
                         for s in scores},
              "n_threads": sim.thread_count, "fluid_particles": nf, "wall_particles": sim.particle_count - nf,
              "particle_steps_per_s": nf * spent["steps_run"] / spent["wall_s"] if spent["wall_s"] > 0 else None,
              "maxrss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
              "job": dataclasses.asdict(job), **spent, **source}
    write_result(out, result)
    ckpt.unlink(missing_ok=True)
    return result

