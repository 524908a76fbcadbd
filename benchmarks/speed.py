"""Shared pieces of the speed benchmarks (make bench): the column, the warmed
states, the stage clock, machine load, and the candidate count of the fluid loop."""
from __future__ import annotations

import json
import os
import re
import subprocess
import time
from functools import lru_cache
from pathlib import Path

import numpy

import sphwall

ROOT = Path(__file__).resolve().parent.parent
WIDTH = sphwall.cases.MM_WIDTH

# The wall methods, as the library lists them.
METHODS = [m.name for m in sphwall.wall_methods()]
THREADS = (1, 2)

# The n2 = 2 column: np = 2 nx^2 (nx particles across). nx = 71 is the
# closest square lattice to np = 10,000 (71 x 142 = 10,082).
N2 = 2
NX_MAIN = 71
# cost vs np: 2,592 .. 1,002,528 particles
NX_SCALING = (36, 50, 71, 100, 158, 224, 354, 500, 708)

# Whole steps: a warm-up of the collapse to WARM_T seconds (on one thread;
# the state is bitwise the same for any thread count), then rounds of steps.
WARM_T = float(os.environ.get("SPH_BENCH_WARM_T", "0.02"))
STEPS = int(os.environ.get("SPH_BENCH_STEPS", "100"))
ROUNDS = int(os.environ.get("SPH_BENCH_ROUNDS", "8"))

STAGES = [sphwall.ffi.string(sphwall.lib.sph_stage_name(s)).decode() for s in range(5)]
FAR = 1e9  # advance(FAR, n): exactly n steps in one C call


def fluid_count(nx: int) -> int:
    return nx * N2 * nx


# The fluid models of the whole-step benchmarks: the library's defaults;
# Table 2's for the particle walls, as reports/martin_moyce runs them
# (experiments/martin_moyce.py SPHYSICS: laminar + SPS, Shepard every 30 steps);
# and the peers' as-dualsphysics variant (experiments/peers/libsph_side.py, with
# case sphysics' artificial alpha 0.1): DualSPHysics' pair forms and step.
FLUIDS = {
    "default": {},
    "table2": {"viscosity": "laminar-sps", "shepard_every": 30, "diffusion": 0.0},
    "dualsphysics": {"viscosity": "artificial", "artificial_alpha": 0.1, "eos": "tait", "tait_gamma": 7.0,
                     "integrator": "symplectic", "shepard_every": 0, "diffusion": 0.0,
                     "momentum_form": "rho-product", "continuity_form": "density-ratio", "tensile": True,
                     "dt_rule": "dualsphysics"},
}
# the walls each fluid is run with: DualSPHysics has the dynamic and mDBC walls only
FLUID_WALLS = {"table2": None, "dualsphysics": ("dynamic", "mdbc")}


def fluid_walls(fluid: str) -> list[str]:
    """The wall methods the benchmarks run `fluid` with (every method: None)."""
    only = FLUID_WALLS.get(fluid)
    return [w for w in METHODS if only is None or w in only]


def column(nx: int, wall: str, fluid: str = "default") -> sphwall.Case:
    """The Martin & Moyce column, n2 = 2, nx particles across, with one of FLUIDS."""
    return sphwall.martin_moyce(n2=N2, d0=WIDTH / nx, wall=wall, **FLUIDS[fluid])


@lru_cache(maxsize=None)
def warm_state(wall: str, nx: int = NX_MAIN, t: float = WARM_T, fluid: str = "default") -> tuple[bytes, float]:
    """The state after the collapse has run to time t, and how long that took."""
    sim = sphwall.Simulation(column(nx, wall, fluid), n_threads=1)
    t0 = time.perf_counter()
    sim.advance(t)
    return bytes(sim.save_state()), time.perf_counter() - t0


def warmed(wall: str, threads: int, nx: int = NX_MAIN, fluid: str = "default") -> sphwall.Simulation:
    """A world on `threads` threads, loaded with the warmed state."""
    state, _ = warm_state(wall, nx, fluid=fluid)
    sim = sphwall.Simulation(column(nx, wall, fluid), n_threads=threads)
    sim.load_state(state)
    return sim


def profile_info(sim: sphwall.Simulation) -> dict:
    """The library's profile of the steps since the last reset, per fluid particle-step."""
    p = sim.profile()
    ps = p.steps * sim.fluid_count
    fluid_s = p.seconds["fluid"]
    return {
        "profile_steps": p.steps,
        "rate_evaluations": p.rate_evaluations,
        "fluid_pairs": p.fluid_pairs,
        "profile_seconds": dict(p.seconds),
        "stage_s_per_particle_step": {k: v / ps for k, v in p.seconds.items()} if ps else {},
        "pairs_per_second": p.fluid_pairs / fluid_s if fluid_s > 0 else None,
        "pairs_per_particle": p.fluid_pairs / (p.rate_evaluations * sim.fluid_count) if p.rate_evaluations else None,
    }


class StageClock:
    """A pytest-benchmark timer that reads the library's own clock of one
    stage: the cumulative seconds of that stage in the attached world's
    profile. With it, a benchmark of whole steps times only that stage."""

    __name__ = "StageClock"

    def __init__(self):
        self.sim = None
        self.stage = None

    def attach(self, sim: sphwall.Simulation, stage: str) -> None:
        self.sim, self.stage = sim, stage

    def __call__(self) -> float:
        return self.sim.profile().seconds[self.stage] if self.sim is not None else time.perf_counter()


STAGE_CLOCK = StageClock()


# -- what else runs on the machine --------------------------------------------------


def _cpu_busy() -> tuple[float, float]:
    """(busy seconds of all CPUs, this process's CPU seconds) so far."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    tick = os.sysconf("SC_CLK_TCK")
    idle = v[3] + (v[4] if len(v) > 4 else 0)  # idle + iowait
    busy = (sum(v[:8]) - idle) / tick  # user..steal, without guest (counted in user)
    t = os.times()
    return busy, t.user + t.system


class Load:
    """The machine's load over a stretch of time: the load average at both
    ends, and the CPU cores that other processes kept busy meanwhile."""

    def __init__(self):
        self.start = time.perf_counter()
        self.busy0, self.own0 = _cpu_busy()
        self.loadavg0 = os.getloadavg()

    def info(self) -> dict:
        wall = time.perf_counter() - self.start
        busy, own = _cpu_busy()
        other = (busy - self.busy0) - (own - self.own0)
        return {
            "loadavg_before": self.loadavg0[0],
            "loadavg_after": os.getloadavg()[0],
            "other_cores": max(0.0, other / wall) if wall > 0 else None,
            "seconds": wall,
        }


# -- the fluid loop's work --------------------------------------------------------------


CELL_SPLIT = 4  # libsph's SPH_CELL_SPLIT: cells are 2h / CELL_SPLIT wide
ROW_SPLIT = 1  # libsph's SPH_ROW_SPLIT: and 2h / ROW_SPLIT tall
VEC = 4  # libsph's SPH_VEC: lanes per vector


def candidates(sim: sphwall.Simulation) -> float:
    """Lanes the fluid loop (fluid.c, fluid_pairs_half) computes for the
    current positions, inside the support or not: each fluid particle meets
    the later entries of its cell and those of the next CELL_SPLIT cells of its
    row, and in each of the ROW_SPLIT rows above the cells under the chord of
    its support at that row's lower edge; every run rounded up to whole
    vectors of VEC lanes. The grid is the library's: over the particles' box
    grown by 2h."""
    x, y = sim.field("x"), sim.field("y")
    nf, S, R, h = sim.fluid_count, CELL_SPLIT, ROW_SPLIT, sim.h
    cw, ch = 2.0 * h / S, 2.0 * h / R

    def grid(v, cell):
        lo, hi = v.min() - 2.0 * h, v.max() + 2.0 * h
        nc = max(1, min(16384, int(numpy.ceil((hi - lo) / cell))))
        return lo, nc, lambda u: numpy.clip(numpy.floor((u - lo) * (1.0 / cell)), 0, nc - 1).astype(numpy.int64)

    xlo, ncx, xcoord = grid(x, cw)
    ylo, ncy, ycoord = grid(y, ch)
    cx, cy = xcoord(x), ycoord(y)
    total = numpy.zeros((ncy, ncx))
    numpy.add.at(total, (cy, cx), 1.0)
    run = numpy.concatenate([numpy.zeros((ncy, 1)), numpy.cumsum(total, axis=1)], axis=1)  # run[r, c]: before cell c

    def vectors(count):
        return numpy.ceil(count / VEC) * VEC

    # a fluid particle's rank in its cell: a cell holds its entries by index, the fluid ones first
    fx, fy, fcx, fcy = x[:nf], y[:nf], cx[:nf], cy[:nf]
    cell = fcy * ncx + fcx
    order = numpy.argsort(cell, kind="stable")
    first = numpy.searchsorted(cell[order], cell[order], side="left")
    rank = numpy.empty(nf, dtype=numpy.int64)
    rank[order] = numpy.arange(nf) - first
    own = total[fcy, fcx] - rank - 1 + run[fcy, numpy.minimum(fcx + S, ncx - 1) + 1] - run[fcy, fcx + 1]
    lanes = vectors(own)
    for r in range(1, R + 1):
        row = fcy + r
        ok = row < ncy
        dy = ylo + row * ch - fy - 1e-6 * ch
        ok &= dy < 2.0 * h
        half = numpy.where(dy > 0.0, numpy.sqrt(numpy.maximum(4.0 * h * h - dy * dy, 0.0)), 2.0 * h) + 1e-6 * cw
        rr = numpy.minimum(row, ncy - 1)
        count = run[rr, xcoord(fx + half) + 1] - run[rr, xcoord(fx - half)]
        lanes += numpy.where(ok, vectors(count), 0.0)
    return float(numpy.sum(lanes))


# -- the machine's peak (benchmarks/peak.c) -----------------------------------------------


def peak_exe() -> Path:
    return Path(os.environ.get("SPH_BENCH_PEAK", ROOT / "build" / "bench" / "peak"))


def run_peak(threads: int = 2) -> dict:
    out = subprocess.run([str(peak_exe()), str(threads)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def extension_path() -> Path:
    return Path(sphwall._sph.__file__)


_INSN = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$")
_MEM = re.compile(r"-?(0x[0-9a-f]+)?\([^)]*\)")


def fluid_loop_instructions(lib: Path | None = None) -> dict:
    """The instruction mix of the vector loop of the fluid loop for the eddy
    viscosity (the default), read from the disassembly of a build (default:
    the extension the benchmarks run). fluid_pairs_half is inlined into the
    row loops (sph_fluid_rates._omp_fn.*); among their loops (backward
    branches), the eddy one's vector body is the innermost with the most
    vsqrtpd: two per vector of lanes (q, and |v|/r of Eq. 10), where the other
    viscosities have one."""
    lib = lib or extension_path()
    text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(lib)], check=True, capture_output=True,
                          text=True).stdout
    best = None
    for func in re.split(r"\n(?=[0-9a-f]+ <)", text):
        head = func.split("\n", 1)[0]
        if "<fluid_pairs_half" not in head and "<sph_fluid_rates" not in head:
            continue
        insns = []
        for line in func.splitlines()[1:]:
            mm = _INSN.match(line)
            if mm:
                insns.append((int(mm.group(1), 16), mm.group(2), mm.group(3)))
        addr = {a: k for k, (a, _, _) in enumerate(insns)}
        for k, (a, op, args) in enumerate(insns):
            tgt = re.match(r"([0-9a-f]+) <", args)
            if not op.startswith("j") or not tgt:
                continue
            t = int(tgt.group(1), 16)
            if t >= a or t not in addr:
                continue
            body = insns[addr[t]:k + 1]
            key = (sum(1 for _, o, _ in body if o.startswith("vsqrtpd")), -len(body))  # the innermost such loop
            if best is None or key > best[0]:
                best = (key, head, body)
    if best is None or best[0][0] == 0:
        return {}
    _, head, body = best
    count: dict[str, int] = {}
    loads = stores = stack = 0
    width = 0
    for _, op, args in body:
        count[op] = count.get(op, 0) + 1
        args = re.sub(r"(\{%k\d\}|\{z\})+$", "", args.split("#")[0].strip())
        if "%zmm" in args:
            width = max(width, 8)
        elif "%ymm" in args:
            width = max(width, 4)
        mem = _MEM.search(args)
        if not op.startswith("v") or not mem:
            continue
        if "%rsp" in mem.group(0) or "%rip" in mem.group(0):
            stack += 1  # a constant, or a value spilled to the stack
        elif args.endswith(mem.group(0)):
            stores += 1  # AT&T order: the destination is last
        else:
            loads += 1

    def n(*prefix):
        return sum(v for k, v in count.items() if k.startswith(prefix))

    vectors = n("vsqrtpd") // 2  # two square roots per vector of lanes
    return {
        "library": str(lib),
        "function": head.split(" ", 1)[-1].strip(" <>:"),
        "instructions": len(body),
        "vector_width": width,
        "lanes_per_iteration": vectors * width,
        "add": n("vaddpd", "vsubpd"),
        "mul": n("vmulpd"),
        "div": n("vdivpd"),
        "sqrt": n("vsqrtpd"),
        "max_min": n("vmaxpd", "vminpd"),
        "compare_blend_mask": n("vcmp", "vblend", "knot", "kand", "kor", "kmov", "vxorpd", "vandpd"),
        "gathers": n("vgather"),
        "scatters": n("vscatter"),
        "loads": loads,
        "stores": stores,
        "stack_accesses": stack,
        "mix": dict(sorted(count.items(), key=lambda kv: -kv[1])),
    }


def git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def cache_kib(level: int) -> int | None:
    """The data or unified cache of cpu0 at that level, in KiB (sysfs)."""
    base = Path("/sys/devices/system/cpu/cpu0/cache")
    for d in sorted(base.glob("index*")):
        try:
            if int((d / "level").read_text()) == level and (d / "type").read_text().strip() != "Instruction":
                size = (d / "size").read_text().strip()
                return int(size[:-1]) * (1024 if size.endswith("M") else 1) if size[-1] in "KM" else int(size) // 1024
        except (OSError, ValueError):
            continue
    return None


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"
