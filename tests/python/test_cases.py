"""Case building, validation and TOML, all in Python before any world exists."""
import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

import sphwall
from sphwall import Case, FluidBlock, Simulation, Wall, martin_moyce
from sphwall.cases import library_defaults, wall_method_params
from sphwall.errors import InvalidInput

from conftest import W0, small_column


@pytest.mark.parametrize("n2, count", [(1, 2500), (2, 5000), (4, 10000)])
def test_martin_moyce_paper_resolution(n2, count):
    case = martin_moyce(n2=n2)
    assert case.d0 == pytest.approx(0.001143, rel=1e-12)
    assert case.fluid_count() == count
    assert martin_moyce(n2=n2, np=count).d0 == pytest.approx(case.d0, rel=1e-12)
    assert case.info["np"] == count and case.info["n2"] == n2


def test_martin_moyce_geometry_and_lattice():
    case = small_column()
    d0 = W0 / 10
    assert case.d0 == pytest.approx(d0, rel=1e-12)
    pos, vel, rho = case.particles()
    assert pos.shape == (200, 2) and vel.shape == (200, 2) and rho.shape == (200,)
    # (i + 1/2) d0 from the block corner, 10 across and 20 up
    assert np.allclose(np.unique(pos[:, 0]), (np.arange(10) + 0.5) * d0)
    assert np.allclose(np.unique(pos[:, 1]), (np.arange(20) + 0.5) * d0)
    assert not vel.any()
    floor, upstream, downstream = case.walls
    assert floor.normal == (0.0, 1.0) and upstream.normal == (1.0, 0.0) and downstream.normal == (-1.0, 0.0)
    assert downstream.a[0] == pytest.approx(4 * W0)
    assert upstream.a[1] == pytest.approx(2 * 2 * W0)  # side walls twice the column height
    assert all(w.roughness == 0.01 for w in case.walls)


def test_hydrostatic_density_uses_the_resolved_sound_speed():
    case = small_column()
    H0 = 2 * W0
    c = case.sound_speed()
    assert c == pytest.approx(10 * math.sqrt(2 * 9.81 * H0))
    pos, _, rho = case.particles()
    # Eq. 7: P = c^2 (rho - rho0) must be rho0 g (H0 - y)
    assert np.allclose(c * c * (rho - 1000.0), 1000.0 * 9.81 * (H0 - pos[:, 1]), rtol=1e-9)
    uniform = case.blocks[0].__class__(lo=(0.0, 0.0), size=(W0, H0), density="uniform")
    assert (Case(d0=case.d0, walls=case.walls, blocks=[uniform]).particles()[2] == 1000.0).all()


def test_hydrostatic_density_follows_the_tait_equation():
    case = small_column(eos="tait", tait_gamma=7.0)
    H0, c = 2 * W0, case.sound_speed()
    pos, _, rho = case.particles()
    B = c * c * 1000.0 / 7.0
    assert np.allclose(B * ((rho / 1000.0) ** 7 - 1.0), 1000.0 * 9.81 * (H0 - pos[:, 1]), rtol=1e-9)
    # and the library agrees: its pressure of those densities is hydrostatic
    sim = Simulation(case)
    assert np.allclose(sim.field("p"), 1000.0 * 9.81 * (H0 - pos[:, 1]), rtol=1e-9, atol=1e-9)
    with pytest.raises(ValueError, match="solver.eos"):
        small_column(eos="stiffened").validate()
    with pytest.raises(ValueError, match="xsph"):
        small_column(xsph=1.5).validate()


def test_explicit_sound_speed_is_used():
    case = small_column(sound_speed=30.0)
    assert case.sound_speed() == 30.0


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(np=201), "np"),
        (dict(n2=2, np=5000 + 50), "np"),
        (dict(np=-5), "np"),
        (dict(d0=-1.0), "d0"),
        (dict(d0=0.0011), "width"),  # 0.05715 / 0.0011 is not whole
        (dict(width=-0.05), "width"),
        (dict(height=float("nan")), "height"),
        (dict(b=float("nan")), "b"),
        (dict(a=-0.01), "a"),
        (dict(wall="no-such-wall"), "solver.wall_method"),
        (dict(integrator="euler"), "solver.integrator"),
        (dict(tank_length=0.01), "tank_length"),
        (dict(np=200, d0=0.001), "d0"),
        (dict(n2=2, height=0.5 * W0), "n2"),
        (dict(cfl=0.0), "solver.cfl"),
        (dict(verlet_euler_every=0), "solver.verlet_euler_every"),
        (dict(gravity=(0.0, "down")), "solver.gravity[1]"),
        (dict(no_such_parameter=1), "no_such_parameter"),
    ],
)
def test_bad_martin_moyce_input_names_the_field(kwargs, field):
    with pytest.raises(ValueError) as e:
        martin_moyce(**kwargs)
    assert type(e.value) is ValueError  # Python's check, not the library's
    assert str(e.value).startswith(field + " = ")


def _base():
    return small_column()


@pytest.mark.parametrize(
    "mutate, field",
    [
        (lambda c: setattr(c, "d0", -1.0), "d0"),
        (lambda c: setattr(c, "d0", float("inf")), "d0"),
        (lambda c: setattr(c.blocks[0], "size", (W0 * 1.05, 2 * W0)), "blocks[0].size[0]"),
        (lambda c: setattr(c.blocks[0], "size", (W0, -1.0)), "blocks[0].size[1]"),
        (lambda c: setattr(c.blocks[0], "density", "wet"), "blocks[0].density"),
        (lambda c: c.blocks.append(FluidBlock(lo=(W0 / 2, 0.0), size=(W0, W0))), "blocks[1]"),
        (lambda c: setattr(c, "blocks", []), "blocks"),
        (lambda c: setattr(c.walls[0], "normal", (0.0, 2.0)), "walls[0].normal"),
        (lambda c: setattr(c.walls[0], "normal", (0.6, 0.8)), "walls[0].normal"),
        (lambda c: setattr(c.walls[1], "b", c.walls[1].a), "walls[1].b"),
        (lambda c: setattr(c.walls[2], "roughness", -0.1), "walls[2].roughness"),
        (lambda c: setattr(c.solver, "domain_lo", (0.0, 0.0)), None),  # both zero: the automatic box
        (lambda c: setattr(c.solver, "domain_hi", (-1.0, -1.0)), "solver.domain_hi"),
        (lambda c: setattr(c.solver, "domain_lo", (0.0, 1.0, 0.0)), "solver.domain_hi"),
        (lambda c: setattr(c.solver, "n_threads", 1.5), "solver.n_threads"),
        (lambda c: setattr(c.run, "until", 0.0), "run.until"),
        (lambda c: setattr(c.run, "every", 0), "run.every"),
        (lambda c: setattr(c.probes, "height_half_width", 0.0), "probes.height_half_width"),
    ],
)
def test_bad_case_raises_before_the_library(mutate, field):
    case = _base()
    mutate(case)
    if field is None:
        case.validate()
        return
    with pytest.raises(ValueError) as e:
        sphwall.Simulation(case)
    assert type(e.value) is ValueError
    assert str(e.value).startswith(field + " = "), str(e.value)


def test_toml_round_trip():
    case = small_column(cfl=0.15, gravity=(0.0, -9.81), integrator="predictor-corrector")
    case.info["note"] = "round trip"
    text = case.to_toml()
    again = Case.from_toml(text)
    assert again == case
    assert again.to_toml() == text
    resolved = case.resolved()
    assert Case.from_toml(resolved.to_toml()) == resolved
    np.testing.assert_array_equal(again.particles()[2], case.particles()[2])


def test_resolved_fills_library_defaults():
    case = small_column()
    r = case.resolved()
    defaults = library_defaults()
    assert all(v is not None for _, v in r.solver.items())
    assert r.solver.rho0 == defaults["rho0"] == 1000.0
    assert r.solver.h_over_d0 == defaults["h_over_d0"]
    assert r.solver.sound_speed == case.sound_speed()
    assert r.solver.wall_method == "nondiscrete" and r.solver.n_threads == 1


@pytest.mark.parametrize(
    "text, field",
    [
        ("d0 = 0.01\nsurprise = 1\n", "surprise"),
        ("name = 'x'\n", "d0"),
        ("d0 = 0.01\n[solver]\ncfll = 0.1\n", "solver.cfll"),
        ("d0 = 0.01\n[[walls]]\na = [0, 0]\nb = [1, 0]\n[[blocks]]\nlo = [0, 0]\nsize = [0.1, 0.1]\n", "walls[0]"),
        ("d0 = 0.01\n[[blocks]]\nlo = [0, 0]\nsize = [0.1, 0.105]\n", "blocks[0].size[1]"),
        ("d0 = = 1", "not a valid TOML case"),
    ],
)
def test_bad_toml_names_the_field(text, field):
    with pytest.raises(ValueError) as e:
        Case.from_toml(text)
    assert str(e.value).startswith(field), str(e.value)


def test_a_hand_written_case_file(tmp_path):
    text = """
name = "two blocks"
d0 = 0.01
[solver]
wall_method = "nondiscrete"
[[walls]]
a = [0.0, 0.0]
b = [1.0, 0.0]
normal = [0.0, 1.0]
[[blocks]]
lo = [0.0, 0.0]
size = [0.1, 0.2]
[[blocks]]
lo = [0.5, 0.0]
size = [0.05, 0.1]
velocity = [-0.5, 0.0]
density = "uniform"
"""
    path = tmp_path / "c.toml"
    path.write_text(text)
    case = Case.load(path)
    assert case.fluid_count() == 200 + 50
    assert case.walls[0].roughness == 0.01
    pos, vel, rho = case.particles()
    assert (vel[200:, 0] == -0.5).all() and (rho[200:] == 1000.0).all()
    # the fluid height H of the default sound speed spans both blocks
    assert case.sound_speed() == pytest.approx(10 * math.sqrt(2 * 9.81 * 0.2))
    assert isinstance(case.walls[0], Wall)


# sph_world_def fields that a Case fills from elsewhere than Solver's plain fields
# (wall_params from Solver.wall_params, the [solver.<method>] tables)
_NOT_SOLVER = {"dim", "d0", "walls", "n_walls", "n_particles", "pos", "vel", "rho", "cookie", "wall_params",
               "n_wall_params"}


def test_solver_mirrors_every_def_field():
    # A field added to sph_world_def fails here until it gets its line in Solver.
    def_fields = {name for name, _ in sphwall.ffi.typeof("sph_world_def").fields}
    solver_fields = {f.name for f in dataclasses.fields(sphwall.Solver)} - {"wall_params"}
    assert solver_fields <= def_fields
    assert def_fields - solver_fields == _NOT_SOLVER


def test_solver_values_reach_the_def_and_come_back():
    solver = small_column(cfl=0.15, integrator="predictor-corrector", nondiscrete={"pressure": "joukowsky-hl"},
                          gravity=(0.5, -9.0), domain_lo=(-1.0, -1.0), domain_hi=(1.0, 2.0)).resolved().solver
    d = sphwall.lib.sph_default_world_def()
    keep = []
    solver.apply(d, keep)
    plain = [f for f in dataclasses.fields(sphwall.Solver) if f.name != "wall_params"]
    back = {f.name: f.metadata["kind"].from_def(d, f.name) for f in plain}
    params = {p.name: p for p in wall_method_params()["nondiscrete"]}
    names = [sphwall.ffi.string(d.wall_params[k].name).decode() for k in range(d.n_wall_params)]
    back["nondiscrete"] = {n: params[n].from_library(d.wall_params[k].value) for k, n in enumerate(names)}
    expected = dict(solver.items())
    for key in ("gravity", "domain_lo", "domain_hi", "periodic_lo", "periodic_hi"):
        expected[key] = tuple(expected[key]) + (0.0,) * (3 - len(expected[key]))
    assert back == expected
    assert back["nondiscrete"] == {"eps": 0.1, "pressure": "joukowsky-hl", "renormalise": True,
                                   "laminar_shear": False, "friction": "eq14", "ks": 1.5e-6, "kappa": 0.41,
                                   "log_b": 5.2, "rough_b": 8.5, "profile": "two-layer", "safety": 0.0}


def test_wall_method_tables():
    # [solver.<method>]: each method's own parameters, checked against the library's list
    text = small_column(wall="repulsive").to_toml().replace("[run]", "[solver.repulsive]\nspacing = 0.25\n\n"
                                                                      "[solver.dynamic]\nlayers = 3\n\n[run]")
    case = Case.from_toml(text)
    assert case.solver.wall_params == {"repulsive": {"spacing": 0.25}, "dynamic": {"layers": 3}}
    assert Case.from_toml(case.to_toml()) == case
    sim = Simulation(case, n_threads=1)
    assert sim.wall_params == {"spacing": 0.25, "coef": 0.01, "depth": 0.5, "eps_u": 40.0, "receding": False, "eps_z": "fluid", "scale": "sound", "drag": "explicit"}  # the table of the method in use, defaults filled
    assert sim.particle_count - sim.fluid_count > 0
    assert case.resolved().solver.wall_params["repulsive"] == {"spacing": 0.25, "coef": 0.01, "depth": 0.5, "eps_u": 40.0, "receding": False, "eps_z": "fluid", "scale": "sound", "drag": "explicit"}
    assert Simulation(dataclasses.replace(case, solver=dataclasses.replace(
        case.solver, wall_method="dynamic")), n_threads=1).wall_params == {"layers": 3, "spacing": 1.0,
                                                                                 "depth": 0.5, "rho_min": "rho0",
                                                                                 "layout": "auto"}


@pytest.mark.parametrize(
    "table, field, why",
    [
        ("[solver.repulsive]\nspacing = 0.01", "solver.repulsive.spacing", ">= 0.05 d0"),
        ("[solver.dynamic]\nlayers = 2.5", "solver.dynamic.layers", "integer"),
        ("[solver.dynamic]\nlayers = 17", "solver.dynamic.layers", "<= 16"),
        ("[solver.nondiscrete]\npressure = \"printed\"", "solver.nondiscrete.pressure", "joukowsky-hl"),
        ("[solver.nondiscrete]\nrenormalise = 2", "solver.nondiscrete.renormalise", "true or false"),
        ("[solver.repulsive]\nspacnig = 0.5", "solver.repulsive.spacnig", "its parameters: spacing, coef, depth, eps_u, receding"),
        ("[solver.repulsive]\nspacing = nan", "solver.repulsive.spacing", "finite"),
    ],
)
def test_bad_wall_method_parameter_names_the_field(table, field, why):
    text = small_column().to_toml().replace("[run]", table + "\n\n[run]")
    with pytest.raises(ValueError) as e:
        Case.from_toml(text)
    assert str(e.value).startswith(field + " = ") and why in str(e.value)


@pytest.mark.parametrize("old, new", [("repulsive_spacing", "[solver.repulsive] spacing"),
                                      ("wall_renormalise", "[solver.nondiscrete] renormalise"),
                                      ("dynamic_layers", "[solver.dynamic] layers")])
def test_an_old_flat_key_names_its_new_place(old, new):
    data = Case.from_toml(small_column().to_toml()).to_dict()
    data["solver"][old] = 1
    with pytest.raises(ValueError, match=re.escape(new)):
        Case.from_dict(data)


def test_the_library_checks_wall_parameters_too():
    # Simulation.from_arrays checks nothing in Python: the library's own message names the parameter
    case = small_column()
    pos, _, _ = case.particles()
    with pytest.raises(InvalidInput, match=r"repulsive.spacing = 0.01 must be finite and >= 0.05 \(in d0\)"):
        Simulation.from_arrays(pos, d0=case.d0, walls=case.walls, wall_method="repulsive", repulsive={"spacing": 0.01})
    with pytest.raises(InvalidInput, match="'spacnig' is not a parameter of wall method 'repulsive'"):
        Simulation.from_arrays(pos, d0=case.d0, walls=case.walls, wall_method="repulsive", repulsive={"spacnig": 0.5})


def test_wall_methods_page_is_up_to_date():
    # docs/wall-methods.md is written from the library: `sphwall methods --markdown > docs/wall-methods.md`
    from sphwall.cli import methods_markdown
    from sphwall.simulation import wall_methods

    page = Path(__file__).resolve().parents[2] / "docs" / "wall-methods.md"
    assert page.read_text() == methods_markdown(wall_methods()), "run: sphwall methods --markdown > " + str(page)


def test_enum_names_come_from_the_library_in_its_order():
    from sphwall.cases import INTEGRATORS, VISCOSITIES

    lib = sphwall.lib
    assert INTEGRATORS.index("predictor-corrector") == lib.SPH_INTEGRATOR_PREDICTOR_CORRECTOR
    assert VISCOSITIES.index("laminar-sps") == lib.SPH_VISCOSITY_LAMINAR_SPS
    assert len(VISCOSITIES) == lib.SPH_VISCOSITY_LAMINAR_SPS + 1 and len(INTEGRATORS) == lib.SPH_INTEGRATOR_SYMPLECTIC + 1
    assert all(sphwall.ffi.string(lib.sph_viscosity_doc(k)) for k in range(len(VISCOSITIES)))
    assert lib.sph_viscosity_name(-1) == sphwall.ffi.NULL and lib.sph_integrator_doc(len(INTEGRATORS)) == sphwall.ffi.NULL


def test_loss_rule_reaches_the_library():
    """solver.loss: a particle a little behind the floor's line, in front of the
    dynamic wall's first row, is in play by default and lost under wall-line;
    the diagnostics count it either way."""
    for loss, lost in ((None, False), ("wall-line", True)):
        sim = Simulation(small_column("dynamic", loss=loss) if loss else small_column("dynamic"))
        y = sim.field("y")[: sim.fluid_count].copy()
        y[0] = -0.1 * sim.case.d0
        sim.set_field("y", y)
        d = sim.diagnostics()
        assert d.behind_walls == 1 and d.deepest == pytest.approx(0.1 * sim.case.d0, rel=1e-9)
        if lost:
            with pytest.raises(sphwall.errors.Blowup, match="particle 0 crossed wall 0"):
                sim.step()
        else:
            sim.step()
    with pytest.raises(ValueError, match="solver.loss"):
        small_column(loss="anywhere").validate()
    with pytest.raises(ValueError, match="solver.dt_rule"):
        small_column(dt_rule="courant").validate()
def test_pair_forms_reach_the_library():
    """solver.momentum_form, continuity_form, tensile (DualSPHysics' pair forms): names from the
    library in its order, bad values named, the defaults written out bitwise the defaults, each
    non-default form changing the rates, and a case file round trip keeping them."""
    from sphwall.cases import CONTINUITY_FORMS, MOMENTUM_FORMS

    lib = sphwall.lib
    assert MOMENTUM_FORMS.index("rho-product") == lib.SPH_MOMENTUM_RHO_PRODUCT
    assert CONTINUITY_FORMS.index("density-ratio") == lib.SPH_CONTINUITY_DENSITY_RATIO
    assert lib.sph_momentum_form_name(len(MOMENTUM_FORMS)) == sphwall.ffi.NULL
    assert lib.sph_continuity_form_doc(len(CONTINUITY_FORMS)) == sphwall.ffi.NULL
    for key, bad in (("momentum_form", "sum"), ("continuity_form", "volume"), ("tensile", 2)):
        with pytest.raises(ValueError, match=f"solver.{key}"):
            small_column(**{key: bad}).validate()
    base = Simulation(small_column())
    same = Simulation(small_column(momentum_form="rho2", continuity_form="mass", tensile=False))
    others = [Simulation(small_column(momentum_form="rho-product")),
              Simulation(small_column(continuity_form="density-ratio")), Simulation(small_column(tensile=True))]
    for s in (base, same, *others):
        s.step(3)
    assert np.array_equal(base.field("ay"), same.field("ay")) and np.array_equal(base.field("drho"), same.field("drho"))
    for s in others:
        assert not (np.array_equal(base.field("ay"), s.field("ay")) and np.array_equal(base.field("drho"), s.field("drho")))
    again = Case.from_dict(small_column(momentum_form="rho-product", continuity_form="density-ratio", tensile=True,
                                        dt_rule="dualsphysics").to_dict())
    assert (again.solver.momentum_form, again.solver.continuity_form, again.solver.tensile, again.solver.dt_rule) == \
        ("rho-product", "density-ratio", True, "dualsphysics")


def test_kernel_option_reaches_the_library():
    from sphwall.cases import KERNELS

    lib = sphwall.lib
    assert KERNELS == ("cubic", "wendland") and KERNELS.index("wendland") == lib.SPH_KERNEL_WENDLAND
    assert lib.sph_kernel_name(len(KERNELS)) == sphwall.ffi.NULL
    with pytest.raises(ValueError, match="solver.kernel"):
        small_column(kernel="gaussian").validate()
    # the cubic written out is the default, bitwise; wendland differs from the first rate evaluation on
    base, cubic, wend = Simulation(small_column()), Simulation(small_column(kernel="cubic")), \
        Simulation(small_column(kernel="wendland"))
    for s in (base, cubic, wend):
        s.step(3)
    assert np.array_equal(base.field("ay"), cubic.field("ay"))
    assert not np.allclose(base.field("ay"), wend.field("ay"), rtol=1e-3)
    # a case file round trip keeps it
    again = Case.from_dict(small_column(kernel="wendland").to_dict())
    assert again.solver.kernel == "wendland"
