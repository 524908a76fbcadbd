"""Probes (sphwall.probes) on hand-made particle fields, and their placement and
bad input in a case (cases.Probes, Case.sensor_points)."""
import math

import numpy
import pytest

import sphwall
from sphwall import probes
from sphwall.cases import Case, FluidBlock, LineProbe, PressureSensor, Probes, SurfaceProbe, Wall

D0 = 0.01
H = 1.2 * D0  # the library's default h = 1.2 d0


def lattice(width=1.0, depth=0.5, d0=D0):
    """A block's particle centres at (i + 1/2) d0, as Case.particles puts them, and their volumes d0^2."""
    jj, ii = numpy.meshgrid(numpy.arange(round(depth / d0)), numpy.arange(round(width / d0)), indexing="ij")
    x, y = (ii.ravel() + 0.5) * d0, (jj.ravel() + 0.5) * d0
    return x, y, numpy.full(x.size, d0 * d0)


def linear_field(x, y):
    return 1000.0 + 2000.0 * x - 9810.0 * y


def test_kernel_integrates_to_one():
    r = numpy.linspace(0.0, 2.0 * H, 20001)
    integral = numpy.trapezoid(2.0 * math.pi * r * probes.kernel(r, H), r)
    assert integral == pytest.approx(1.0, abs=1e-7)


def test_shepard_reproduces_a_linear_pressure_field_in_the_bulk():
    x, y, v = lattice()
    pts = numpy.array([[0.5031, 0.2473], [0.3, 0.3], [0.71234, 0.1111]])
    (p,) = probes.shepard(pts, x, y, v, H, linear_field(x, y))
    err = numpy.abs(p - linear_field(pts[:, 0], pts[:, 1])) / (9810.0 * 0.5)
    # measured: 5.9e-6 of rho g H at worst (the lattice's own centroid offset; 5e-17 at a
    # lattice site); bound 1e-5. Without the Shepard denominator it is 1.0e-3.
    assert err.max() < 1e-5


def test_shepard_near_a_wall_has_the_cut_kernel_bias():
    # At h from the floor the kernel reaches past the first row (at d0/2) to y = h - 2h < 0:
    # no particles there, the weighted centroid moves up and a field falling with y reads low.
    x, y, v = lattice()
    pt = numpy.array([[0.5, H]])
    (p,) = probes.shepard(pt, x, y, v, H, linear_field(x, y))
    err = (p[0] - linear_field(0.5, H)) / (9810.0 * 0.5)
    # measured: -7.5e-4 of rho g H (-8.7e-3 without the Shepard denominator); bound: the
    # sign of the bias and within 2.5e-4 of the measured value
    assert -1.0e-3 < err < -5.0e-4


def test_shepard_of_velocity_and_a_dry_point():
    x, y, v = lattice()
    u, w = probes.shepard([[0.4, 0.2], [0.4, 0.9]], x, y, v, H, 3.0 * numpy.ones(x.size), -x)
    assert u[0] == pytest.approx(3.0, rel=1e-12) and w[0] == pytest.approx(-0.4, abs=1e-12)
    assert u[1] == 0.0 and w[1] == 0.0  # no fluid within 2h: dry


def test_shepard_fades_out_as_the_sensor_dries():
    # one lone particle: its kernel sum is below 1/2, the reading is the plain kernel sum / 1/2
    x, y, v = numpy.array([0.0]), numpy.array([0.0]), numpy.array([D0 * D0])
    r = numpy.array([[0.0, 0.0], [H, 0.0], [1.9 * H, 0.0], [2.1 * H, 0.0]])
    (p,) = probes.shepard(r, x, y, v, H, numpy.array([1000.0]))
    expected = 1000.0 * D0 * D0 * probes.kernel(r[:, 0], H) / 0.5
    assert p == pytest.approx(expected, rel=1e-12) and p[0] < 1000.0 and p[-1] == 0.0


def test_colour_is_one_in_the_bulk():
    x, y, v = lattice()
    c = probes.colour([[0.5, 0.25], [0.5, 0.9]], x, y, v, H)
    # measured: 1.0037 at a lattice site (the kernel sum of a square lattice at h = 1.2 d0);
    # bound 1 +- 5e-3; 0 in the air
    assert c[0] == pytest.approx(1.0, abs=5e-3) and c[1] == 0.0


def test_surface_height_of_a_flat_block():
    x, y, v = lattice()
    eta = probes.surface_height(0.5, x, y, v, H, D0)
    # the block's top is 0.5 m (its last row at 0.495 m); the colour function is 0.5 at
    # measured: 0.50003 m. Bound: within 0.05 d0 of the top.
    assert eta == pytest.approx(0.5, abs=0.05 * D0)
    # one more row moves the reading by d0
    x2 = numpy.concatenate([x, (numpy.arange(100) + 0.5) * D0])
    y2 = numpy.concatenate([y, numpy.full(100, 0.505)])
    v2 = numpy.full(x2.size, D0 * D0)
    assert probes.surface_height(0.5, x2, y2, v2, H, D0) == pytest.approx(0.51, abs=0.05 * D0)
    assert math.isnan(probes.surface_height(5.0, x, y, v, H, D0))


def tank(**probes_kw) -> Case:
    walls = [Wall(a=(0.0, 0.0), b=(1.0, 0.0), normal=(0.0, 1.0)), Wall(a=(0.0, 1.0), b=(0.0, 0.0), normal=(1.0, 0.0)),
             Wall(a=(1.0, 0.0), b=(1.0, 1.0), normal=(-1.0, 0.0)),
             # a wedge in the right corner: fluid above the line from (0.6, 0) to (1, 0.4)
             Wall(a=(0.6, 0.0), b=(1.0, 0.4), normal=(-math.sqrt(0.5), math.sqrt(0.5)))]
    return Case(d0=0.05, walls=walls, blocks=[FluidBlock(lo=(0.0, 0.0), size=(0.5, 0.5))],
                solver=sphwall.Solver(n_threads=1), probes=Probes(**probes_kw))


def test_sensor_points_are_inset_along_the_wall_normal():
    case = tank(pressure=(PressureSensor("floor", (0.3, 0.0)), PressureSensor("wedge", (0.8, 0.2), inset=0.1)),
                line=(LineProbe("l", (0.1, 0.1), (0.1, 0.4), 4),), surface=(SurfaceProbe("s", 0.25),))
    pts = case.sensor_points()
    assert pts["p_floor"][0] == pytest.approx([0.3, 1.2 * 0.05])  # h above the floor
    assert pts["p_wedge"][0] == pytest.approx([0.8 - 0.1 * math.sqrt(0.5), 0.2 + 0.1 * math.sqrt(0.5)])
    assert pts["line_l"][:, 1] == pytest.approx([0.1, 0.2, 0.3, 0.4])


@pytest.mark.parametrize("kw, field, why", [
    ({"pressure": (PressureSensor("P", (0.3, 0.02)),)}, "probes.pressure[0].at", "is not on a wall"),
    ({"pressure": (PressureSensor("P", (0.3, 0.0), inset=2.0),)}, "probes.pressure[0].inset", "outside the domain"),
    ({"line": (LineProbe("L", (0.1, 0.2), (0.9, 0.2), 5),)}, "probes.line[0].b", "behind walls[3]"),
    ({"line": (LineProbe("L", (0.1, 0.2), (0.9, 0.2), 9),)}, "probes.line[0]", "behind walls[3]"),
    ({"line": (LineProbe("L", (0.1, 0.1), (0.1, -0.1), 3),)}, "probes.line[0].b", "outside the domain"),
    ({"line": (LineProbe("L", (0.1, 0.1), (0.1, 0.3), 0),)}, "probes.line[0].n", "needs points"),
    ({"surface": (SurfaceProbe("S", 1.5),)}, "probes.surface[0].x", "outside the domain"),
    ({"surface": (SurfaceProbe("S", 0.1), SurfaceProbe("S", 0.2))}, "probes.surface[1].name", "repeats"),
    ({"surface": (SurfaceProbe("a b", 0.1),)}, "probes.surface[0].name", "letters, digits"),
])
def test_bad_sensors_are_refused_naming_the_field(kw, field, why):
    with pytest.raises(ValueError) as e:
        tank(**kw).validate()
    assert str(e.value).startswith(field) and why in str(e.value)


def test_bad_sensor_tables_in_a_case_file():
    data = tank().to_dict()
    data["probes"]["pressure"] = [{"name": "P", "at": [0.3, 0.0], "depth": 0.01}]
    with pytest.raises(ValueError, match=r"^probes.pressure\[0\].depth = .*unknown key"):
        Case.from_dict(data)
    data["probes"]["pressure"] = [{"name": "P"}]
    with pytest.raises(ValueError, match=r"^probes.pressure\[0\].at: missing"):
        Case.from_dict(data)
    data["probes"]["pressure"] = {"name": "P"}
    with pytest.raises(ValueError, match=r"^probes.pressure = .*array of tables"):
        Case.from_dict(data)


def test_probe_columns_in_the_series_are_read_from_the_fluid():
    case = tank(pressure=(PressureSensor("floor", (0.25, 0.0)),), line=(LineProbe("l", (0.1, 0.1), (0.1, 0.3), 2),),
                surface=(SurfaceProbe("s", 0.25),))
    sim = sphwall.Simulation(case)
    from sphwall.runner import series_columns, series_row

    row = series_row(sim)
    assert list(series_columns(case))[-6:] == ["p_floor", "u_l_0", "v_l_0", "u_l_1", "v_l_1", "eta_s"]
    rho0g = 1000.0 * 9.81
    # hydrostatic start at rest: the floor sensor (h above the floor) reads rho g (H - h) less the
    # cut-kernel bias; measured: 0.8762 of rho g H against 0.88 exact (d0 = 0.05, 10 rows);
    # bound 0.88 +- 0.01
    assert row["p_floor"] / (rho0g * 0.5) == pytest.approx(0.88, abs=0.01)
    assert row["u_l_0"] == 0.0 and row["v_l_1"] == 0.0
    assert row["eta_s"] == pytest.approx(0.5, abs=0.05 * 0.05)
