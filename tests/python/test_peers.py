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
                     "libsph-repulsive-as-sphysics", "libsph-repulsive-as-sphysics-cfl0.17"]
    assert "libsph-dynamic-as-sphysics-nofloor" in [s.name for s in specs(("libsph",), ("dynamic",))]
    # the settings reach the case the library runs
    rep = build(CASE, "repulsive", VARIANTS["as-sphysics"])
    assert (rep.solver.eos, rep.solver.xsph) == ("tait", 0.5)
    assert sphwall.Simulation(rep, n_threads=1).wall_params["receding"] is True
    dyn = sphwall.Simulation(build(CASE, "dynamic", VARIANTS["as-sphysics-nofloor"]), n_threads=1)
    assert dyn.wall_params["rho_min"] == "none"
    assert VARIANTS["as-sphysics"].key("dynamic")["wall_params"] == {}  # receding is the repulsive wall's only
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
