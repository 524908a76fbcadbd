"""3D cases: the case file, validation, the lattice, the tank helpers, worlds, a short still-tank run and the
3D Martin & Moyce column."""
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sphwall
from sphwall import Case, FluidBlock, Simulation, Wall, lib
from sphwall.builtin3d import (CASES_3D, box_walls, fill_around_box, floor_layer_pressure, lost_particles_3d,
                               martin_moyce_3d, obstacle_walls, still_tank_3d, tank_with_obstacle)
from sphwall.cases import LineProbe, PressureSensor, Probes, Solver, SurfaceProbe

from conftest import small_column

G3 = (0.0, 0.0, -9.81)


def tank3d(**solver) -> Case:
    """Water 0.1 x 0.05 x 0.05 m at d0 = 0.01 m (250 particles) in an open box tank."""
    return Case(dim=3, d0=0.01, walls=box_walls((0.0, 0.0, 0.0), (0.1, 0.05, 0.1)),
                blocks=[FluidBlock(lo=(0.0, 0.0, 0.0), size=(0.1, 0.05, 0.05))],
                solver=Solver.from_table({"gravity": G3, "n_threads": 1, **solver}, prefix=""))


def with_wall(case: Case, **changes) -> Case:
    return dataclasses.replace(case, walls=[dataclasses.replace(case.walls[0], **changes)] + case.walls[1:])


def with_block(case: Case, **changes) -> Case:
    return dataclasses.replace(case, blocks=[dataclasses.replace(case.blocks[0], **changes)])


def methods_with_dims():
    names = sphwall.wall_method_names()
    return {name: lib.sph_wall_method_dims(i) for i, name in enumerate(names)}


# ----------------------------------------------------------------------------
# the case file


def test_a_3d_case_round_trips_through_toml(tmp_path):
    case = still_tank_3d(np=1024)
    text = case.to_toml()
    assert text.startswith('name = "still-tank-3d"\ndim = 3\n')
    assert "span = [0.0, 0.1, 0.0]" in text and "gravity = [0.0, 0.0, -9.81]" in text
    case.save(tmp_path / "c.toml")
    back = Case.load(tmp_path / "c.toml")
    assert back == case and back.to_toml() == text
    assert back.dim == 3 and back.walls[0].span == (0.0, 0.1, 0.0) and back.walls[0].velocity == (0.0, 0.0, 0.0)
    # a wall or block without a velocity is at rest, in 3 components
    data = case.to_dict()
    for table in data["walls"] + data["blocks"]:
        del table["velocity"]
    again = Case.from_dict(data)
    assert again == case


def test_the_3d_still_tank_settles_under_a_gravity_ramp_when_asked():
    # ramp > 0: at rest at rho0 while gravity grows (as the 2D hydrostatic case); 0: hydrostatic start
    ramped, plain = still_tank_3d(np=1024, ramp=0.5), still_tank_3d(np=1024)
    assert ramped.solver.gravity_ramp == 0.5 and ramped.blocks[0].density == "uniform"
    assert not plain.solver.gravity_ramp and plain.blocks[0].density == "hydrostatic"
    assert Case.from_toml(ramped.to_toml()) == ramped
    with pytest.raises(ValueError, match="ramp"):
        still_tank_3d(np=1024, ramp=-1.0)


def test_a_2d_case_file_is_as_before():
    # no dim key, and the walls' and blocks' velocities written as 2 components as always
    case = small_column()
    data = case.to_dict()
    assert "dim" not in data and case.dim == 2
    assert all(w["velocity"] == [0.0, 0.0] and "span" not in w for w in data["walls"])
    assert data["blocks"][0]["velocity"] == [0.0, 0.0]
    assert Case.from_toml(case.to_toml()).to_toml() == case.to_toml()
    assert Case.from_toml("dim = 2\n" + case.to_toml()) == case  # dim = 2 said is the same case


def test_a_3d_file_without_dim_is_refused_naming_the_field():
    text = still_tank_3d().to_toml().replace("dim = 3\n", "")
    with pytest.raises(ValueError, match=r"walls\[0\]\.span = .*is for a 3D case's rectangle \(dim = 3\)"):
        Case.from_toml(text)
    no_span = text.replace("span = [0.0, 0.1, 0.0]\n", "", 1)
    with pytest.raises(ValueError, match=r"walls\[0\]\.a = .*list of 2 numbers \(x, y\): the case is 2D "
                                         r"\(a 3D case says dim = 3\)"):
        Case.from_toml(no_span)


# ----------------------------------------------------------------------------
# validation: each message names the field


@pytest.mark.parametrize("edit, field, why", [
    (lambda c: with_wall(c, span=(0.01, 0.05, 0.0)), r"walls\[0\]\.span", "must be perpendicular to b - a"),
    (lambda c: with_wall(c, span=(0.0, 0.0, 0.0)), r"walls\[0\]\.span", "must not be zero"),
    (lambda c: with_wall(c, span=None), r"walls\[0\]\.span", "missing"),
    (lambda c: with_wall(c, span=(0.0, 0.1)), r"walls\[0\]\.span", r"3 numbers \(x, y, z\): the case is 3D"),
    (lambda c: with_wall(c, b=(0.0, 0.0, 0.0)), r"walls\[0\]\.b", "must differ from a"),
    (lambda c: with_wall(c, normal=(0.0, 0.6, 0.8)), r"walls\[0\]\.normal", "perpendicular to b - a and to span"),
    (lambda c: with_wall(c, normal=(0.0, 0.0, 2.0)), r"walls\[0\]\.normal", "unit vector"),
    (lambda c: with_wall(c, a=(0.0, 0.0)), r"walls\[0\]\.a", r"3 numbers \(x, y, z\): the case is 3D \(dim = 3\)"),
    (lambda c: with_wall(c, normal=(0.0, 1.0)), r"walls\[0\]\.normal", "the case is 3D"),
    (lambda c: with_wall(c, velocity=(0.0, 0.0)), r"walls\[0\]\.velocity", "the case is 3D"),
    (lambda c: with_wall(c, roughness=-1.0), r"walls\[0\]\.roughness", ">= 0"),
    (lambda c: with_block(c, lo=(0.0, 0.0)), r"blocks\[0\]\.lo", "the case is 3D"),
    (lambda c: with_block(c, size=(0.1, 0.05)), r"blocks\[0\]\.size", "the case is 3D"),
    (lambda c: with_block(c, velocity=(1.0, 0.0)), r"blocks\[0\]\.velocity", "the case is 3D"),
    (lambda c: with_block(c, size=(0.1, 0.05, 0.055)), r"blocks\[0\]\.size\[2\]", "whole number of d0"),
    (lambda c: dataclasses.replace(c, solver=dataclasses.replace(c.solver, gravity=(0.0, -9.81))),
     r"solver\.gravity", "the case is 3D"),
    (lambda c: dataclasses.replace(c, solver=dataclasses.replace(c.solver, gravity=None)),
     r"solver\.gravity", "missing; a 3D case gives its gravity"),
    (lambda c: dataclasses.replace(c, solver=dataclasses.replace(c.solver, domain_lo=(-1.0, -1.0, 0.5),
                                                                 domain_hi=(1.0, 1.0, 0.5))),
     r"solver\.domain_hi", "in z too"),
    (lambda c: dataclasses.replace(c, dim=4), "dim", "must be 2 or 3"),
    (lambda c: dataclasses.replace(c, dim=3.0), "dim", "must be 2 or 3"),
    (lambda c: dataclasses.replace(c, probes=Probes(pressure=(PressureSensor("floor", (0.05, 0.02)),))),
     r"probes\.pressure\[0\]\.at", "the case is 3D"),
    (lambda c: dataclasses.replace(c, probes=Probes(pressure=(PressureSensor("mid", (0.05, 0.02, 0.03)),))),
     r"probes\.pressure\[0\]\.at", r"is not on a wall \(the nearest, walls\[3\]"),
    (lambda c: dataclasses.replace(c, probes=Probes(pressure=(PressureSensor("floor", (0.05, 0.02, 0.0), 0.2),))),
     r"probes\.pressure\[0\]\.inset", "outside the domain"),
    (lambda c: dataclasses.replace(c, probes=Probes(line=(LineProbe("l", (0.05, 0.02, 0.01), (0.05, -0.01, 0.01), 3),))),
     r"probes\.line\[0\]\.b", "outside the domain"),
    (lambda c: dataclasses.replace(c, probes=Probes(surface=(SurfaceProbe("s", 0.05),))),
     r"probes\.surface\[0\]\.y", "missing; a 3D surface probe stands at"),
    (lambda c: dataclasses.replace(c, probes=Probes(surface=(SurfaceProbe("s", 0.05, 0.07),))),
     r"probes\.surface\[0\]\.y", "outside the domain's y range"),
    (lambda c: dataclasses.replace(c, solver=dataclasses.replace(c.solver, gravity=(0.0, -9.81, 0.0)),
                                   probes=Probes(surface=(SurfaceProbe("s", 0.05, 0.02),))),
     r"probes\.surface\[0\]", "must point along -z"),
])
def test_each_bad_3d_field_is_named(edit, field, why):
    case = tank3d()
    case.validate()
    with pytest.raises(ValueError, match=rf"^{field}( =|:).*{why}"):
        edit(case).validate()


def test_2d_cases_refuse_3d_vectors_and_spans():
    case = small_column()
    with pytest.raises(ValueError, match=r"^walls\[0\]\.a = .*list of 2 numbers \(x, y\): the case is 2D"):
        with_wall(case, a=(0.0, 0.0, 0.0)).validate()
    with pytest.raises(ValueError, match=r"^walls\[1\]\.span = .*is for a 3D case's rectangle"):
        dataclasses.replace(case, walls=case.walls[:1] + [dataclasses.replace(case.walls[1], span=(0.0, 0.0, 1.0))]
                            + case.walls[2:]).validate()
    with pytest.raises(ValueError, match=r"^blocks\[0\]\.lo = .*the case is 2D"):
        with_block(case, lo=(0.0, 0.0, 0.0)).validate()


def test_overlap_of_3d_blocks_is_checked_in_z_too():
    base = tank3d()
    lower = FluidBlock(lo=(0.0, 0.0, 0.0), size=(0.1, 0.05, 0.02))
    upper = FluidBlock(lo=(0.0, 0.0, 0.02), size=(0.1, 0.05, 0.03))  # on top of it, touching
    dataclasses.replace(base, blocks=[lower, upper]).validate()
    apart = FluidBlock(lo=(0.05, 0.0, 0.03), size=(0.05, 0.05, 0.02))  # over the same x and y, higher up
    dataclasses.replace(base, blocks=[lower, apart]).validate()
    inside = FluidBlock(lo=(0.05, 0.0, 0.01), size=(0.05, 0.05, 0.02))
    with pytest.raises(ValueError, match=r"^blocks\[1\] = .*overlaps blocks\[0\]"):
        dataclasses.replace(base, blocks=[lower, inside]).validate()


# ----------------------------------------------------------------------------
# the lattice and its density


def test_particles_fill_a_cubic_lattice_x_fastest():
    case = tank3d()
    d0 = case.d0
    pos, vel, rho = case.particles()
    assert case.fluid_count() == 10 * 5 * 5 == len(pos)
    assert pos.shape == (250, 3) and vel.shape == (250, 3) and rho.shape == (250,)
    for k, n in enumerate((10, 5, 5)):
        assert np.allclose(np.unique(pos[:, k]), (np.arange(n) + 0.5) * d0)
    assert np.allclose(pos[:3], [[0.005, 0.005, 0.005], [0.015, 0.005, 0.005], [0.025, 0.005, 0.005]])
    assert np.allclose(pos[10], [0.005, 0.015, 0.005]) and np.allclose(pos[50], [0.005, 0.005, 0.015])
    assert not vel.any()
    moving = with_block(case, velocity=(0.1, -0.2, 0.3)).particles()[1]
    assert (moving == [0.1, -0.2, 0.3]).all()


def test_hydrostatic_density_is_along_gravity():
    case = tank3d()
    c, H = case.sound_speed(), 0.05
    assert c == pytest.approx(10 * math.sqrt(2 * 9.81 * H)) and case.fluid_height() == pytest.approx(H)
    pos, _, rho = case.particles()
    # Eq. 7: c^2 (rho - rho0) = rho0 g (H - z)
    assert np.allclose(c * c * (rho - 1000.0), 1000.0 * 9.81 * (H - pos[:, 2]), rtol=1e-12)
    # gravity along -x: the same block is a column 0.1 m tall in x
    sideways = dataclasses.replace(case, solver=dataclasses.replace(case.solver, gravity=(-9.81, 0.0, 0.0)))
    assert sideways.fluid_height() == pytest.approx(0.1)
    c2 = sideways.sound_speed()
    pos, _, rho = sideways.particles()
    assert np.allclose(c2 * c2 * (rho - 1000.0), 1000.0 * 9.81 * (0.1 - pos[:, 0]), rtol=1e-12)
    assert (with_block(case, density="uniform").particles()[2] == 1000.0).all()


# ----------------------------------------------------------------------------
# tank helpers


def test_box_walls_face_into_the_tank():
    lo, hi = np.array([0.1, -0.2, 0.0]), np.array([0.4, 0.0, 0.25])
    for open_top, count in ((True, 5), (False, 6)):
        walls = box_walls(lo, hi, roughness=0.003, open_top=open_top)
        assert len(walls) == count and all(w.roughness == 0.003 for w in walls)
        case = Case(dim=3, d0=0.025, walls=walls, blocks=[FluidBlock(lo=tuple(lo), size=tuple(hi - lo))],
                    solver=Solver(gravity=G3))
        case.validate()
        pos = case.particles()[0]
        # every fluid particle is in front of every wall, d0/2 from the nearest
        side = np.array([(pos - w.a) @ np.asarray(w.normal) for w in walls])
        assert (side > 0).all() and np.allclose(side.min(axis=0).min(), 0.0125)
        # the rectangles lie on the box's faces and cover them
        areas = [np.linalg.norm(np.cross(np.subtract(w.b, w.a), w.span)) for w in walls]
        L = hi - lo
        faces = 2 * (L[0] * L[1] + L[0] * L[2] + L[1] * L[2]) - (L[0] * L[1] if open_top else 0.0)
        assert sum(areas) == pytest.approx(faces)
        assert lost_particles_3d(case, pos) == 0
    assert walls[0].normal == (0.0, 0.0, 1.0) and walls[-1].normal == (0.0, 0.0, -1.0)
    with pytest.raises(ValueError, match=r"^hi\[2\] = 0.*must exceed lo\[2\]"):
        box_walls((0, 0, 0), (1, 1, 0))


def test_tank_with_an_obstacle():
    lo, hi = (0.0, 0.0, 0.0), (0.2, 0.1, 0.15)
    olo, ohi = (0.08, 0.03, 0.0), (0.12, 0.06, 0.04)
    d0 = 0.01
    walls = tank_with_obstacle(lo, hi, olo, ohi)
    assert len(walls) == 4 + 4 + 5  # the floor in four around the footprint, four sides, five faces
    blocks = fill_around_box(lo, (0.2, 0.1, 0.1), olo, ohi, d0)
    case = Case(dim=3, d0=d0, walls=walls, blocks=blocks, solver=Solver(gravity=G3))
    case.validate()
    pos = case.particles()[0]
    assert len(pos) == 20 * 10 * 10 - 4 * 3 * 4
    assert lost_particles_3d(case, pos) == 0
    # the obstacle's faces point out of it, and a point inside it is behind them
    centre = 0.5 * (np.array(olo) + np.array(ohi))
    for w in obstacle_walls(olo, ohi):
        assert (np.asarray(w.a) + 0.5 * (np.subtract(w.b, w.a) + w.span) - centre) @ np.asarray(w.normal) > 0
    assert lost_particles_3d(case, [centre, [0.05, 0.05, -0.01], [0.05, 0.05, 0.01]]) == 2
    # the floor pieces: the floor less the footprint, nothing under the obstacle
    floor = walls[:4]
    assert sum(np.linalg.norm(np.cross(np.subtract(w.b, w.a), w.span)) for w in floor) == pytest.approx(
        0.2 * 0.1 - 0.04 * 0.03)
    with pytest.raises(ValueError, match=r"^obstacle_lo\[2\] = 0.01: must be the floor's z"):
        tank_with_obstacle(lo, hi, (0.08, 0.03, 0.01), ohi)
    with pytest.raises(ValueError, match=r"^obstacle_hi\[0\] = 0.2: must be inside the tank"):
        tank_with_obstacle(lo, hi, olo, (0.2, 0.06, 0.04))
    with pytest.raises(ValueError, match=r"^obstacle_lo\[0\] - lo\[0\] = 0.085: must be a whole number of d0"):
        fill_around_box(lo, (0.2, 0.1, 0.1), (0.085, 0.03, 0.0), ohi, d0)


@pytest.mark.parametrize("wall", [m for m, d in methods_with_dims().items() if d & 8])
def test_a_tank_with_an_obstacle_steps_and_keeps_its_water(wall):
    lo, olo, ohi = (0.0, 0.0, 0.0), (0.08, 0.03, 0.0), (0.12, 0.06, 0.04)
    case = Case(dim=3, d0=0.01, walls=tank_with_obstacle(lo, (0.2, 0.1, 0.15), olo, ohi),
                blocks=fill_around_box(lo, (0.2, 0.1, 0.1), olo, ohi, 0.01),
                solver=Solver(gravity=G3, n_threads=1, wall_method=wall))
    sim = Simulation(case)
    sim.step(100)
    nf = sim.fluid_count
    assert nf == 1952 and lost_particles_3d(case, sim.positions()[:nf]) == 0 and sim.diagnostics().behind_walls == 0


# ----------------------------------------------------------------------------
# worlds


def test_a_world_from_a_3d_case():
    assert methods_with_dims()["nondiscrete"] & 8  # the library's non-discrete wall steps in 3D
    case = tank3d()
    sim = Simulation(case)
    pos, vel, rho = case.particles()
    assert sim.dim == 3 and sim.fluid_count == 250 and sim.wall_method == "nondiscrete"
    assert np.array_equal(sim.positions(), pos) and np.array_equal(sim.velocities(), vel)
    assert np.array_equal(sim.field("z"), pos[:, 2]) and np.array_equal(sim.vz, vel[:, 2])
    assert np.allclose(sim.p, 1000.0 * 9.81 * (0.05 - pos[:, 2]), rtol=1e-9, atol=1e-9)
    assert np.allclose(sim.mass, 1000.0 * 0.01 ** 3)
    assert set(sim.snapshot().fields) == {"x", "y", "z", "vx", "vy", "vz", "rho", "p"}
    d = sim.diagnostics()
    assert len(d.momentum) == 3 and d.mass == pytest.approx(0.25)
    again = Simulation.from_arrays(pos, d0=0.01, walls=case.walls, rho=rho, gravity=G3)
    assert again.dim == 3 and np.array_equal(again.positions(), pos) and again.sound_speed == sim.sound_speed
    moving = Simulation(with_block(case, velocity=(0.1, 0.0, -0.2)))
    assert moving.diagnostics().momentum == pytest.approx((0.025, 0.0, -0.05))


def test_the_particle_walls_step_in_3d():
    # the dynamic and the repulsive wall particles step in 3D (sheets on the rectangles), each with
    # its own parameters; 50 steps of the small tank keep every particle in front of the walls
    dims = methods_with_dims()
    assert dims["dynamic"] & 8 and dims["repulsive"] & 8
    for solver in (dict(wall_method="repulsive"),
                   dict(wall_method="repulsive", repulsive={"receding": True, "drag": "implicit", "eps_z": "wall"})):
        sim = Simulation(tank3d(**solver))
        sim.step(50)
        assert sim.fluid_count == 250 and sim.diagnostics().behind_walls == 0


def test_the_dynamic_walls_layouts_in_3d():
    # 3D's default (layout = auto) is GenCase's lattice, as DualSPHysics: every wall particle on the
    # fluid's lattice, (i + 1/2) d0 in each axis, d0 apart across the wall; `staggered` gives
    # SPHysics' sheets d0/2 apart (the C test still_tank_3d compares their hydrostatic pressure)
    d0 = 0.01
    for layout, gap in (("auto", 1.0), ("lattice", 1.0), ("staggered", 0.5)):
        sim = Simulation(tank3d(wall_method="dynamic", dynamic={"layout": layout}))
        nf = sim.fluid_count
        walls = np.column_stack([sim.field(k)[nf:] for k in "xyz"]) / d0
        under = (walls[:, 0] > 0.0) & (walls[:, 0] < 10.0) & (walls[:, 1] > 0.0) & (walls[:, 1] < 5.0)
        floor = np.unique(np.round(walls[under, 2], 9))  # the floor's rows under the water
        assert np.allclose(floor, -0.5 - gap * np.arange(len(floor))[::-1]) and len(floor) == 2, (layout, floor)
        on_lattice = np.allclose(walls - np.floor(walls), 0.5)
        assert on_lattice == (gap == 1.0), layout


def test_the_reference_codes_time_step_rules_step_in_3d():
    # at rest the pair rate is 0: SPHysics' rule is cfl min(sqrt(h/|a|), h/c), DualSPHysics' the same
    # with |a - g|; the C test dt_rules_3d checks both against every pair in motion
    dts = {}
    for rule in ("libsph", "sphysics", "dualsphysics"):
        sim = Simulation(tank3d(dt_rule=rule, n_threads=1))
        sim.step(3)
        assert sim.diagnostics().behind_walls == 0
        dts[rule] = sim.last_dt
    assert all(dt > 0.0 for dt in dts.values()) and dts["sphysics"] != dts["libsph"]


def test_a_3d_case_can_be_periodic_in_x():
    # a slab between a floor and a lid spanning the period (3h past it), moving along x: the particles
    # that leave through x = L come back at x = 0, none leaves the period or goes through a plate;
    # the C test periodic_matches_unrolled_3d checks the rates against the slab laid out three times
    L, W, H, d0 = 0.08, 0.04, 0.04, 0.01
    over = 3.0 * 1.2 * d0
    walls = [Wall(a=(-over, -over, 0.0), b=(L + over, -over, 0.0), normal=(0.0, 0.0, 1.0), span=(0.0, W + 2 * over, 0.0)),
             Wall(a=(-over, -over, H), b=(L + over, -over, H), normal=(0.0, 0.0, -1.0), span=(0.0, W + 2 * over, 0.0))]
    case = Case(dim=3, d0=d0, walls=walls, blocks=[FluidBlock(lo=(0.0, 0.0, 0.0), size=(L, W, H), velocity=(0.5, 0.0, 0.0))],
                solver=Solver.from_table({"gravity": (0.0, 0.0, 0.0), "sound_speed": 10.0, "n_threads": 1,
                                          "periodic_lo": (0.0, 0.0, 0.0), "periodic_hi": (L, 0.0, 0.0),
                                          "wall_method": "dynamic"}, prefix=""))
    case.validate()
    sim = Simulation(case)
    x0 = sim.field("x")[:sim.fluid_count].copy()
    sim.advance(0.03)
    x = sim.field("x")[:sim.fluid_count]
    assert np.all((x >= 0.0) & (x < L)) and sim.diagnostics().behind_walls == 0
    assert np.count_nonzero(x < x0) >= 4 * 4  # at least the last column of 4 x 4 came round


def test_what_the_library_does_not_do_in_3d_is_unsupported():
    # the library's refusals come through as sphwall.Unsupported with its message naming the field
    refused = {f"wall_method = {m!r}": (dict(wall_method=m), rf"def.wall_method '{m}' is 2D only")
               for m, d in methods_with_dims().items() if not d & 8}
    if not refused:
        pytest.skip("every wall method steps in 3D: the library refuses nothing a case can ask for in 3D")
    for solver, message in refused.values():
        case = tank3d(**solver)
        case.validate()  # a valid case: the library, not Python, says what it cannot do yet
        with pytest.raises(sphwall.Unsupported, match=message):
            Simulation(case)


def test_laminar_sps_steps_in_3d():
    # SPS's six-component stress (fluid3d.c) from a case: the run keeps its fluid, and its
    # accelerations differ from plain laminar viscosity's once the column moves
    runs = {}
    for viscosity in ("laminar", "laminar-sps"):
        sim = Simulation(tank3d(viscosity=viscosity))
        sim.step(40)
        assert sim.diagnostics().behind_walls == 0
        runs[viscosity] = sim.field("az", copy=True)[:sim.fluid_count]
    assert np.all(np.isfinite(runs["laminar-sps"]))
    # measured 2.4e-5 of the largest after 40 steps
    assert np.max(np.abs(runs["laminar-sps"] - runs["laminar"])) > 1e-6 * np.max(np.abs(runs["laminar"]))


def test_from_arrays_refuses_a_2d_wall_in_a_3d_world():
    pos = tank3d().particles()[0]
    wall = Wall(a=(0.0, 0.0), b=(1.0, 0.0), normal=(0.0, 1.0))
    with pytest.raises(ValueError, match=r"walls\[0\]\.a = \(0.0, 0.0\): a 3D world's wall needs 3 components"):
        Simulation.from_arrays(pos, d0=0.01, walls=[wall], gravity=G3)


# ----------------------------------------------------------------------------
# any edit of a 3D case file is a valid case or a ValueError naming the field


_floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 1e308, 0.01, 0.05, 0.1, -9.81]))
_values = st.recursive(st.one_of(_floats, st.integers(-3, 5), st.booleans(), st.text(max_size=6)),
                       lambda inner: st.lists(inner, max_size=4), max_leaves=8)
_vectors = st.one_of(st.lists(_floats, min_size=2, max_size=3), _values)


@st.composite
def edited_3d_cases(draw) -> dict:
    data = tank3d().to_dict()
    for _ in range(draw(st.integers(1, 4))):
        where = draw(st.sampled_from(["dim", "wall", "block", "gravity", "remove"]))
        if where == "dim":
            data["dim"] = draw(st.one_of(st.sampled_from([2, 3, None]), _values))
        elif where == "gravity":
            data["solver"]["gravity"] = draw(_vectors)
        elif where == "remove":
            wall = data["walls"][draw(st.integers(0, len(data["walls"]) - 1))]
            wall.pop(draw(st.sampled_from(["a", "b", "normal", "span", "velocity"])), None)
        else:
            table = data["walls"][draw(st.integers(0, 4))] if where == "wall" else data["blocks"][0]
            keys = (["a", "b", "normal", "span", "velocity", "roughness"] if where == "wall"
                    else ["lo", "size", "velocity"])
            table[draw(st.sampled_from(keys))] = draw(_vectors)
    return {k: v for k, v in data.items() if v is not None}


@settings(max_examples=150, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(edited_3d_cases())
def test_an_edited_3d_case_is_valid_or_a_value_error(data):
    try:
        case = Case.from_dict(data)
    except ValueError as e:
        assert str(e)
        return
    assert Case.from_toml(case.to_toml()) == case
    try:
        Simulation(case)  # what passes here, the library takes or refuses with its message
    except (sphwall.SphError, ValueError) as e:
        assert str(e)


# ----------------------------------------------------------------------------
# stepping: a short still tank in 3D


# The floor layer's mean pressure over the first STILL_STEPS steps of still_tank_3d(np=1024) on the
# non-discrete wall (sampled every 5 steps), against rho0 g (H - z) over the layer, less 1: measured
# -0.0024. The water bounces acoustically about +-50 % of rho g H there (8 particles deep, hydrostatic
# start); where the mean window ends in that oscillation moves it by up to 0.016 (600 to 1000 steps,
# 0.035 at 400), hence the bound: the measured value plus a margin of 0.028.
STILL_STEPS = 600
MEASURED_FLOOR = -0.0024
FLOOR_BOUND = 0.03


@pytest.fixture(scope="module")
def still_run():
    case = still_tank_3d(np=1024, n_threads=1)
    sim = Simulation(case)
    nf = sim.fluid_count
    floor = []
    while sim.step_count < STILL_STEPS:
        sim.step(5)
        measured, expected = floor_layer_pressure(case, sim.z[:nf], sim.p[:nf])
        floor.append(measured / expected)
    return case, sim, np.array(floor)


def test_a_short_3d_still_tank_keeps_every_particle(still_run):
    case, sim, _ = still_run
    nf = sim.fluid_count
    pos = sim.positions()[:nf]
    assert nf == 1024 and sim.step_count == STILL_STEPS and np.isfinite(pos).all()
    assert lost_particles_3d(case, pos) == 0 and sim.diagnostics().behind_walls == 0
    assert (pos > 0).all() and (pos[:, :2] < [0.2, 0.1]).all()
    # the tank is symmetric in x and y: no momentum along them
    assert np.allclose(sim.diagnostics().momentum[:2], 0.0, atol=1e-9)


def test_a_short_3d_still_tank_is_hydrostatic_at_the_floor(still_run):
    case, sim, floor = still_run
    nf = sim.fluid_count
    assert abs(floor.mean() - 1.0) <= FLOOR_BOUND, f"measured {MEASURED_FLOOR:+.4f} when the bound was set"
    _, expected = floor_layer_pressure(case, sim.z[:nf], sim.p[:nf])
    assert expected == pytest.approx(1000.0 * 9.81 * (0.1 - 0.0125 / 2), rel=0.01)  # rho g H at the layer, d0/2 up


def test_run_still_tank_3d_from_the_command_line(tmp_path, capsys):
    from sphwall import cli
    from sphwall.runner import snapshot_entries
    from sphwall.vtk import read_vtp

    out = tmp_path / "run"
    assert cli.main(["run", "still-tank-3d", "--np", "1024", "--max-steps", "40", "--every", "20", "--threads", "1",
                     "--out", str(out), "--quiet"]) == 0
    case = Case.load(out / "case.toml")
    assert case.dim == 3 and case.fluid_count() == 1024
    entries = snapshot_entries(out)
    assert len(entries) == 3
    first, last = (read_vtp(out / entries[k][1]) for k in (0, -1))
    assert np.array_equal(first["points"], still_tank_3d(np=1024).particles()[0])  # x, y and z, fluid only
    assert last["points"][:, 2].std() > 0.02 and last["point_data"]["velocity"].shape == (1024, 3)
    scores = (out / "scores.csv").read_text()
    assert "p_floor" in scores and "lost" in scores


def test_a_3d_checkpoint_resumes_bitwise(tmp_path):
    from sphwall.checkpoint import read_checkpoint, write_checkpoint

    case = still_tank_3d(np=1024, n_threads=1)
    whole = Simulation(case)
    whole.step(20)
    write_checkpoint(tmp_path / "c.npz", whole)
    whole.step(20)
    part, _ = read_checkpoint(tmp_path / "c.npz")
    part.step(20)
    assert part.case == case and np.array_equal(part.positions(), whole.positions())
    assert np.array_equal(part.rho, whole.rho)


# ----------------------------------------------------------------------------
# Martin & Moyce 3D

W0 = 0.05715  # the column's width (cases.MM_WIDTH)


def test_martin_moyce_3d_builds_between_frictionless_side_walls():
    case = martin_moyce_3d(np=2000)
    assert case.dim == 3 and case.d0 == pytest.approx(W0 / 10) and case.fluid_count() == 2000
    assert case.solver.gravity == (0.0, 0.0, -9.81) and case.info["n2"] == 2.0 and case.run.until == 0.4
    floor, up, down, y0, y1 = case.walls
    assert floor.normal == (0.0, 0.0, 1.0) and up.normal == (1.0, 0.0, 0.0) and down.normal == (-1.0, 0.0, 0.0)
    assert y0.normal == (0.0, 1.0, 0.0) and y1.normal == (0.0, -1.0, 0.0)
    assert y0.a[1] == 0.0 and y1.a[1] == pytest.approx(W0)  # one column width apart
    assert down.a[0] == pytest.approx(16 * W0) and up.span[2] == pytest.approx(4 * W0)  # the 2D case's tank
    assert floor.roughness == up.roughness == down.roughness == 0.01 and y0.roughness == y1.roughness == 0.0
    pos = case.particles()[0]
    assert pos.shape == (2000, 3) and lost_particles_3d(case, pos) == 0
    for w in case.walls:  # in front of every wall's plane, d0/2 at least
        assert ((pos - w.a) @ np.asarray(w.normal) >= case.d0 / 2 - 1e-12).all()
    assert pos[:, 0].max() < W0 and pos[:, 1].max() < W0 and pos[:, 2].max() == pytest.approx(2 * W0 - case.d0 / 2)
    # the default: the 2D case's d0 = W0/50, 50 x 50 x 100
    assert martin_moyce_3d().info["np"] == 250000 and martin_moyce_3d().d0 == pytest.approx(W0 / 50)


def test_martin_moyce_3d_round_trips_through_toml(tmp_path):
    case = martin_moyce_3d(np=1024, wall="dynamic", b=0.02, until=0.1)
    case.save(tmp_path / "c.toml")
    back = Case.load(tmp_path / "c.toml")
    assert back == case and back.to_toml() == case.to_toml()
    assert back.solver.wall_method == "dynamic" and [w.roughness for w in back.walls] == [0.02] * 3 + [0.0] * 2


def test_martin_moyce_3d_takes_the_2d_flags(tmp_path, capsys):
    from sphwall import cli

    path = tmp_path / "c.toml"
    assert cli.main(["case", "martin-moyce-3d", "--n2", "1", "--np", "512", "--tank-length", "0.3",
                     "--until", "0.2", "-o", str(path)]) == 0
    case = Case.load(path)
    assert case.fluid_count() == 512 and case.info["height"] == pytest.approx(W0) and case.run.until == 0.2
    assert case.walls[2].a[0] == 0.3 and case.walls[0].b[0] == 0.3
    assert cli.main(["case", "martin-moyce-3d", "--d0", str(W0 / 4), "-o", str(path)]) == 0
    assert Case.load(path).fluid_count() == 4 * 4 * 8
    assert cli.main(["case", "martin-moyce-3d", "--np", "1000", "-o", str(path)]) == 1  # 10 x 10 x 10: not n2 = 2
    assert "np = 1000" in capsys.readouterr().err
    assert cli.main(["case", "martin-moyce-3d", "--tank-length", "0.01", "-o", str(path)]) == 1
    assert "tank_length" in capsys.readouterr().err
    assert cli.main(["case", "still-tank-3d", "--n2", "1", "-o", str(path)]) == 1
    assert "--n2 applies to 'martin-moyce', 'martin-moyce-3d' only" in capsys.readouterr().err
    cli.main(["cases"])
    assert "martin-moyce-3d" in capsys.readouterr().out and "martin-moyce-3d" in CASES_3D


def test_a_short_martin_moyce_3d_run_keeps_its_water_and_surges(tmp_path):
    from sphwall import cli
    from sphwall.runner import snapshot_entries
    from sphwall.vtk import read_vtp

    out = tmp_path / "run"
    assert cli.main(["run", "martin-moyce-3d", "--np", "1024", "--max-steps", "300", "--every", "50",
                     "--threads", "1", "--out", str(out), "--quiet"]) == 0
    case = Case.load(out / "case.toml")
    last = read_vtp(out / snapshot_entries(out)[-1][1])["points"]
    assert last.shape == (1024, 3) and np.isfinite(last).all() and lost_particles_3d(case, last) == 0
    assert (last[:, 1] > 0).all() and (last[:, 1] < W0).all()
    import csv
    rows = list(csv.DictReader(open(out / "series.csv")))
    front = np.array([float(r["front"]) for r in rows])
    height = np.array([float(r["height"]) for r in rows])
    assert int(rows[-1]["step"]) == 300 and all(float(r["behind_walls"]) == 0 for r in rows)
    assert front[0] == pytest.approx(W0 - case.d0 / 2) and front[-1] > front[0] + case.d0  # it surges forward
    assert height[0] == pytest.approx(2 * W0 - case.d0 / 2) and height[-1] < height[0]  # the column's z, not y
    scores = (out / "scores.csv").read_text()
    assert "front_rms" in scores and "height_rms" in scores and "lost" in scores


# ----------------------------------------------------------------------------
# 3D sensors


def test_3d_sensors_read_the_hydrostatic_lattice():
    """On the still tank's hydrostatic lattice (p = rho0 g (H - z) at every particle, a uniform velocity):
    a floor sensor reads rho0 g (H - h) (h its inset) to the Shepard interpolant's error where the floor
    cuts its support, measured -0.36 %, bound 0.6 %; a side-wall sensor at mid-depth, measured -4e-5, bound
    1e-3; a line probe the velocity's three components exactly (Shepard is exact for a constant); a
    surface probe the depth H within 0.0045 d0 (mid-tank) and 0.028 d0 (at a vertical edge), bound 0.05
    and 0.06 d0."""
    from sphwall.probes import read_probes
    from sphwall.runner import series_columns

    case = still_tank_3d(d0=0.01)
    case = dataclasses.replace(
        case, blocks=[dataclasses.replace(case.blocks[0], velocity=(0.1, -0.2, 0.3))],
        probes=Probes(pressure=(PressureSensor("floor", (0.1, 0.05, 0.0)), PressureSensor("side", (0.0, 0.05, 0.05))),
                      line=(LineProbe("l", (0.05, 0.05, 0.02), (0.15, 0.05, 0.08), 3),),
                      surface=(SurfaceProbe("mid", 0.1, 0.05), SurfaceProbe("edge", 0.012, 0.012))))
    case.validate()
    points = case.sensor_points()
    h, H, rg = case.smoothing_length(), 0.1, 1000.0 * 9.81
    assert points["p_floor"] == pytest.approx(np.array([[0.1, 0.05, h]]))
    assert points["p_side"] == pytest.approx(np.array([[h, 0.05, 0.05]]))
    sim = Simulation(case)
    r = read_probes(case, sim)
    assert r["p_floor"] / (rg * (H - h)) - 1.0 == pytest.approx(-0.0036, abs=0.0024)
    assert abs(r["p_side"] / (rg * 0.05) - 1.0) < 1e-3
    for k in range(3):
        assert (r[f"u_l_{k}"], r[f"v_l_{k}"], r[f"w_l_{k}"]) == pytest.approx((0.1, -0.2, 0.3), abs=1e-12)
    assert abs(r["eta_mid"] - H) < 0.05 * case.d0 and abs(r["eta_edge"] - H) < 0.06 * case.d0
    cols = series_columns(case)
    assert "w_l_2" in cols and "along z" in cols["eta_mid"] and set(r) <= set(cols)
    text = case.to_toml()
    assert Case.from_toml(text) == case  # the 3D sensors round-trip


def test_2d_surface_probes_refuse_a_y():
    case = small_column()
    bad = dataclasses.replace(case, probes=Probes(surface=(SurfaceProbe("s", 0.01, 0.02),)))
    with pytest.raises(ValueError, match=r"^probes\.surface\[0\]\.y = .*3D's only"):
        bad.validate()


# ----------------------------------------------------------------------------
# SPHERIC benchmark 2


def test_spheric_test2_builds_the_marin_tank():
    from sphwall.builtin3d import ST2_BOX, ST2_PRESSURE, spheric_test2

    case = spheric_test2()
    assert case.dim == 3 and case.d0 == pytest.approx(0.04) and case.fluid_count() == 31 * 25 * 14
    (block,) = case.blocks
    assert block.lo[0] + block.size[0] == pytest.approx(3.22) and block.size[1] == pytest.approx(1.0)
    assert case.info["water_length"] == pytest.approx(1.24) and case.info["water_depth"] == pytest.approx(0.56)
    assert len(case.walls) == 4 + 4 + 5  # the floor around the box, the tank's sides, the box's faces
    points = case.sensor_points()
    h = case.smoothing_length()
    (x1, _, z1) = ST2_BOX[1]
    for k in range(1, 5):  # on the face towards the water, read h in front of it
        assert points[f"p_P{k}"][0] == pytest.approx(np.array(ST2_PRESSURE[f"P{k}"]) + [h, 0.0, 0.0])
        assert ST2_PRESSURE[f"P{k}"][0] == x1
    for k in range(5, 9):  # on the top, read h above it
        assert points[f"p_P{k}"][0][2] == pytest.approx(z1 + h)
    assert case.run.every >= 1 and case.run.snapshot_every > 50 * case.run.every
    assert spheric_test2(across=32).d0 == pytest.approx(1 / 32)
    for bad, match in (({"d0": 0.03}, r"^d0 = 0\.03: must divide the tank's width"),
                       ({"across": 0}, r"^across = 0: must be a whole number"),
                       ({"across": 25, "d0": 0.05}, r"^d0 = 0\.05: contradicts across = 25"),
                       ({"wall_height": 0.5}, r"^wall_height = 0\.5: must exceed the water's depth")):
        with pytest.raises(ValueError, match=match):
            spheric_test2(**bad)


def test_spheric_test2_scores_the_measurements_as_exact():
    """The scores of a run whose series are the measured ones: every error 0, P1's and H4's pass."""
    from sphwall.builtin3d import score_spheric_test2, spheric_test2, spheric_test2_measured

    case = spheric_test2()
    ref = spheric_test2_measured()
    w = ref["t_s"] <= 2.001  # a run ends at its first step at or past 2 s
    series = {"t": ref["t_s"][w], **{f"p_P{k}": ref[f"P{k}_Pa"][w] for k in (1, 3)},
              **{f"eta_H{k}": ref[f"H{k}_m"][w] for k in (2, 4)}}

    class Fluid:  # the initial lattice: nothing lost
        fluid_count = case.fluid_count()

        def __init__(self):
            self.pos = case.particles()[0]

        def field(self, k):
            return self.pos[:, "xyz".index(k)]

    scores = {s.metric: s for s in score_spheric_test2(case, series, Fluid())}
    assert scores["peak_P1"].value == pytest.approx(11239.4) and scores["peak_P1"].status == "pass"
    assert scores["peak_t_P1"].value == pytest.approx(0.415, abs=1e-3)
    assert scores["peak_P3"].value == pytest.approx(scores["peak_P3"].reference)
    # the impulse to 0.7 s by hand: 1,831 Pa s at P1 (the measured series' trapezoids)
    w7 = ref["t_s"] <= 0.7
    tt, pp = ref["t_s"][w7], ref["P1_Pa"][w7]
    by_hand = sum(0.5 * (pp[i] + pp[i + 1]) * (tt[i + 1] - tt[i]) for i in range(len(tt) - 1))
    assert scores["impulse_P1"].value == pytest.approx(by_hand, rel=1e-12) == pytest.approx(1831.0, abs=1.0)
    assert scores["impulse_P3"].value == pytest.approx(scores["impulse_P3"].reference)
    for m in ("rms_P1", "rms_P3", "rms_H2", "rms_H4"):
        assert scores[m].value == pytest.approx(0.0, abs=1e-9), m
    assert scores["rms_H4"].status == "pass" and scores["lost"].value == 0
    # a run 25 % low at P1 and 6 cm high at H4 fails both
    series["p_P1"] = 0.75 * series["p_P1"]
    series["eta_H4"] = series["eta_H4"] + 0.06
    scores = {s.metric: s for s in score_spheric_test2(case, series, Fluid())}
    assert scores["peak_P1"].status == "fail" and scores["rms_H4"].status == "fail"
    assert scores["impulse_P1"].value == pytest.approx(0.75 * scores["impulse_P1"].reference)
    assert scores["rms_H4"].value == pytest.approx(0.06)
    # cut short before 2 s: the RMS over what it ran, not judged
    cut = {k: v[series["t"] <= 1.5] for k, v in series.items()}
    short = {s.metric: s for s in score_spheric_test2(case, cut, Fluid())}
    assert short["rms_H4"].value == pytest.approx(0.06) and short["rms_H4"].status == "info"
    assert short["rms_until"].value == pytest.approx(1.5, abs=2e-3) and short["peak_P1"].status == "fail"
    early = {k: v[series["t"] <= 0.5] for k, v in series.items()}
    early_scores = {s.metric: s for s in score_spheric_test2(case, early, Fluid())}
    assert math.isnan(early_scores["peak_P1"].value) and math.isnan(early_scores["impulse_P1"].value)


def test_spheric_test2_from_the_command_line(tmp_path, capsys):
    from sphwall import cli

    path = tmp_path / "c.toml"
    assert cli.main(["case", "spheric-test2", "--d0", "0.05", "--wall-height", "1.2", "-o", str(path)]) == 0
    case = Case.load(path)
    assert case.fluid_count() == 25 * 20 * 11 and case.walls[4].span[2] == pytest.approx(1.2)
    assert cli.main(["case", "spheric-test2", "--np", "100", "-o", str(path)]) == 1
    assert "--np applies to" in capsys.readouterr().err
    cli.main(["cases"])
    assert "spheric-test2" in capsys.readouterr().out


def test_the_spheric_study_runs_resumes_and_reports(tmp_path):
    """experiments/spheric_test2 on a coarse lattice (10 across, 720 particles) for 0.02 s: a run folder
    with its series and result, not run again, and the report's files."""
    from experiments import spheric_test2 as st2
    from experiments import spheric_test2_report as report

    job = st2.Job("nondiscrete", 10, until=0.02)
    r = st2.run(job, tmp_path, n_threads=1, progress=False)
    assert r["status"] == "finished" and r["fluid_particles"] == 12 * 10 * 6 and r["t"] >= 0.02
    assert r["particle_steps_per_s"] > 0 and r["scores"]["lost"]["value"] == 0
    folder = job.folder(tmp_path)
    assert (folder / "series.csv").exists() and (folder / "result.json").exists()
    assert not (folder / "checkpoint.npz").exists()
    again = st2.run(job, tmp_path, n_threads=1, progress=False)  # finished: read, not run
    assert (again["wall_s"], again["steps"], again["key"]) == (r["wall_s"], r["steps"], r["key"])
    out = report.write_report([job], tmp_path, tmp_path / "report")
    text = (out / "README.md").read_text()
    assert "| nondiscrete | 10 (100.0 mm) | 720 | finished |" in text
    assert (out / "sensors.png").exists() and (out / "results.csv").exists()
    memory = st2.world_memory(job, tmp_path)  # measured by the report in a fresh process, kept beside the run
    assert memory["fluid"] == 720 and memory["world_bytes"] > 0 and (folder / "memory.json").exists()
    assert "nondiscrete" in st2.methods_3d() and "mdbc" in st2.methods_3d()  # every method steps in 3D
