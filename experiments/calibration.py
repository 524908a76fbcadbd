"""Figs. 8-10 of Petkovsek et al. (2010): the front's sensitivity to the
particle number np (Fig. 8) and to the wall roughness b of Eq. 14 (Fig. 9),
and the calibration of b against np (Fig. 10), on the sweep runner
(sphwall.sweep) with its results in one SQLite store.

    python -m experiments calibration [--grid report|full] [--jobs N] [--threads N] [--scheduler ADDR]

Every run is the Martin & Moyce collapse with the non-discrete wall (Table 1:
a = b = 0.01 unless b is what varies, Verlet), W0 = 2.25 in, np particles in
the column (d0 = W0 sqrt(n2 / np)), to T = 10.

Calibration (Fig. 10): for each (n2, np), the b that minimises the RMS of
Z_sim - Z_measured over the measured front points (0 < T <= 9.53 for n2 = 1,
Lobovsky's copy of M&M; 0 < T <= 9.24 for n2 = 2, PySPH's digitised M&M), by
a golden-section search in log10 b: a bracket from three points half a decade
apart (moved half a decade at a time until the middle one is lowest), then
golden steps until the bracket is under BRACKET_TOL decades, then the vertex
of the parabola through the last three points. Seven or eight runs per np
instead of a dense grid. The search is a deterministic function of the
results, so rerunning it after a kill replays the stored runs and goes on.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Generator

import numpy

from sphwall.driver import Columns, Plan, drive, resume_or_start
from sphwall.sweep import ResultStore, point_key, run_sweep

from . import martin_moyce as mm
from .reference import points, sources

STORE = mm.RUNS / "calibration.sqlite"
CHECKPOINT_EVERY = 4000  # steps between a run's checkpoints in its workdir

# The measured front each n2 is calibrated against (experiments/reference.py)
FIT_SOURCE = {1: "lobovsky_fig12_MM_H0.057", 2: "pysph_mm_data_2"}

BRACKET_START = (-2.5, -2.0, -1.5)  # log10 b of the first three runs: 0.00316, 0.01, 0.0316
BRACKET_STEP = 0.5  # decades a bracket moves
BRACKET_TOL = 0.15  # decades: the search stops below this bracket (b known to about +-19 %)
LOG_B_RANGE = (-4.0, 0.0)  # the search stays in 1e-4 <= b <= 1 (Verlet blows up for b >~ 0.5)
GOLDEN = (3.0 - math.sqrt(5.0)) / 2.0

# `make report` runs GRIDS["report"]; `make report-full` GRIDS["full"]. A grid may
# also set "T_end" (in T) and "tank_length" [m] (the tests' coarse grids do).
GRIDS = {
    "report": {"fig8_n2": 1, "fig8_np": (2500, 5000, 10000, 20000, 40000),
               "fig9_n2": 1, "fig9_np": 2500, "fig9_b": (0.001, 0.003, 0.01, 0.03, 0.1),
               "calib_n2": (1, 2), "calib_np": (2500, 5000, 10000)},
    "full": {"fig8_n2": 1, "fig8_np": (2500, 5000, 10000, 20000, 40000, 80000),
             "fig9_n2": 1, "fig9_np": 2500, "fig9_b": (0.0, 0.001, 0.003, 0.01, 0.03, 0.1, 0.3),
             "calib_n2": (1, 2), "calib_np": (2500, 5000, 10000, 20000, 40000)},
}


def lattice_np(n2: int, np: int) -> int:
    """The particle count nearest `np` that fills the W0 x n2 W0 column on a
    square lattice: n2 nx^2 (nx across). np = 2500, 10000, 40000 are exact for
    n2 = 1 and 5000, 20000 for n2 = 2; 5000 becomes 5041 for n2 = 1 (71 across)."""
    nx = max(1, round(math.sqrt(np / n2)))
    return int(n2 * nx * nx)


def collapse_params(n2: int, np: int, b: float, t_end: float = mm.T_END, tank_length: float = mm.TANK_LENGTH) -> dict:
    """The parameters of one collapse run: all of them, so that the store's key
    (their hash) changes with any of them. np is put on the lattice (lattice_np)."""
    return {"n2": int(n2), "np": lattice_np(n2, np), "b": float(b), "variant": "nondiscrete", "integrator": "verlet",
            "T_end": float(t_end), "tank_length": float(tank_length)}


def experiment(params: dict) -> mm.Experiment:
    return mm.Experiment(params["n2"], params["variant"], params["integrator"], np=params["np"], b=params["b"],
                         t_end=params["T_end"], tank_length=params["tank_length"])


def cost(params: dict) -> float:
    return experiment(params).cost()


# ----------------------------------------------------------------------------
# the task: one collapse, the front and height against T


def collapse(params: dict, n_threads: int, workdir: str | None) -> dict:
    """Run the collapse of `params`; a row of (T, Z, H) every ROW_EVERY steps.
    Checkpoints into `workdir` every CHECKPOINT_EVERY steps and goes on from
    the latest one, bitwise as if never stopped."""
    exp = experiment(params)
    case = exp.case(n_threads=n_threads)
    ckpt = Path(workdir) / "checkpoint.npz" if workdir else None
    start = resume_or_start(case, ckpt, n_threads=n_threads)
    cpu_before = float(start.progress["cpu_s"]) if start.resumed else 0.0
    cols = Columns({"T": "T", "Z": "Z", "H": exp.height_column, "step": "step"})

    def near_the_wall(row):
        return f"front at Z = {row['Z']:.3f}, one W0 from the downstream wall" if row["Z"] >= exp.z_stop() else ""

    outcome = drive(start, Plan(case.run.until, mm.ROW_EVERY, CHECKPOINT_EVERY), row=lambda sim: mm.probe(sim, exp),
                    rows=cols, checkpoint=ckpt, checkpoint_extra=lambda spent: {"cpu_s": cpu_before + spent.cpu_s},
                    stop=near_the_wall)
    sim = start.sim
    if outcome.status == "failed":
        stop, end = "blow-up", "blow-up"
    elif outcome.stop:
        stop, end = outcome.stop, "wall"
    else:
        stop, end = f"T = {cols.data['T'][-1]:.3f} >= T_end", "T_end"
    return {"status": outcome.status, "stop": stop, "end": end, "message": outcome.message, "steps": sim.step_count,
            "T_last": cols.data["T"][-1], "fluid_particles": sim.fluid_count, "d0": sim.case.d0,
            "cpu_s": cpu_before + outcome.spent.cpu_s, "series": cols.data}


# ----------------------------------------------------------------------------
# the error of a run against the measured front


@dataclass(frozen=True)
class FrontError:
    rms: float  # inf when the run blew up before the last measured point
    mean: float
    n: int  # measured points compared
    T_lo: float
    T_hi: float
    bound: bool  # the front reached the downstream wall early: the points after it count at Z_stop (a lower bound)


def front_error(result: dict, n2: int, z_stop: float = mm.Z_STOP) -> FrontError:
    """RMS of Z_sim - Z_measured over the measured points of FIT_SOURCE[n2]
    up to the run's last T. A run whose front reached the downstream wall
    before the last point is counted there at Z_stop for the points after (its
    front would be at least that far); a run that blew up before the last
    point is unusable (inf)."""
    ref = points(next(s for s in sources(n2, "front") if s.id == FIT_SOURCE[n2]))
    T, Z = numpy.asarray(result["series"]["T"]), numpy.asarray(result["series"]["Z"])
    Tm, Zm = ref["T"].to_numpy(), ref["value"].to_numpy()
    covered = Tm <= T[-1]
    bound = result["end"] == "wall" and not covered.all()
    if result["status"] != "finished" and not covered.all():
        return FrontError(math.inf, math.nan, len(Tm), float(Tm[0]), float(Tm[-1]), False)
    if not bound:
        Tm, Zm, covered = Tm[covered], Zm[covered], covered[covered]
    if len(Tm) == 0:
        return FrontError(math.nan, math.nan, 0, math.nan, math.nan, False)
    sim = numpy.where(covered, numpy.interp(Tm, T, Z), max(z_stop, float(Z[-1])))
    d = sim - Zm
    return FrontError(float(numpy.sqrt(numpy.mean(d * d))), float(d.mean()), len(Tm), float(Tm[0]), float(Tm[-1]),
                      bound)


# ----------------------------------------------------------------------------
# the search for the best b


def log_b_to_b(x: float) -> float:
    """The b run for log10 b = x, rounded to 4 significant digits so that a
    replayed search asks for exactly the stored points."""
    return float(f"{10.0 ** x:.4g}")


@dataclass
class SearchResult:
    b_best: float  # the vertex of the parabola through the final bracket (log b)
    b_lo: float  # the final bracket
    b_hi: float
    rms_at_best_run: float
    b_best_run: float  # the best b actually run
    evaluations: int
    edge: str  # "" or which end of LOG_B_RANGE the minimum ran into


def golden_search(start=BRACKET_START, step=BRACKET_STEP, tol=BRACKET_TOL, limits=LOG_B_RANGE
                  ) -> Generator[list[float], dict[float, float], SearchResult]:
    """Minimise f(log10 b): yields the b values it needs next, receives {b: f}
    for them, returns a SearchResult. Deterministic in the f values."""
    f: dict[float, float] = {}

    def need(*xs):
        want = [log_b_to_b(x) for x in xs if log_b_to_b(x) not in f]
        if want:
            got = yield want
            f.update(got)
        return [f[log_b_to_b(x)] for x in xs]

    a, m, c = start
    fa, fm, fc = yield from need(a, m, c)
    edge = ""
    while not (fm <= fa and fm <= fc):  # move the bracket toward the lower end
        if fa < fc:
            if a - step < limits[0] - 1e-9:
                edge = "low"
                break
            a, m, c, fm, fc = a - step, a, m, fa, fm
            (fa,) = yield from need(a)
        else:
            if c + step > limits[1] + 1e-9:
                edge = "high"
                break
            a, m, c, fa, fm = m, c, c + step, fm, fc
            (fc,) = yield from need(c)
        if all(math.isinf(v) for v in (fa, fm, fc)):
            edge = "every run blew up"
            break
    if not edge and math.isinf(fm):
        edge = "every run blew up"
    while not edge and c - a > tol:
        x = m + GOLDEN * (c - m) if c - m > m - a else m - GOLDEN * (m - a)
        (fx,) = yield from need(x)
        if fx < fm:
            if x > m:
                a, fa = m, fm
            else:
                c, fc = m, fm
            m, fm = x, fx
        elif x > m:
            c, fc = x, fx
        else:
            a, fa = x, fx
    best = min(f, key=lambda b: f[b])
    vertex = m
    den = (m - a) * (fm - fc) - (m - c) * (fm - fa)
    if not edge and den != 0.0 and all(math.isfinite(v) for v in (fa, fm, fc)):
        vertex = min(max(m - 0.5 * ((m - a) ** 2 * (fm - fc) - (m - c) ** 2 * (fm - fa)) / den, a), c)
    return SearchResult(b_best=10.0 ** vertex, b_lo=10.0 ** a, b_hi=10.0 ** c, rms_at_best_run=f[best],
                        b_best_run=best, evaluations=len(f), edge=edge)


# ----------------------------------------------------------------------------
# the driver


def extra_points(g: dict) -> list[dict]:
    """Figs. 8 and 9: b = 0.01 over np, and b over one np."""
    t_end, tank_length = g.get("T_end", mm.T_END), g.get("tank_length", mm.TANK_LENGTH)
    pts = [collapse_params(g["fig8_n2"], np_, 0.01, t_end, tank_length) for np_ in g["fig8_np"]]
    pts += [collapse_params(g["fig9_n2"], g["fig9_np"], b, t_end, tank_length) for b in g["fig9_b"]]
    return pts


def calibrate(g: dict, store: ResultStore, *, run: bool = True, jobs=None, threads=None, scheduler=None,
              progress=True) -> dict[tuple[int, int], SearchResult | None]:
    """The searches of every (n2, np) of the grid in lockstep: each round runs
    the b values all the searches need next in one sweep (the Figs. 8-9 points
    join the first round), so the cores stay busy. With run=False nothing is
    run: the searches replay what the store holds, and one that needs a run
    the store lacks comes back as None."""
    t_end, tank_length = g.get("T_end", mm.T_END), g.get("tank_length", mm.TANK_LENGTH)
    searches = {(n2, np_): golden_search() for n2 in g["calib_n2"] for np_ in g["calib_np"]}
    wanted = {k: next(s) for k, s in searches.items()}
    results: dict[tuple[int, int], SearchResult | None] = {}
    extra = extra_points(g)
    rnd = 0
    while wanted:
        rnd += 1
        pts = [collapse_params(n2, np_, b, t_end, tank_length) for (n2, np_), bs in wanted.items() for b in bs]
        if run:
            run_sweep(collapse, sorted(pts + extra, key=cost, reverse=True),  # the longest first
                      store, jobs=jobs, threads=threads, scheduler=scheduler, progress=progress,
                      desc=f"round {rnd}")
        extra = []
        nxt = {}
        for (n2, np_), bs in wanted.items():
            rows = [store.get(point_key(collapse, collapse_params(n2, np_, b, t_end, tank_length))) for b in bs]
            if any(r is None for r in rows):
                results[(n2, np_)] = None  # replaying: not run yet
                continue
            got = {b: front_error(r["result"], n2, tank_length / mm.W0 - 1.0).rms for b, r in zip(bs, rows)}
            try:
                nxt[(n2, np_)] = searches[(n2, np_)].send(got)
            except StopIteration as done:
                results[(n2, np_)] = done.value
        wanted = nxt
    return results
