"""The built-in cases: each a case builder, its reference and its error metric.

    sphwall cases                       list them
    sphwall case hydrostatic -o h.toml  write one as a case file
    sphwall run hydrostatic --out DIR   run it: series.csv (with its sensors) and scores.csv

A built-in case's file carries its name in info.case and the numbers its
metric needs in [info], so a case file written out, edited and run is scored
the same way (`score(case, series, sim)`). Every case takes d0 (the
resolution), wall (the wall method), until [s] and solver keywords; its
resolution in the suite is `across` (particles across the depth) = H / d0.
The metrics are in sphwall.scores; what each compares is in its builder's doc.
"""
from __future__ import annotations

import csv
import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy

from .cases import (Case, FluidBlock, LineProbe, PressureSensor, Probes, Run, Solver, SurfaceProbe, Wall,
                    _fail, _nonnegative, _positive, lattice_count, library_defaults, martin_moyce)
from . import scores as sc
from ._sph import lib
from .scores import Band, Score, judged

# reference_data/ of the project (the package is installed editable from it)
DATA = Path(__file__).resolve().parents[2] / "reference_data"


def _data(name: str) -> Path:
    path = DATA / name
    if not path.exists():
        raise FileNotFoundError(f"{path}: the reference data of the built-in cases (reference_data/ of the "
                                f"sphwall project) is not there")
    return path


def _read_csv(name: str) -> dict[str, numpy.ndarray]:
    with open(_data(name), newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {}
    for k, h in enumerate(header):
        try:
            cols[h] = numpy.array([float(r[k]) for r in body])
        except ValueError:
            cols[h] = numpy.array([r[k] for r in body])
    return cols


def _solver(wall: str, a, integrator, solver: dict) -> Solver:
    table = {"wall_method": wall, **{k: v for k, v in solver.items() if v is not None}}
    if a is not None:
        table["eddy_a"] = a
    if integrator is not None:
        table["integrator"] = integrator
    return Solver.from_table(table, prefix="")


def _tank(length: float, height: float, roughness: float) -> list[Wall]:
    """Floor from x = 0 to length, side walls `height` tall, no lid."""
    return [Wall(a=(0.0, 0.0), b=(length, 0.0), normal=(0.0, 1.0), roughness=roughness),
            Wall(a=(0.0, height), b=(0.0, 0.0), normal=(1.0, 0.0), roughness=roughness),
            Wall(a=(length, 0.0), b=(length, height), normal=(-1.0, 0.0), roughness=roughness)]


def _rows_every(case: Case, interval: float) -> int:
    """Steps between rows for about one row every `interval` [s] (the acoustic step 0.2 h / c)."""
    dt = 0.2 * case.smoothing_length() / case.sound_speed()
    return max(1, int(interval / dt))


def lost_particles(case: Case, x, y) -> int:
    """Fluid particles behind their nearest wall, or not finite (0 when the case has no walls)."""
    x, y = numpy.asarray(x, float), numpy.asarray(y, float)
    bad = ~(numpy.isfinite(x) & numpy.isfinite(y))
    if not case.walls:
        return int(bad.sum())
    xs, ys = numpy.where(bad, 0.0, x), numpy.where(bad, 0.0, y)
    best, side = numpy.full(x.size, numpy.inf), numpy.zeros(x.size)
    for w in case.walls:
        (ax, ay), (bx, by), (nx, ny) = w.a, w.b, w.normal
        ex, ey = bx - ax, by - ay
        s = numpy.clip(((xs - ax) * ex + (ys - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        d = numpy.hypot(xs - ax - s * ex, ys - ay - s * ey)
        closer = d < best
        best = numpy.where(closer, d, best)
        side = numpy.where(closer, (xs - ax) * nx + (ys - ay) * ny, side)
    return int((bad | (side < 0)).sum())


def wall_distance(case: Case, x, y) -> numpy.ndarray:
    """Each point's distance to the nearest wall segment [m]."""
    x, y = numpy.asarray(x, float), numpy.asarray(y, float)
    best = numpy.full(x.size, numpy.inf)
    for w in case.walls:
        (ax, ay), (bx, by) = w.a, w.b
        ex, ey = bx - ax, by - ay
        s = numpy.clip(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        best = numpy.minimum(best, numpy.hypot(x - ax - s * ex, y - ay - s * ey))
    return best


def _rho0(case: Case) -> float:
    return float(case.solver.rho0 if case.solver.rho0 is not None else library_defaults()["rho0"])


# ----------------------------------------------------------------------------
# hydrostatic


HYDRO_TARGET = 0.005  # issue 16: at least one wall within 0.5 % of rho g H after 2 s


HYDRO_RAMP = 1.0  # [s]: gravity's ramp in the hydrostatic case (half of its 2 s)


def hydrostatic(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
                width: float = 1.0, depth: float = 0.5, wall_height: float = 1.0, a: float | None = None,
                b: float = 0.01, integrator: str | None = None, ramp: float = HYDRO_RAMP, **solver: Any) -> Case:
    """Still water: width x depth (1 m x 0.5 m) in a tank of three walls
    (floor, sides wall_height tall, no lid), d0 = 0.01 m, 2 s. As Adami, Hu &
    Adams (2012, Sec. 6) settle their hydrostatic tank: the water starts at
    rest at rho0 and gravity grows smoothly from 0 over `ramp` = 1 s
    (solver.gravity_ramp); ramp = 0 starts it at full gravity from the
    hydrostatic density instead, which launches a slow oscillation that the
    end state catches in some phase (docs/method.md). Reference p = rho0 g
    (H - y). Metrics (scores at the end): the RMS pressure error over the
    fluid and over the fluid within 3 d0 of a wall, as fractions of rho0 g H
    (target over the fluid: 0.5 %); the kinetic energy per unit mass and the
    largest speed (all of it spurious); particles lost. Sensors: pressure on
    the floor at mid-width (p_floor) and on the left wall at half depth
    (p_side), a vertical velocity line at mid-width (line mid, 5 points), the
    surface at mid-width (eta_mid)."""
    d0 = 0.01 if d0 is None else _positive("d0", d0)
    until = 2.0 if until is None else until
    ramp = _nonnegative("ramp", ramp)
    if ramp > 0.0:
        solver = {"gravity_ramp": ramp, **solver}
    case = Case(name="hydrostatic", d0=d0, walls=_tank(width, wall_height, b),
                blocks=[FluidBlock(lo=(0.0, 0.0), size=(width, depth), density="uniform" if ramp > 0.0 else "hydrostatic")],
                solver=_solver(wall, a, integrator, solver), run=Run(until=until, every=100),
                probes=Probes(pressure=(PressureSensor("floor", (0.5 * width, 0.0)),
                                        PressureSensor("side", (0.0, 0.5 * depth))),
                              line=(LineProbe("mid", (0.5 * width, 0.1 * depth), (0.5 * width, 0.9 * depth), 5),),
                              surface=(SurfaceProbe("mid", 0.5 * width),)),
                info={"case": "hydrostatic", "width": width, "depth": depth})
    case.validate()
    return _with_every(case, _rows_every(case, 0.01))


def gravity_at_end(case: Case, series: dict) -> float:
    """|g| acting at the series' last row: under solver.gravity_ramp, the
    library's own share of it (sph_gravity_share), so that a run cut short
    inside the ramp is scored against the body force it had."""
    ramp = float(case.solver.gravity_ramp or 0.0)
    return case.gravity_magnitude() * float(lib.sph_gravity_share(ramp, float(series["t"][-1]) if ramp > 0 else 0.0))


def score_hydrostatic(case: Case, series: dict, sim) -> list[Score]:
    H, g, rho0 = float(case.info["depth"]), gravity_at_end(case, series), _rho0(case)
    nf = sim.fluid_count
    x, y, p = (sim.field(k)[:nf] for k in ("x", "y", "p"))
    near = wall_distance(case, x, y) < 3.0 * float(case.d0)
    rms, rms_wall = sc.hydrostatic_errors(y, p, near, rho0, g, H)
    mass = float(numpy.sum(sim.field("mass")[:nf]))
    kinetic = float(series["kinetic"][-1]) / mass
    return [
        judged("p_rms", rms, 0.0, rms <= HYDRO_TARGET, "rho g H",
               "RMS of p - rho0 g (H - y) over the fluid at the end, / rho0 g H (target 0.005)"),
        judged("p_rms_wall", rms_wall, 0.0, None, "rho g H",
               "the same over the fluid within 3 d0 of a wall"),
        judged("kinetic", kinetic, 0.0, None, "J/kg", "kinetic energy per unit mass at the end (spurious)"),
        judged("max_speed", float(numpy.max(series["max_speed"])), 0.0, None, "m/s",
               "largest fluid speed at any row (spurious)"),
    ]


# ----------------------------------------------------------------------------
# still wedge


# The still-wedge tank of English et al. (2022)'s mDBC tests, as DualSPHysics
# ships it (examples/mDBC, "StillWedge"; its XML was not in the stored sources)
# and as AhmedSalih3d/SPHExample reproduces it (its StillWedge geometry test,
# still_wedge_2d_polygons: water 2.2 m x 0.5 m less a wedge 0.52 m wide and 0.26 m
# tall on the floor at mid-length, tank walls 0.7 m tall).
WEDGE_LENGTH, WEDGE_DEPTH, WEDGE_HEIGHT, WEDGE_HALF_BASE, WEDGE_WALLS = 2.2, 0.5, 0.26, 0.26, 0.7  # [m]
WEDGE_SLOPE_SENSORS = (0.25, 0.5, 0.75)  # sensors on the left slope, as fractions of its length from the foot
WEDGE_SENSOR_WINDOW = 0.25  # the slope sensors are averaged over the last quarter of the run (the acoustic noise)


def wedge_walls(length: float, height: float, apex_x: float, apex_y: float, half_base: float,
                roughness: float) -> list[Wall]:
    """Floor (split at the wedge's feet: no wall under the wedge), side walls
    `height` tall, and the wedge's two slopes meeting at the apex (apex_x, apex_y),
    normals into the fluid."""
    foot_l, foot_r = apex_x - half_base, apex_x + half_base
    slope = math.hypot(half_base, apex_y)
    return [Wall(a=(0.0, 0.0), b=(foot_l, 0.0), normal=(0.0, 1.0), roughness=roughness),
            Wall(a=(foot_l, 0.0), b=(apex_x, apex_y), normal=(-apex_y / slope, half_base / slope),
                 roughness=roughness),
            Wall(a=(apex_x, apex_y), b=(foot_r, 0.0), normal=(apex_y / slope, half_base / slope),
                 roughness=roughness),
            Wall(a=(foot_r, 0.0), b=(length, 0.0), normal=(0.0, 1.0), roughness=roughness),
            Wall(a=(0.0, height), b=(0.0, 0.0), normal=(1.0, 0.0), roughness=roughness),
            Wall(a=(length, 0.0), b=(length, height), normal=(-1.0, 0.0), roughness=roughness)]


def wedge_snap(size: float, d0: float) -> float:
    """`size` rounded to the nearest (m + 1/2) d0 (m >= 0)."""
    return (max(0, round(size / d0 - 0.5)) + 0.5) * d0


def wedge_fill(length: float, depth: float, apex_x: float, apex_y: float, half_base: float,
               d0: float) -> list[FluidBlock]:
    """The lattice sites inside the water (above the wedge's slopes), as one
    block per run of columns of the same bottom. With the apex on a lattice
    line and the half-base (m + 1/2) d0 (wedge_snap), a 45-degree slope crosses
    the lattice half-way between its diagonal rows: the first row is
    d0 / (2 sqrt 2) from it, half the rows' spacing, as the first row sits d0/2
    (half the spacing) from a flat wall, so that the particles' volumes end at
    the wall line."""
    n = lattice_count("length", length, d0)
    ny = lattice_count("depth", depth, d0)

    def surface(x: float) -> float:
        return apex_y * (1.0 - abs(x - apex_x) / half_base) if abs(x - apex_x) < half_base else 0.0

    bottoms = []
    for i in range(n):
        floor = surface((i + 0.5) * d0)
        bottoms.append(0 if floor <= 0.0 else min(ny, math.floor(floor / d0 - 0.5 + 1e-9) + 1))
    blocks, start = [], 0
    for i in range(1, n + 1):  # runs of columns of equal bottom, one block each
        if i == n or bottoms[i] != bottoms[start]:
            if bottoms[start] < ny:
                blocks.append(FluidBlock(lo=(start * d0, bottoms[start] * d0),
                                         size=((i - start) * d0, (ny - bottoms[start]) * d0)))
            start = i
    return blocks


def still_wedge(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
                length: float = WEDGE_LENGTH, depth: float = WEDGE_DEPTH, wedge_height: float = WEDGE_HEIGHT,
                wedge_half_base: float = WEDGE_HALF_BASE, wall_height: float = WEDGE_WALLS, a: float | None = None,
                b: float = 0.01, integrator: str | None = None, **solver: Any) -> Case:
    """Still water over a wedge (English et al. 2022's still-wedge test, the
    geometry of DualSPHysics' mDBC example: see WEDGE_*): water length x depth
    (2.2 m x 0.5 m) at rest in a tank of walls wall_height (0.7 m) tall, no lid,
    a wedge wedge_half_base either side of mid-length and wedge_height tall on
    the floor (45-degree slopes, a 90-degree apex: the solid's acute corner,
    a convex 270-degree corner of the fluid; 135-degree corners at its feet),
    hydrostatic density, d0 = 0.025 m (20 across the depth), 2 s. The fluid
    fills the lattice sites inside the water (wedge_fill); the wedge's
    half-base is snapped to the nearest (m + 1/2) d0 (0.2625, 0.2583, 0.2563 m
    at 20, 30, 40 across), its slope kept, so that a 45-degree slope crosses
    the lattice half-way between its diagonal rows at every resolution (with
    the slope through lattice nodes instead, the first row sits d0/sqrt(2) off
    it and the particle sums miss a strip of fluid d0/(2 sqrt 2) wide: every
    method then pushes that row into the slope at about 5 g at the first step).
    The reference does not depend on the wedge's size. Reference p = rho0 g (H - y).
    Metrics: as hydrostatic (p_rms over the fluid, target 0.5 %; p_rms_wall within
    3 d0 of any wall; kinetic; max_speed), and what the inclined walls add:
    p_rms_slope over the fluid within 3 d0 of the two slopes, p_rms_apex within
    3 d0 of the apex, and p_slope_sensors, the RMS over the sensors on the left
    slope (at WEDGE_SLOPE_SENSORS of its length, read h into the fluid along its
    normal) of their mean over the last quarter of the run less rho0 g (H - y) at
    the point read, all as fractions of rho0 g H. Sensors: those (p_slope25,
    p_slope50, p_slope75), the floor half-way between the left wall and the
    wedge (p_floor), a vertical line above the apex (line apex, 5 points), the
    surface at a quarter length (eta_quarter)."""
    d0 = 0.025 if d0 is None else _positive("d0", d0)
    until = 2.0 if until is None else until
    _positive("wedge_height", wedge_height)
    _positive("wedge_half_base", wedge_half_base)
    if wedge_height >= depth:
        _fail("wedge_height", wedge_height, f"must be below the water depth {depth:g} m")
    if 2.0 * wedge_half_base >= length:
        _fail("wedge_half_base", wedge_half_base, f"must leave floor either side in the tank {length:g} m long")
    apex_x = 0.5 * length
    if lattice_count("length", length, d0) % 2:
        _fail("d0", d0, f"must fit an even number of times in the length {length:g} m (the apex on a lattice line)")
    # the lattice's own wedge (wedge_fill): the half-base snapped to (m + 1/2) d0, the slope kept
    half_base = wedge_snap(wedge_half_base, d0)
    wedge_height, wedge_half_base = wedge_height * half_base / wedge_half_base, half_base
    walls = wedge_walls(length, wall_height, apex_x, wedge_height, wedge_half_base, b)
    foot = apex_x - wedge_half_base
    slope_sensors = tuple(PressureSensor(f"slope{round(100 * f)}", (foot + f * wedge_half_base, f * wedge_height))
                          for f in WEDGE_SLOPE_SENSORS)
    case = Case(name="still-wedge", d0=d0, walls=walls,
                blocks=wedge_fill(length, depth, apex_x, wedge_height, wedge_half_base, d0),
                solver=_solver(wall, a, integrator, solver), run=Run(until=until, every=100),
                probes=Probes(pressure=(PressureSensor("floor", (0.5 * foot, 0.0)),) + slope_sensors,
                              line=(LineProbe("apex", (apex_x, wedge_height + 0.1 * (depth - wedge_height)),
                                              (apex_x, 0.9 * depth), 5),),
                              surface=(SurfaceProbe("quarter", 0.25 * length),)),
                info={"case": "still-wedge", "length": length, "depth": depth, "apex_x": apex_x,
                      "apex_y": wedge_height, "half_base": wedge_half_base})
    case.validate()
    return _with_every(case, _rows_every(case, 0.01))


def _slope_walls(case: Case) -> list[Wall]:
    """The walls that are neither horizontal nor vertical (the wedge's slopes)."""
    return [w for w in case.walls if abs(w.normal[0]) > 1e-9 and abs(w.normal[1]) > 1e-9]


def score_still_wedge(case: Case, series: dict, sim) -> list[Score]:
    H, g, rho0, d0 = float(case.info["depth"]), case.gravity_magnitude(), _rho0(case), float(case.d0)
    nf = sim.fluid_count
    x, y, p = (sim.field(k)[:nf] for k in ("x", "y", "p"))
    near = wall_distance(case, x, y) < 3.0 * d0
    rms, rms_wall = sc.hydrostatic_errors(y, p, near, rho0, g, H)
    slope = dataclasses.replace(case, walls=_slope_walls(case))
    _, rms_slope = sc.hydrostatic_errors(y, p, wall_distance(slope, x, y) < 3.0 * d0, rho0, g, H)
    apex = numpy.hypot(x - float(case.info["apex_x"]), y - float(case.info["apex_y"])) < 3.0 * d0
    _, rms_apex = sc.hydrostatic_errors(y, p, apex, rho0, g, H)
    points = case.sensor_points()
    t = numpy.asarray(series["t"], float)
    late = t >= t[-1] - WEDGE_SENSOR_WINDOW * float(case.run.until) if t.size else numpy.zeros(0, bool)
    readings, heights = [], []
    for f in WEDGE_SLOPE_SENSORS:
        stem = f"p_slope{round(100 * f)}"
        if stem in series and late.any():
            readings.append(float(numpy.mean(numpy.asarray(series[stem], float)[late])))
            heights.append(float(points[stem][0, 1]))
    sensors = sc.hydrostatic_errors(heights, readings, [], rho0, g, H)[0] if readings else math.nan
    mass = float(numpy.sum(sim.field("mass")[:nf]))
    kinetic = float(series["kinetic"][-1]) / mass
    return [
        judged("p_rms", rms, 0.0, rms <= HYDRO_TARGET, "rho g H",
               "RMS of p - rho0 g (H - y) over the fluid at the end, / rho0 g H (target 0.005)"),
        judged("p_rms_wall", rms_wall, 0.0, None, "rho g H", "the same over the fluid within 3 d0 of a wall"),
        judged("p_rms_slope", rms_slope, 0.0, None, "rho g H",
               "the same over the fluid within 3 d0 of the wedge's inclined walls"),
        judged("p_rms_apex", rms_apex, 0.0, None, "rho g H", "the same over the fluid within 3 d0 of the apex"),
        judged("p_slope_sensors", sensors, 0.0, None, "rho g H",
               "RMS over the left slope's sensors of their mean over the last quarter of the run less "
               "rho0 g (H - y) at the point read"),
        judged("kinetic", kinetic, 0.0, None, "J/kg", "kinetic energy per unit mass at the end (spurious)"),
        judged("max_speed", float(numpy.max(series["max_speed"])), 0.0, None, "m/s",
               "largest fluid speed at any row (spurious)"),
    ]


# ----------------------------------------------------------------------------
# standing wave


WAVE_TARGET = 0.01  # issue 16: period within 1 % of linear theory for at least one wall
WAVE_AMPLITUDE = 0.075  # [m]: the default amplitude (libsph 0.8; 0.02 m before)


def standing_wave(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
                  length: float = 1.0, depth: float = 0.5, amplitude: float | None = None, mode: int = 1,
                  wall_height: float = 1.0, periods: float = 3.0, a: float | None = None, b: float = 0.01,
                  integrator: str | None = None, **solver: Any) -> Case:
    """A standing wave in a closed tank (length x depth, 1 m x 0.5 m): the
    surface starts at depth + amplitude cos(k x), k = mode pi / length, at rest,
    each lattice column d0 wide filled to its height rounded to whole d0 (a
    staircase: the case format has rectangles of fluid only; its error is in
    the higher modes, which the metric filters out), hydrostatic under its own
    top. amplitude: default WAVE_AMPLITUDE = 0.075 m (k A = 0.24, A/H = 0.15;
    second order, Tadjbakhsh & Keller 1960, lengthens the period by about
    0.5 %): below it every wall's period comes out short by an amount that
    grows as A shrinks and does not depend on d0 (docs/method.md); at least
    max(A, d0), so that the staircase has a step. d0 = 0.01 m; run `periods` linear periods. Reference: linear theory,
    omega^2 = g k tanh(k H) (Lamb 1932, art. 228). Metrics: the period from the
    zero crossings of the mode's amplitude (a least-squares fit of the tank's
    first WAVE_MODES_FITTED standing modes cos(j pi x / L) and a mean level to
    the surface heights at WAVE_PROBES points x_i = (i + 1) L / (WAVE_PROBES + 1):
    the staircase also starts the higher modes, the third as much as a third
    of the first, and two probes alone would mix them; target 1 %), its relative
    error, and the damping rate from the decay of its half-period peaks
    (reference: 2 nu k^2 with nu = 1e-6 m^2/s, the viscous decay of a deep-water
    wave, Lamb 1932, art. 348: a floor, not a target)."""
    d0 = 0.01 if d0 is None else _positive("d0", d0)
    amplitude = max(WAVE_AMPLITUDE, d0) if amplitude is None else _positive("amplitude", amplitude)
    if amplitude >= 0.5 * depth:
        _fail("amplitude", amplitude, f"must be small against the depth {depth:g} m (below half of it)")
    if isinstance(mode, bool) or not isinstance(mode, int) or mode < 1:
        _fail("mode", mode, "must be a whole number >= 1")
    k = mode * math.pi / length
    period = sc.linear_wave_period(k, depth, 9.81)
    until = periods * period if until is None else until
    n = lattice_count("length", length, d0)
    heights = [max(1, round((depth + amplitude * math.cos(k * (i + 0.5) * d0)) / d0)) for i in range(n)]
    blocks, start = [], 0
    for i in range(1, n + 1):  # runs of columns of equal height, one block each
        if i == n or heights[i] != heights[start]:
            blocks.append(FluidBlock(lo=(start * d0, 0.0), size=(i * d0 - start * d0, heights[start] * d0)))
            start = i
    xs = wave_probe_xs(length)
    case = Case(name="standing-wave", d0=d0, walls=_tank(length, wall_height, b), blocks=blocks,
                solver=_solver(wall, a, integrator, solver), run=Run(until=until, every=100),
                probes=Probes(surface=tuple(SurfaceProbe(f"s{i}", x) for i, x in enumerate(xs)),
                              line=(LineProbe("mid", (0.5 * length, 0.1 * depth), (0.5 * length, 0.9 * depth), 5),)),
                info={"case": "standing-wave", "length": length, "depth": depth, "amplitude": amplitude,
                      "mode": mode, "k": k})
    case.validate()
    return _with_every(case, _rows_every(case, period / 200.0))


WAVE_PROBES = 10  # surface probes across the tank
WAVE_MODES_FITTED = 6  # standing modes fitted to them (and a mean level)


def wave_probe_xs(length: float) -> list[float]:
    return [(i + 1) * length / (WAVE_PROBES + 1) for i in range(WAVE_PROBES)]


def wave_signal(case: Case, series: dict) -> numpy.ndarray:
    """The mode's amplitude a(t) [m] from the surface probes (scores.mode_amplitude)."""
    L = float(case.info["length"])
    heights = numpy.column_stack([series[f"eta_s{i}"] for i in range(WAVE_PROBES)])
    return sc.mode_amplitude(heights, wave_probe_xs(L), math.pi / L, WAVE_MODES_FITTED, int(case.info["mode"]))


def score_standing_wave(case: Case, series: dict, sim) -> list[Score]:
    k, H, g = float(case.info["k"]), float(case.info["depth"]), case.gravity_magnitude()
    reference = sc.linear_wave_period(k, H, g)
    t = numpy.asarray(series["t"], float)
    period, delta, halves = sc.wave_period(t, wave_signal(case, series))
    err = (period - reference) / reference
    return [
        judged("period", period, reference, abs(err) <= WAVE_TARGET, "s",
               f"period from {halves} half-periods of the mode's amplitude; reference 2 pi / sqrt(g k tanh kH)"),
        judged("period_error", err, 0.0, abs(err) <= WAVE_TARGET, "", "(period - linear) / linear (target 1 %)"),
        judged("damping", delta, 2.0 * 1e-6 * k * k, None, "1/s",
               "decay rate of the half-period peaks; reference 2 nu k^2, nu = 1e-6 (viscous, deep water)"),
    ]


# ----------------------------------------------------------------------------
# Lobovsky et al. (2014)


LOB_H, LOB_TANK, LOB_COLUMN = 0.3, 1.61, 0.6  # [m]: water height, floor to the downstream wall, column length
LOB_SENSORS = {"S1": 0.003, "S2": 0.015, "S3": 0.030, "S4": 0.080}  # heights on the downstream wall [m]
LOB_IMPACT_LEVEL = 0.2  # p / (rho g H) that marks the impact (our choice, applied to sim and median alike)
LOB_WINDOW = (1.5, 7.0)  # T = t sqrt(g/H) over which the band fraction is counted


def lobovsky(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
             wall_height: float = 1.0, a: float | None = None, b: float = 0.01, integrator: str | None = None,
             **solver: Any) -> Case:
    """The 2D dam break of Lobovsky et al. (2014), H = 0.3 m: a column 0.6 m x
    0.3 m at the upstream wall of a tank 1.61 m long (side walls wall_height =
    1 m tall so that the run-up does not spill; no lid), d0 = 0.3/60 m, run to
    T = t sqrt(g/H) = 7. Pressure sensors S1..S4 on the downstream wall at
    3, 15, 30 and 80 mm (reference_data/PROVENANCE.md), read h into the fluid.
    Reference: the measured median and 2.5-97.5 % band of each sensor, and the
    surge front, reference_data/lobovsky2014_*. Metrics, in T and p / (rho g H):
    each sensor's peak (pass: inside [max p_2.5, max p_97.5] over the impact),
    the impact time at S1 (first p >= 0.2), the fraction of each sensor's
    series inside the band for 1.5 <= T <= 7, and the RMS of the front travel
    x/H against the measured one until it reaches the wall."""
    d0 = LOB_H / 60 if d0 is None else _positive("d0", d0)
    until = 7.0 * math.sqrt(LOB_H / 9.81) if until is None else until
    sensors = tuple(PressureSensor(name, (LOB_TANK, y)) for name, y in LOB_SENSORS.items())
    case = Case(name="lobovsky", d0=d0, walls=_tank(LOB_TANK, wall_height, b),
                blocks=[FluidBlock(lo=(0.0, 0.0), size=(LOB_COLUMN, LOB_H))],
                solver=_solver(wall, a, integrator, solver), run=Run(until=until, every=100),
                probes=Probes(origin_x=LOB_COLUMN, pressure=sensors),
                info={"case": "lobovsky", "H": LOB_H, "column": LOB_COLUMN, "tank": LOB_TANK})
    case.validate()
    # rows every ~0.5 ms of t (T steps of 0.003): the impact peak lasts a few ms
    return _with_every(case, _rows_every(case, 5e-4))


@functools.cache
def lobovsky_band(sensor: int) -> Band:
    """The measured series of sensor 1..4 (reference_data/lobovsky2014_H300_pressure_sensor*_percentiles.csv)."""
    c = _read_csv(f"lobovsky2014_H300_pressure_sensor{sensor}_percentiles.csv")
    return Band(c["T_t_sqrt_g_over_H"], c["p_median"], c["p_pct2.5"], c["p_pct97.5"])


@functools.cache
def lobovsky_front() -> tuple[numpy.ndarray, numpy.ndarray]:
    """The measured surge front: T and front travel x/H (until x/H = 3.37, the wall)."""
    c = _read_csv("lobovsky2014_H300_surge_front.csv")
    return c["T_t_sqrt_g_over_H"], c["X_front_travel_over_H"]


def lobovsky_time_scale(case: Case) -> float:
    return math.sqrt(case.gravity_magnitude() / float(case.info["H"]))


def score_lobovsky(case: Case, series: dict, sim) -> list[Score]:
    H, g, rho0 = float(case.info["H"]), case.gravity_magnitude(), _rho0(case)
    scale = lobovsky_time_scale(case)  # T per second
    T = numpy.asarray(series["t"], float) * scale
    T_end = float(T[-1])
    out = []
    for i, name in enumerate(LOB_SENSORS, start=1):
        p = numpy.nan_to_num(numpy.asarray(series[f"p_{name}"], float), nan=0.0) / (rho0 * g * H)
        band = lobovsky_band(i)
        # the first impact: the peak of the median before T = 4 (S4's larger second peak comes at T ~ 6)
        T_lo, T_hi = LOB_WINDOW[0], 4.0
        T_peak, median_peak, low, high = sc.peak_band(band, T_lo, T_hi)
        w = (T >= T_lo) & (T <= T_hi)
        peak = float(p[w].max()) if w.any() and T_end >= T_hi else math.nan
        out.append(judged(f"peak_{name}", peak, median_peak, low <= peak <= high, "rho g H",
                          f"largest p at {name} for {T_lo} <= T <= {T_hi}; reference the median's peak "
                          f"(T = {T_peak:.3f}), pass inside [{low:.3g}, {high:.3g}]", until=T_hi / scale))
        frac = sc.band_fraction(T, p, band, LOB_WINDOW[0], min(LOB_WINDOW[1], T_end))
        out.append(judged(f"band_{name}", frac, 1.0, None, "",
                          f"fraction of the rows of {name} inside the 2.5-97.5 % band, {LOB_WINDOW[0]} <= T <= "
                          f"{LOB_WINDOW[1]}"))
        if i == 1:
            impact = sc.first_crossing(T, p, LOB_IMPACT_LEVEL)
            ref = sc.first_crossing(band.T, band.median, LOB_IMPACT_LEVEL)
            out.append(judged("impact_T", impact, ref, None, "T",
                              f"first T with p >= {LOB_IMPACT_LEVEL} rho g H at S1; reference the median's",
                              until=impact / scale if math.isfinite(impact) else math.inf))
    T_ref, X_ref = lobovsky_front()
    X = numpy.asarray(series["front"], float) / H
    wall_reach = (LOB_TANK - LOB_COLUMN) / LOB_H
    T_wall = float(T_ref[numpy.argmax(X_ref >= wall_reach - 1e-3)]) if (X_ref >= wall_reach - 1e-3).any() else T_ref[-1]
    rms = sc.front_rms(T, X, T_ref, X_ref, T_wall) if T_end >= T_wall else math.nan
    out.append(judged("front_rms", rms, 0.0, None, "H",
                      f"RMS of the front travel x/H against the measured one for 0 < T <= {T_wall:.3g} (the wall)",
                      until=T_wall / scale))
    return out


# ----------------------------------------------------------------------------
# Martin & Moyce (1952)


def martin_moyce_case(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
                      a: float | None = None, b: float | None = None, integrator: str | None = None,
                      **kw: Any) -> Case:
    """The Martin & Moyce (1952) column collapse of the paper (cases.martin_moyce;
    n2 = 2, W0 = 2.25 in, 50 particles across unless d0 or np is given, to 0.4 s).
    Reference: M&M's n2 = 2 Table 2 front and Table 6 height (reference_data/,
    as experiments/reference.py reads them). Metrics: RMS of Z = z/a and of
    eta = h/(n2 a) against them at the measured T = n t sqrt(g/a) up to the run's end."""
    args = {k: v for k, v in dict(d0=d0, wall=wall, a=a, b=b, integrator=integrator).items() if v is not None}
    if until is not None:
        args["until"] = until
    return martin_moyce(**args, **kw)


@functools.cache
def _mm_reference() -> dict[str, tuple[numpy.ndarray, numpy.ndarray]]:
    front = _read_csv("martin_moyce_1952_surge_front.csv")
    height = _read_csv("martin_moyce_1952_column_height.csv")
    f = front["source_id"] == "lspinn_table2"
    h = height["source_id"] == "lspinn_table6_n22"
    return {"front": (front["T_nt_sqrt_g_over_a"][f], front["Z_z_over_a"][f]),
            "height": (math.sqrt(2.0) * height["tau_t_sqrt_g_over_a"][h], height["eta_h_over_n2a"][h])}


def score_martin_moyce(case: Case, series: dict, sim) -> list[Score]:
    W, n2 = float(case.info["width"]), float(case.info["n2"])
    t = numpy.asarray(series["t"], float)
    T = math.sqrt(n2) * t * math.sqrt(case.gravity_magnitude() / W)
    out = []
    if abs(n2 - 2.0) > 1e-9:
        return [judged("front_rms", math.nan, 0.0, None, "a", "measured M&M data used here are for n2 = 2 only")]
    ref = _mm_reference()
    for metric, col, scale in (("front_rms", "front", W), ("height_rms", "height", n2 * W)):
        T_ref, v_ref = ref[col]
        value = sc.front_rms(T, numpy.asarray(series[col], float) / scale, T_ref, v_ref, math.inf)
        out.append(judged(metric, value, 0.0, None, "a" if col == "front" else "n2 a",
                          f"RMS of {'Z = z/a' if col == 'front' else 'eta = h/(n2 a)'} against M&M n2 = 2 "
                          f"Table {'2' if col == 'front' else '6'} for 0 < T <= the run's end"))
    return out


# ----------------------------------------------------------------------------
# Poiseuille and Couette flow (Morris, Fox & Zhu 1997, Sec. 4)


MORRIS_GAP, MORRIS_NU, MORRIS_F, MORRIS_U0 = 1e-3, 1e-6, 1e-4, 1.25e-5  # L [m], nu [m^2/s], F [m/s^2], u0 [m/s]
CHANNEL_COLUMNS = 12  # the period along x, in d0 (>= 4h; a whole number of every wall's particle spacings)
CHANNEL_TIMES = (0.02, 0.05, 0.1, 0.2)  # [s] the transient compared (L^2 / (pi^2 nu) = 0.1 s decays its first mode)
CHANNEL_STEADY = 1.0  # [s]: the first mode is down to exp(-pi^2) = 5e-5 of itself
# h / d0 of the channel cases: at the library's 1.2 the laminar viscous sum (Lo & Shao 2002) on a square
# lattice gives 0.981 of the Laplacian of a parabola (cubic spline, eps = 0.1 h; 0.9998 at 1.3), a 2 %
# velocity error in the bulk whatever the wall and the resolution (Poiseuille, adami: u_l2 0.028 / 0.018 /
# 0.015 at 10 / 20 / 40 across with 1.2; 0.016 / 0.0045 / 0.0014 with 1.3): 1.3 leaves the walls' own error
CHANNEL_H_OVER_D0 = 1.3
POISEUILLE_TARGET = 0.01  # issue 16: the best no-slip wall within 1 % L2 at 40 across


def morris_sound_speed(V: float, F: float, nu: float, L: float, delta: float = 0.01) -> float:
    """c with c^2 = max(V^2, nu V / L, F L) / delta, the density varying by delta:
    Morris, Fox & Zhu (1997) Sec. 2.3, the speed of sound that keeps the flow
    quasi-incompressible (their Eq. 10's three scales: flow, viscous, body force)."""
    return math.sqrt(max(V * V, nu * V / L, F * L) / delta)


def _channel(kind: str, d0: float | None, wall: str, until: float | None, gap: float, nu: float, force: float,
             u0: float, a, b: float, integrator, solver: dict) -> Case:
    d0 = gap / 10 if d0 is None else _positive("d0", d0)
    across = lattice_count("gap / d0", gap, d0)
    until = CHANNEL_STEADY if until is None else until
    width = CHANNEL_COLUMNS * d0
    u_max = force * gap * gap / (8.0 * nu) if kind == "poiseuille" else u0
    solver = {"h_over_d0": CHANNEL_H_OVER_D0, **solver}
    h = float(solver["h_over_d0"]) * d0
    # the plates run 2h + d0 past both sides of the period (periodic.c: a plate spans it)
    over = 2.0 * h + d0
    walls = [Wall(a=(-over, 0.0), b=(width + over, 0.0), normal=(0.0, 1.0), roughness=b),
             Wall(a=(width + over, gap), b=(-over, gap), normal=(0.0, -1.0), roughness=b,
                  velocity=(u0, 0.0))]
    table = {"viscosity": "laminar", "laminar_nu": nu, "gravity": (force, 0.0, 0.0), "rho0": 1000.0,
             "sound_speed": morris_sound_speed(u_max, force, nu, gap), "integrator": "symplectic",
             # the hydrostatic part of Eq. 16 would take the body force along x for gravity
             "diffusion_hydrostatic": False,
             "periodic_lo": (0.0, 0.0, 0.0), "periodic_hi": (width, 0.0, 0.0), **solver}
    # the line probe reads the lattice rows at mid-period
    probe = LineProbe("gap", (0.5 * width, 0.5 * d0), (0.5 * width, gap - 0.5 * d0), across)
    case = Case(name=kind, d0=d0, walls=walls,
                blocks=[FluidBlock(lo=(0.0, 0.0), size=(width, gap), density="uniform")],
                solver=_solver(wall, a, integrator, table), run=Run(until=until, every=100),
                probes=Probes(line=(probe,)),
                info={"case": kind, "gap": gap, "nu": nu, "force": force, "u0": u0, "u_max": u_max})
    case.validate()
    # about 400 rows over the run, from the viscous step bound visc_cfl h^2 / nu (Morris et al. 1997)
    dt = min(0.2 * h / case.sound_speed(), 0.125 * h * h / nu)
    return _with_every(case, max(1, int(until / 400.0 / dt)))


def poiseuille(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
               gap: float = MORRIS_GAP, nu: float = MORRIS_NU, force: float = MORRIS_F, a: float | None = None,
               b: float = 0.01, integrator: str | None = None, **solver: Any) -> Case:
    """Body-force-driven flow between two plates (Morris, Fox & Zhu 1997, Sec.
    4): gap L = 1 mm, nu = 1e-6 m^2/s, F = 1e-4 m/s^2 along x (the gravity
    vector), rho0 = 1000, laminar viscosity, periodic in x over 12 d0, the
    fluid at rest at t = 0, d0 = L / 10, 1 s (steady state), h = 1.3 d0
    (CHANNEL_H_OVER_D0: at 1.2 the bulk's viscous sum alone is 2 % off). Sound speed by
    Morris's Sec. 2.3 rule with a 1 % density variation: c^2 = F L / 0.01,
    c = 3.2e-3 m/s (u_max = F L^2 / (8 nu) = 1.25e-5 m/s: Mach 0.004).
    Reference: Morris's Eq. 21 series. Metric: the L2 error of u / u_max over a
    velocity line probe across the gap (one point a lattice row, at mid-period)
    at steady state (target at 40 across: 1 %) and at t = 0.02, 0.05, 0.1,
    0.2 s, the analytic profile read through the same probe (the Shepard
    interpolant of the analytic field on the starting lattice), so that the
    probe's own smoothing at the walls is not counted as the wall's error;
    u_l2_raw: the same against the analytic values at the probe points."""
    return _channel("poiseuille", d0, wall, until, gap, nu, force, 0.0, a, b, integrator, solver)


def couette(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
            gap: float = MORRIS_GAP, nu: float = MORRIS_NU, u0: float = MORRIS_U0, a: float | None = None,
            b: float = 0.01, integrator: str | None = None, **solver: Any) -> Case:
    """Couette flow (Morris, Fox & Zhu 1997, Sec. 4): the plates of `poiseuille`,
    the upper one sliding at u0 = 1.25e-5 m/s (its wall segment's velocity), no
    body force, the fluid at rest at t = 0. c by the same rule (viscous scale:
    c^2 = nu u0 / (L 0.01), c = 1.1e-3 m/s). Reference: Morris's Eq. 22 series;
    metrics as `poiseuille`, u / u0."""
    return _channel("couette", d0, wall, until, gap, nu, 0.0, u0, a, b, integrator, solver)


def channel_reference(case: Case, t: float) -> tuple[numpy.ndarray, numpy.ndarray]:
    """(at the probe points, through the probe) the analytic u of the case at time t [m/s]."""
    from . import probes

    info = case.info
    gap, nu, d0 = float(info["gap"]), float(info["nu"]), float(case.d0)
    exact = (functools.partial(sc.poiseuille_velocity, F=float(info["force"])) if info["case"] == "poiseuille"
             else functools.partial(sc.couette_velocity, u0=float(info["u0"])))
    pts = case.sensor_points()["line_gap"]
    # the starting lattice, a few columns either side of the probe (the period repeats it)
    across = lattice_count("gap / d0", gap, d0)
    cols = numpy.arange(-4, CHANNEL_COLUMNS + 4)
    xx, yy = numpy.meshgrid((cols + 0.5) * d0, (numpy.arange(across) + 0.5) * d0)
    x, y = xx.ravel(), yy.ravel()
    u_lattice = exact(y, t, nu=nu, L=gap)
    (through,) = probes.shepard(pts, x, y, numpy.full(x.size, d0 * d0), case.smoothing_length(), u_lattice)
    return exact(pts[:, 1], t, nu=nu, L=gap), through


def score_channel(case: Case, series: dict, sim) -> list[Score]:
    info = case.info
    scale = float(info["u_max"])
    n = case.probes.line[0].n
    t = numpy.asarray(series["t"], float)
    u = numpy.column_stack([series[f"u_gap_{k}"] for k in range(n)])
    label = "u / u_max" if info["case"] == "poiseuille" else "u / u0"
    ref = "Morris et al. (1997) Eq. " + ("21" if info["case"] == "poiseuille" else "22")
    out = []
    last = len(t) - 1
    at_end, through_end = channel_reference(case, math.inf)
    steady = t[last] >= 0.999 * CHANNEL_STEADY
    l2 = sc.profile_l2(u[last], through_end, scale) if steady else math.nan
    out.append(judged("u_l2", l2, 0.0, l2 <= POISEUILLE_TARGET if info["case"] == "poiseuille" else None, "",
                      f"L2 of {label} at steady state (t >= {CHANNEL_STEADY:g} s), the probe against {ref} read "
                      f"through the same probe (target 1 % at 40 across)"))
    out.append(judged("u_l2_raw", sc.profile_l2(u[last], at_end, scale) if steady else math.nan, 0.0, None, "",
                      f"L2 of {label} at steady state against {ref} at the probe points"))
    for when in CHANNEL_TIMES:
        k = sc.row_at(t, when)
        value = math.nan
        if k is not None:
            _, through = channel_reference(case, float(t[k]))
            value = sc.profile_l2(u[k], through, scale)
        out.append(judged(f"u_l2_t{when:g}", value, 0.0, None, "",
                          f"L2 of {label} at the first row at or after t = {when:g} s, against {ref} at that "
                          f"row's time, through the probe"))
    return out


# ----------------------------------------------------------------------------
# the registry


def _with_every(case: Case, every: int) -> Case:
    import dataclasses

    return dataclasses.replace(case, run=dataclasses.replace(case.run, every=every))


@dataclass(frozen=True)
class Builtin:
    name: str
    doc: str  # one line, for `sphwall cases`
    build: Callable[..., Case]  # build(d0=None, wall=..., until=None, a=, b=, integrator=, **solver)
    score: Callable[[Case, dict, Any], list[Score]]
    depth: float  # the length `across` counts particles over [m]
    grids: dict[str, tuple[int, ...]]  # particles across `depth` for each suite grid
    quick_until: float | None = None  # [s]: the quick grid's shorter run (None: the case's own)
    # the suite's wall variants (sphwall.suite.WALL_VARIANTS) run by default beside the methods: in
    # the flows where Adami's or mDBC's defaults let a particle through a wall (REMEDY_VARIANTS)
    wall_variants: tuple[str, ...] = ()

    def d0(self, across: int) -> float:
        return self.depth / across


# The remedies of issue 14 (sphwall.suite.WALL_VARIANTS), run where the methods at their defaults let a
# particle through a wall in the report grid: the dam breaks (a film on the upstream wall, the run-up)
# and the standing wave (Adami at 25 and 30 across: a particle creeps through a side wall 0.12 m up at
# t = 1.7 s). Still water and the channels keep every particle in without them.
REMEDY_VARIANTS = ("adami-safety", "mdbc-rho0")

CASES: dict[str, Builtin] = {
    b.name: b for b in [
        Builtin("hydrostatic", "still water 1 m x 0.5 m for 2 s: pressure against rho g (H - y), spurious "
                "kinetic energy, particles lost", hydrostatic, score_hydrostatic, 0.5,
                {"quick": (20,), "report": (20, 24, 28), "full": (20, 40, 80)}),
        Builtin("still-wedge", "still water 2.2 m x 0.5 m over a 45-degree wedge 0.26 m tall for 2 s "
                "(English et al. 2022): pressure against rho g (H - y), on the slopes and at the apex too",
                still_wedge, score_still_wedge, WEDGE_DEPTH,
                {"quick": (20,), "report": (20, 25, 30), "full": (20, 40, 80)}),
        Builtin("standing-wave", "a small standing wave (k = pi/L) in a closed 1 m x 0.5 m tank: period against "
                "omega^2 = g k tanh(kH), damping", standing_wave, score_standing_wave, 0.5,
                {"quick": (20,), "report": (20, 24, 28), "full": (20, 40, 80)}, wall_variants=REMEDY_VARIANTS),
        Builtin("lobovsky", "the 2D dam break of Lobovsky et al. (2014), H = 0.3 m: pressure at 4 wall sensors "
                "against the measured band, impact time, surge front", lobovsky, score_lobovsky, LOB_H,
                {"quick": (30,), "report": (30, 34, 38), "full": (30, 60, 120)}, wall_variants=REMEDY_VARIANTS),
        Builtin("martin-moyce", "the Martin & Moyce (1952) column collapse, n2 = 2 (the paper's): front and "
                "height against M&M's tables", martin_moyce_case, score_martin_moyce, 2 * 0.05715,
                {"quick": (40,), "report": (40, 48, 56), "full": (40, 100, 200)}, quick_until=0.3,
                wall_variants=REMEDY_VARIANTS),
        Builtin("poiseuille", "body-force-driven flow between plates 1 mm apart (Morris et al. 1997), periodic "
                "in x: the velocity profile against the transient series and at steady state", poiseuille,
                score_channel, MORRIS_GAP, {"quick": (10,), "report": (10, 20, 40), "full": (10, 20, 40, 80)}),
        Builtin("couette", "the same gap, the upper plate sliding at 1.25e-5 m/s (Morris et al. 1997): the "
                "velocity profile against the transient series and at steady state", couette, score_channel,
                MORRIS_GAP, {"quick": (10,), "report": (10, 20, 40), "full": (10, 20, 40, 80)}),
    ]
}


def builtin(name: str) -> Builtin:
    """The built-in case of that name; ValueError naming the known ones."""
    if name not in CASES:
        raise ValueError(f"case = {name!r}: unknown built-in case (known: {', '.join(CASES)}; or give a .toml file)")
    return CASES[name]


def score(case: Case, series: dict, sim) -> list[Score]:
    """The metrics of a built-in case (by info.case) for its series (columns of
    series.csv) and its final state `sim`; [] for a case that is not built in."""
    name = case.info.get("case")
    if name not in CASES:
        return []
    return CASES[name].score(case, {k: numpy.asarray(v) for k, v in series.items()}, sim)
