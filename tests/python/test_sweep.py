"""The sweep runner (sphwall.sweep) and the calibration of Figs. 8-10 on it
(experiments/calibration.py): keys, the store, skipping what is stored, a
killed sweep resumed without redoing finished runs, a Dask cluster giving the
same results as local processes, the golden-section search, the front error."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # experiments/ is a package at the project root, not installed
    sys.path.insert(0, str(ROOT))

from experiments import calibration as cal  # noqa: E402
from experiments import martin_moyce as mm  # noqa: E402
from experiments.reference import points, sources  # noqa: E402
from sphwall.sweep import (ResultStore, SweepError, grid, plan_threads, point_key, run_sweep,  # noqa: E402
                           task_name)

# Coarse collapses: 6 to 20 particles across, to T = 2 in a 6 W0 tank: well under a second each.
T_END = 2.0
TANK = 6.0 * mm.W0


def coarse(np_: int, b: float = 0.01, n2: int = 1) -> dict:
    return cal.collapse_params(n2, np_, b, T_END, TANK)


def test_grid_is_the_product_and_keys_hash_every_parameter():
    pts = grid(np=[100, 400], b=[0.01, 0.03, 0.1])
    assert len(pts) == 6 and pts[0] == {"np": 100, "b": 0.01} and pts[-1] == {"np": 400, "b": 0.1}
    k = point_key("t", {"np": 100, "b": 0.01}, "1.0")
    assert k == point_key("t", {"b": 0.01, "np": 100}, "1.0")  # the order of the keys does not matter
    assert k != point_key("t", {"np": 100, "b": 0.0100001}, "1.0")
    assert k != point_key("t", {"np": 100, "b": 0.01}, "1.1")  # nor does the library version
    assert k != point_key("u", {"np": 100, "b": 0.01}, "1.0")
    with pytest.raises(ValueError, match="must be a list"):
        grid(np=100)
    with pytest.raises(ValueError, match="JSON"):
        point_key("t", {"b": math.nan})


def test_a_task_is_named_after_its_module_also_when_that_runs_as_main(tmp_path):
    (tmp_path / "pkgx").mkdir()
    (tmp_path / "pkgx" / "__init__.py").write_text("")
    (tmp_path / "pkgx" / "mod.py").write_text(
        "def task(params, n_threads, workdir):\n    return {}\n"
        "if __name__ == '__main__':\n    from sphwall.sweep import task_name\n    print(task_name(task))\n")
    out = subprocess.run([sys.executable, "-m", "pkgx.mod"], cwd=tmp_path, capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "pkgx.mod.task"  # not __main__.task: the keys must not depend on how it is run


def test_threads_fill_the_cores_without_oversubscribing():
    assert plan_threads(todo=10, cores=8, jobs=None, threads=None) == (8, 1)
    assert plan_threads(todo=2, cores=8, jobs=None, threads=None) == (2, 4)  # few runs: more threads each
    assert plan_threads(todo=10, cores=8, jobs=None, threads=2) == (4, 2)
    assert plan_threads(todo=10, cores=8, jobs=3, threads=None) == (3, 2)
    with pytest.raises(ValueError, match="jobs"):
        plan_threads(todo=1, cores=2, jobs=0, threads=None)


def test_a_sweep_stores_each_run_and_skips_the_stored_ones(tmp_path):
    pts = [coarse(36), coarse(100), coarse(100, b=0.03)]
    with ResultStore(tmp_path / "s.sqlite") as store:
        first = run_sweep(cal.collapse, pts, store, jobs=2, progress=False)
        assert (first.ran, first.skipped, len(store)) == (3, 0, 3)
        again = run_sweep(cal.collapse, pts + [coarse(36, b=0.1)], store, jobs=2, progress=False)
        assert (again.ran, again.skipped, len(store)) == (1, 3, 4)
        row = store.get(point_key(cal.collapse, coarse(100)))
        assert row["status"] == "finished" and row["result"]["T_last"] >= T_END
        assert row["params"] == coarse(100)
        frame = store.frame()
        assert set(frame["np"]) == {36, 100} and frame["session"].nunique() == 2
    assert not any((tmp_path / "s.sqlite.work").glob("*/checkpoint.npz"))  # workdirs go once stored


def test_a_run_that_raises_is_recorded_and_retried(tmp_path):
    bad = coarse(36)
    bad["np"] = -4
    with ResultStore(tmp_path / "s.sqlite") as store:
        with pytest.raises(SweepError, match="np") as e:
            run_sweep(cal.collapse, [coarse(36), bad], store, jobs=1, progress=False)
        assert len(e.value.failures) == 1 and len(store) == 1  # the good run is stored
        assert "np" in store.errors()[0]["error"]
        with pytest.raises(SweepError):  # not stored, so tried again
            run_sweep(cal.collapse, [bad], store, jobs=1, progress=False)
        assert len(store.errors()) == 2


KILLED_SWEEP = textwrap.dedent("""
    import sys
    sys.path.insert(0, {root!r})
    from experiments import calibration as cal
    from sphwall.sweep import ResultStore, run_sweep
    if __name__ == "__main__":
        pts = [cal.collapse_params(1, 400, b, 4.0, {tank!r}) for b in {bs!r}]
        with ResultStore({store!r}) as store:
            run_sweep(cal.collapse, pts, store, jobs=1, progress=False)
""")


def test_a_killed_sweep_resumes_without_redoing_finished_runs(tmp_path):
    bs = [0.002, 0.004, 0.008, 0.016, 0.032, 0.064, 0.128, 0.256]
    path = tmp_path / "s.sqlite"
    script = tmp_path / "sweep.py"
    script.write_text(KILLED_SWEEP.format(root=str(ROOT), tank=TANK, bs=bs, store=str(path)))
    proc = subprocess.Popen([sys.executable, str(script)], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if path.exists():
                with ResultStore(path) as s:
                    if len(s) >= 2:
                        break
            time.sleep(0.05)
        assert proc.poll() is None, f"the sweep ended before it was killed: {proc.stderr.read().decode()}"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker, mid-run
        proc.wait()
    with ResultStore(path) as store:
        before = {r["key"]: (r["session"], r["finished"]) for r in store.rows()}
        assert 2 <= len(before) < len(bs)
        pts = [cal.collapse_params(1, 400, b, 4.0, TANK) for b in bs]
        summary = run_sweep(cal.collapse, pts, store, jobs=2, progress=False)
        assert summary.skipped == len(before) and summary.ran == len(bs) - len(before)
        after = {r["key"]: (r["session"], r["finished"]) for r in store.rows()}
        assert len(after) == len(bs)
        assert all(after[k] == v for k, v in before.items())  # the finished runs were not redone
        assert {after[k][0] for k in after if k not in before} == {summary.session}


def test_a_run_resumes_from_its_checkpoint_bitwise(tmp_path, monkeypatch):
    monkeypatch.setattr(cal, "CHECKPOINT_EVERY", 200)
    p = coarse(100)
    whole = cal.collapse(p, 1, str(tmp_path))  # leaves its last checkpoint in the workdir
    assert (tmp_path / "checkpoint.npz").exists()
    resumed = cal.collapse(p, 2, str(tmp_path))  # goes on from it, on two threads
    assert resumed["series"] == whole["series"] and resumed["steps"] == whole["steps"]
    assert resumed["series"]["step"][0] == 0  # the rows before the checkpoint came back from it


def test_a_dask_cluster_gives_the_local_results(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    pts = [coarse(36), coarse(100), coarse(100, b=0.05)]
    with ResultStore(tmp_path / "local.sqlite") as local:
        run_sweep(cal.collapse, pts, local, jobs=2, progress=False)
        want = {r["key"]: r["result"]["series"] for r in local.rows()}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster:
        with ResultStore(tmp_path / "dask.sqlite") as store:
            summary = run_sweep(cal.collapse, pts, store, scheduler=cluster.scheduler_address, progress=False)
            assert summary.ran == 3
            got = {r["key"]: r["result"]["series"] for r in store.rows()}
            workers = {r["worker"] for r in store.rows()}
    assert got == want  # bitwise: the same runs wherever they ran
    assert not any(w.endswith(f":{os.getpid()}") for w in workers)


# ----------------------------------------------------------------------------
# the search and the error it minimises


def _search(f) -> cal.SearchResult:
    """Drive a golden_search with f(b) as the runs' errors."""
    search = cal.golden_search()
    want = next(search)
    try:
        while True:
            want = search.send({b: f(b) for b in want})
    except StopIteration as done:
        return done.value


def test_golden_search_finds_the_minimum_of_a_known_function():
    target = math.log10(0.0213)
    calls = []

    def f(b):
        calls.append(b)
        return (math.log10(b) - target) ** 2 + 0.5

    res = _search(f)
    assert res.edge == "" and res.b_lo < 0.0213 < res.b_hi
    assert math.log10(res.b_hi / res.b_lo) <= cal.BRACKET_TOL
    assert abs(math.log10(res.b_best) - target) < 0.005  # a parabola's vertex is exact on a parabola
    assert res.evaluations == len(set(calls)) <= 9


def test_golden_search_moves_its_bracket_and_stops_at_the_edge():
    run = _search
    low = run(lambda b: abs(math.log10(b) + 3.3))  # the minimum at b = 5e-4: two decades below the start
    assert low.edge == "" and low.b_lo < 5.0e-4 < low.b_hi
    assert run(lambda b: b).edge == "low"  # no minimum inside 1e-4 <= b <= 1
    assert run(lambda b: -b).edge == "high"
    assert run(lambda b: math.inf).edge == "every run blew up"


def _fake_result(T, Z, status="finished", end="T_end"):
    return {"series": {"T": list(T), "Z": list(Z)}, "status": status, "end": end}


def test_front_error_against_the_measured_points():
    ref = points(next(s for s in sources(1, "front") if s.id == cal.FIT_SOURCE[1]))
    T = numpy.concatenate([[0.0], ref["T"].to_numpy(), [10.0]])
    Z = numpy.concatenate([[1.0], ref["value"].to_numpy(), [ref["value"].iloc[-1]]])
    exact = cal.front_error(_fake_result(T, Z), 1)
    assert exact.rms == pytest.approx(0.0, abs=1e-12) and exact.n == len(ref) and not exact.bound
    ahead = cal.front_error(_fake_result(T, Z + 0.5), 1)
    assert ahead.rms == pytest.approx(0.5) and ahead.mean == pytest.approx(0.5)
    cut = len(ref) // 2
    blew_up = cal.front_error(_fake_result(T[:cut], Z[:cut], "failed", "blow-up"), 1)
    assert math.isinf(blew_up.rms)
    short = cal.front_error(_fake_result(T[:cut], Z[:cut]), 1)  # T_end before the last point
    assert short.rms == pytest.approx(0.0, abs=1e-12) and short.n == cut - 1
    wall = cal.front_error(_fake_result(T[:cut], Z[:cut], end="wall"), 1, z_stop=20.0)
    assert wall.bound and wall.n == len(ref)
    missing = ref["value"].to_numpy()[cut - 1:]
    assert wall.rms == pytest.approx(math.sqrt(((20.0 - missing) ** 2).sum() / len(ref)))


def test_the_particle_count_is_put_on_the_lattice():
    assert [cal.lattice_np(1, n) for n in (2500, 5000, 10000, 40000)] == [2500, 5041, 10000, 40000]
    assert [cal.lattice_np(2, n) for n in (2500, 5000, 20000)] == [2450, 5000, 20000]


def test_calibration_and_its_report_on_a_coarse_grid(tmp_path):
    from experiments import calibration_report as cr

    g = {"fig8_n2": 1, "fig8_np": (36, 100), "fig9_n2": 1, "fig9_np": 36, "fig9_b": (0.003, 0.03),
         "calib_n2": (1, 2), "calib_np": (36, 100), "T_end": T_END, "tank_length": TANK}
    cal.GRIDS["test"] = g
    try:
        with ResultStore(tmp_path / "s.sqlite") as store:
            found = cal.calibrate(g, store, jobs=2, progress=False)
            assert set(found) == {(1, 36), (1, 100), (2, 36), (2, 100)}
            assert all(r is not None and r.evaluations >= 3 for r in found.values())
            n = len(store)
            assert cal.calibrate(g, store, run=False) == found  # the replay needs no run
            assert len(store) == n
            old = store.rows()[0]  # a run of another library version is not reported
            store.put("0" * 16, old["task"], old["params"], "0.0.0", old["result"], session="old", worker="w",
                      n_threads=1, started=0.0, finished=1.0)
            out = cr.write_report(store, "test", tmp_path / "report")
            assert len(cr.evaluations(store)) == n
    finally:
        del cal.GRIDS["test"]
    for name in ("README.md", "fig8.png", "fig9.png", "fig10.png", "calibration.csv", "fit.csv",
                 "evaluations.csv", "series.parquet"):
        assert (out / name).exists(), name
    text = (out / "README.md").read_text()
    assert "`test` grid" in text and "b* =" in text
    assert task_name(cal.collapse) == "experiments.calibration.collapse"


# ----------------------------------------------------------------------------
# `sphwall sweep`: any case's fields


def test_sphwall_sweep_over_case_fields_resumes_and_refuses_bad_values(tmp_path, capsys):
    from sphwall.cli import main
    from sphwall.sweep import ResultStore

    store = tmp_path / "s.sqlite"
    base = ["sweep", "martin-moyce", "--np", "200", "--tank-length", str(TANK), "--until", "0.05", "--quiet",
            "--store", str(store), "--vary", "walls.roughness=0.003,0.01"]
    assert main(base + ["--vary", "solver.wall_method=nondiscrete,dynamic"]) == 0
    assert "4 runs: 4 run now, 0 already" in capsys.readouterr().out
    assert main(base + ["--vary", "solver.wall_method=nondiscrete,dynamic,repulsive"]) == 0
    assert "6 runs: 2 run now, 4 already" in capsys.readouterr().out
    frame = ResultStore(store).frame()
    assert sorted(set(frame["solver.wall_method"])) == ["dynamic", "nondiscrete", "repulsive"]
    assert (frame["status"] == "finished").all() and (frame["t"] >= 0.05).all()
    assert main(base + ["--vary", "solver.cfl=0.2,-1"]) == 1  # refused before anything runs
    assert "solver.cfl = -1" in capsys.readouterr().err
    assert len(ResultStore(store)) == 6


def test_a_case_run_resumes_from_its_checkpoint_bitwise(tmp_path):
    from sphwall.sweep import case_points, case_task

    from conftest import small_column

    case = small_column(tank_length=TANK)
    case.run.until, case.run.every, case.run.checkpoint_every = 0.03, 20, 100
    (p,) = case_points(case, {"solver.eddy_a": [0.02]})
    whole = case_task(p, 1, str(tmp_path))
    assert (tmp_path / "checkpoint.npz").exists()
    resumed = case_task(p, 2, str(tmp_path))
    assert resumed == whole


def test_a_sweep_varies_a_wall_methods_own_parameter():
    from sphwall.cases import Case
    from sphwall.sweep import case_points

    from conftest import small_column

    points = case_points(small_column(wall="repulsive"), {"solver.repulsive.spacing": [0.3, 0.5]})
    assert [Case.from_dict(p["case"]).solver.wall_params["repulsive"]["spacing"] for p in points] == [0.3, 0.5]
    with pytest.raises(ValueError, match=r"solver.repulsive.spacing = 0.01: must be >= 0.05 d0"):
        case_points(small_column(wall="repulsive"), {"solver.repulsive.spacing": [0.01]})
