"""experiments/peers/ without a peer build: the SPHysics input it writes, the reader of
SPHysics' output (on files written here in its format), the series arithmetic, and the
libsph side on a few steps. With SPHYSICS2D_SRC set and gfortran on PATH, the generator
is built and run on the case too; without them that test skips."""
import json
import math
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # experiments/ is a package at the project root, not installed
    sys.path.insert(0, str(ROOT))

import sphwall  # noqa: E402
from experiments.peers import series  # noqa: E402
from experiments.peers import sphysics2d as sph  # noqa: E402
from experiments.peers.case import PeerCase  # noqa: E402

CASE = PeerCase()


def answers(text: str) -> list[str]:
    """The first token of each line: what Fortran's list-directed read takes from it."""
    return [line.split()[0] for line in text.splitlines()]


# ----------------------------------------------------------------------------
# the case and the input


def test_case_is_the_issue_case():
    assert CASE.particles == 5000 and (CASE.across, CASE.rows) == (50, 100)
    assert CASE.d0 == pytest.approx(0.001143)
    assert CASE.sound_speed == pytest.approx(10.59, abs=0.005)  # coef 10, h_SWL = H0
    assert CASE.h_over_d0 == pytest.approx(1.301, abs=5e-4)  # 0.92 sqrt(2)


@pytest.mark.parametrize("wall,ibc,extra", [("repulsive", "1", "0"), ("dynamic", "2", "1")])
def test_generator_input_answers_in_the_generators_order(wall, ibc, extra):
    a = answers(sph.generator_input(CASE, wall))
    # SPHYSICSgen_2D.f: restart, kernel, algorithm, ndt_Verlet, filter, ndt_Filter, kernel correction,
    # viscosity, alpha, vorticity, EoS, h_SWL, coef, IBC, visc_wall | ndt_DBC, geometry, lattice, box...
    assert a[:14] == ["0", "3", "2", "40", "1", "30", "0", "1", "0.1", "0", "1", f"{CASE.height:.10g}", "10", ibc]
    assert a[14] == extra
    assert a[15:17] == ["1", "1"]  # box, SC lattice
    lx, lz = (float(v) for v in a[17].split(","))
    assert lx == pytest.approx(CASE.tank_length + CASE.d0) and lz == pytest.approx(2 * CASE.height + CASE.d0)
    assert [float(v) for v in a[18].split(",")] == pytest.approx([CASE.d0, CASE.d0])
    assert a[21:27] == ["0", "0", "0", "0", "0", "2"]  # no wall, obstacle, wavemaker, gate, body; fill a box
    assert [float(v) for v in a[28].split(",")] == pytest.approx([CASE.d0, 50 * CASE.d0])
    assert [float(v) for v in a[29].split(",")] == pytest.approx([CASE.d0, 100 * CASE.d0])
    assert [float(v) for v in a[31].split(",")] == pytest.approx([CASE.until, CASE.out_every])
    assert a[36] == "0.92" and a[-2:] == ["1", "2"]  # h coefficient; gfortran, double precision
    assert len(a) == 40


def test_table2_case_asks_sphysics_for_laminar_sps_with_the_librarys_c_and_h():
    import sphwall

    from experiments.peers.case import CASES

    case = CASES["table2"]
    a = answers(sph.generator_input(case, "repulsive"))
    assert a[7:9] == ["3", "1e-06"]  # laminar + SPS, nu
    assert case.h_over_d0 == pytest.approx(sphwall.cases.library_defaults()["h_over_d0"])
    assert case.sound_speed == pytest.approx(10 * math.sqrt(2 * 9.81 * case.height))  # README: c = 10 sqrt(2 g H)
    assert float(a[36]) * math.sqrt(2) == pytest.approx(1.2, rel=1e-9)


def test_generator_input_refuses_what_sphysics_has_not():
    with pytest.raises(ValueError, match="particle walls"):
        sph.generator_input(CASE, "nondiscrete")
    with pytest.raises(ValueError, match="kernel 'quintic'"):
        sph.generator_input(PeerCase(kernel="quintic"), "dynamic")


def test_a_wendland_case_runs_wendland_on_both_sides():
    from experiments.peers import libsph_side

    case = PeerCase(kernel="wendland")
    assert answers(sph.generator_input(case, "dynamic"))[1] == "5"  # SPHysics' i_kernel: Wendland
    assert libsph_side.build(case, "dynamic").solver.kernel == "wendland"
    assert libsph_side.build(CASE, "dynamic").solver.kernel == "cubic"
    assert case.settings().startswith("wendland C2 kernel") and CASE.settings().startswith("cubic spline kernel")


def test_missing_source_tree_says_what_to_set(tmp_path, monkeypatch):
    monkeypatch.delenv(sph.ENV, raising=False)
    with pytest.raises(sph.PeerUnavailable, match=sph.ENV):
        sph.find_source(None)
    with pytest.raises(sph.PeerUnavailable, match="not a SPHysics 2D tree"):
        sph.find_source(tmp_path)


def test_missing_compiler_says_so(monkeypatch):
    monkeypatch.setenv("FC", "no-such-fortran-compiler")
    with pytest.raises(sph.PeerUnavailable, match="no-such-fortran-compiler"):
        sph.find_compiler()


@pytest.fixture(scope="module")
def generator(tmp_path_factory):
    """Their generator, built once from $SPHYSICS2D_SRC by its own makefile."""
    if not os.environ.get(sph.ENV) or shutil.which(os.environ.get("FC") or "gfortran") is None:
        pytest.skip(f"no SPHysics 2D tree ({sph.ENV}) or no gfortran")
    return sph.build_generator(sph.find_source(None), tmp_path_factory.mktemp("sphysics2d"), sph.find_compiler())


@pytest.mark.parametrize("wall", ["repulsive", "dynamic"])
def test_their_generator_lays_out_our_column(wall, generator, tmp_path):
    gen = generator
    case_dir = tmp_path / "run" / "case"
    case_dir.mkdir(parents=True)
    (tmp_path / "source" / "SPHYSICS2D").mkdir(parents=True)  # where precisionWrite writes
    import subprocess

    subprocess.run([str(gen)], cwd=case_dir, input=sph.generator_input(CASE, wall), text=True, check=True,
                   capture_output=True)
    ind = sph.read_indat(case_dir / "INDAT")
    a = sph.read_particles(case_dir / "IPART")
    fluid = a[ind["nb"]:]
    assert fluid.shape[0] == 5000
    i, k = np.rint(fluid[:, 0] / CASE.d0), np.rint(fluid[:, 1] / CASE.d0)
    assert (i.min(), i.max(), k.min(), k.max()) == (1, 50, 1, 100)  # one d0 from the boundary rows
    assert ind["h"] == pytest.approx(CASE.h_over_d0 * CASE.d0, rel=1e-6)
    assert math.sqrt(7 * ind["B"] / ind["rho0"]) == pytest.approx(CASE.sound_speed, rel=1e-6)


# ----------------------------------------------------------------------------
# reading SPHysics' output, written here in its format


def e16_8(v: float) -> str:
    """Fortran's e16.8 as gfortran writes it: 0.12345678E+01, the E dropped for 3-digit exponents."""
    mant, e = 0.0, 0
    if v != 0:
        e = math.floor(math.log10(abs(v))) + 1
        mant = v / 10.0 ** e
        if round(abs(mant), 8) >= 1.0:
            mant, e = mant / 10, e + 1
    exp = f"E{e:+03d}" if abs(e) < 100 else f"{e:+04d}"
    return f"{mant:.8f}{exp}".rjust(16)


def write_part(path: Path, a: np.ndarray) -> None:
    path.write_text("".join("".join(e16_8(v) for v in r) + "\n" for r in a))


def test_read_particles_takes_fortran_fields(tmp_path):
    a = np.array([[0.5, 1e-3, -2.5e-120, 3.0, 1000.25, -12.5, 1.3e-3]])
    write_part(tmp_path / "PART_0001", a)
    assert "-0.25000000-119" in (tmp_path / "PART_0001").read_text()
    got = sph.read_particles(tmp_path / "PART_0001")
    assert got == pytest.approx(a, rel=1e-8)


def fake_run(tmp_path: Path, case: PeerCase, lose_at: int | None = None) -> Path:
    """A SPHysics case folder as the solver leaves it, for a still column: boundary rows at
    z = 0 and x = 0 as the generator places them, the fluid from (dx, dz); two PART files
    (the fluid moved by +dx, then one particle sent to SPHysics' trash, 2 xmax, 0) and EPART."""
    d = case.d0
    xb = np.arange(0, 20) * d
    bound = np.column_stack([np.r_[xb, np.zeros(10)], np.r_[np.zeros(20), np.arange(1, 11) * d]])
    ii, kk = np.meshgrid(np.arange(1, 4), np.arange(1, 6), indexing="ij")
    fluid = np.column_stack([ii.ravel() * d, kk.ravel() * d])
    nb, nf = len(bound), len(fluid)
    B, rho0 = 16018.3291, 1000.0

    def table(fx, fz, u=0.0, rho=1001.0):
        a = np.zeros((nb + nf, 7))
        a[:nb, :2] = bound
        a[nb:, 0], a[nb:, 1] = fx, fz
        a[nb:, 2] = u
        a[:, 4] = rho0
        a[nb:, 4] = rho
        a[:, 6] = rho0 * d * d
        return a

    indat = [3, 2, 1, 1, 1, 0, 0, 0, 1, 1, case.height, B, 7.0, 10.0, 0.5, rho0, 0.1, 0.0, 0.9, 0.0, 0.2, d, 0.0,
             d, case.h_over_d0 * d, nb + nf, nb, nb, 1, 1e-5, case.until, case.out_every, 0, 1, 1, -1, 0, 0.2, 0, 0,
             0, 0, 0, 0, 40, 30, 0]
    (tmp_path / "INDAT").write_text("".join(f" {v}\n" for v in indat))
    write_part(tmp_path / "IPART", table(fluid[:, 0], fluid[:, 1], rho=rho0))
    write_part(tmp_path / "PART_0001", table(fluid[:, 0] + d, fluid[:, 1], u=0.5))
    x2 = fluid[:, 0] + 2 * d
    z2 = fluid[:, 1].copy()
    if lose_at is not None:
        x2[lose_at], z2[lose_at] = 2 * bound[:, 0].max(), 0.0
    write_part(tmp_path / "PART_0002", table(x2, z2, u=0.25))
    write_part(tmp_path / "EPART", table(x2, z2, u=0.25))
    (tmp_path / "DT").write_text(" time dt1 dt2 dt_new\n 0.0025 1 1 1\n 0.0050 1 1 1\n 0.0061 1 1 1\n")
    (tmp_path / "run.out").write_text("PART_0001\n In poute_2D, itime =          90\nPART_0002\n"
                                      " In poute_2D, itime =          180\n In poute_2D, itime =          220\n")
    return tmp_path


def test_read_series_in_our_frame(tmp_path):
    rows, info = sph.read_series(CASE, fake_run(tmp_path, CASE))
    d, W = CASE.d0, CASE.width
    assert [r["step"] for r in rows] == [0, 90, 180, 220]
    assert [r["t"] for r in rows] == pytest.approx([0, 0.0025, 0.005, 0.0061])
    # the fluid's last column at x = 3 dx is 2.5 d0 from our wall line: their frame less d0/2
    assert rows[0]["Z"] == pytest.approx(2.5 * d / W)
    assert rows[1]["Z"] == pytest.approx(3.5 * d / W)
    assert rows[0]["H_wall"] == pytest.approx(4.5 * d / CASE.height)  # band |x - d0| <= d0 holds column 1
    assert rows[1]["kinetic"] == pytest.approx(0.5 * 15 * 1000 * d * d * 0.25)
    assert rows[0]["potential"] == pytest.approx(1000 * d * d * 9.81 * 3 * sum(k - 0.5 for k in range(1, 6)) * d)
    assert info["fluid"] == 15 and info["box"]["box_xmin"] == pytest.approx(-0.5 * d)
    assert all(r["lost_box"] == 0 and r["lost_line"] == 0 for r in rows)


def test_read_series_counts_sphysics_losses(tmp_path):
    rows, _ = sph.read_series(CASE, fake_run(tmp_path, CASE, lose_at=0))
    assert [r["lost_box"] for r in rows] == [0, 0, 1, 1]
    assert [r["lost_line"] for r in rows] == [0, 0, 1, 1]
    assert rows[2]["fluid"] == 15 and rows[2]["Z"] == pytest.approx(4.5 * CASE.d0 / CASE.width)  # the lost one left out


# ----------------------------------------------------------------------------
# series arithmetic


def test_compressive_energies_are_the_integral_of_p_over_rho_squared():
    rho0, c0, B = 1000.0, 10.59, 16018.0
    rho = np.array([985.0, 1000.0, 1012.0])
    m = np.array([1.0, 2.0, 0.5])

    def integral(p, r):
        s = np.linspace(rho0, r, 20001)
        f = p(s) / s ** 2
        return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(s)))

    lin = sum(mi * integral(lambda s: c0 ** 2 * (s - rho0), r) for mi, r in zip(m, rho))
    tait = sum(mi * integral(lambda s: B * ((s / rho0) ** 7 - 1), r) for mi, r in zip(m, rho))
    assert series.linear_compressive(rho, m, rho0, c0) == pytest.approx(lin, rel=1e-6)
    assert series.tait_compressive(rho, m, rho0, B) == pytest.approx(tait, rel=1e-6)


def s_of(t, z, T_scale=1.0):
    t = np.asarray(t, dtype=float)
    return {"t": t, "T": t * T_scale, "Z": np.asarray(z, dtype=float), "total": np.ones_like(t)}


def test_rms_between_interpolates_ours_at_their_instants():
    ours = s_of([0, 1, 2, 3], [0, 1, 2, 3])
    theirs = s_of([0, 0.5, 1.5, 2.5, 4.0], [0, 0.4, 1.6, 2.5, 9.0])
    # at t = 0.5, 1.5, 2.5 (t = 4 is past ours): differences 0.1, -0.1, 0
    assert series.rms_between(ours, theirs) == pytest.approx(math.sqrt(0.02 / 3))
    assert series.rms_between(ours, theirs, t_max=1.0) == pytest.approx(0.1)


def test_rms_against_points_stops_at_the_run_and_at_T_max():
    s = s_of([0, 1, 2, 10], [1, 2, 3, 11])
    rms, n = series.rms_against_points(s, [0.5, 1.5, 6.0, 8.0], [1.5, 2.0, 7.0, 0.0], T_max=6.0)
    assert n == 3 and rms == pytest.approx(math.sqrt((0 + 0.25 + 0) / 3))


def test_energy_drift_and_first_loss():
    s = {"t": np.array([0.0, 1.0, 2.0]), "total": np.array([-2.0, -1.9, -2.1]), "lost_box": np.array([0, 0, 2])}
    assert series.energy_drift(s) == pytest.approx((5.0, -5.0))
    assert series.first_loss(s) == 2.0
    assert math.isnan(series.first_loss({"t": s["t"], "lost_box": np.zeros(3)}))


def test_series_file_round_trip(tmp_path):
    (tmp_path / "run").mkdir()
    rows, _ = sph.read_series(CASE, fake_run(tmp_path / "run", CASE))
    series.write(tmp_path / "s.csv", rows)
    back = series.read(tmp_path / "s.csv")
    assert back["Z"] == pytest.approx([r["Z"] for r in rows], rel=1e-9)
    assert list(back["step"]) == [r["step"] for r in rows]
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="not a peers series"):
        series.read(tmp_path / "bad.csv")


# ----------------------------------------------------------------------------
# the libsph side


def test_libsph_side_series_matches_the_librarys_own_diagnostics():
    from experiments.peers import libsph_side

    case = PeerCase(until=0.001, out_every=0.0005)
    rows, info = libsph_side.run(case, "dynamic", n_threads=1)
    assert info["status"] == "ok" and [r["t"] for r in rows][-1] >= 0.001 and len(rows) == 3
    sim = sphwall.Simulation(libsph_side.build(case, "dynamic"), n_threads=1)
    d = sim.diagnostics()
    assert rows[0]["kinetic"] == 0.0
    assert rows[0]["potential"] == pytest.approx(d.potential, rel=1e-12)
    assert rows[0]["compressive"] == pytest.approx(d.internal, rel=1e-9)
    assert rows[0]["Z"] == pytest.approx(sim.front() / CASE.width)
    assert rows[0]["gap_up"] == pytest.approx(0.5) and rows[0]["gap_up_max"] == pytest.approx(0.5)  # (i + 1/2) d0
    sim.advance(rows[-1]["t"] - 1e-15)
    assert sim.step_count == rows[-1]["step"]
    assert rows[-1]["total"] == pytest.approx(sim.diagnostics().total, rel=1e-9)
    assert json.dumps(info)  # the result is JSON as written


# ----------------------------------------------------------------------------
# the report keeps a peer's last figures


def test_report_keeps_the_last_figures_of_a_peer_not_run_again(tmp_path):
    from experiments.peers import Spec, report

    case = PeerCase(until=0.01)
    runs, out = tmp_path / "runs", tmp_path / "out"
    (tmp_path / "fake").mkdir()
    rows, _ = sph.read_series(case, fake_run(tmp_path / "fake", case))
    folder = runs / case.name / Spec("sphysics2d", "dynamic").name
    folder.mkdir(parents=True)
    series.write(folder / "series.csv", rows)
    result = {"name": "sphysics2d-dynamic", "case": case.key(), "date": "2026-01-01 00:00 UTC", "status": "ok",
              "steps": 220, "commit": "abc"}
    (folder / "result.json").write_text(json.dumps(result))
    got = report.gather(case, runs, out, ("sphysics2d",))
    assert got["sphysics2d-dynamic"]["kept"] is False
    shutil.rmtree(runs)  # the peer cannot be run now: its figures come from out/
    got = report.gather(case, runs, out, ("sphysics2d",))
    assert got["sphysics2d-dynamic"]["kept"] is True
    assert got["sphysics2d-dynamic"]["result"]["date"] == "2026-01-01 00:00 UTC"
    assert list(got["sphysics2d-dynamic"]["series"]["step"]) == [0, 90, 180, 220]
    # figures for another case are not passed off as this one's
    assert report.gather(PeerCase(until=0.02), runs, out, ("sphysics2d",)) == {}


@pytest.mark.skipif(shutil.which("gfortran") is None or shutil.which("make") is None, reason="no gfortran or make")
def test_a_tree_that_does_not_build_says_so(tmp_path, monkeypatch):
    monkeypatch.delenv("FC", raising=False)
    gen = tmp_path / "src" / "source" / "SPHYSICSgen2D"
    gen.mkdir(parents=True)
    (tmp_path / "src" / "source" / "SPHYSICS2D").mkdir()
    (tmp_path / "src" / "source" / "SPHYSICS2D" / "SPHYSICS_2D.f").write_text("")
    (gen / "SPHYSICSgen_2D.f").write_text("      program broken\n      this is not fortran\n      end\n")
    (gen / "SPHYSICSgen_gfortran.mak").write_text("SPHYSICSgen_2D: SPHYSICSgen_2D.o\n\t$(FC) -o $@ $<\n")
    src = sph.find_source(tmp_path / "src")
    with pytest.raises(sph.PeerUnavailable, match="the generator SPHYSICSgen_2D did not build"):
        sph.build_generator(src, tmp_path / "build", sph.find_compiler())


# ----------------------------------------------------------------------------
# libsph's variants: each its own run, its settings in its key


def test_variant_key_names_the_run_and_a_run_with_other_settings_is_not_taken_for_it(tmp_path):
    from experiments.peers import Spec, load, run, specs
    from experiments.peers.libsph_side import VARIANTS, build

    assert Spec("libsph", "dynamic").variant == "defaults"  # libsph without a variant is its defaults
    with pytest.raises(ValueError, match="known variants"):
        Spec("libsph", "dynamic", "as-ispysics")
    with pytest.raises(ValueError, match="only libsph has variants"):
        Spec("sphysics2d", "dynamic", "defaults")
    names = [s.name for s in specs(("sphysics2d", "libsph"), ("repulsive",))]
    assert names == ["sphysics2d-repulsive", "libsph-repulsive-defaults", "libsph-repulsive-tait-xsph",
                     "libsph-repulsive-as-sphysics", "libsph-repulsive-as-sphysics-dt"]
    assert "libsph-dynamic-as-sphysics-nofloor" in [s.name for s in specs(("libsph",), ("dynamic",))]
    # the settings reach the case the library runs
    rep = build(CASE, "repulsive", VARIANTS["as-sphysics"])
    assert (rep.solver.eos, rep.solver.xsph) == ("tait", 0.5)
    rep_params = sphwall.Simulation(rep, n_threads=1).wall_params
    assert rep_params["receding"] is True
    assert (rep_params["eps_z"], rep_params["scale"], rep_params["drag"]) == ("wall", "swl", "implicit")
    assert build(CASE, "dynamic", VARIANTS["as-sphysics-dt"]).resolved().solver.dt_rule == "sphysics"
    dyn = sphwall.Simulation(build(CASE, "dynamic", VARIANTS["as-sphysics-nofloor"]), n_threads=1)
    assert dyn.wall_params["rho_min"] == "none"
    assert VARIANTS["as-sphysics"].key("dynamic")["wall_params"] == {}  # receding is the repulsive wall's only
    # the crossing remedies reach the wall methods
    assert sphwall.Simulation(build(CASE, "adami", VARIANTS["safety"]), n_threads=1).wall_params["safety"] == 0.01
    ada = sphwall.Simulation(build(CASE, "adami", VARIANTS["as-pysph-safety"]), n_threads=1)
    assert ada.wall_params["safety"] == 0.01 and ada.case.solver.integrator == "predictor-corrector"
    mdbc = sphwall.Simulation(build(CASE, "mdbc", VARIANTS["as-dualsphysics-libsph-forms-rho0"]), n_threads=1)
    assert mdbc.wall_params["rho_min"] == "rho0" and mdbc.case.solver.integrator == "symplectic"
    # a finished run is found again under its own variant only
    case = PeerCase(until=0.0005, out_every=0.00025)
    spec = Spec("libsph", "dynamic", "as-sphysics")
    r = run(spec, case, tmp_path, log=lambda m: None)
    assert r["variant"] == VARIANTS["as-sphysics"].key("dynamic") and r["eos"] == "tait"
    assert load(spec, case, tmp_path) is not None
    stale = json.loads((tmp_path / case.name / spec.name / "result.json").read_text())
    stale["variant"]["solver"]["xsph"] = 0.25  # as if the variant's settings changed since the run
    (tmp_path / case.name / spec.name / "result.json").write_text(json.dumps(stale))
    assert load(spec, case, tmp_path) is None


def test_libsph_repulsive_series_counts_the_walls_potential():
    from experiments.peers import libsph_side

    case = PeerCase(until=0.001, out_every=0.0005)
    rows, info = libsph_side.run(case, "repulsive", n_threads=1)
    assert info["status"] == "ok" and len(rows) == 3
    sim = sphwall.Simulation(libsph_side.build(case, "repulsive"), n_threads=1)
    sim.advance(rows[-1]["t"] - 1e-15)
    d = sim.diagnostics()
    assert d.wall > 0.0  # the column presses on the floor: the wall holds energy
    assert rows[-1]["wall"] == pytest.approx(d.wall, rel=1e-9)
    assert rows[-1]["total"] == pytest.approx(d.total, rel=1e-9)  # total includes the wall's potential


# ----------------------------------------------------------------------------
# the PySPH side: its case, its output reader and its absence, without pysph

from experiments.peers import pysph_side  # noqa: E402

HAVE_PYSPH = __import__("importlib").util.find_spec("pysph") is not None


def test_pysph_settings_are_the_case_with_pysphs_own_step():
    s = pysph_side.settings(CASE, "adami")
    h = 0.92 * math.sqrt(2) * CASE.d0
    assert s["scheme"] == "AdamiHuAdamsScheme" and not s["hg_correction"]
    assert (s["c0"], s["h"], s["alpha"], s["gamma"], s["rho0"]) == pytest.approx((10.589, h, 0.1, 7.0, 1000.0),
                                                                                  rel=1e-4)
    assert s["dt"] == pytest.approx(0.125 * h / s["c0"]) and s["until"] == 0.3
    assert s["kernel"] == "CubicSpline" and s["integrator"] == "PECIntegrator" and s["xsph_eps"] == 0.5
    assert len(s["output_at_times"]) == 120 and s["output_at_times"][-1] == pytest.approx(0.3)
    d = pysph_side.settings(CASE, "dynamic")
    assert d["scheme"] == "WCSPHScheme" and d["hg_correction"]  # libsph's dynamic rho_min = rho0
    with pytest.raises(ValueError, match="walls dynamic, adami|walls adami, dynamic"):
        pysph_side.settings(CASE, "repulsive")
    from experiments.peers.case import CASES

    with pytest.raises(ValueError, match="SPS"):
        pysph_side.settings(CASES["table2"], "dynamic")


def test_pysph_specs_follow_the_walls_and_cases_each_side_has():
    from experiments.peers import specs
    from experiments.peers.case import CASES

    names = [s.name for s in specs(walls=("adami",), case=CASE)]
    assert names == ["pysph-adami", "libsph-adami-defaults", "libsph-adami-as-pysph",
                     "libsph-adami-as-pysph-nonnegative", "libsph-adami-nonnegative", "libsph-adami-safety",
                     "libsph-adami-as-pysph-safety"]  # SPHysics has no adami
    assert "pysph-dynamic" in [s.name for s in specs(walls=("dynamic",), case=CASE)]
    t2 = [s.name for s in specs(walls=("dynamic", "adami"), case=CASES["table2"])]
    assert not any("pysph" in n for n in t2)  # PySPH has no SPS: not run on table2, nor libsph's as-pysph


def test_pysph_case_is_libsphs_particles(tmp_path):
    from experiments.peers.libsph_side import VARIANTS, build

    pysph_side.write_case(CASE, "adami", tmp_path)
    a = np.load(tmp_path / "case.npz")
    sim = sphwall.Simulation(build(CASE, "adami", VARIANTS["as-pysph"]), n_threads=1)
    nf = sim.fluid_count
    assert a["fluid_x"].size == 5000 and a["solid_x"].size == sim.particle_count - nf
    assert np.array_equal(a["solid_x"], np.array(sim.x[nf:])) and np.array_equal(a["solid_y"], np.array(sim.y[nf:]))
    # wall_adami.c: rows from d0/2 behind the wall line to within 2h, here 3 rows (to 2.5 d0)
    assert a["solid_x"].min() == pytest.approx(-2.5 * CASE.d0) and a["solid_y"].min() == pytest.approx(-2.5 * CASE.d0)
    assert a["fluid_m"] == pytest.approx(1000.0 * CASE.d0 ** 2)
    # hydrostatic Tait: rho0 (1 + rho0 g (H0 - y) / B)^(1/7), B = c0^2 rho0 / 7, at the lowest particle
    B = CASE.sound_speed ** 2 * 1000.0 / 7
    k = int(np.argmin(a["fluid_y"]))
    assert a["fluid_rho"][k] == pytest.approx(1000.0 * (1 + 1000.0 * 9.81 * (CASE.height - a["fluid_y"][k]) / B)
                                              ** (1 / 7), rel=2e-4)
    s = json.loads((tmp_path / "settings.json").read_text())
    assert s == json.loads(json.dumps(pysph_side.settings(CASE, "adami")))


def write_pysph_output(path: Path, t: float, count: int, fluid: dict, solid: dict) -> None:
    """A PySPH output file as NumpyOutput (version 2) writes it: numpy's savez of pickled dicts."""
    def info(arrays):
        return {"arrays": arrays, "properties": {k: {"name": k, "type": "double"} for k in arrays}, "constants": {}}

    np.savez(path, version=2, particles={"fluid": info(fluid), "solid": info(solid)},
             solver_data={"t": t, "dt": 1e-5, "count": count})


def fake_pysph_run(folder: Path, case: PeerCase) -> None:
    """settings.json, case.npz and three outputs of a 3 x 5 block of fluid: at rest, then moved
    by +d0 with u = 0.5, then one particle pushed below the floor line (inside the wall's box)."""
    d = case.d0
    folder.mkdir(parents=True)
    s = pysph_side.settings(case, "dynamic")
    (folder / "settings.json").write_text(json.dumps(s))
    ii, kk = np.meshgrid(np.arange(3), np.arange(5), indexing="ij")
    fx, fy = (ii.ravel() + 0.5) * d, (kk.ravel() + 0.5) * d
    sx = np.r_[np.arange(-1, 20) * d, np.full(10, -1.0 * d)]
    sy = np.r_[np.full(21, -1.0 * d), np.arange(10) * d]
    m = np.full(fx.size, 1000.0 * d * d)
    np.savez(folder / "case.npz", fluid_x=fx, fluid_y=fy, fluid_m=m, fluid_rho=np.full(fx.size, 1000.0),
             solid_x=sx, solid_y=sy, solid_m=np.full(sx.size, 500.0 * d * d), solid_rho=np.full(sx.size, 1000.0))
    out = folder / "output"
    out.mkdir()
    solid = {"x": sx, "y": sy, "rho": np.full(sx.size, 1000.0), "m": np.full(sx.size, 0.5e3 * d * d)}
    z = np.zeros(fx.size)
    write_pysph_output(out / "column_00000.npz", 0.0, 0, dict(x=fx, y=fy, u=z, v=z, rho=z + 1000.0, m=m), solid)
    write_pysph_output(out / "column_00142.npz", 0.0025, 142,
                       dict(x=fx + d, y=fy, u=z + 0.5, v=z, rho=z + 1001.0, m=m), solid)
    y2 = fy.copy()
    y2[0] = -0.25 * d
    write_pysph_output(out / "column_00285.npz", 0.005, 285, dict(x=fx + d, y=y2, u=z, v=z, rho=z + 1000.0, m=m),
                       solid)
    (out / "column_summary.npz").write_bytes(b"not an output file")  # another npz: not read


def test_pysph_output_reader_takes_numpy_layout(tmp_path):
    fake_pysph_run(tmp_path / "run", CASE)
    solver, arrays = pysph_side.read_output(tmp_path / "run" / "output" / "column_00142.npz")
    assert solver == {"t": 0.0025, "dt": 1e-5, "count": 142}
    assert set(arrays) == {"fluid", "solid"} and arrays["fluid"]["u"] == pytest.approx(0.5)
    rows, info = pysph_side.read_series(CASE, tmp_path / "run")
    d, W = CASE.d0, CASE.width
    assert [r["step"] for r in rows] == [0, 142, 285] and [r["t"] for r in rows] == [0.0, 0.0025, 0.005]
    assert rows[0]["Z"] == pytest.approx(2.5 * d / W) and rows[1]["Z"] == pytest.approx(3.5 * d / W)
    assert rows[1]["kinetic"] == pytest.approx(0.5 * 15 * 1000 * d * d * 0.25)
    B = CASE.sound_speed ** 2 * 1000 / 7
    assert rows[1]["compressive"] == pytest.approx(series.tait_compressive(np.full(15, 1001.0), np.full(15, 1e3 * d * d),
                                                                           1000.0, B))
    assert rows[0]["compressive"] == 0.0
    # below the floor line but inside the wall particles' box: lost by libsph's test only
    assert [(r["lost_box"], r["lost_line"]) for r in rows] == [(0, 0), (0, 0), (0, 1)]
    assert info["fluid"] == 15 and info["box"]["box_ymin"] == pytest.approx(-d)


def test_pysph_output_reader_names_what_a_file_lacks(tmp_path):
    np.savez(tmp_path / "a.npz", x=np.zeros(3))
    with pytest.raises(ValueError, match="no `version`"):
        pysph_side.read_output(tmp_path / "a.npz")
    np.savez(tmp_path / "b.npz", version=2, particles={"fluid": {"arrays": {}}})
    with pytest.raises(ValueError, match="without `solver_data`"):
        pysph_side.read_output(tmp_path / "b.npz")
    np.savez(tmp_path / "c.npz", version=3, particles={}, solver_data={})
    with pytest.raises(ValueError, match="version 3"):
        pysph_side.read_output(tmp_path / "c.npz")
    (tmp_path / "empty" / "output").mkdir(parents=True)
    (tmp_path / "empty" / "settings.json").write_text(json.dumps(pysph_side.settings(CASE, "dynamic")))
    np.savez(tmp_path / "empty" / "case.npz", fluid_x=np.zeros(1), solid_x=np.zeros(1), solid_y=np.zeros(1))
    with pytest.raises(ValueError, match="no PySPH output files"):
        pysph_side.read_series(CASE, tmp_path / "empty")


def test_without_pysph_the_side_is_skipped_saying_how_to_install(tmp_path, monkeypatch):
    import importlib.util

    from experiments.peers import Spec, run

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pysph" else real(name, *a))
    with pytest.raises(sph.PeerUnavailable, match=r"pysph is not installed .*\.\[peers\]"):
        pysph_side.find_pysph()
    with pytest.raises(sph.PeerUnavailable, match="peers-extra"):
        run(Spec("pysph", "dynamic"), PeerCase(until=0.001), tmp_path, log=lambda m: None)
    assert not (tmp_path / "sphysics" / "pysph-dynamic" / "result.json").exists()


def test_harness_without_pysph_writes_the_report_saying_so(tmp_path, monkeypatch):
    import importlib.util

    from experiments.peers.__main__ import main

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pysph" else real(name, *a))
    monkeypatch.delenv(sph.ENV, raising=False)
    main(["--sides", "pysph", "--walls", "dynamic", "--cases", "sphysics", "--until", "0.001",
          "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "out")])
    text = (tmp_path / "out" / "README.md").read_text()
    assert "**PySPH**: the package pysph is not installed" in text and "No earlier figures of it are kept" in text


@pytest.mark.skipif(not HAVE_PYSPH, reason="pysph is not installed (the `peers` extra)")
def test_pysph_and_libsph_as_pysph_start_alike_on_the_adami_wall(tmp_path):
    """PySPH's Adami scheme and libsph's adami wall with PySPH's settings, 0.004 s from rest, on the
    same particles with the same fixed step: the column starts to fall the same way."""
    from experiments.peers import libsph_side

    case = PeerCase(until=0.004, out_every=0.002)
    timing = pysph_side.run_app(case, "adami", tmp_path / "pysph", log=lambda m: None)
    assert timing["returncode"] == 0
    theirs, _ = pysph_side.read_series(case, tmp_path / "pysph")
    ours, info = libsph_side.run(case, "adami", n_threads=1, variant=libsph_side.VARIANTS["as-pysph"])
    assert info["status"] == "ok" and [r["step"] for r in ours] == [r["step"] for r in theirs]
    assert ours[0]["potential"] == pytest.approx(theirs[0]["potential"], rel=1e-12)  # the same particles
    # measured: Z 0.99876 against 0.99902 (dZ = -2.6e-4 W0, the front moved 0.009 W0 from 0.99); bound 1e-3
    assert abs(ours[-1]["Z"] - theirs[-1]["Z"]) < 1e-3
    # measured: kinetic energy 0.009878 against 0.010170 J/m (-2.9 %: the schemes' pressure gradient and
    # wall density differ, pysph_side.DIFFERENCES); bound 6 %
    assert ours[-1]["kinetic"] == pytest.approx(theirs[-1]["kinetic"], rel=0.06)
    # the floor's push on the two bottom rows, away from the upstream wall and the front (5 to 40 d0):
    # their mean vertical velocity, which Eq. 27's hydrostatic term sets. measured: 1.6507e-3 against
    # 1.6583e-3 m/s (-0.46 %; without the hydrostatic term in wall_adami.c, 1.7011e-3: +2.6 %); bound 1.5 %
    sim = sphwall.Simulation(libsph_side.build(case, "adami", libsph_side.VARIANTS["as-pysph"]), n_threads=1)
    sim.advance(case.until)
    nf = sim.fluid_count
    x, y, vy = (np.array(a[:nf]) for a in (sim.x, sim.y, sim.vy))
    _, arrays = pysph_side.read_output(pysph_side.output_files(tmp_path / "pysph" / "output")[-1])
    f = arrays["fluid"]

    def floor_push(x, y, v):
        band = (y < 2 * case.d0) & (x > 5 * case.d0) & (x < 40 * case.d0)
        return float(np.mean(v[band]))

    assert floor_push(x, y, vy) == pytest.approx(floor_push(f["x"], f["y"], f["v"]), rel=0.015)


# DualSPHysics: the case written without GenCase, its binary format, its output

from experiments.peers import dualsphysics as dsph  # noqa: E402
from experiments.peers import jbinarydata as jbd  # noqa: E402


def _synthetic_item():
    root = jbd.Item("JPartDataBi4")
    root.set("Npiece", "uint", 1).set("CaseName", "text", "Case").set("Data2d", "bool", True)
    root.set("H", "double", 0.0014867).set("CaseNp", "ullong", 7).set("PeriMode", "int", -3)
    root.set("CasePosMin", "double3", (-0.5, 0.0, 1.25)).set("Scale", "float", 0.25)
    part = jbd.Item("PART_0003")
    part.set("TimeStep", "double", 0.0075).set("Step", "uint", 321)
    rng = np.random.default_rng(7)
    part.array("Idp", "uint", np.arange(7, dtype=np.uint32))
    part.array("Posd", "double3", rng.normal(size=(7, 3)))
    part.array("Vel", "float3", rng.normal(size=(7, 3)))
    part.array("Rhop", "float", 1000 + rng.normal(size=7))
    root.items.append(part)
    return root


def test_jbinarydata_round_trip(tmp_path):
    root = _synthetic_item()
    jbd.write(tmp_path / "a.bi4", root)
    back = jbd.read(tmp_path / "a.bi4", "JPartDataBi4")
    assert back.name == "JPartDataBi4" and [i.name for i in back.items] == ["PART_0003"]
    for k, (kind, v) in root.values.items():
        assert back.values[k][0] == kind
        assert back.values[k][1] == pytest.approx(v) if kind != "text" else back.values[k][1] == v
    part, got = root.items[0], back.items[0]
    assert got.value("Step") == 321 and got.value("TimeStep") == 0.0075
    for k, (kind, a) in part.arrays.items():
        assert got.arrays[k][0] == kind
        np.testing.assert_array_equal(got.get_array(k), a)  # bit for bit: float3 stays float32
    with pytest.raises(jbd.FormatError, match="file code 'JPartDataBi4', expected 'JPartOutBi4Save'"):
        jbd.read(tmp_path / "a.bi4", "JPartOutBi4Save")


def test_jbinarydata_layout_is_dualsphysics_own(tmp_path):
    """The bytes where JBinaryData.cpp puts them: MakeFileHead's 64-byte header, then InItem:
    the definition's size, "\\nITEM\\n", the name, hide flags, formats, counts, the values' size."""
    it = jbd.Item("JPartDataBi4").set("Npiece", "uint", 1)
    jbd.write(tmp_path / "b.bi4", it)
    b = (tmp_path / "b.bi4").read_bytes()
    assert b[:21] == b"#FileJBD JPartDataBi4" and b[21:58] == b" " * 37 and b[58:60] == b"\n\0"
    assert b[60:64] == b"\0\0\0\0"  # little-endian, 32-bit sizes
    u32 = lambda at: int.from_bytes(b[at:at + 4], "little")  # noqa: E731
    at = 64
    size_def = u32(at)
    assert u32(at + 4) == 6 and b[at + 8:at + 14] == b"\nITEM\n"
    assert u32(at + 14) == 12 and b[at + 18:at + 30] == b"JPartDataBi4"
    assert b[at + 30:at + 38] == b"\0" * 8  # hide, hidevalues
    end_def = at + 4 + size_def
    narrays, nitems, svalues = u32(end_def - 12), u32(end_def - 8), u32(end_def - 4)
    assert (narrays, nitems) == (0, 0)
    values = b[end_def:]
    assert len(values) == svalues and values[4:11] == b"\nVALUES" and int.from_bytes(values[11:15], "little") == 1
    # one value: name, type DatUint = 8, the number
    assert values[15:25] == (6).to_bytes(4, "little") + b"Npiece" and values[25:29] == (8).to_bytes(4, "little")
    assert int.from_bytes(values[29:33], "little") == 1 and len(values) == 33


def test_jbinarydata_refuses_what_it_cannot_read(tmp_path):
    (tmp_path / "x.bi4").write_bytes(b"not a JBinaryData file at all" * 3)
    with pytest.raises(jbd.FormatError, match="no '#FileJBD ' header"):
        jbd.read(tmp_path / "x.bi4")
    jbd.write(tmp_path / "t.bi4", _synthetic_item())
    (tmp_path / "t2.bi4").write_bytes((tmp_path / "t.bi4").read_bytes()[:200])
    with pytest.raises(jbd.FormatError, match="truncated"):
        jbd.read(tmp_path / "t2.bi4")
    with pytest.raises(ValueError, match="shape"):
        jbd.Item("x").array("Pos", "double3", np.zeros(5))


@pytest.fixture(scope="module")
def dsph_parts():
    return {w: dsph.particles(CASE, w) for w in dsph.WALLS}


def test_dualsphysics_xml_key_values(dsph_parts):
    import xml.etree.ElementTree as ET

    for wall, boundary in (("dynamic", "1"), ("mdbc", "2")):
        p = dsph_parts[wall]
        root = ET.fromstring(dsph.case_xml(CASE, wall, p))
        c = root.find("execution/constants")
        val = lambda k: float(c.find(k).get("value"))  # noqa: E731
        assert c.find("data2d").get("value") == "true" and float(c.find("gravity").get("z")) == -9.81
        assert val("dp") == pytest.approx(0.001143) and val("h") == pytest.approx(0.92 * math.sqrt(2) * 0.001143)
        assert val("gamma") == 7 and val("rhop0") == 1000
        assert math.sqrt(7 * val("b") / 1000) == pytest.approx(CASE.sound_speed)  # c0 = sqrt(gamma B / rho0)
        assert val("massfluid") == pytest.approx(1000 * 0.001143 ** 2) == val("massbound")
        prm = {e.get("key"): e.get("value") for e in root.find("execution/parameters")}
        assert prm["Kernel"] == "1" and prm["StepAlgorithm"] == "2" and prm["Boundary"] == boundary
        assert float(prm["Visco"]) == 0.1 and prm["ViscoTreatment"] == "1" and prm["DensityDT"] == "0"
        assert float(prm["TimeMax"]) == CASE.until and float(prm["TimeOut"]) == CASE.out_every
        assert (prm.get("SlipMode") == "1") == (wall == "mdbc")
        parts = root.find("execution/particles")
        assert int(parts.get("np")) == p.n and int(parts.get("nb")) == int(parts.get("nbf")) == p.nbound
        assert int(parts.find("fluid").get("count")) == 5000 and int(parts.find("fluid").get("begin")) == p.nbound


def test_dualsphysics_particles_are_gencases_layout(dsph_parts):
    d = CASE.d0
    p = dsph_parts["mdbc"]
    fluid, bound = p.pos[p.nbound:], p.pos[:p.nbound]
    assert fluid.shape[0] == 5000 and np.all(p.pos[:, 1] == 0)
    assert fluid[:, 0].min() == pytest.approx(0.5 * d) and fluid[:, 2].min() == pytest.approx(0.5 * d)
    # boundary rows d0 apart from d0/2 behind the wall lines, enough of them for the kernel's 2h
    floor_rows = np.unique(np.round(bound[bound[:, 2] < 0, 2] / d, 6))
    assert floor_rows.max() == -0.5 and np.all(np.diff(floor_rows) == pytest.approx(1.0))
    assert -floor_rows.min() + 0.5 >= 2 * CASE.h_over_d0
    # normals: to the boundary limit; the floor's first row d0/2 straight up; a corner one at the corner
    n = p.normals
    first = np.isclose(bound[:, 2], -0.5 * d) & (bound[:, 0] > 0) & (bound[:, 0] < CASE.tank_length)
    np.testing.assert_allclose(n[first], np.tile([0.0, 0.0, 0.5 * d], (first.sum(), 1)), atol=1e-12)
    corner = np.isclose(bound[:, 0], -0.5 * d) & np.isclose(bound[:, 2], -0.5 * d)
    np.testing.assert_allclose(n[corner], [[0.5 * d, 0.0, 0.5 * d]], atol=1e-12)
    assert np.all(np.linalg.norm(n, axis=1) > 0)  # none null (JSph::ConfigBoundNormals warns of those)
    # the initial density: hydrostatic Tait in the fluid, rho0 in the wall
    assert np.all(p.rho[:p.nbound] == 1000.0) and p.rho[p.nbound:].max() > 1000.0
    assert dsph_parts["dynamic"].normals is None


def test_dualsphysics_case_bi4_holds_what_jpartsload4_reads(tmp_path, dsph_parts):
    p = dsph_parts["mdbc"]
    jbd.write(tmp_path / "Case.bi4", dsph.case_bi4(CASE, p, "Case"))
    root = jbd.read(tmp_path / "Case.bi4", "JPartDataBi4")
    for k in ("Piece", "Npiece", "Data2d", "Data2dPosY", "CaseNp", "CaseNfixed", "CaseNmoving", "CaseNfloat",
              "CaseNfluid", "CasePosMin", "CasePosMax", "MapPosMin", "MapPosMax", "PeriMode", "H", "Dp"):
        assert k in root.values, k
    assert root.value("CaseNp") == p.n and root.value("CaseNfluid") == 5000
    part = root.item("PART_0000")
    assert part.value("Npok") == p.n
    np.testing.assert_array_equal(part.get_array("Idp"), np.arange(p.n))
    np.testing.assert_array_equal(part.get_array("Posd"), p.pos)
    assert part.get_array("BoundNor").shape == (p.nbound, 3)


def _fake_output(folder: Path, case, p, nout_last: int):
    """Part files as JSph::SavePartData writes them: the particles still in the domain."""
    data = folder / "out" / "data"
    data.mkdir(parents=True)
    for k, t in enumerate((0.0, case.out_every)):
        root = dsph.case_bi4(case, p, "Case")
        part = root.items[0]
        keep = np.arange(p.n - (nout_last if k else 0))
        part.name = f"PART_{k:04d}"
        part.set("TimeStep", "double", t).set("Step", "uint", 10 * k).set("Nout", "uint", nout_last if k else 0)
        part.set("Npok", "uint", keep.size)
        part.arrays = {}
        part.array("Idp", "uint", keep).array("Posd", "double3", p.pos[keep]).array("Vel", "float3", p.vel[keep])
        part.array("Rhop", "float", p.rho[keep])
        jbd.write(data / f"Part_{k:04d}.bi4", root)


def test_dualsphysics_read_series_counts_excluded_particles(tmp_path, dsph_parts):
    p = dsph_parts["dynamic"]
    _fake_output(tmp_path, CASE, p, nout_last=3)
    rows, info = dsph.read_series(CASE, tmp_path)
    assert [r["step"] for r in rows] == [0, 10] and rows[1]["t"] == pytest.approx(CASE.out_every)
    assert rows[0]["lost_box"] == 0 and rows[1]["lost_box"] == 3 and rows[1]["lost_line"] == 3
    assert info["excluded"] == 3 and info["fluid"] == 5000
    assert rows[0]["Z"] == pytest.approx(1.0 - 0.5 / 50) and rows[0]["kinetic"] == 0.0
    assert rows[0]["compressive"] > 0  # Tait's e(rho) of the hydrostatic column


def test_dualsphysics_status_without_a_tree(tmp_path, monkeypatch):
    monkeypatch.delenv("DUALSPHYSICS_SRC", raising=False)
    assert "DUALSPHYSICS_SRC" in dsph.status() and "no source tree" in dsph.status()
    assert "is not a DualSPHysics tree" in dsph.status(tmp_path)
    with pytest.raises(sph.PeerUnavailable, match="Makefile_cpu"):
        dsph.check(tmp_path)


def test_dualsphysics_make_command_disables_the_missing_libraries():
    cmd = dsph.make_command("g++", Path("/tmp/bin"), 2)
    assert cmd[:3] == ["make", "-f", "Makefile_cpu"]
    assert {"COMPILE_CHRONO=NO", "COMPILE_WAVEGEN=NO", "COMPILE_MOORDYNPLUS=NO", "EXECS_DIRECTORY=/tmp/bin"} <= set(cmd)


@pytest.mark.skipif(not os.environ.get("DUALSPHYSICS_SRC") or shutil.which("g++") is None,
                    reason="needs DUALSPHYSICS_SRC (a DualSPHysics tree) and g++")
def test_dualsphysics_runs_the_hand_written_case(tmp_path):
    import dataclasses

    case = dataclasses.replace(CASE, until=0.005)
    src = dsph.find_source()
    rows, info = dsph.run(case, "mdbc", src, Path(os.environ.get("SPHWALL_PEERS_BUILD", ROOT / "build" / "peers")))
    assert info["status"] == "ok", info
    # its last Part is written at the first step past TimeMax (measured: t = 0.0050207 s, one dt past)
    assert rows[-1]["t"] == pytest.approx(0.005, abs=5e-5) and info["excluded"] == 0
    assert rows[-1]["Z"] > rows[0]["Z"]  # the column has started to spread


from experiments.peers import still_tank_3d as st3  # noqa: E402


def test_the_3d_still_tank_case_for_dualsphysics(tmp_path):
    # libsph's fluid and GenCase's solid, 3 nodes deep on the fluid's lattice, in a 3D case;
    # its hydrostatic start scores p_rms ~ 0 read back as the solver's own Part file would be
    info = st3.write_case(tmp_path, 0.1, 3)
    assert info["fluid"] == 28 * 14 * 14 and info["boundary"] == 34 * 20 * 24 - 28 * 14 * 21
    xml = (tmp_path / "Case.xml").read_text()
    assert '<data2d value="false" />' in xml and "data2dposy" not in xml and '"DensityDT" value="3"' in xml
    root = jbd.read(tmp_path / "Case.bi4", "JPartDataBi4")
    assert root.value("Data2d") == 0 and root.value("CaseNfluid") == info["fluid"]
    pos = root.item("PART_0000").get_array("Posd")
    solid = pos[:info["boundary"]] / info["d0"]
    assert np.allclose(solid - np.floor(solid), 0.5) and solid[:, 2].min() == pytest.approx(-2.5)
    inside = (solid[:, 0] > 0) & (solid[:, 0] < 28) & (solid[:, 1] > 0) & (solid[:, 1] < 14) & (solid[:, 2] > 0)
    assert not inside.any()
    data = tmp_path / "out" / "data"
    data.mkdir(parents=True)
    shutil.copy(tmp_path / "Case.bi4", data / "Part_0000.bi4")
    (row,) = st3.read_scores(tmp_path, info)
    assert row["fluid"] == info["fluid"] and row["p_rms"] < 1e-4  # Rhop is float32
