"""3D tanks: box walls, a box obstacle on the floor, and the 3D built-in cases.

    sphwall run still-tank-3d --out DIR   still water in a closed 3D tank, scored (scores.csv)
    sphwall run martin-moyce-3d --out DIR   the Martin & Moyce column collapse between two side walls

martin-moyce-3d against martin-moyce at the same d0 = W0/10 (n2 = 2; 3D np = 10 x 10 x 20 =
2000, 2D np = 10 x 20 = 200), 1 thread, to t = 0.27 s (T = sqrt(n2) t sqrt(g/W0) = 5, front at
Z = 6.6, short of the downstream wall at 16): RMS of Z_3D(T) - Z_2D(T) over the 2D run's rows
(every 20 steps; the 3D front interpolated linearly in T), measured 2026-12-24 on branch mm3d:

    sphwall run martin-moyce    --np 200  --until 0.27 --every 20 --threads 1 --wall W --out 2d
    sphwall run martin-moyce-3d --np 2000 --until 0.27 --every 20 --threads 1 --wall W --out 3d

    nondiscrete: RMS dZ = 0.028 (max 0.046, mean +0.026: the 3D front a little ahead), RMS of
                 eta = h/(n2 W0) 0.006; no particle lost. With roughness 0.01 on the side walls
                 too: RMS dZ 0.027, mean -0.005 (the side walls' friction slows the 3D front).
    dynamic:     RMS dZ = 0.160 (max 0.28, mean +0.13: the 3D front ahead); eta 0.034. The
                 dynamic wall's particles have no roughness (they shear the fluid through the
                 pair terms): the side walls are not frictionless there, and the 3D front is
                 still ahead, not behind.
At d0 = W0/20 (3D np = 16000, 2D np = 800) on the non-discrete wall the 3D run stopped at
t = 0.1328 s (T = 2.46): a particle crossed the upstream wall x = 0 (5.6e-7 m behind it,
step 3093); to there RMS dZ = 0.014 (W0/10 to the same T: 0.020).

The 3D cases are z up (gravity (0, 0, -9.81)). A wall is a rectangle
(sphwall.cases.Wall: corner a, edges b - a and span, normal into the fluid).
The built-in 3D cases are listed with the 2D ones by `sphwall cases`.
still-tank-3d and martin-moyce-3d are in the suite (`sphwall suite`, their
grids below) with the wall methods whose sph_wall_method_dims has 3;
spheric-test2 is not (an hour a resolution: experiments/spheric_test2.py).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy

from . import scores as sc
from .builtin import (Builtin, _read_csv, _rho0, _rows_every, _solver, _with_every, gravity_at_end,
                      score_martin_moyce)
from .cases import (MM_WIDTH, Case, FluidBlock, Probes, PressureSensor, Run, SurfaceProbe, Wall, _fail,
                    _nonnegative, _positive, _vector, behind_walls_3d, lattice_count, martin_moyce,
                    rectangle_distances)
from .scores import Score, judged


def _box(lo, hi, name_lo: str, name_hi: str) -> tuple[numpy.ndarray, numpy.ndarray]:
    lo = numpy.array(_vector(name_lo, lo, 3))
    hi = numpy.array(_vector(name_hi, hi, 3))
    for k in range(3):
        if not hi[k] > lo[k]:
            _fail(f"{name_hi}[{k}]", float(hi[k]), f"must exceed {name_lo}[{k}] = {lo[k]:g}")
    return lo, hi


def _face(a, b, span, normal, roughness: float) -> Wall:
    return Wall(a=tuple(float(x) for x in a), b=tuple(float(x) for x in b), normal=tuple(float(x) for x in normal),
                roughness=roughness, span=tuple(float(x) for x in span))


def _floor(x0: float, y0: float, x1: float, y1: float, z: float, roughness: float) -> Wall:
    """The floor rectangle [x0, x1] x [y0, y1] at height z, facing up."""
    return _face((x0, y0, z), (x1, y0, z), (0.0, y1 - y0, 0.0), (0.0, 0.0, 1.0), roughness)


def _sides(lo, hi, roughness: float, sign: float) -> list[Wall]:
    """The four vertical faces of the box [lo, hi]: sign +1 faces inwards, -1 outwards."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    up = (0.0, 0.0, z1 - z0)
    return [_face((x0, y0, z0), (x0, y1, z0), up, (sign, 0.0, 0.0), roughness),  # x = x0
            _face((x1, y0, z0), (x1, y1, z0), up, (-sign, 0.0, 0.0), roughness),  # x = x1
            _face((x0, y0, z0), (x1, y0, z0), up, (0.0, sign, 0.0), roughness),  # y = y0
            _face((x0, y1, z0), (x1, y1, z0), up, (0.0, -sign, 0.0), roughness)]  # y = y1


def box_walls(lo, hi, roughness: float = 0.01, open_top: bool = True) -> list[Wall]:
    """The walls of a closed rectangular tank [lo, hi] [m], z up: the floor
    (z = lo[2]), the sides x = lo[0], x = hi[0], y = lo[1], y = hi[1] and, unless
    open_top, the lid (z = hi[2]), in that order; normals into the tank."""
    lo, hi = _box(lo, hi, "lo", "hi")
    roughness = _nonnegative("roughness", roughness)
    walls = [_floor(lo[0], lo[1], hi[0], hi[1], lo[2], roughness)] + _sides(lo, hi, roughness, 1.0)
    if not open_top:
        walls.append(_face((lo[0], lo[1], hi[2]), (hi[0], lo[1], hi[2]), (0.0, hi[1] - lo[1], 0.0),
                           (0.0, 0.0, -1.0), roughness))
    return walls


def obstacle_walls(lo, hi, roughness: float = 0.01) -> list[Wall]:
    """A box obstacle [lo, hi] [m] standing on a floor at z = lo[2]: its top and
    its four sides (x = lo[0], x = hi[0], y = lo[1], y = hi[1]), normals out of
    the box into the fluid; no bottom face (the floor is there). Its edges are
    convex corners of the solid, 270 degrees on the fluid's side."""
    lo, hi = _box(lo, hi, "obstacle_lo", "obstacle_hi")
    roughness = _nonnegative("roughness", roughness)
    top = _face((lo[0], lo[1], hi[2]), (hi[0], lo[1], hi[2]), (0.0, hi[1] - lo[1], 0.0), (0.0, 0.0, 1.0), roughness)
    return [top] + _sides(lo, hi, roughness, -1.0)


def tank_with_obstacle(lo, hi, obstacle_lo, obstacle_hi, roughness: float = 0.01,
                       open_top: bool = True) -> list[Wall]:
    """box_walls(lo, hi) with a box obstacle [obstacle_lo, obstacle_hi] standing
    on its floor (obstacle_lo[2] = lo[2]), its footprint inside the floor and its
    top below hi[2]. The floor is split into the four rectangles around the
    footprint (no wall under the obstacle, inside the solid), then come the
    tank's sides (and lid) and the obstacle's five faces (obstacle_walls)."""
    lo, hi = _box(lo, hi, "lo", "hi")
    olo, ohi = _box(obstacle_lo, obstacle_hi, "obstacle_lo", "obstacle_hi")
    if olo[2] != lo[2]:
        _fail("obstacle_lo[2]", float(olo[2]), f"must be the floor's z = {lo[2]:g} (the obstacle stands on it)")
    for k in range(2):
        if not lo[k] < olo[k]:
            _fail(f"obstacle_lo[{k}]", float(olo[k]), f"must be inside the tank, > lo[{k}] = {lo[k]:g}")
        if not ohi[k] < hi[k]:
            _fail(f"obstacle_hi[{k}]", float(ohi[k]), f"must be inside the tank, < hi[{k}] = {hi[k]:g}")
    if not ohi[2] < hi[2]:
        _fail("obstacle_hi[2]", float(ohi[2]), f"must be below the tank's top hi[2] = {hi[2]:g}")
    tank = box_walls(lo, hi, roughness, open_top)
    r = tank[0].roughness
    z = lo[2]
    floor = [_floor(lo[0], lo[1], olo[0], hi[1], z, r),  # x < obstacle, the tank's whole width
             _floor(ohi[0], lo[1], hi[0], hi[1], z, r),  # x > obstacle
             _floor(olo[0], lo[1], ohi[0], olo[1], z, r),  # beside it, y < obstacle
             _floor(olo[0], ohi[1], ohi[0], hi[1], z, r)]  # y > obstacle
    return floor + tank[1:] + obstacle_walls(olo, ohi, r)


def fill_around_box(lo, hi, obstacle_lo, obstacle_hi, d0: float, density: str = "hydrostatic") -> list[FluidBlock]:
    """Water filling the box [lo, hi] [m] less a box obstacle [obstacle_lo,
    obstacle_hi] standing on its floor, as fluid blocks on the one lattice
    lo + (i + 1/2) d0: the slabs either side of it in x (whole width), either
    side of it in y (between those), and the block over it when the water is
    deeper than the obstacle. The obstacle's sides must lie on lattice lines
    (lo + k d0) so that the first rows sit d0/2 from its faces."""
    lo, hi = _box(lo, hi, "lo", "hi")
    olo, ohi = _box(obstacle_lo, obstacle_hi, "obstacle_lo", "obstacle_hi")
    d0 = _positive("d0", d0)
    for k in range(3):
        lattice_count(f"hi[{k}] - lo[{k}]", float(hi[k] - lo[k]), d0)
        if k < 2:
            lattice_count(f"obstacle_lo[{k}] - lo[{k}]", float(olo[k] - lo[k]), d0)
            lattice_count(f"hi[{k}] - obstacle_hi[{k}]", float(hi[k] - ohi[k]), d0)
    if olo[2] != lo[2]:
        _fail("obstacle_lo[2]", float(olo[2]), f"must be the water's bottom z = {lo[2]:g}")

    def block(a, b):
        return FluidBlock(lo=tuple(float(x) for x in a), size=tuple(float(y - x) for x, y in zip(a, b)),
                          density=density)

    (x0, y0, z0), (x1, y1, z1) = lo, hi
    (ox0, oy0, _), (ox1, oy1, oz1) = olo, ohi
    blocks = [block((x0, y0, z0), (ox0, y1, z1)), block((ox1, y0, z0), (x1, y1, z1)),
              block((ox0, y0, z0), (ox1, oy0, z1)), block((ox0, oy1, z0), (ox1, y1, z1))]
    if oz1 < z1:
        lattice_count("obstacle_hi[2] - lo[2]", float(oz1 - z0), d0)
        blocks.append(block((ox0, oy0, oz1), (ox1, oy1, z1)))
    return blocks


def wall_distance_3d(case: Case, pos) -> numpy.ndarray:
    """Each point's distance to the nearest wall rectangle of a 3D case [m]."""
    pos = numpy.atleast_2d(numpy.asarray(pos, float))
    if not case.walls:
        return numpy.full(len(pos), numpy.inf)
    return rectangle_distances(case.walls, pos)[0].min(axis=0)


def lost_particles_3d(case: Case, pos) -> int:
    """Points (n, 3) behind the walls of a 3D case, or not finite: as the library
    tells a particle that crossed (world.c sph_point_behind_walls3), in front
    of every wall's plane is in, else behind every nearest rectangle is out."""
    pos = numpy.atleast_2d(numpy.asarray(pos, float))
    bad = ~numpy.isfinite(pos).all(axis=1)
    if not case.walls:
        return int(bad.sum())
    behind = behind_walls_3d(case.walls, numpy.where(bad[:, None], 0.0, pos), case.smoothing_length())
    return int((bad | behind).sum())


# ----------------------------------------------------------------------------
# still tank 3D


TANK3D_SIZE = (0.2, 0.1, 0.1)  # [m]: the water, length (x) x width (y) x depth (z)
# Particles across the depth by default: the library's own 3D still tank (libsph/tests/test_3d.c), which
# keeps every particle on the non-discrete wall to 0.5 s (measured here; at 10 across one crosses the
# floor at 0.22 s, at 8 across none to 1 s).
TANK3D_ACROSS = 14


def still_tank_3d(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
                  np: int | None = None, length: float = TANK3D_SIZE[0], width: float = TANK3D_SIZE[1],
                  depth: float = TANK3D_SIZE[2], wall_height: float | None = None, a: float | None = None,
                  b: float = 0.01, integrator: str | None = None, ramp: float = 0.0, **solver: Any) -> Case:
    """Still water in a closed 3D tank: length x width x depth (0.2 m x 0.1 m x
    0.1 m, x, y, z) filling the floor of a tank of five walls (box_walls: floor
    and four sides wall_height = 1.5 depth tall, no lid), gravity (0, 0, -9.81),
    hydrostatic density from the start (ramp = 0, the default; ramp > 0 settles
    it as the 2D hydrostatic case does, Adami et al. 2012 Sec. 6: at rest at rho0
    while gravity grows from 0 over `ramp` seconds, solver.gravity_ramp), d0 = depth / TANK3D_ACROSS
    (14 across the depth, 28 x 14 x 14 = 5,488 particles), 0.5 s. Give `np`
    (particles, nx ny nz on a cubic lattice) instead of d0 to set it by count.
    Reference p = rho0 g (H - z). Metrics (at the end, information only): the RMS pressure error over the
    fluid and over the fluid within 3 d0 of a wall, as fractions of rho0 g H;
    p_floor, the mean pressure of the bottom layer (z < d0) against the mean
    of rho0 g (H - z) over it, less 1; the kinetic energy per unit mass and
    the largest speed (all of it spurious); particles lost (behind a wall)."""
    L, W, H = _positive("length", length), _positive("width", width), _positive("depth", depth)
    if np is not None:
        if isinstance(np, bool) or not isinstance(np, int) or np < 1:
            _fail("np", np, "must be a whole number >= 1")
        d = (L * W * H / np) ** (1.0 / 3.0)
        counts = [s / d for s in (L, W, H)]
        if any(abs(c - round(c)) > 1e-6 * c for c in counts) or math.prod(round(c) for c in counts) != np:
            _fail("np", np, f"does not fill {L:g} m x {W:g} m x {H:g} m on a cubic lattice (L/d0, W/d0, H/d0 = "
                            f"{', '.join(f'{c:.6g}' for c in counts)} must be whole)")
        if d0 is not None and abs(_positive("d0", d0) - d) > 1e-9 * d:
            _fail("d0", d0, f"contradicts np = {np} (which gives d0 = {d!r})")
        d0 = H / round(H / d)  # exact for the depth, where the pressure is read
    d0 = H / TANK3D_ACROSS if d0 is None else _positive("d0", d0)
    until = 0.5 if until is None else until
    Hw = 1.5 * H if wall_height is None else _positive("wall_height", wall_height)
    if Hw < H:
        _fail("wall_height", wall_height, f"must be at least the water depth {H:g} m")
    ramp = _nonnegative("ramp", ramp)
    solver = {"gravity": (0.0, 0.0, -9.81), **({"gravity_ramp": ramp} if ramp > 0.0 else {}), **solver}
    case = Case(name="still-tank-3d", dim=3, d0=d0, walls=box_walls((0.0, 0.0, 0.0), (L, W, Hw), b),
                blocks=[FluidBlock(lo=(0.0, 0.0, 0.0), size=(L, W, H), density="uniform" if ramp > 0.0 else "hydrostatic")],
                solver=_solver(wall, a, integrator, solver), run=Run(until=until, every=100),
                info={"case": "still-tank-3d", "length": L, "width": W, "depth": H})
    case.validate()
    case.info["np"] = case.fluid_count()  # what the lattice holds, for the file's reader
    return _with_every(case, _rows_every(case, 0.01))


def floor_layer_pressure(case: Case, z, p, g: float | None = None) -> tuple[float, float]:
    """(mean p, mean rho0 g (H - z)) over the fluid of the bottom layer, z < d0 [Pa]
    (the floor at z = 0, H = info.depth; g None: the case's |g| at full strength);
    (nan, rho0 g H) when no particle is in that layer."""
    z, p = numpy.asarray(z, float), numpy.asarray(p, float)
    layer = z < float(case.d0)
    H, rho0 = float(case.info["depth"]), _rho0(case)
    g = case.gravity_magnitude() if g is None else g
    if not layer.any():
        return math.nan, rho0 * g * H
    return float(p[layer].mean()), float(numpy.mean(rho0 * g * (H - z[layer])))


def score_still_tank_3d(case: Case, series: dict, sim) -> list[Score]:
    H, g, rho0 = float(case.info["depth"]), gravity_at_end(case, series), _rho0(case)
    nf = sim.fluid_count
    pos = numpy.column_stack([sim.field(k)[:nf] for k in ("x", "y", "z")])
    p = sim.field("p")[:nf]
    near = wall_distance_3d(case, pos) < 3.0 * float(case.d0)
    rms, rms_wall = sc.hydrostatic_errors(pos[:, 2], p, near, rho0, g, H)
    measured, expected = floor_layer_pressure(case, pos[:, 2], p, g)
    mass = float(numpy.sum(sim.field("mass")[:nf]))
    return [
        judged("p_rms", rms, 0.0, None, "rho g H", "RMS of p - rho0 g (H - z) over the fluid at the end, / rho0 g H"),
        judged("p_rms_wall", rms_wall, 0.0, None, "rho g H", "the same over the fluid within 3 d0 of a wall"),
        judged("p_floor", measured / expected - 1.0, 0.0, None, "",
               "mean p of the bottom layer (z < d0) / the mean of rho0 g (H - z) over it, less 1, at the end"),
        judged("kinetic", float(series["kinetic"][-1]) / mass, 0.0, None, "J/kg",
               "kinetic energy per unit mass at the end (spurious)"),
        judged("max_speed", float(numpy.max(series["max_speed"])), 0.0, None, "m/s",
               "largest fluid speed at any row (spurious)"),
        judged("lost", float(lost_particles_3d(case, pos)), 0.0, None, "particles",
               "fluid particles behind a wall at the end"),
    ]


# ----------------------------------------------------------------------------
# Martin & Moyce 3D


def martin_moyce_3d(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
                    np: int | None = None, n2: float | None = None, width: float = MM_WIDTH,
                    height: float | None = None, tank_length: float | None = None,
                    wall_height: float | None = None, a: float | None = None, b: float | None = None,
                    integrator: str | None = None, **solver: Any) -> Case:
    """The Martin & Moyce (1952) column collapse of `martin-moyce` extruded in y:
    the 2D case's column (width W0 = `width` in x, height n2 W0 in z) is W0 wide
    in y too, between two frictionless side walls (y = 0 and y = W0, roughness
    0: the 2D case has no y), on the floor z = 0 and against the upstream wall
    x = 0, the downstream wall at x = `tank_length` (default 16 W0); floor,
    upstream and downstream walls carry the 2D case's roughness `b`; walls
    `wall_height` tall (default 2 H0), no lid; gravity (0, 0, -9.81). Every
    other parameter (n2, d0 = W0/50 by default, a, b, integrator, until = 0.4 s,
    the solver's keywords) is the 2D case's, which builds them (cases.martin_moyce).
    `np` is the particle count of the column, nx ny nz on a cubic lattice with
    nx = ny = W0/d0 (the 2D case's np times nx). The series carry the front
    (largest x from the upstream wall) and the height (highest z by the upstream
    wall); the scores are the 2D case's (Z = front / W0 and eta = height / H0
    against M&M at T = sqrt(n2) t sqrt(g / W0)) and the particles lost.

    Measured against the 2D case at the same d0: see the module's doc."""
    W = _positive("width", width)
    if np is not None:
        if isinstance(np, bool) or not isinstance(np, int) or np < 1:
            _fail("np", np, "must be a whole number >= 1")
        H = W * (2.0 if n2 is None else _positive("n2", n2)) if height is None else _positive("height", height)
        d = (W * W * H / np) ** (1.0 / 3.0)
        counts = [W / d, W / d, H / d]
        if any(abs(c - round(c)) > 1e-6 * c for c in counts) or math.prod(round(c) for c in counts) != np:
            _fail("np", np, f"does not fill a {W:g} m x {W:g} m x {H:g} m column on a cubic lattice "
                            f"(W/d0 and H/d0 = {counts[0]:.6g}, {counts[2]:.6g} must be whole)")
        if d0 is not None and abs(_positive("d0", d0) - d) > 1e-9 * d:
            _fail("d0", d0, f"contradicts np = {np} (which gives d0 = {d!r})")
        d0 = W / round(W / d)  # exact for the width, so the lattice closes at W in x and y
    args = {k: v for k, v in dict(d0=d0, n2=n2, width=W, height=height, tank_length=tank_length,
                                  wall_height=wall_height, wall=wall, a=a, b=b, integrator=integrator,
                                  until=until).items() if v is not None}
    gravity = solver.pop("gravity", (0.0, 0.0, -9.81))  # a 3-vector: not the 2D case's
    flat = martin_moyce(**args, **solver)  # the 2D case: checks and derives every shared parameter
    H, d0v = float(flat.info["height"]), float(flat.d0)
    L, Hw = float(flat.walls[0].b[0]), float(flat.walls[1].a[1])
    r = flat.walls[0].roughness
    walls = [_floor(0.0, 0.0, L, W, 0.0, r)] + _sides((0.0, 0.0, 0.0), (L, W, Hw), r, 1.0)
    walls[3:5] = [dataclasses.replace(w, roughness=0.0) for w in walls[3:5]]  # y = 0, y = W: frictionless
    n = round(W / d0v)
    case = Case(name="martin-moyce-3d", dim=3, d0=d0v, walls=walls,
                blocks=[FluidBlock(lo=(0.0, 0.0, 0.0), size=(W, W, H))],
                solver=dataclasses.replace(flat.solver, gravity=gravity), run=flat.run, probes=flat.probes,
                info={**flat.info, "case": "martin-moyce-3d", "np": n * n * round(H / d0v)})
    case.validate()
    return case


def score_martin_moyce_3d(case: Case, series: dict, sim) -> list[Score]:
    nf = sim.fluid_count
    pos = numpy.column_stack([sim.field(k)[:nf] for k in ("x", "y", "z")])
    return score_martin_moyce(case, series, sim) + [
        judged("lost", float(lost_particles_3d(case, pos)), 0.0, None, "particles",
               "fluid particles behind a wall at the end")]


# ----------------------------------------------------------------------------
# SPHERIC benchmark 2: the dam break with an obstacle of Kleefsman et al. (2005)


ST2_TANK = (3.22, 1.0, 1.0)  # [m]: length (x), width (y), height (z) of the tank, open top
ST2_COLUMN = (1.228, 0.55)  # [m]: the water's length against the far wall x = 3.22, and depth (full width)
ST2_BOX = ((0.6635, 0.295, 0.0), (0.8245, 0.698, 0.161))  # [m]: the box on the floor (reference_data/PROVENANCE.md)
ST2_SENSOR_Y = 0.471  # [m]: the pressure sensors' y
ST2_PRESSURE = {**{f"P{k + 1}": (0.8245, ST2_SENSOR_Y, 0.021 + 0.04 * k) for k in range(4)},  # the box's face
                **{f"P{k + 5}": (0.8035 - 0.04 * k, ST2_SENSOR_Y, 0.161) for k in range(4)}}  # its top
ST2_HEIGHT = {"H1": (0.496, 0.5), "H2": (0.992, 0.5), "H3": (1.488, 0.5), "H4": (2.638, 0.5)}  # (x, y) [m]
ST2_ACROSS = 25  # particles across the tank's width by default: d0 = 0.04 m, 31 x 25 x 14 = 10,850
ST2_IMPACT = 0.7  # [s]: the first peak of a sensor is its largest reading up to here (the impact on the box;
# measured: P1 at 0.415 s, P3 at 0.459 s, and nothing larger before the return wave at about 4.5 s)
ST2_RMS_UNTIL = 2.0  # [s]: the series are compared over 0 < t <= this
ST2_P1_TARGET, ST2_H4_TARGET = 0.20, 0.05  # issue 19: P1's first peak within 20 %, H4 within RMS 0.05 m


def spheric_test2(d0: float | None = None, wall: str = "nondiscrete", until: float | None = None, *,
                  across: int | None = None, wall_height: float = ST2_TANK[2], a: float | None = None,
                  b: float = 0.01, integrator: str | None = None, **solver: Any) -> Case:
    """SPHERIC benchmark 2 (Kleefsman et al. 2005, MARIN): a column of water
    1.228 m long and 0.55 m deep over the whole 1 m width of a tank 3.22 m x 1 m,
    against its far wall (x = 3.22), released at t = 0 towards a box 0.161 m x
    0.403 m x 0.161 m on the floor near the other end (z up, gravity (0, 0, -9.81)).
    Walls: the tank's floor (around the box), four sides `wall_height` tall (the
    tank's 1 m), no lid, and the box's top and sides (tank_with_obstacle), all of
    roughness b. d0 = 1 / `across` m (25 across the width by default), so that the
    lattice closes across the width; the column's length and depth are the
    nearest whole numbers of d0 (info: water_length, water_depth). Hydrostatic
    density from the start; 6 s of flow by default (the measured series run to 7.4 s).

    Sensors (ST2_*, reference_data/PROVENANCE.md): P1-P4 on the box's face
    towards the water and P5-P8 on its top, read h into the fluid; H1-H4 the
    water height on vertical lines. Reference: the measured series,
    reference_data/spheric_test2_kleefsman2005_experiment.csv. Metrics: P1's
    and P3's first peak (t <= 0.7 s; pass for P1: within 20 % of the measured
    peak) and its time, and their impulse (the integral of p over the same
    window); the RMS of P1, P3, H2 and H4 against the measured series over the
    first 2 s (pass for H4: at most 0.05 m); particles lost."""
    if across is not None:
        if isinstance(across, bool) or not isinstance(across, int) or across < 1:
            _fail("across", across, "must be a whole number >= 1")
        if d0 is not None and abs(_positive("d0", d0) - ST2_TANK[1] / across) > 1e-9 * d0:
            _fail("d0", d0, f"contradicts across = {across} (which gives d0 = {ST2_TANK[1] / across!r})")
        d0 = ST2_TANK[1] / across
    d0 = ST2_TANK[1] / ST2_ACROSS if d0 is None else _positive("d0", d0)
    ny = round(ST2_TANK[1] / d0)
    if ny < 1 or abs(ST2_TANK[1] / d0 - ny) > 1e-6 * ny:
        _fail("d0", d0, f"must divide the tank's width {ST2_TANK[1]:g} m into a whole number of spacings "
                        f"(it is {ST2_TANK[1] / d0:.6g} d0; d0 = 1 / across)")
    nx, nz = max(1, round(ST2_COLUMN[0] / d0)), max(1, round(ST2_COLUMN[1] / d0))
    L, W, Hw = ST2_TANK[0], ST2_TANK[1], _positive("wall_height", wall_height)
    if Hw <= nz * d0:
        _fail("wall_height", wall_height, f"must exceed the water's depth {nz * d0:g} m")
    walls = tank_with_obstacle((0.0, 0.0, 0.0), (L, W, Hw), *ST2_BOX, roughness=b)
    until = 6.0 if until is None else until
    solver = {"gravity": (0.0, 0.0, -9.81), **solver}
    probes = Probes(origin_x=L, height_x=L - d0,  # the front and height columns: from the far wall, at it
                    pressure=tuple(PressureSensor(k, at) for k, at in ST2_PRESSURE.items()),
                    surface=tuple(SurfaceProbe(k, x, y) for k, (x, y) in ST2_HEIGHT.items()))
    case = Case(name="spheric-test2", dim=3, d0=d0, walls=walls,
                blocks=[FluidBlock(lo=(L - nx * d0, 0.0, 0.0), size=(nx * d0, ny * d0, nz * d0))],
                solver=_solver(wall, a, integrator, solver), run=Run(until=until, every=100), probes=probes,
                info={"case": "spheric-test2", "water_length": nx * d0, "water_depth": nz * d0,
                      "np": nx * ny * nz})
    case.validate()
    # a row about every 1 ms, the measurements' rate (the impact on the box lasts a few ms); snapshots
    # (`sphwall run`) every 0.1 s
    return dataclasses.replace(case, run=dataclasses.replace(case.run, every=_rows_every(case, 1e-3),
                                                             snapshot_every=_rows_every(case, 0.1)))


def spheric_test2_measured() -> dict[str, numpy.ndarray]:
    """The measured series by column: t_s [s], P1_Pa ... P8_Pa [Pa], H1_m ... H4_m [m]."""
    return _read_csv("spheric_test2_kleefsman2005_experiment.csv")


def _first_peak(t, p, until: float) -> tuple[float, float]:
    """(largest p, its t) over t <= until; NaN, NaN if no row is in that window."""
    t, p = numpy.asarray(t, float), numpy.nan_to_num(numpy.asarray(p, float), nan=0.0)
    w = t <= until
    if not w.any():
        return math.nan, math.nan
    j = int(numpy.argmax(p[w]))
    return float(p[w][j]), float(t[w][j])


def pressure_impulse(t, p, until: float) -> float:
    """The integral of p over 0 <= t <= until, by trapezoids over the rows; NaN if no two rows are in it."""
    t, p = numpy.asarray(t, float), numpy.nan_to_num(numpy.asarray(p, float), nan=0.0)
    w = t <= until
    if w.sum() < 2:
        return math.nan
    t, p = t[w], p[w]
    return float(0.5 * numpy.sum((p[1:] + p[:-1]) * numpy.diff(t)))


def spheric_test2_series_scores(case: Case, series: dict) -> list[Score]:
    """The metrics of spheric-test2 that its series give (all but the particles lost). A run that
    stopped early is scored over what it ran: its peaks if it passed ST2_IMPACT, its RMS over
    0 < t <= its end (pass and fail are judged only over the whole ST2_RMS_UNTIL); rms_until says
    over which time."""
    ref = spheric_test2_measured()
    t = numpy.asarray(series["t"], float)
    end = float(t[-1])
    done = end >= ST2_RMS_UNTIL * (1.0 - 1e-9)
    window = min(end, ST2_RMS_UNTIL)
    out = []
    for name in ("P1", "P3"):
        p = numpy.nan_to_num(numpy.asarray(series[f"p_{name}"], float), nan=0.0)
        peak, when = _first_peak(t, p, ST2_IMPACT) if end >= ST2_IMPACT else (math.nan, math.nan)
        ref_peak, ref_when = _first_peak(ref["t_s"], ref[f"{name}_Pa"], ST2_IMPACT)
        ok = abs(peak / ref_peak - 1.0) <= ST2_P1_TARGET if name == "P1" and math.isfinite(peak) else None
        out.append(judged(f"peak_{name}", peak, ref_peak, ok, "Pa",
                          f"largest p at {name} for t <= {ST2_IMPACT:g} s (the impact on the box); reference the "
                          f"measured one (t = {ref_when:.3f} s)" + (", pass within 20 %" if name == "P1" else ""),
                          until=ST2_IMPACT))
        out.append(judged(f"peak_t_{name}", when, ref_when, None, "s", f"the time of peak_{name}", until=ST2_IMPACT))
        # what the peak alone hides: the momentum the water gives the face over the impact's window
        impulse = pressure_impulse(t, p, ST2_IMPACT) if end >= ST2_IMPACT else math.nan
        ref_impulse = pressure_impulse(ref["t_s"], ref[f"{name}_Pa"], ST2_IMPACT)
        out.append(judged(f"impulse_{name}", impulse, ref_impulse, None, "Pa s",
                          f"the integral of p at {name} over 0 <= t <= {ST2_IMPACT:g} s (the impact and the flow "
                          "against the face after it); reference the measured one", until=ST2_IMPACT))
        rms = sc.front_rms(t, p, ref["t_s"], ref[f"{name}_Pa"], window)
        out.append(judged(f"rms_{name}", rms, 0.0, None, "Pa",
                          f"RMS of p at {name} less the measured series over 0 < t <= rms_until", until=window))
    for name in ("H2", "H4"):
        eta = numpy.asarray(series[f"eta_{name}"], float)
        eta = numpy.where(numpy.isfinite(eta), eta, 0.0)  # no fluid near the line: dry
        rms = sc.front_rms(t, eta, ref["t_s"], ref[f"{name}_m"], window)
        ok = rms <= ST2_H4_TARGET if name == "H4" and done and math.isfinite(rms) else None
        out.append(judged(f"rms_{name}", rms, 0.0, ok, "m",
                          f"RMS of the water height at {name} less the measured series over 0 < t <= rms_until"
                          + (f", pass at most {ST2_H4_TARGET:g} m over {ST2_RMS_UNTIL:g} s" if name == "H4" else ""),
                          until=window))
    out.append(judged("rms_until", window, ST2_RMS_UNTIL, None, "s",
                      f"the end of the RMS window: {ST2_RMS_UNTIL:g} s, or the run's end if it stopped before"))
    return out


def score_spheric_test2(case: Case, series: dict, sim) -> list[Score]:
    nf = sim.fluid_count
    pos = numpy.column_stack([sim.field(k)[:nf] for k in ("x", "y", "z")])
    return spheric_test2_series_scores(case, series) + [
        judged("lost", float(lost_particles_3d(case, pos)), 0.0, None, "particles",
               "fluid particles behind a wall at the end")]


# ----------------------------------------------------------------------------
# the registry (beside sphwall.builtin.CASES; the suite takes those with grids)


CASES_3D: dict[str, Builtin] = {
    b.name: b for b in [
        Builtin("still-tank-3d", "still water 0.2 m x 0.1 m x 0.1 m deep in a 3D tank for 0.5 s (z up): pressure "
                "against rho g (H - z), at the floor too, spurious kinetic energy, particles lost",
                still_tank_3d, score_still_tank_3d, TANK3D_SIZE[2],
                {"quick": (12,), "report": (10, 12, 14), "full": (10, 20, 40)}, quick_until=0.2),
        Builtin("martin-moyce-3d", "the Martin & Moyce (1952) column collapse, n2 = 2, extruded in y between "
                "frictionless side walls (z up): front and height against M&M's tables",
                martin_moyce_3d, score_martin_moyce_3d, 2 * MM_WIDTH,
                {"quick": (16,), "report": (16, 20, 24), "full": (16, 32, 64)}, quick_until=0.3),
        Builtin("spheric-test2", "SPHERIC benchmark 2 (Kleefsman et al. 2005): a 3D dam break against a box, "
                "pressure on the box and water heights against the measured series (z up)",
                spheric_test2, score_spheric_test2, ST2_TANK[1], {}),
    ]
}


# The case-building flags of `sphwall run` / `sphwall case` each 3D built-in takes (beyond --d0, --wall, ...).
CLI_FLAGS_3D = {"still-tank-3d": ("np",),
                "martin-moyce-3d": ("n2", "np", "width", "height", "tank_length", "wall_height"),
                "spheric-test2": ("wall_height",)}
