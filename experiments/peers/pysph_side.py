"""PySPH (`pypr/pysph`, from the package registry as the project's `peers` extra) on the peers' case.

Nothing of PySPH is in this repository: `pip install -e '.[peers]'` (or `make
peers-extra`) installs pysph into the project's venv, and this module writes
the case, runs PySPH's own schemes on it through experiments/peers/pysph_app.py
(an Application written here from PySPH's documented API) in a subprocess, and
reads its output into the series every side has (series.py).

Per wall, PySPH's scheme for it (pysph/sph/scheme.py, 1.0b2):
  adami    AdamiHuAdamsScheme: Adami, Hu & Adams (2012) walls, the reference of
           libsph's `adami` (wall_adami.c): SolidWallPressureBC (Eq. 27, 28),
           SetWallVelocity (Eqs. 22-23), ContinuitySolid with the ghost velocity.
           It is the scheme that uses SolidWallPressureBC with a Tait EOS and
           continuity (TVFScheme uses it too, with summation density and the
           transport velocity: further from libsph). With nu = 0 the scheme
           leaves out SolidWallNoSlipBC, so the wall acts on the fluid through
           the pressure gradient and the artificial viscosity (with the wall
           particles' own velocity, zero).
  dynamic  WCSPHScheme: dynamic boundary particles (continuity and Tait EOS on
           the solid, Crespo et al. 2007), with hg_correction = True: the solid's
           density floored at rho0 (TaitEOSHGCorrection), as libsph's dynamic
           wall's rho_min = rho0.
Both: the cubic spline (pysph.base.kernels.CubicSpline, libsph's kernel; the
Adami scheme's default is the quintic spline), Tait with gamma = 7 and B =
c0^2 rho0 / 7, artificial viscosity alpha = 0.1 (beta = 0), XSPH eps = 0.5
(both schemes always add XSPHCorrection), PECIntegrator with WCSPHStep, a
fixed step dt = 0.125 h / c0 (PySPH's dam_break_2d example's step for both
schemes), no Shepard filter (neither scheme has one), no density diffusion.

The particles are libsph's own: write_case builds the case in libsph with the
variant `as-pysph` (libsph_side.py) and hands PySPH its fluid (positions,
mass rho0 d0^2, the hydrostatic Tait density) and the wall particles of the
same wall method (wall_adami.c: square lattice d0, rows from d0/2 behind the
wall line to 2h; wall_dynamic.c: two staggered rows d0/2 apart), so both codes
start from the same particles.

Output (pysph/solver/output.py NumpyOutput, version 2): column_<count>.npz,
numpy's savez of `version` = 2, `particles` = {name: {"arrays": {prop: array},
"properties": ..., "constants": ...}} and `solver_data` = {"t", "dt",
"count"}, the last two pickled objects; read here with numpy alone
(read_output), so that the reader works (and is tested) without pysph.
"""
from __future__ import annotations

import importlib.metadata
import importlib.util
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from . import series
from .case import G, PeerCase
from .sphysics2d import PeerUnavailable

NAME = "PySPH"
PACKAGE = "pysph"
VERSION = "1.0b2"  # the version the `peers` extra pins (pyproject.toml)
SCHEMES = {"adami": "AdamiHuAdamsScheme", "dynamic": "WCSPHScheme"}
WALLS = tuple(SCHEMES)
APP = Path(__file__).resolve().with_name("pysph_app.py")
DT_H_C0 = 0.125  # dt = 0.125 h / c0, pysph/examples/dam_break_2d.py's step for its wcsph and aha schemes
XSPH_EPS = 0.5  # XSPHCorrection's default (pysph/sph/basic_equations.py), which both schemes use
FNAME = "column"  # the Application's fname: output files column_<count>.npz
INSTALL_HINT = ("install the project's `peers` extra into this venv: .venv/bin/pip install -e '.[peers]' "
                "(or `make peers-extra`; pysph 1.0b2 compiles for about 10 minutes)")


def supports(case: PeerCase) -> str:
    """'' when PySPH's schemes can run `case`, else why not (the schemes have no SPS model)."""
    if case.viscosity != "artificial":
        return (f"{NAME}: case {case.name}: its viscosity is {case.viscosity}; PySPH's AdamiHuAdamsScheme and "
                "WCSPHScheme have laminar viscosity but no SPS turbulence model, so only the artificial-viscosity "
                "case is run")
    if case.kernel != "cubic":
        return f"{NAME}: case {case.name}: kernel {case.kernel!r}; this side writes the cubic spline only"
    return ""


def find_pysph(python: str | None = None) -> str:
    """pysph's version in this Python; PeerUnavailable (saying how to install it) when it is not there."""
    if python is None or Path(python).resolve() == Path(sys.executable).resolve():
        if importlib.util.find_spec(PACKAGE) is None:
            raise PeerUnavailable(f"{NAME}: the package {PACKAGE} is not installed in {sys.executable}; "
                                  + INSTALL_HINT)
        try:
            return importlib.metadata.version(PACKAGE)
        except importlib.metadata.PackageNotFoundError:
            return "unknown"
    r = subprocess.run([python, "-c", "import importlib.metadata as m; print(m.version('pysph'))"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise PeerUnavailable(f"{NAME}: the package {PACKAGE} is not installed in {python}; " + INSTALL_HINT)
    return r.stdout.strip()


# ----------------------------------------------------------------------------
# the case


def settings(case: PeerCase, wall: str) -> dict:
    """What pysph_app.py reads (settings.json): the scheme and its parameters, in SI units."""
    if wall not in SCHEMES:
        raise ValueError(f"wall {wall!r}: the PySPH side runs the walls {', '.join(SCHEMES)}")
    why = supports(case)
    if why:
        raise ValueError(why)
    h = case.h_over_d0 * case.d0
    n_out = int(round(case.until / case.out_every))
    return {"scheme": SCHEMES[wall], "wall": wall, "rho0": 1000.0, "c0": case.sound_speed, "h": h, "d0": case.d0,
            "g": G, "gamma": 7.0, "alpha": case.alpha, "dt": DT_H_C0 * h / case.sound_speed, "until": case.until,
            "output_at_times": [k * case.out_every for k in range(1, n_out + 1)],
            "hg_correction": wall == "dynamic", "kernel": "CubicSpline", "integrator": "PECIntegrator",
            "xsph_eps": XSPH_EPS}


def write_case(case: PeerCase, wall: str, folder: Path) -> dict:
    """case.npz (libsph's particles for `wall`, variant as-pysph) and settings.json in `folder`."""
    import sphwall

    from .libsph_side import VARIANTS, build

    s = settings(case, wall)
    sim = sphwall.Simulation(build(case, wall, VARIANTS["as-pysph"]), n_threads=1)
    nf = sim.fluid_count
    if abs(sim.h - s["h"]) > 1e-12 * s["h"] or abs(sim.sound_speed - s["c0"]) > 1e-9 * s["c0"]:
        raise RuntimeError(f"libsph's case has h = {sim.h}, c0 = {sim.sound_speed}; PySPH's would have "
                           f"{s['h']}, {s['c0']}")
    a = {k: np.array(v, dtype=float) for k, v in (("x", sim.x), ("y", sim.y), ("m", sim.mass), ("rho", sim.rho))}
    folder.mkdir(parents=True, exist_ok=True)
    np.savez(folder / "case.npz", **{f"fluid_{k}": v[:nf] for k, v in a.items()},
             **{f"solid_{k}": v[nf:] for k, v in a.items()})
    (folder / "settings.json").write_text(json.dumps(s, indent=1) + "\n")
    return s


# ----------------------------------------------------------------------------
# running


def _finished(folder: Path, s: dict) -> bool:
    """The output of a whole run with these settings is there (a finished run is not redone)."""
    try:
        written = json.loads((folder / "settings.json").read_text())
        if written != json.loads(json.dumps(s)) or not (folder / "done.json").is_file():
            return False
        last = output_files(folder / "output")[-1]
        return read_output(last)[0]["t"] >= s["until"] - 1e-9
    except (OSError, ValueError, IndexError, KeyError):
        return False


def run_app(case: PeerCase, wall: str, folder: Path, timeout: float | None = None, log=print) -> dict:
    """Write the case and run PySPH on it in a subprocess (one thread), unless a finished run with
    the same settings is in `folder`. Returns the timings (those of the run that made the output)."""
    version = find_pysph()
    s = settings(case, wall)
    folder = folder.resolve()
    if _finished(folder, s):
        log(f"{NAME} {wall}: the output of a finished run is in {folder}, not run again")
        return json.loads((folder / "done.json").read_text())
    out = folder / "output"
    if out.exists():
        for f in out.iterdir():
            f.unlink()
    (folder / "done.json").unlink(missing_ok=True)
    write_case(case, wall, folder)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, str(APP), "--case-dir", str(folder), "-d", str(out), "--no-openmp", "--fname", FNAME]
    t0 = time.perf_counter()
    c0 = os.times()
    with open(folder / "run.out", "w") as f:
        try:
            r = subprocess.run(cmd, cwd=folder, stdout=f, stderr=subprocess.STDOUT, env=env, timeout=timeout)
        except subprocess.TimeoutExpired:
            raise PeerUnavailable(f"{NAME}: the run ran past {timeout} s in {folder}") from None
    wall_s = time.perf_counter() - t0
    c1 = os.times()
    text = (folder / "run.out").read_text(errors="replace")
    timing = {"returncode": r.returncode, "wall_s": wall_s,
              "cpu_s": (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system),
              "stepping_s": run_took(text, out), "command": " ".join(cmd), "version": version}
    if r.returncode != 0:
        tail = "\n".join(text.splitlines()[-15:])
        if not output_files(out):
            raise PeerUnavailable(f"{NAME}: the run failed (exit {r.returncode}) before writing output, in "
                                  f"{folder}; the last lines of run.out:\n{tail}")
        timing["message"] = f"exit {r.returncode}: " + tail.splitlines()[-1] if tail else f"exit {r.returncode}"
    (folder / "done.json").write_text(json.dumps(timing, indent=1) + "\n")
    return timing


def run_took(text: str, out: Path) -> float | None:
    """The solver's own time, 'Run took: X secs' (pysph/solver/application.py logs it), from the
    run's output or its log file; None where neither has it."""
    logs = [text] + [p.read_text(errors="replace") for p in sorted(out.glob("*.log"))] if out.is_dir() else [text]
    for t in logs:
        m = re.search(r"Run took:\s*([0-9.eE+-]+)\s*secs", t)
        if m:
            return float(m.group(1))
    return None


# ----------------------------------------------------------------------------
# reading the output


def output_files(out: Path) -> list[Path]:
    """column_<count>.npz in `out`, by count."""
    files = [p for p in out.glob(f"{FNAME}_*.npz") if re.fullmatch(rf"{FNAME}_\d+\.npz", p.name)] \
        if out.is_dir() else []
    return sorted(files, key=lambda p: int(p.stem.rsplit("_", 1)[1]))


def _item(a):
    """A pickled dict as numpy stores it: a 0-d object array."""
    return a.item() if isinstance(a, np.ndarray) and a.dtype == object and a.shape == () else a


def read_output(path: Path) -> tuple[dict, dict[str, dict[str, np.ndarray]]]:
    """(solver_data, {array name: {property: values}}) of one PySPH output file (NumpyOutput,
    version 2). ValueError names what the file lacks."""
    with np.load(path, allow_pickle=True) as data:
        if "version" not in data.files:
            raise ValueError(f"{path}: not a PySPH output file (no `version`)")
        version = int(data["version"])
        if version != 2:
            raise ValueError(f"{path}: PySPH output version {version}; this reader knows version 2")
        for key in ("particles", "solver_data"):
            if key not in data.files:
                raise ValueError(f"{path}: PySPH output without `{key}`")
        particles, solver = _item(data["particles"]), _item(data["solver_data"])
    if not isinstance(particles, dict) or not isinstance(solver, dict):
        raise ValueError(f"{path}: `particles` and `solver_data` should be dicts")
    arrays = {}
    for name, info in particles.items():
        if "arrays" not in info:
            raise ValueError(f"{path}: particle array {name!r} has no `arrays`")
        arrays[name] = {k: np.asarray(v) for k, v in info["arrays"].items()}
    missing = [k for k in ("t", "count") if k not in solver]
    if missing:
        raise ValueError(f"{path}: solver_data without {', '.join(missing)}")
    return {"t": float(solver["t"]), "dt": float(solver.get("dt", float("nan"))), "count": int(solver["count"])}, arrays


def read_series(case: PeerCase, folder: Path) -> tuple[list[dict], dict]:
    """The series of a run (finished or stopped) from its output, and what the run says of itself.
    The frames are the same: PySPH ran libsph's particles as they are."""
    s = json.loads((folder / "settings.json").read_text())
    with np.load(folder / "case.npz") as c:
        sx, sy = c["solid_x"], c["solid_y"]
        n_fluid = int(c["fluid_x"].size)
    # SPHysics' loss test (outside the wall particles' box) and libsph's (behind a wall line), as every side
    box = series.Box(length=case.tank_length, box_xmin=float(sx.min()), box_xmax=float(sx.max()),
                     box_ymin=float(sy.min()))
    B = s["c0"] ** 2 * s["rho0"] / s["gamma"]  # TaitEOS (pysph/sph/wc/basic.py): B = rho0 c0^2 / gamma
    rows = []
    for p in output_files(folder / "output"):
        solver, arrays = read_output(p)
        if "fluid" not in arrays:
            raise ValueError(f"{p}: no particle array `fluid`")
        f = arrays["fluid"]
        if rows and solver["t"] <= rows[-1]["t"]:
            continue
        comp = series.tait_compressive(f["rho"], f["m"], s["rho0"], B, s["gamma"])
        rows.append(series.row(case, box, solver["count"], solver["t"], f["x"], f["y"], f["u"], f["v"], f["m"],
                               comp))
    if not rows:
        raise ValueError(f"{folder / 'output'}: no PySPH output files")
    info = {"fluid": n_fluid, "wall_particles": int(sx.size), "h": s["h"], "c0": s["c0"], "B": B, "dt": s["dt"],
            "scheme": s["scheme"], "box": box.__dict__, "settings": s}
    return rows, info


# ----------------------------------------------------------------------------
# for the report

SUMMARY = (f"PySPH {VERSION} (the `peers` extra), through experiments/peers/pysph_app.py, one thread (no OpenMP), "
           "on libsph's own particles (libsph's variant `as-pysph` builds them: the same fluid, hydrostatic Tait "
           "density, the same wall particles as libsph's wall method). Its output (column_<count>.npz, at the "
           "series' instants) is read into the same series as every side (experiments/peers/series.py); its "
           "compressive energy is Tait's with B = c0^2 rho0 / 7 (TaitEOS). Wall time includes PySPH's setup, "
           "which turns the equations into Cython and compiles them (about 20 s, once per run); `stepping` is "
           "PySPH's own 'Run took' (its solver loop, with its output).")


def describe(s: dict) -> str:
    """settings() in words."""
    wall = ("SolidWallPressureBC + SetWallVelocity + ContinuitySolid, no SolidWallNoSlipBC (nu = 0)"
            if s["scheme"] == "AdamiHuAdamsScheme" else
            "solid with ContinuityEquation and Tait, hg_correction = " + str(s["hg_correction"]))
    return (f"{s['kernel']}, Tait gamma {s['gamma']:g}, c0 = {s['c0']:.4g} m/s, h = {s['h'] / s['d0']:.4f} d0, "
            f"artificial alpha = {s['alpha']:g} (beta 0), XSPH eps = {s['xsph_eps']:g}, {s['integrator']}, "
            f"fixed dt = {DT_H_C0:g} h/c0 = {s['dt']:.4g} s, no Shepard filter; {wall}")


# (item, PySPH 1.0b2, libsph as-pysph): what the variant cannot take over
DIFFERENCES = (
    ("adami: pressure gradient",
     "-(1/m_i) sum (V_i^2 + V_j^2) p_ij grad W, p_ij = (rho_j p_i + rho_i p_j)/(rho_i + rho_j), 1/V = sum_j W_ij "
     "over fluid and wall (transport_velocity.py MomentumEquationPressureGradient, VolumeSummation; Adami et al. "
     "2013 Eq. 8)", "-sum m_j (P_i/rho_i^2 + P_j/rho_j^2) grad W (libsph's Eq. 8, wall_adami.c)"),
    ("adami: continuity", "rho_i sum (m_j/rho_j) v_ij . grad W, with the ghost velocity at the wall "
     "(ContinuityEquation, ContinuitySolid of transport_velocity.py)",
     "sum m_j v_ij . grad W, with the ghost velocity at the wall (Eq. 9)"),
    ("adami: wall density from its pressure",
     "rho0 (p_w/B + 1), linear (SolidWallPressureBC.post_loop; its docstring's Eq. 28 has the power 1/gamma, "
     "the code has none)", "the Tait inverse rho0 (p_w/B + 1)^(1/7) (sph_eos_density)"),
    ("adami: viscosity at the wall",
     "artificial viscosity with the wall particles' own velocity (0); the ghost velocity enters continuity only "
     "(SolidWallNoSlipBC is added for nu > 0 only)", "the ghost velocity 2 v_wall - v~ (slip = noslip, Eq. 23)"),
    ("dynamic: sound speed in the artificial viscosity",
     "the pair's mean of c_i = c0 (rho_i/rho0)^3 (wc/basic.py MomentumEquation, TaitEOS's cs)", "c0"),
)
