"""DualSPHysics (`DualSPHysics/DualSPHysics`, CPU 5.4), built and run from a source tree, without GenCase.

Nothing of DualSPHysics is in this repository. The user gives its tree (the
folder with src/source/Makefile_cpu) by `--dualsphysics-src` or
DUALSPHYSICS_SRC. Its case generator GenCase is distributed only as a binary,
so the case is written here, in the two files the solver reads
(JSph::LoadCaseConfig, JSph::LoadCaseParticles):

  <case>.xml  case.execution.constants (JCaseCtes::ReadXmlRun: data2d,
              data2dposy, gravity x/y/z, cflnumber, gamma, rhop0, dp, h, b,
              massbound, massfluid), case.execution.parameters (JCaseEParms::
              ReadXml: <parameter key value/>, read by JSph::LoadKernelSelection
              and JSph::LoadConfigParameters), case.execution.particles
              (JCaseParts::ReadXml: np, nb, nbf, mkboundfirst, mkfluidfirst and
              one <fixed>/<fluid> block each with mkbound/mkfluid, begin, count).
  <case>.bi4  JPartDataBi4 over JBinaryData (jbinarydata.py): the root's values
              as JPartDataBi4::ConfigBasic/ConfigParticles/ConfigCtes/ConfigSimMap/
              ConfigSimPeri/ConfigSimDiv set them, an item PART_0000
              (JPartDataBi4::AddPartInfo) with arrays Idp (uint), Posd (double3),
              Vel (float3), Rhop (float) (JPartDataBi4::AddPartData), and for mDBC
              BoundNor (float3, one per boundary particle: the vector from the
              particle to the boundary limit, JPartsLoad4::LoadParticles; the
              solver doubles it to reach the ghost node, JSph::ConfigBoundNormals,
              and does not compute normals itself).

The particles are libsph's initial state for the same case (libsph_side,
variant as-dualsphysics, the mdbc wall): the fluid lattice at (i + 1/2) d0
and its hydrostatic Tait density, and GenCase's boundary layout, square d0
rows from d0/2 behind the wall lines (libsph's wall_mdbc.c places them so,
as GenCase draws them: the boundary limit half a spacing from the first
row). DualSPHysics is 2D in x-z: libsph's y is its z, at y = 0. DBC and mDBC
get the same particles; libsph's `dynamic` wall has SPHysics' two staggered
rows instead (a difference the report states).

The build: their Makefile_cpu in a copy of src/source under build/peers/
dualsphysics/, with COMPILE_CHRONO/WAVEGEN/MOORDYNPLUS=NO on the make command
line (the Makefile turns them into -DDISABLE_CHRONO etc., DualSphDef.h), so
no binary library of theirs is linked; EXECS_DIRECTORY points into our build
folder. Output read: data/Part_NNNN.bi4 (JSph::SavePartData: PART_NNNN's
TimeStep, Step, Nout and the arrays of the particles still in the domain);
particles excluded (out of the domain, or density out of RhopOutMin..Max) are
missing from it and counted as lost.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from . import jbinarydata as jbd
from . import series
from .case import G, PeerCase
from .sphysics2d import PeerUnavailable

ENV = "DUALSPHYSICS_SRC"
NAME = "DualSPHysics"
UPSTREAM = "https://github.com/DualSPHysics/DualSPHysics"
MAKEFILE = Path("src/source/Makefile_cpu")
EXE = "DualSPHysics5.4CPU_linux64"  # Makefile_cpu EXECNAME
WALLS = ("dynamic", "mdbc")  # libsph's names; DualSPHysics' Boundary 1 (DBC) and 2 (mDBC)
BOUNDARY = {"dynamic": 1, "mdbc": 2}  # JSph::LoadConfigParameters "Boundary"
KERNELS = {"cubic": 1, "wendland": 2}  # JSph::LoadKernelSelection "Kernel"
RHO0 = 1000.0
GAMMA = 7.0


@dataclass(frozen=True)
class Settings:
    """DualSPHysics' settings for the peers' case (the libsph variant as-dualsphysics matches them)."""

    integrator: str = "symplectic"  # StepAlgorithm 2
    slip: str = "vel0"  # mDBC SlipMode 1 (DualSPHysics' default, English et al. 2022)
    density_diffusion: int = 0  # DensityDT 0: none (libsph runs the peers' case with diffusion = 0)
    cfl: float = 0.2  # DualSPHysics' cflnumber (its shipped cases), libsph's default

    def key(self) -> dict:
        return {"integrator": self.integrator, "slip": self.slip, "density_diffusion": self.density_diffusion,
                "cfl": self.cfl}


SETTINGS = Settings()


# ----------------------------------------------------------------------------
# the tree, the compiler, the build


def find_source(given: str | os.PathLike | None = None) -> Path:
    """The DualSPHysics tree: `given`, else $DUALSPHYSICS_SRC. PeerUnavailable says what is missing."""
    raw = given if given is not None else os.environ.get(ENV)
    if not raw:
        raise PeerUnavailable(f"{NAME}: no source tree given. Set {ENV} (or --dualsphysics-src) to a checkout of "
                              f"{UPSTREAM}, the folder that holds src/source/Makefile_cpu")
    src = Path(raw).expanduser().resolve()
    for sub in (MAKEFILE, Path("src/source/JSph.cpp"), Path("src/source/JBinaryData.cpp")):
        if not (src / sub).is_file():
            raise PeerUnavailable(f"{NAME}: {src} is not a DualSPHysics tree: it has no {sub} "
                                  f"(expected a checkout of {UPSTREAM})")
    return src


def find_compiler() -> str:
    """g++ (or $CXX): Makefile_cpu compiles with CC=g++ and -fopenmp."""
    cxx = os.environ.get("CXX") or "g++"
    path = shutil.which(cxx)
    if path is None:
        raise PeerUnavailable(f"{NAME}: the C++ compiler {cxx!r} is not on PATH; DualSPHysics builds with g++ "
                              f"and OpenMP (Debian/Ubuntu: apt-get install g++), or set CXX")
    return path


def tree_sha(src: Path) -> str:
    """sha256 (12 hex) of src/source's files: which code was built and ran (an export has no .git)."""
    h = hashlib.sha256()
    for p in sorted((src / "src" / "source").rglob("*")):
        if p.is_file():
            h.update(p.relative_to(src).as_posix().encode() + b"\0" + p.read_bytes())
    return h.hexdigest()[:12]


def source_commit(src: Path) -> str:
    """The tree's git commit; else $DUALSPHYSICS_COMMIT; else 'unknown'."""
    try:
        out = subprocess.run(["git", "-C", str(src), "rev-parse", "--show-toplevel", "HEAD"], capture_output=True,
                             text=True, timeout=10)
        lines = out.stdout.split()
        if out.returncode == 0 and len(lines) == 2 and Path(lines[0]).resolve() == src.resolve():
            return lines[1]
    except (OSError, subprocess.SubprocessError):
        pass
    return os.environ.get("DUALSPHYSICS_COMMIT") or "unknown"


def make_command(cxx: str, bin_dir: Path, jobs: int) -> list[str]:
    """Their Makefile_cpu with the libraries we lack switched off (Makefile_cpu: COMPILE_X=NO adds
    -DDISABLE_X; JChronoObjects.h, JWaveGen.h, DSphMoorDynPlus.h then compile stand-ins)."""
    return ["make", "-f", "Makefile_cpu", f"-j{jobs}", "COMPILE_CHRONO=NO", "COMPILE_WAVEGEN=NO",
            "COMPILE_MOORDYNPLUS=NO", f"CC={cxx}", f"EXECS_DIRECTORY={bin_dir}"]


def build(src: Path, build_dir: Path, cxx: str, jobs: int | None = None, log=print) -> tuple[Path, dict]:
    """The solver, built by their Makefile_cpu in a copy of src/source under `build_dir`; kept while
    the tree's sources are the same (build.json records their sha and the build's time)."""
    sha = tree_sha(src)
    stamp = build_dir / "build.json"
    exe = build_dir / "bin" / EXE
    if exe.is_file() and stamp.is_file():
        info = json.loads(stamp.read_text())
        if info.get("tree_sha") == sha:
            return exe, info
    if build_dir.exists():
        shutil.rmtree(build_dir)
    (build_dir / "bin").mkdir(parents=True)
    shutil.copytree(src / "src" / "source", build_dir / "source")
    jobs = jobs or max(1, min(os.cpu_count() or 1, 2))
    cmd = make_command(cxx, (build_dir / "bin").resolve(), jobs)
    logf = build_dir / "build.log"
    log(f"{NAME}: building the CPU solver ({' '.join(cmd)} in {build_dir / 'source'}) ...")
    t0 = time.perf_counter()
    with open(logf, "w") as f:
        r = subprocess.run(cmd, cwd=build_dir / "source", stdout=f, stderr=subprocess.STDOUT)
    seconds = time.perf_counter() - t0
    if r.returncode != 0 or not exe.is_file():
        tail = logf.read_text(errors="replace").splitlines()[-15:]
        raise PeerUnavailable(f"{NAME}: the solver did not build ({' '.join(cmd)} in {build_dir / 'source'}, "
                              f"exit {r.returncode}); the last lines of {logf}:\n" + "\n".join(tail))
    info = {"tree_sha": sha, "build_s": seconds, "jobs": jobs, "command": " ".join(cmd), "compiler": cxx,
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    stamp.write_text(json.dumps(info, indent=1) + "\n")
    log(f"{NAME}: built in {seconds:.0f} s")
    return exe, info


def status(given: str | os.PathLike | None = None) -> str:
    """'' when DualSPHysics can be built and run here with this tree, else why not."""
    try:
        find_source(given)
        find_compiler()
    except PeerUnavailable as e:
        return str(e)
    return ""


def check(given: str | os.PathLike | None = None) -> None:
    why = status(given)
    if why:
        raise PeerUnavailable(why)


# ----------------------------------------------------------------------------
# the case


@dataclass
class Particles:
    """The case's particles in DualSPHysics' frame (x, z; y = 0), boundary first."""

    pos: np.ndarray  # (n, 3) double
    vel: np.ndarray  # (n, 3)
    rho: np.ndarray  # (n,)
    nbound: int
    normals: np.ndarray | None  # (nbound, 3): particle -> boundary limit, for mDBC

    @property
    def n(self) -> int:
        return self.pos.shape[0]


def tank_normals(x, z, length: float) -> np.ndarray:
    """From each boundary particle to the closest point of the fluid's side of the wall lines
    (x in [0, L], z >= 0): at a corner, the corner point (libsph wall_mdbc.c, as GenCase's normals
    read by JSph::ConfigBoundNormals: 'from boundary particles to boundary limit')."""
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    nx = np.clip(x, 0.0, length) - x
    nz = np.maximum(z, 0.0) - z
    return np.stack([nx, np.zeros_like(nx), nz], axis=1)


def particles(case: PeerCase, wall: str) -> Particles:
    """libsph's initial state of the case with its mdbc wall (GenCase's layout) and Tait density."""
    import sphwall

    from . import libsph_side

    if wall not in WALLS:
        raise ValueError(f"wall {wall!r}: DualSPHysics runs {', '.join(WALLS)} here (DBC, mDBC)")
    sim = sphwall.Simulation(libsph_side.build(case, "mdbc", libsph_side.VARIANTS["as-dualsphysics"]), n_threads=1)
    nf = sim.fluid_count
    x, y, rho = np.array(sim.x), np.array(sim.y), np.array(sim.rho)
    vx, vy = np.array(sim.vx), np.array(sim.vy)
    order = np.r_[np.arange(nf, x.size), np.arange(nf)]  # boundary first (JPartsLoad4::CheckSortParticles)
    pos = np.stack([x[order], np.zeros(x.size), y[order]], axis=1)
    vel = np.stack([vx[order], np.zeros(x.size), vy[order]], axis=1)
    nb = x.size - nf
    normals = tank_normals(pos[:nb, 0], pos[:nb, 2], case.tank_length) if wall == "mdbc" else None
    return Particles(pos=pos, vel=vel, rho=rho[order], nbound=nb, normals=normals)


def constants(case: PeerCase) -> dict:
    """The constants block's values: B = c0^2 rho0 / gamma (JSph::ConfigConstants1 takes c0 = sqrt(gamma B / rho0)),
    h = coefh sqrt(2) dp in 2D, masses rho0 dp^2 (libsph's fluid and mdbc wall particles)."""
    d = case.d0
    return {"gravity": (0.0, 0.0, -G), "cflnumber": SETTINGS.cfl, "gamma": GAMMA, "rhop0": RHO0, "dp": d,
            "h": case.h_over_d0 * d, "b": case.sound_speed ** 2 * RHO0 / GAMMA, "massbound": RHO0 * d * d,
            "massfluid": RHO0 * d * d}


def parameters(case: PeerCase, wall: str, settings: Settings = SETTINGS) -> dict:
    """<parameter key value/> of case.execution.parameters (JSph::LoadKernelSelection, LoadConfigParameters)."""
    if case.viscosity != "artificial":
        raise ValueError(f"viscosity {case.viscosity!r}: this harness runs DualSPHysics with artificial viscosity")
    if case.kernel not in KERNELS:
        raise ValueError(f"kernel {case.kernel!r}: DualSPHysics has {', '.join(KERNELS)}")
    p = {"SavePosDouble": 1, "Boundary": BOUNDARY[wall], "StepAlgorithm": {"verlet": 1, "symplectic": 2}[
        settings.integrator], "VerletSteps": case.verlet_every, "Kernel": KERNELS[case.kernel],
         "ViscoTreatment": 1, "Visco": case.alpha, "ViscoBoundFactor": 1, "DensityDT": settings.density_diffusion,
         "Shifting": 0, "RigidAlgorithm": 1, "DtIni": 1e-5, "DtMin": 1e-7, "CoefDtMin": 0.05,
         "DtAllParticles": 0, "TimeMax": case.until, "TimeOut": case.out_every, "RhopOutMin": 700,
         "RhopOutMax": 1300}
    if wall == "mdbc":
        p["SlipMode"] = {"vel0": 1, "noslip": 2, "freeslip": 3}[settings.slip]
    return p


def _num(v) -> str:
    return repr(float(v)) if isinstance(v, float) else str(v)


def xml_text(consts: dict, params: dict, nbound: int, n: int, data2d: bool = True) -> str:
    """<case>.xml: the constants block (constants()'s keys), the particles' blocks, the parameters;
    data2d (2D in x-z at y = 0) or 3D."""
    lines = ['<?xml version="1.0" encoding="UTF-8" ?>',
             '<case app="sphwall experiments/peers/dualsphysics.py (no GenCase)">', "  <execution>",
             "    <constants>", f'      <data2d value="{"true" if data2d else "false"}" />']
    if data2d:
        lines.append('      <data2dposy value="0" />')
    lines.append('      <gravity x="{}" y="{}" z="{}" />'.format(*(_num(g) for g in consts["gravity"])))
    for k in ("cflnumber", "gamma", "rhop0", "dp", "h", "b", "massbound", "massfluid"):
        lines.append(f'      <{k} value="{_num(consts[k])}" />')
    lines += ["    </constants>",
              f'    <particles np="{n}" nb="{nbound}" nbf="{nbound}" mkboundfirst="11" mkfluidfirst="1">',
              f'      <fixed mkbound="0" begin="0" count="{nbound}" />',
              f'      <fluid mkfluid="0" begin="{nbound}" count="{n - nbound}" />', "    </particles>", "    <parameters>"]
    for k, v in params.items():
        lines.append(f"      <parameter key={quoteattr(k)} value={quoteattr(_num(v))} />")
    lines += ["    </parameters>", "  </execution>", "</case>", ""]
    return "\n".join(lines)


def case_xml(case: PeerCase, wall: str, parts: Particles, settings: Settings = SETTINGS) -> str:
    return xml_text(constants(case), parameters(case, wall, settings), parts.nbound, parts.n)


def case_item(parts: Particles, casename: str, consts: dict, data2d: bool = True) -> jbd.Item:
    """The JPartDataBi4 item the solver loads (JPartsLoad4::LoadParticles), 2D or 3D."""
    c = consts
    nb, n = parts.nbound, parts.n
    root = jbd.Item("JPartDataBi4")
    root.set("Piece", "uint", 0).set("Npiece", "uint", 1).set("RunCode", "text", "00000000")
    root.set("Date", "text", "???").set("AppName", "text", "sphwall experiments/peers").set("CaseName", "text",
                                                                                               casename)
    root.set("Data2d", "bool", data2d).set("Data2dPosY", "double", 0.0)
    root.set("MapPosMin", "double3", (0, 0, 0)).set("MapPosMax", "double3", (0, 0, 0))  # 0 = not given: computed
    root.set("PeriMode", "int", 0)  # PERI_None (JPeriodicDef.h TpPeri)
    for k in ("PeriXinc", "PeriYinc", "PeriZinc"):
        root.set(k, "double3", (0, 0, 0))
    root.set("AxisDiv", "int", 0)
    root.set("CaseNp", "ullong", n).set("CaseNfixed", "ullong", nb).set("CaseNmoving", "ullong", 0)
    root.set("CaseNfloat", "ullong", 0).set("CaseNfluid", "ullong", n - nb)
    root.set("CasePosMin", "double3", tuple(parts.pos.min(axis=0))).set("CasePosMax", "double3",
                                                                        tuple(parts.pos.max(axis=0)))
    root.set("NpDynamic", "bool", False).set("ReuseIds", "bool", False)
    root.set("Dp", "double", c["dp"]).set("H", "double", c["h"]).set("B", "double", c["b"])
    root.set("Rhop0", "double", c["rhop0"]).set("Gamma", "double", c["gamma"])
    root.set("MassBound", "double", c["massbound"]).set("MassFluid", "double", c["massfluid"])
    root.set("Symmetry", "bool", False).set("Splitting", "bool", False)
    part = jbd.Item("PART_0000")
    part.set("Cpart", "uint", 0).set("TimeStep", "double", 0.0).set("Npok", "uint", n).set("Nout", "uint", 0)
    part.set("Step", "uint", 0).set("RunTime", "double", 0.0)
    part.set("DomainMin", "double3", tuple(parts.pos.min(axis=0))).set("DomainMax", "double3",
                                                                       tuple(parts.pos.max(axis=0)))
    part.array("Idp", "uint", np.arange(n, dtype=np.uint32))
    part.array("Posd", "double3", parts.pos)
    part.array("Vel", "float3", parts.vel)
    part.array("Rhop", "float", parts.rho)
    if parts.normals is not None:
        part.array("BoundNor", "float3", parts.normals)
    root.items.append(part)
    return root


def case_bi4(case: PeerCase, parts: Particles, casename: str) -> jbd.Item:
    return case_item(parts, casename, constants(case))


def write_case(case: PeerCase, wall: str, folder: Path, casename: str = "Case") -> Particles:
    folder.mkdir(parents=True, exist_ok=True)
    parts = particles(case, wall)
    (folder / f"{casename}.xml").write_text(case_xml(case, wall, parts))
    jbd.write(folder / f"{casename}.bi4", case_bi4(case, parts, casename))
    return parts


# ----------------------------------------------------------------------------
# running and reading


def run_solver(exe: Path, folder: Path, n_threads: int = 1, casename: str = "Case",
               timeout: float | None = None) -> dict:
    """Run the solver on folder/<casename> into folder/out; wall time of the whole run."""
    folder, exe = folder.resolve(), exe.resolve()  # the solver runs in `folder`
    out = folder / "out"
    if out.exists():
        shutil.rmtree(out)
    cmd = [str(exe), str(folder / casename), str(out), "-cpu", f"-ompthreads:{n_threads}", "-sv:binx",
           "-svres:0", "-saveposdouble:1"]
    env = {**os.environ, "OMP_NUM_THREADS": str(n_threads)}
    t0 = time.perf_counter()
    with open(folder / "run.log", "w") as f:
        r = subprocess.run(cmd, cwd=folder, stdout=f, stderr=subprocess.STDOUT, env=env, timeout=timeout)
    wall = time.perf_counter() - t0
    return {"returncode": r.returncode, "wall_s": wall, "command": " ".join(cmd), "n_threads": n_threads}


def read_part(path: Path) -> dict:
    """One Part_NNNN.bi4 (JSph::SavePartData): t, step, and id, position (x, z), velocity, density."""
    root = jbd.read(path, "JPartDataBi4")
    part = next(i for i in root.items if i.name.startswith("PART_"))
    pos = part.get_array("Posd") if "Posd" in part.arrays else part.get_array("Pos").astype(float)
    vel = part.get_array("Vel").astype(float)
    return {"t": float(part.value("TimeStep")), "step": int(part.value("Step")), "nout": int(part.value("Nout")),
            "idp": part.get_array("Idp").astype(np.int64), "x": pos[:, 0], "z": pos[:, 2], "vx": vel[:, 0],
            "vz": vel[:, 2], "rho": part.get_array("Rhop").astype(float),
            "nbound": int(root.value("CaseNp") - root.value("CaseNfluid")), "nfluid": int(root.value("CaseNfluid")),
            "mass": float(root.value("MassFluid")), "B": float(root.value("B")), "rho0": float(root.value("Rhop0")),
            "gamma": float(root.value("Gamma"))}


def read_series(case: PeerCase, folder: Path, parts: Particles | None = None) -> tuple[list[dict], dict]:
    """The series of a run from its Part files (libsph's frame is DualSPHysics' x, z). Excluded
    particles (missing from a Part file) count lost both ways (lost_box, lost_line)."""
    files = sorted((folder / "out" / "data").glob("Part_[0-9][0-9][0-9][0-9].bi4"))
    if not files:
        raise PeerUnavailable(f"{NAME}: no output in {folder / 'out' / 'data'}; see {folder / 'run.log'}")
    rows = []
    first = read_part(files[0])
    nb = first["nbound"]
    bx, bz = first["x"][first["idp"] < nb], first["z"][first["idp"] < nb]
    box = series.Box(length=case.tank_length, box_xmin=float(bx.min()), box_xmax=float(bx.max()),
                     box_ymin=float(bz.min()))
    excluded = 0
    for f in files:
        p = read_part(f)
        fl = p["idp"] >= nb
        m = np.full(int(fl.sum()), p["mass"])
        comp = series.tait_compressive(p["rho"][fl], m, p["rho0"], p["B"], p["gamma"])
        r = series.row(case, box, p["step"], p["t"], p["x"][fl], p["z"][fl], p["vx"][fl], p["vz"][fl], m, comp)
        excluded = p["nfluid"] - int(fl.sum())
        r["lost_box"] += excluded
        r["lost_line"] += excluded
        r["fluid"] = p["nfluid"]
        rows.append(r)
    info = {"steps": rows[-1]["step"], "t": rows[-1]["t"], "excluded": excluded, "fluid": first["nfluid"],
            "wall_particles": nb, "box": box.__dict__}
    return rows, info


def run(case: PeerCase, wall: str, src: Path, build_root: Path, n_threads: int = 1, log=print) -> tuple[list, dict]:
    """Build (once), write the case, run, read: the series and the result's info."""
    cxx = find_compiler()
    exe, binfo = build(src, build_root / "dualsphysics", cxx, log=log)
    folder = build_root / "dualsphysics" / "runs" / case.name / f"{wall}-t{n_threads}"
    write_case(case, wall, folder)
    timing = run_solver(exe, folder, n_threads)
    rows, info = read_series(case, folder)
    info.update(timing)
    ok = timing["returncode"] == 0 and rows[-1]["t"] >= case.until - 2 * case.out_every
    info["status"] = "ok" if ok else "failed"
    if not ok:
        tail = (folder / "run.log").read_text(errors="replace").splitlines()[-6:]
        info["message"] = " | ".join(tail)
    info.update({"settings": SETTINGS.key(), "build_s": binfo.get("build_s"), "commit": source_commit(src),
                 "tree_sha": binfo["tree_sha"], "source": str(src), "case_dir": str(folder)})
    return rows, info
