"""The runs of the reproduction: the Martin & Moyce (1952) column collapse of
Petkovsek et al. (2010), Figs. 2-4, with each wall method.

A run is an `Experiment` (n2, wall variant, integrator, and overrides for a
coarse test). `run()` takes it into its own folder under the runs root:

    <name>-<hash>/case.toml      the case as run (every solver field explicit)
    <name>-<hash>/series.csv     step, t, T, Z, H, energies: a row every ROW_EVERY steps, flushed as written
    <name>-<hash>/checkpoint.npz the latest state (every CHECKPOINT_EVERY steps); removed when the run ends
    <name>-<hash>/snap_T*.npz    fluid positions at the SNAPSHOT_T times
    <name>-<hash>/result.json    written last: status, stop reason, the library's message, wall time

The hash is of the case, so a changed parameter is a new run in a new folder.
A folder with result.json is never run again; one with a checkpoint goes on
from it (bitwise as if never stopped); one without either starts over.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy

import sphwall
from sphwall.driver import AtTimes, Bar, CsvRows, Plan, drive, resume_or_start

from .folder_runs import RUNS, extension_sha, read_result, run_locked, source_state, write_result

G = 9.81  # the library's default |g| [m/s^2]
W0 = sphwall.cases.MM_WIDTH  # column width a = 2.25 in [m]
ACROSS = sphwall.cases.MM_ACROSS  # particles across the column: d0 = W0/50 = 0.001143 m (Tables 1, 2)
N2 = (1, 2, 4)

# The tank: its floor runs 20 W0 to the downstream wall, past the farthest
# measured front (Z = 14 at T = 9.2) with room for a front that runs ahead.
TANK_LENGTH = 20.0 * W0
# A run stops at T_END (past the last measured point, T = 9.53) or when the
# front comes within one column width of the downstream wall.
T_END = 10.0
Z_STOP = TANK_LENGTH / W0 - 1.0

ROW_EVERY = 40  # steps between series rows (about 0.015 in T)
CHECKPOINT_EVERY = 4000  # steps between checkpoints (about a minute of one core)
SNAPSHOT_T = (1.5, 3.0, 5.5, 8.0)  # fluid positions kept at these T (t = 0.08 s, n2 = 2: the paper's Fig. 5)

# The heights are read in a band 2 d0 wide: next to the wall for the
# non-discrete wall, 3 spacings off it for the particle walls, as the paper
# did because particles stuck to them (Sec. 3). Both are in every series.
HEIGHT_BANDS = {"H_wall": (0.0, 2.0), "H_off3": (3.0, 5.0)}  # in d0, from the upstream wall

# Table 2's SPHysics-like settings for the particle walls: laminar + SPS
# viscosity, a Shepard filter every 30 steps. SPHysics (2007) has no density
# diffusion term; the filter is its treatment of the density, so Eq. 16 is off.
SPHYSICS = {"viscosity": "laminar-sps", "shepard_every": 30, "diffusion": 0.0}
# SPHysics 2D's own fluid (reports/fidelity, case `sphysics`): artificial viscosity alpha = 0.1, h = 0.92
# sqrt(2) d0, Tait with gamma 7 (EoS_Tait_2D.f), XSPH eps = 0.5 (SPHYSICSgen_2D.f); c0 = 10 sqrt(g H0) is
# set per n2 (Variant.sound_coef). The repulsive wall's SPHysics form: experiments/peers/libsph_side.py.
SPHYSICS_DEFAULTS = {"viscosity": "artificial", "artificial_alpha": 0.1, "shepard_every": 30, "diffusion": 0.0,
                     "h_over_d0": 0.92 * math.sqrt(2.0), "eos": "tait", "tait_gamma": 7.0, "xsph": 0.5}
SPHYSICS_COEF = 10.0  # c0 = coef sqrt(g H0) with SPHysics' defaults (Table 2 has 10 sqrt 2)
REPULSIVE_AS_SPHYSICS = {"receding": True, "eps_z": "wall", "scale": "swl", "drag": "implicit"}


@dataclass(frozen=True)
class Variant:
    wall: str  # the library's wall method
    label: str
    solver: dict = field(default_factory=dict)  # Solver fields over the library's defaults
    height: str = "H_wall"  # the series column the paper's reading of the height uses
    sound_coef: float | None = None  # c0 = sound_coef sqrt(g H0) at each n2; None: the case's (Table 2's)


VARIANTS = {
    # Table 1: a = b = 0.01 (set for every run), eddy viscosity, Eq. 16 density flux;
    # with the project's gamma renormalisation and hydrostatic density flux (the defaults).
    "nondiscrete": Variant("nondiscrete", "non-discrete"),
    # The same, as printed in the paper.
    "nondiscrete-printed": Variant("nondiscrete", "non-discrete, as printed",
                                   {"nondiscrete": {"renormalise": False}, "diffusion_hydrostatic": False}),
    # Issue 18: the law of the wall (library defaults: ks = 1.5e-6 m) in place of Eq. 14's b.
    "nondiscrete-walllaw": Variant("nondiscrete", "non-discrete, wall law", {"nondiscrete": {"friction": "wall-law"}}),
    "nondiscrete-walllaw-spalding": Variant("nondiscrete", "non-discrete, wall law (Spalding)",
                                            {"nondiscrete": {"friction": "wall-law", "profile": "spalding"}}),
    # The repulsive wall as SPHysics 2D has it (issue 14; reports/fidelity): its receding A, eps(z) from the
    # wall particle, A scaled by beta = coef/10 (monaghanBC_2D.f, getdata_2D.f), the receding drag implicit
    # (libsph's one departure: SPHysics' explicit drag loses particles through the corner).
    "repulsive": Variant("repulsive", "repulsive particles (as SPHysics)",
                         {**SPHYSICS, "repulsive": REPULSIVE_AS_SPHYSICS}, "H_off3"),
    # The same wall in libsph's default form (the guide's A = 0.01 c^2/h): not in experiments()
    "repulsive-guide": Variant("repulsive", "repulsive particles (guide's A)", SPHYSICS, "H_off3"),
    "dynamic": Variant("dynamic", "dynamic particles", SPHYSICS, "H_off3"),
    # The walls users compare against today, with the same fluid (Table 2's), so
    # that only the wall differs: Adami et al. (2012) and mDBC (English et al. 2022).
    "adami": Variant("adami", "Adami et al.", SPHYSICS, "H_off3"),
    "mdbc": Variant("mdbc", "mDBC", SPHYSICS, "H_off3"),
    # Issue 14: the adami wall with the wall lines' safety force (safety = 0.01: D = 0.01 c^2), mDBC with
    # its corrected density floored at rho0 (rho_min). At their defaults (the variants above, as their
    # reference codes) both let a film particle through the upstream wall or the floor with Verlet
    # (reports/fidelity/findings.md); experiments() runs both.
    "adami-safety": Variant("adami", "Adami et al., safety force", {**SPHYSICS, "adami": {"safety": 0.01}}, "H_off3"),
    "mdbc-rho0": Variant("mdbc", "mDBC, rho_b >= rho0", {**SPHYSICS, "mdbc": {"rho_min": "rho0"}}, "H_off3"),
    # SPHysics 2D's own defaults (its example's: artificial viscosity alpha = 0.1, c0 = 10 sqrt(g H0),
    # h = 0.92 sqrt(2) d0, Tait, XSPH 0.5, Shepard every 30), as reports/fidelity's case `sphysics`
    "repulsive-sphysics": Variant("repulsive", "repulsive particles, SPHysics' defaults",
                                  {**SPHYSICS_DEFAULTS, "repulsive": REPULSIVE_AS_SPHYSICS}, "H_off3", SPHYSICS_COEF),
    "dynamic-sphysics": Variant("dynamic", "dynamic particles, SPHysics' defaults", SPHYSICS_DEFAULTS, "H_off3",
                                SPHYSICS_COEF),
}
INTEGRATORS = {"verlet": "Verlet", "predictor-corrector": "PC", "symplectic": "symplectic"}
# The integrators each particle-wall variant runs with at every n2: Table 2's two for the paper's
# walls; for the newer walls Verlet and the integrator of their reference code (PySPH's
# predictor-corrector for Adami's, DualSPHysics' symplectic for mDBC), at their defaults and with
# issue 14's remedies (Verlet at the defaults lets a film particle through; mDBC's symplectic run
# keeps it out without the floor).
WALL_INTEGRATORS = {"repulsive": ("verlet", "predictor-corrector"), "dynamic": ("verlet", "predictor-corrector"),
                    "adami": ("verlet", "predictor-corrector"), "adami-safety": ("verlet", "predictor-corrector"),
                    "mdbc": ("verlet", "symplectic"), "mdbc-rho0": ("verlet",)}
# SPHysics' own defaults, at the paper's n2 = 2 only, with SPHysics' integrator (Verlet)
SPHYSICS_DEFAULT_RUNS = (("repulsive-sphysics", "verlet"), ("dynamic-sphysics", "verlet"))


@dataclass(frozen=True)
class Experiment:
    """One run of the collapse. The defaults are the paper's (np = 2500 n2);
    `np`, `b`, `t_end` and `tank_length` exist for the coarse test."""

    n2: int
    variant: str
    integrator: str = "verlet"
    np: int | None = None  # particles in the column; None = 50 across (d0 = 0.001143 m)
    b: float = 0.01  # wall roughness of Eq. 14 (Table 1)
    t_end: float = T_END  # in T
    tank_length: float = TANK_LENGTH  # [m]

    @property
    def name(self) -> str:
        extra = "" if self.np is None else f"_np{self.np}"
        return f"n2-{self.n2}_{self.variant}_{self.integrator}{extra}"

    @property
    def label(self) -> str:
        return f"{VARIANTS[self.variant].label}, {INTEGRATORS[self.integrator]}"

    @property
    def height_column(self) -> str:
        return VARIANTS[self.variant].height

    @property
    def n(self) -> float:
        return math.sqrt(self.n2)

    def time_scale(self) -> float:
        """T per second: T = n t sqrt(g/W0) (Eq. 17)."""
        return self.n * math.sqrt(G / W0)

    def z_stop(self) -> float:
        return self.tank_length / W0 - 1.0

    def case(self, n_threads: int = 1) -> sphwall.Case:
        v = VARIANTS[self.variant]
        np_ = ACROSS * ACROSS * self.n2 if self.np is None else self.np
        solver = dict(v.solver)
        if v.sound_coef is not None:
            solver["sound_speed"] = v.sound_coef * math.sqrt(G * self.n2 * W0)
        case = sphwall.martin_moyce(n2=self.n2, np=np_, tank_length=self.tank_length, wall=v.wall, a=0.01, b=self.b,
                                    integrator=self.integrator, n_threads=n_threads, **solver)
        case.run.until = self.t_end / self.time_scale()
        case.run.every = ROW_EVERY
        case.info.update({"experiment": self.name, "variant": self.variant, "T_end": self.t_end})
        return case

    def key(self) -> str:
        """A hash of the case (less the thread count, which does not change the results)."""
        return hashlib.sha256(self.case(n_threads=0).to_toml().encode()).hexdigest()[:10]

    def folder(self, root: Path = RUNS) -> Path:
        return Path(root) / f"{self.name}-{self.key()}"

    def cost(self) -> float:
        """A rough cost in particle-steps, to start the longest runs first."""
        np_ = ACROSS * ACROSS * self.n2 if self.np is None else self.np
        d0 = W0 * math.sqrt(self.n2 / np_)
        c = 10.0 * math.sqrt(2.0 * G * self.n2 * W0)
        steps = self.t_end / self.time_scale() / (0.2 * 1.2 * d0 / (1.3 * c))
        walls = 1.0 if VARIANTS[self.variant].wall == "nondiscrete" else 1.5
        return np_ * steps * walls * (1.0 if self.integrator == "verlet" else 2.0)


def experiments() -> list[Experiment]:
    """Every run of the reproduction: for each n2, the non-discrete wall with
    Verlet as the paper ran it (project defaults, and as printed), and the
    particle-wall variants with the integrators of WALL_INTEGRATORS; at n2 = 2
    also SPHysics' own defaults (SPHYSICS_DEFAULT_RUNS)."""
    out = []
    for n2 in N2:
        out.append(Experiment(n2, "nondiscrete", "verlet"))
        out.append(Experiment(n2, "nondiscrete-printed", "verlet"))
        for variant, integrators in WALL_INTEGRATORS.items():
            for integ in integrators:
                out.append(Experiment(n2, variant, integ))
        if n2 == 2:
            out.extend(Experiment(n2, v, integ) for v, integ in SPHYSICS_DEFAULT_RUNS)
    return out


# ----------------------------------------------------------------------------
# one run

SERIES = ["step", "t", "T", "dt", "Z", "H_wall", "H_off3", "front", "mass", "kinetic", "potential", "internal",
          "total", "max_speed", "behind_walls", "deepest"]


def probe(sim: sphwall.Simulation, exp: Experiment) -> dict:
    d0 = sim.case.d0
    d = sim.diagnostics()
    H0 = exp.n2 * W0
    row = {"step": sim.step_count, "t": sim.time, "T": sim.time * exp.time_scale(), "dt": sim.last_dt,
           "front": sim.front(), "mass": d.mass, "kinetic": d.kinetic, "potential": d.potential,
           "internal": d.internal, "total": d.total, "max_speed": d.max_speed,
           # in play but behind a wall line (a particle past the wall particles' first row stops the run)
           "behind_walls": d.behind_walls, "deepest": d.deepest}
    row["Z"] = row["front"] / W0  # the front from the upstream wall x = 0
    for col, (lo, hi) in HEIGHT_BANDS.items():
        row[col] = sim.column_height(0.5 * (lo + hi) * d0, 0.5 * (hi - lo) * d0) / H0
    return row


def load_result(exp: Experiment, root: Path = RUNS) -> dict | None:
    return read_result(exp.folder(root))


def run(exp: Experiment, root: Path = RUNS, *, n_threads: int = 1, progress: bool = True, position: int = 0,
        checkpoint_every: int = CHECKPOINT_EVERY, source: dict | None = None) -> dict:
    """Run `exp` into its folder under `root`, or go on from its checkpoint, or
    return the result of the finished run. A blow-up is a result too: status
    "failed" with the library's message. `source` is source_state() as taken
    when the extension was built (default: now)."""
    out = exp.folder(root)
    return run_locked(out, lambda: load_result(exp, root),
                      lambda: _run(exp, out, n_threads, progress, position, checkpoint_every, source or source_state()))


def _run(exp, out, n_threads, progress, position, checkpoint_every, source) -> dict:
    source = {**source, "extension_sha": extension_sha()}  # the build this process loaded
    ckpt = out / "checkpoint.npz"
    case = exp.case(n_threads=n_threads)
    start = resume_or_start(case, ckpt, n_threads=n_threads)
    if not start.resumed:
        case.resolved().save(out / "case.toml")
    before = start.progress or {"wall_s": 0.0, "cpu_s": 0.0, "segments": []}
    segments = [list(s) for s in before["segments"]]
    began = time.time()
    scale = exp.time_scale()

    # Each segment (a start or a resume): its start and end times [unix s] and the code it ran.
    def progress_table(spent):
        return {"wall_s": float(before["wall_s"]) + spent.wall_s, "cpu_s": float(before["cpu_s"]) + spent.cpu_s,
                "segments": segments + [[began, time.time(), source["solver_sha"], source["extension_sha"]]]}

    def positions(sim, f):
        nf = sim.fluid_count
        numpy.savez_compressed(f, T=sim.time * scale, t=sim.time, x=sim.x[:nf].astype(numpy.float32),
                               y=sim.y[:nf].astype(numpy.float32), wall_x=sim.x[nf:].astype(numpy.float32),
                               wall_y=sim.y[nf:].astype(numpy.float32))

    def near_the_wall(row):
        if row["Z"] >= exp.z_stop():
            return f"front at Z = {row['Z']:.3f} >= {exp.z_stop():g}, one W0 from the downstream wall"
        return ""

    bar = Bar(exp.name, "T", scale, position, leave=False, postfix=lambda sim, row: f"Z {row['Z']:.2f}" if row else "")
    outcome = drive(start, Plan(case.run.until, ROW_EVERY, checkpoint_every), row=lambda sim: probe(sim, exp),
                    rows=CsvRows(out / "series.csv", SERIES, float_format=".10g", line_end="\n"),
                    snapshots=AtTimes(SNAPSHOT_T, lambda T: out / f"snap_T{T:g}.npz", positions, scale=scale,
                                      at_rows=True),
                    checkpoint=ckpt, checkpoint_extra=progress_table, stop=near_the_wall,
                    bar=bar if progress else None)
    sim = start.sim
    if outcome.status == "failed":
        reason = "blow-up"
    else:
        reason = outcome.stop or f"T = {sim.time * scale:.3f} >= T_end = {exp.t_end:g}"
    prog = progress_table(outcome.spent)
    result = {
        "name": exp.name, "key": exp.key(), "experiment": dataclasses.asdict(exp), "status": outcome.status,
        "stop": reason, "message": outcome.message, "steps": sim.step_count, "t": sim.time,
        "T": sim.time * scale, "wall_s": prog["wall_s"], "cpu_s": prog["cpu_s"],
        "segments": prog["segments"],
        "n_threads": sim.thread_count, "fluid_particles": sim.fluid_count,
        "wall_particles": sim.particle_count - sim.fluid_count, "d0": sim.case.d0, "h": sim.h,
        "sound_speed": sim.sound_speed, **source,
        # a run resumed under other code than it started with says so
        "same_code_throughout": len({(x[2], x[3]) for x in prog["segments"]}) == 1,
    }
    write_result(out, result)
    ckpt.unlink(missing_ok=True)
    return result


def read_series(exp: Experiment, root: Path = RUNS):
    import pandas

    return pandas.read_csv(exp.folder(root) / "series.csv")
