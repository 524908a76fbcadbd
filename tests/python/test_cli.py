"""The sphwall command, end to end on tiny cases."""
import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sphwall
from sphwall.checkpoint import read_checkpoint
from sphwall.cli import main
from sphwall.runner import SERIES_COLUMNS
from sphwall.vtk import read_pvd, read_vtp

from conftest import W0

# 10 x 20 particles, a short tank, one thread; a run stops after --max-steps.
TINY = ["martin-moyce", "--n2", "2", "--np", "200", "--tank-length", str(4 * W0), "--threads", "1",
        "--until", "1.0", "--quiet"]


def _series(out: Path) -> list[dict]:
    with open(out / "series.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_help_documents_the_commands(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for word in ("methods", "run", "resume", "case"):
        assert word in text
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = capsys.readouterr().out
    for flag in ("--n2", "--np", "--d0", "--width", "--height", "--tank-length", "--wall", "--b", "--until",
                 "--threads", "--every", "--checkpoint-every", "series.csv", "particles.pvd"):
        assert flag in text, flag


def test_methods_lists_the_library_methods(capsys):
    assert main(["methods"]) == 0
    lines = capsys.readouterr().out.splitlines()
    methods = sphwall.wall_methods()
    assert len(lines) == len(methods)
    for line, m in zip(lines, methods):
        assert line.split()[0] == m.name and line.endswith(m.doc)


def test_the_console_script_runs():
    # the installed entry point, or the module when running from a bare checkout
    exe = Path(sys.executable).with_name("sphwall")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "sphwall"]
    r = subprocess.run(cmd + ["methods"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.startswith("nondiscrete")


def test_run_writes_series_and_snapshots(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", *TINY, "--max-steps", "100", "--every", "25", "--snapshot-every", "50", "--out", str(out)]) == 0
    rows = _series(out)
    assert list(rows[0]) == list(SERIES_COLUMNS)
    assert [int(r["step"]) for r in rows] == [0, 25, 50, 75, 100]
    t = [float(r["t"]) for r in rows]
    assert t[0] == 0 and all(b > a for a, b in zip(t, t[1:]))
    first = rows[0]
    assert float(first["front"]) == pytest.approx(W0 - W0 / 20)  # last lattice column at W0 - d0/2
    assert float(first["height"]) == pytest.approx(2 * W0 - W0 / 20)
    assert float(first["kinetic"]) == 0 and float(rows[-1]["kinetic"]) > 0
    assert len({r["mass"] for r in rows}) == 1

    entries = read_pvd(out / "particles.pvd")
    assert [Path(f).name for _, f in entries] == [f"step_{s:09d}.vtp" for s in (0, 50, 100)]
    assert [tm for tm, _ in entries] == [t[0], t[2], t[4]]
    last = read_vtp(out / entries[-1][1])
    n = len(last["points"])
    assert n >= 200 and last["time"] == t[4]
    assert set(last["point_data"]) >= {"velocity", "pressure", "density"}
    assert last["point_data"]["velocity"].shape == (n, 3)
    assert last["point_data"]["fluid"].sum() == 200
    assert np.isfinite(last["points"]).all() and (last["points"][:, 2] == 0).all()
    # the case as run, complete, reloads and describes the same particles
    case = sphwall.Case.load(out / "case.toml")
    assert case.fluid_count() == 200 and case.solver.n_threads == 1 and case.solver.cfl is not None
    assert "100 steps" in capsys.readouterr().out


def test_run_a_case_file_with_overrides(tmp_path):
    path = tmp_path / "c.toml"
    assert main(["case", *TINY[:-1], "-o", str(path)]) == 0
    case = sphwall.Case.load(path)
    assert case.fluid_count() == 200
    out = tmp_path / "run"
    rc = main(["run", str(path), "--quiet", "--b", "0.02", "--a", "0.02", "--set", "solver.cfl=0.1",
               "--set", "run.every=10", "--set", "solver.nondiscrete.eps=0.2", "--max-steps", "20", "--out", str(out)])
    assert rc == 0
    ran = sphwall.Case.load(out / "case.toml")
    assert all(w.roughness == 0.02 for w in ran.walls)
    assert ran.solver.eddy_a == 0.02 and ran.solver.cfl == 0.1 and ran.run.every == 10
    assert ran.solver.wall_params["nondiscrete"] == {"eps": 0.2, "pressure": "joukowsky", "renormalise": True,
                                                   "laminar_shear": False, "friction": "eq14", "ks": 1.5e-6,
                                                   "kappa": 0.41, "log_b": 5.2, "rough_b": 8.5,
                                                   "profile": "two-layer", "safety": 0.0}
    assert [int(r["step"]) for r in _series(out)] == [0, 10, 20]
    # --kernel, and --set solver.kernel as any field
    for flags in (["--kernel", "wendland"], ["--set", "solver.kernel=wendland"]):
        out_k = tmp_path / ("k" + flags[0])
        assert main(["run", str(path), "--quiet", *flags, "--max-steps", "2", "--out", str(out_k)]) == 0
        assert sphwall.Case.load(out_k / "case.toml").solver.kernel == "wendland"


def test_bad_input_is_a_message_and_status_1(tmp_path, capsys):
    assert main(["run", *TINY, "--np", "201", "--out", str(tmp_path / "x")]) == 1
    err = capsys.readouterr().err
    assert "np = 201" in err and "Traceback" not in err
    path = tmp_path / "c.toml"
    path.write_text("d0 = 0.01\n[solver]\ncfl = -1\n")
    assert main(["run", str(path), "--out", str(tmp_path / "y")]) == 1
    assert "solver.cfl" in capsys.readouterr().err
    assert main(["run", *TINY, "--set", "solver.kernel=quintic", "--out", str(tmp_path / "z")]) == 1
    assert "solver.kernel" in capsys.readouterr().err
    assert main(["run", str(path), "--np", "100", "--out", str(tmp_path / "y")]) == 1
    assert "--np applies to 'martin-moyce' only" in capsys.readouterr().err


def test_a_blowup_ends_the_run_with_status_2(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["run", *TINY, "--set", "solver.dt_fixed=0.001", "--every", "1000", "--out", str(out)])
    assert rc == 2
    assert "run failed" in capsys.readouterr().err
    rows = _series(out)
    assert int(rows[0]["step"]) == 0 and int(rows[-1]["step"]) > 0  # the failed state is written
    assert len(read_pvd(out / "particles.pvd")) == 2


def test_resume_equals_an_uninterrupted_run(tmp_path):
    common = [*TINY, "--every", "10", "--snapshot-every", "30", "--checkpoint-every", "20"]
    whole, part = tmp_path / "whole", tmp_path / "part"
    assert main(["run", *common, "--max-steps", "90", "--out", str(whole)]) == 0
    # the same run stopped at step 40, then resumed into its own folder
    assert main(["run", *common, "--max-steps", "40", "--out", str(part)]) == 0
    assert main(["resume", str(part / "checkpoint.npz"), "--max-steps", "90", "--quiet", "--out", str(part)]) == 0
    a, _ = read_checkpoint(whole / "checkpoint.npz")
    b, _ = read_checkpoint(part / "checkpoint.npz")
    assert a.step_count == b.step_count == 90
    assert bytes(a.save_state()) == bytes(b.save_state())
    # the written output is the same too, row for row and snapshot for snapshot
    assert (whole / "series.csv").read_text() == (part / "series.csv").read_text()
    assert read_pvd(whole / "particles.pvd") == read_pvd(part / "particles.pvd")
    for _, f in read_pvd(whole / "particles.pvd"):
        assert (whole / f).read_bytes() == (part / f).read_bytes()


def test_resume_into_another_folder(tmp_path):
    part, other = tmp_path / "part", tmp_path / "other"
    args = [*TINY, "--every", "10", "--checkpoint-every", "20"]
    assert main(["run", *args, "--max-steps", "40", "--out", str(part)]) == 0
    assert main(["resume", str(part / "checkpoint.npz"), "--max-steps", "60", "--quiet", "--out", str(other)]) == 0
    assert [int(r["step"]) for r in _series(other)] == [40, 50, 60]
    entries = read_pvd(other / "particles.pvd")
    assert entries and all((other / f).exists() for _, f in entries)
    assert (part / "checkpoint.npz").exists()  # the checkpoint resumed from is left alone
