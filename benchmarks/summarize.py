"""The speed report: reads the pytest-benchmark JSON of `make bench` and
writes README.md and PNG figures into the output folder.

    python benchmarks/summarize.py reports/speed/bench.json reports/speed

Every number in the report comes from the JSON; the only constants here are
the targets of the issue and the counts of the fluid loop's data columns,
read off libsph/src/fluid.c (see FLUID_COLUMNS)."""
from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Issue 17's targets: the 2D column, np = 10,000, the non-discrete wall.
TARGETS = {1: 15e6, 2: 30e6}  # particle-steps per second on 1 and 2 threads
TARGET_WALL = "nondiscrete"
# issue 17's other bounds that make bench measures (done_when_section)
SECOND_THREAD_GAIN = 1.8  # at np = 5,000, the non-discrete wall
TABLE2_RATE = 5e6  # every wall with Table 2's fluid, Verlet, one thread
BYTES_PER_PARTICLE = 300  # at 1 M particles
COST_GROWTH = 1.3  # cost per particle-step from 2,500 to 1,000,000 particles, 1 and 2 threads

# The fluid stage's data per particle and rate evaluation (fluid.c): the packed
# copy has 7 columns (x, y, vx, vy, rho, p/rho^2, fluid flag) of 8 bytes, read
# by the loop where they lie (each particle's row and the row above are
# contiguous runs), and 4 accumulators (ax, ay, drho, the flux's diagonal) in
# the same order, read and written back.
FLUID_COLUMNS = 7
RATE_COLUMNS = 4
COMPULSORY_BYTES = 8 * (FLUID_COLUMNS + 2 * RATE_COLUMNS)  # once per particle: read the data, update the rates

STAGE_COLOURS = {"neighbours": "#4c72b0", "fluid": "#dd8452", "wall": "#55a868", "integrate": "#c44e52",
                 "check": "#8172b3"}
THREAD_COLOURS = {1: "#4c72b0", 2: "#dd8452"}


def fmt(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "–"
    if x == 0:
        return "0"
    return f"{x:.{digits}g}" if abs(x) < 10 ** digits else f"{x:,.0f}"


def mega(x: float | None) -> str:
    return "–" if x is None else f"{x / 1e6:.2f}"


def table(head: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


class Bench:
    def __init__(self, path: Path):
        self.d = json.loads(path.read_text())
        self.all = self.d["benchmarks"]

    def group(self, g: str) -> list[dict]:
        return [b for b in self.all if b["group"] == g]

    def one(self, g: str, **kw) -> dict | None:
        for b in self.group(g):
            if all(b["extra_info"].get(k) == v for k, v in kw.items()):
                return b
        return None


def rate(b: dict, which: str = "median") -> float:
    """Particle-steps per second of a whole-step benchmark, from its round time."""
    e = b["extra_info"]
    return e["steps_per_round"] * e["fluid"] / b["stats"][which]


def ns_pps(b: dict, which: str = "median") -> float:
    return 1e9 / rate(b, which)


def methods_of(bench: Bench) -> list[str]:
    return bench.d["machine_info"].get("sphwall", {}).get("methods") or sorted(
        {b["extra_info"]["wall"] for b in bench.group("steps")})


# -- the sections ----------------------------------------------------------------------


def cpu_line(mi: dict) -> str:
    """Model, cores, x86 family/model and widest vector ISA: the VM's model name alone ("AMD EPYC") does not
    tell one host generation from the next, and the fluid loop's speed follows the vector width."""
    s, cpu = mi.get("sphwall", {}), mi.get("cpu", {})
    flags = set(cpu.get("flags", []))
    isa = "AVX-512" if "avx512f" in flags else "AVX2" if "avx2" in flags else "no AVX2"
    return (f"{s.get('cpu_model', '?')}, {s.get('cpus', '?')} cores, family {cpu.get('family', '?')} model "
            f"{cpu.get('model', '?')}, {isa} ({cpu.get('hz_advertised_friendly', '?')} advertised)")


def header(bench: Bench) -> str:
    mi = bench.d["machine_info"]
    s = mi.get("sphwall", {})
    ses = bench.d.get("sphwall_session", {})
    load = ses.get("load", {})
    commit = s.get("commit_short", "?") + (" (with uncommitted changes)" if s.get("dirty") else "")
    lines = [
        "# Speed of libsph",
        "",
        "Written by `make bench` (benchmarks/, pytest-benchmark; mk/bench.mk) from "
        "[`bench.json`](bench.json). Every number below is measured in that run.",
        "",
        table(["", ""], [
            ["date (UTC)", s.get("date", bench.d.get("datetime", "?"))],
            ["commit", commit],
            ["CPU", cpu_line(mi)],
            ["threads", "1 and 2 (each world's n_threads); OMP settings: "
                        + (", ".join(f"{k}={v}" for k, v in s.get("omp_env", {}).items()) or "defaults")],
            ["extension", f"`{Path(s.get('extension', '?')).name}` (sphwall {s.get('sphwall_version', '?')})"],
            ["pytest-benchmark", bench.d.get("version", "?")],
            ["benchmarks' duration", f"{ses.get('seconds', 0) / 60:.1f} min"],
            ["load average", f"{fmt(load.get('loadavg_before'))} at the start, "
                             f"{fmt(ses.get('loadavg_end', [None])[0])} at the end"],
            ["other processes", f"kept {fmt(load.get('other_cores'), 2)} of the {s.get('cpus', '?')} cores busy "
                                "on average during the run"],
        ]),
        "> **A shared machine.** This is a 2-core virtual machine shared with other work (test suites, "
        "fuzzers, report runs). Each benchmark records the cores that other processes kept busy while it "
        "ran (`other_cores` in its extra_info, from /proc/stat less this process's CPU time); tables show "
        "it where it matters. With one of the two cores taken by someone else, a 2-thread world loses far "
        "more than half: its threads meet at a barrier in every parallel loop (the fluid loop's 2 colours of "
        "rows are 2 per evaluation), and one thread waits for the other to be scheduled. The best "
        "round is the nearest to an idle machine; the median is what a user of this machine got.",
        "",
    ]
    return "\n".join(lines) + "\n"


def targets_section(bench: Bench) -> str:
    if not bench.group("steps"):
        return ""
    rows = []
    for t, goal in TARGETS.items():
        b = bench.one("steps", wall=TARGET_WALL, threads=t)
        c = bench.one("c-driver", threads=t, wait="default")
        cp = bench.one("c-driver", threads=t, wait="passive")
        if not b:
            continue
        rb, rm = rate(b, "min"), rate(b)
        ok = "yes" if rm >= goal else ("best round only" if rb >= goal else "no")
        rows.append([f"{t} thread{'s' if t > 1 else ''}", mega(goal), mega(rm), mega(rb),
                     mega(c["extra_info"]["median_particle_steps_per_second"]) if c else "–",
                     mega(c["extra_info"]["best_particle_steps_per_second"]) if c else "–",
                     mega(cp["extra_info"]["best_particle_steps_per_second"]) if cp else "–", ok,
                     fmt(b["extra_info"]["load"]["other_cores"], 2)])
    e = (bench.one("steps", wall=TARGET_WALL) or {}).get("extra_info", {})
    s = [
        "## The targets",
        "",
        f"The 2D Martin & Moyce column, n² = 2, np = {e.get('fluid', '?'):,} (71 × 142, the square lattice "
        f"nearest 10,000), non-discrete wall, after the collapse has run to t = {fmt(e.get('warm_t'))} s; "
        f"rounds of {e.get('steps_per_round', '?')} steps. Million particle-steps per second:",
        "",
        table(["threads", "target", "median", "best round", "C driver, median", "C driver, best",
               "C driver, best, passive wait", "met (median)", "other cores busy"], rows),
        "The *C driver* is `build/bench_column` (libsph/bench/column.c, `make bench-c`) on the same column, "
        "linked with the Makefile's build of the library; it warms up for a quarter of its steps from rest. "
        "*Passive wait*: the same with `OMP_WAIT_POLICY=passive`, where a thread that reaches a barrier "
        "sleeps at once instead of spinning first.",
        "",
        limits_summary(bench),
    ]
    return "\n".join(s) + "\n" + wrapv_note(bench)


def second_thread_data(bench: Bench) -> dict:
    """wall -> the second thread's gain at the small np of test_second_thread: the median of the paired
    rounds' ratios (each 1-thread round against the 2-thread round right after it) and best against best."""
    out = {}
    for b in bench.group("second-thread"):
        e = b["extra_info"]
        one, two = e["round_seconds"]["1"], e["round_seconds"]["2"]
        out[e["wall"]] = dict(fluid=e["fluid"], paired=statistics.median(a / b for a, b in zip(one, two)),
                              best=min(one) / min(two), other=e["load"]["other_cores"])
    return out


def done_when_section(bench: Bench, methods: list[str]) -> str:
    """Issue 17's bounds that make bench measures, each against this run's figure."""
    rows = []

    def row(what: str, bound: str, measured: str, ok: bool | None) -> None:
        rows.append([what, bound, measured, "–" if ok is None else ("yes" if ok else "**no**")])

    for t, goal in TARGETS.items():
        b = bench.one("steps", wall=TARGET_WALL, threads=t)
        if b:
            row(f"non-discrete wall, np = {b['extra_info']['fluid']:,}, {t} thread{'s' if t > 1 else ''}",
                f">= {mega(goal)} M particle-steps/s", f"{mega(rate(b))} (best round {mega(rate(b, 'min'))})",
                rate(b) >= goal)
    st = second_thread_data(bench)
    if TARGET_WALL in st:
        g = st[TARGET_WALL]
        row(f"non-discrete wall, np = {g['fluid']:,}: the second thread's gain", f">= {SECOND_THREAD_GAIN}x",
            f"{g['paired']:.2f}x (paired rounds' median; best against best {g['best']:.2f}x)",
            g["paired"] >= SECOND_THREAD_GAIN)
    for w in methods:
        b = bench.one("steps-table2", wall=w)
        if b:
            row(f"{w}, Table 2's fluid, Verlet, 1 thread", f">= {mega(TABLE2_RATE)} M fluid particle-steps/s",
                f"{mega(rate(b))} (best round {mega(rate(b, 'min'))})", rate(b) >= TABLE2_RATE)
    mem = [(bench.one("memory", wall=w), w) for w in methods]
    mem = [(b["extra_info"]["bytes_per_fluid_particle"], w, b["extra_info"]["large"]["fluid"]) for b, w in mem if b]
    if mem:
        worst = max(mem)
        row(f"memory at {worst[2]:,} particles, every wall", f"<= {BYTES_PER_PARTICLE} bytes per particle",
            f"{worst[0]:.0f} at most ({worst[1]})", worst[0] <= BYTES_PER_PARTICLE)
    data = scaling_data(bench)
    for t in THREAD_COLOURS:
        gs = sorted((growth(v), w) for (w, tt), v in data.items() if tt == t)
        if gs:
            v = data[(gs[-1][1], t)]
            row(f"cost per particle-step from {v[0][0]:,} to {v[-1][0]:,} particles, {t} thread{'s' if t > 1 else ''}, "
                "every wall", f"grows <= {COST_GROWTH}x",
                f"{gs[-1][0]:.2f}x at most ({gs[-1][1]})" + "".join(f", {w} {g:.2f}" for g, w in gs[:-1]),
                gs[-1][0] <= COST_GROWTH)
    if not rows:
        return ""
    row("SPHysics' own case: 10x SPHysics 2D and DualSPHysics", "", "measured by `make peers` (reports/fidelity)", None)
    row("`make report` on 2 cores", "<= 10 min", "printed at the end of `make report`", None)
    return "\n".join([
        "## Issue 17's bounds, as this run measured them",
        "",
        "Each bound of issue 17 that `make bench` measures, against this run's figure: medians decide (the "
        "best round is the figure nearest to an idle machine), the second thread's gain is the median of "
        "the ratios of paired rounds (a 1-thread and a 2-thread world from the same state, their rounds "
        "alternating: benchmarks/test_bench_threads.py), and the cost's growth with np compares best rounds "
        "taken in turn across the sizes (below).",
        "",
        table(["bound", "issue 17", "this run", "met"], rows),
    ]) + "\n"


def limits_summary(bench: Bench) -> str:
    """What limits the rate: the floor the divider puts under the fluid loop."""
    r = roofline_data(bench)
    if not r:
        return ""
    floor = max(r["t_arith"], r["t_div"]) * r["lanes_per_particle"]  # ns per particle and evaluation
    b1 = bench.one("steps", wall=TARGET_WALL, threads=1)
    sp = b1["extra_info"]["stage_s_per_particle_step"]
    rest = (sum(sp.values()) - sp["fluid"]) * 1e9  # the other stages, ns per particle-step
    return (
        "**What limits it.** The fluid stage is "
        f"{100 * sp['fluid'] / sum(sp.values()):.0f}% of a step on one thread. Its loop computes "
        f"{r['lanes_per_particle']:.1f} lanes per particle, of which {100 * r['e']['inside_fraction']:.0f}% are "
        "inside the support, and each lane has a division and 2 square roots: at this machine's measured "
        f"divider throughput those alone take {r['t_div']:.2f} ns per lane (the {r['arith']:.0f} adds and "
        f"multiplies need {r['t_arith']:.2f} ns at the mul+add peak), so the fluid loop cannot go below "
        f"{floor:.0f} ns per particle-step on one core: **{1e3 / floor:.1f} M particle-steps/s at most** "
        f"even if the rest of the step were free (it takes {max(rest, 0):.0f} ns now), against the target's "
        f"{1e9 / TARGETS[1]:.0f} ns. It runs at {r['ns_lane']:.1f} ns per lane. The levers: fewer lanes outside "
        "the support (the runs are rounded up to whole vectors of 4), fewer square roots, and the stages other than "
        "the fluid one, which take a larger share on 2 threads. See *How far from the machine's limit*."
        "\n")


def wrapv_note(bench: Bench) -> str:
    ext, c = bench.d.get("sphwall_fluid_loop", {}), bench.d.get("sphwall_fluid_loop_c", {})
    if not ext or not ext.get("gathers"):
        return ""
    b1, c1 = bench.one("steps", wall=TARGET_WALL, threads=1), bench.one("c-driver", threads=1, wait="default")
    ratio = (c1["extra_info"]["best_particle_steps_per_second"] / rate(b1, "min")) if b1 and c1 else None
    return (
        "**The Python extension's fluid loop is not the Makefile's.** In the extension the benchmarks run, "
        f"the eddy-viscosity loop of `fluid_pairs_half` is compiled with {ext['gathers']} `vgatherdpd` and "
        f"{ext['scatters']} `vscatterdpd` per {ext['lanes_per_iteration']} lanes; the Makefile's "
        f"`build/libsph.so` has {c.get('gathers', '?')} gathers: contiguous loads. The cause is Python's own "
        "compile flags, which setuptools puts before the extension's: they include `-fwrapv`, under which "
        "the `int` loop index may wrap and the compiler can no longer prove `px[kk]` contiguous. "
        + (f"The C driver runs the same column {ratio:.2f} times as fast (best rounds, 1 thread). " if ratio
           else "")
        + "Adding `-fno-wrapv` to the extension's flags (bindings/sphwall_build.py, after the others) or a "
        "`ptrdiff_t` index in the loop would give the extension the Makefile's loop.\n\n"
    )


def steps_section(bench: Bench, methods: list[str]) -> str:
    if not bench.group("steps"):
        return ""
    rows = []
    for w in methods:
        for t in (1, 2):
            b = bench.one("steps", wall=w, threads=t)
            if not b:
                continue
            e = b["extra_info"]
            rows.append([w, t, f"{e['fluid']:,} + {e['particles'] - e['fluid']:,}", mega(rate(b)),
                         mega(rate(b, "min")), fmt(ns_pps(b)), mega(e["pairs_per_second"]),
                         fmt(e["pairs_per_particle"]), fmt(e["load"]["other_cores"], 2)])
    return "\n".join([
        "## Whole steps, each wall method",
        "",
        "Particle-steps count fluid particles only (the wall particles of the particle methods are work, "
        "not output). Pair interactions are the library's count of ordered fluid pairs closer than 2h "
        "(`profile().fluid_pairs`, each computed pair counts twice: the loop applies Newton's third law) "
        "per second of the fluid stage.",
        "",
        table(["wall", "threads", "fluid + wall particles", "M particle-steps/s (median)", "best round",
               "ns per particle-step", "M pairs/s (fluid stage)", "pairs per particle", "other cores busy"],
              rows),
        "![particle-steps and pairs per second](throughput.png)",
        "",
    ]) + "\n"


FLUID_SECTIONS = {
    "table2": ("Whole steps with Table 2's fluid, each wall method",
               "Laminar + SPS viscosity, the Shepard filter every 30 steps, no density diffusion, Verlet, one "
               "thread: the fluid reports/martin_moyce runs the particle walls with (issue 17's target: 5 M "
               "particle-steps/s)."),
    "dualsphysics": ("Whole steps with DualSPHysics' fluid, its walls",
                     "The peers' as-dualsphysics variant (experiments/peers/libsph_side.py): Tait, symplectic, "
                     "artificial viscosity 0.1, DualSPHysics' pair forms (rho-product, density-ratio, tensile) "
                     "and time-step rule, no Shepard filter, no density diffusion, one thread."),
}


def fluid_section(bench: Bench, methods: list[str], fluid: str) -> str:
    """test_steps_fluid: each wall with one of the other fluids, one thread, and its stages."""
    group = f"steps-{fluid}"
    if not bench.group(group):
        return ""
    rows = []
    for w in methods:
        b = bench.one(group, wall=w)
        if not b:
            continue
        e = b["extra_info"]
        per = e["stage_s_per_particle_step"]
        rows.append([w, mega(rate(b)), mega(rate(b, "min")), fmt(ns_pps(b))]
                    + [fmt(1e9 * per.get(s, 0.0)) for s in STAGE_COLOURS] + [fmt(e["load"]["other_cores"], 2)])
    title, text = FLUID_SECTIONS[fluid]
    return "\n".join([
        f"## {title}",
        "",
        text + " Stages in ns per fluid particle-step (the library's profile of the timed rounds).",
        "",
        table(["wall", "M particle-steps/s (median)", "best round", "ns per particle-step"] + list(STAGE_COLOURS)
              + ["other cores busy"], rows),
        "",
    ]) + "\n"


def section_3d(bench: Bench) -> str:
    """test_steps_3d: the 3D still tank with each wall method that steps in 3D, 1 and 2 threads."""
    runs = bench.group("steps-3d")
    if not runs:
        return ""
    rows = []
    for b in sorted(runs, key=lambda b: (b["extra_info"]["wall"], b["extra_info"]["threads"])):
        e = b["extra_info"]
        per = e["stage_s_per_particle_step"]
        rows.append([e["wall"], e["threads"], e["fluid"], e["particles"], mega(rate(b)), mega(rate(b, "min")),
                     fmt(ns_pps(b))] + [fmt(1e9 * per.get(s, 0.0)) for s in STAGE_COLOURS])
    return "\n".join([
        "## 3D (test_steps_3d)",
        "",
        "The 3D still tank of sphwall.builtin3d (28 x 14 x 14 fluid particles, z up), each wall method that steps "
        "in 3D. Issue 19's target: 2 M particle-steps/s on one thread with the non-discrete wall. Stages in ns per "
        "fluid particle-step.",
        "",
        table(["wall", "threads", "fluid", "particles", "M particle-steps/s (median)", "best round",
               "ns per particle-step"] + list(STAGE_COLOURS), rows),
        "",
    ]) + "\n" + memory_3d_section(bench)


def memory_3d_section(bench: Bench) -> str:
    """test_memory_3d: the resident memory a 3D world adds per particle (benchmarks/memory.py 3d)."""
    runs = bench.group("memory-3d")
    if not runs:
        return ""
    rows = [[e["wall"], f"{e['bytes_per_fluid_particle']:.0f}", f"{e['bytes_per_particle']:.0f}",
             f"{e['state_bytes_per_particle']:.0f}", f"{(e['large']['rss_stepped'] - e['large']['rss_before']) / 2 ** 20:.0f}"]
            for e in sorted((b["extra_info"] for b in runs), key=lambda e: e["wall"])]
    e = runs[0]["extra_info"]
    return "\n".join([
        "Memory in 3D (test_memory_3d): the resident memory a world of the 3D still tank adds, created and "
        f"stepped 3 times in a fresh process, at {e['small']['fluid']:,} and {e['large']['fluid']:,} fluid "
        "particles; the difference over the difference in particles.",
        "",
        table(["wall", "bytes per fluid particle", "per particle (fluid + wall)", "checkpoint state per particle",
               f"MiB at {e['large']['fluid']:,}"], rows),
        "",
    ]) + "\n"


def profile_section(bench: Bench, methods: list[str]) -> str:
    if not bench.group("steps"):
        return ""
    stages = list(STAGE_COLOURS)
    rows = []
    for w in methods:
        for t in (1, 2):
            b = bench.one("steps", wall=w, threads=t)
            if not b:
                continue
            sp = b["extra_info"]["stage_s_per_particle_step"]
            tot = sum(sp.values())
            rows.append([w, t] + [f"{sp[s] * 1e9:.1f} ({100 * sp[s] / tot:.0f}%)" for s in stages]
                        + [f"{tot * 1e9:.1f}"])
    srows = []
    for w in methods:
        for t in (1, 2):
            cells = []
            for s in stages:
                b = bench.one(f"stage-{s}", wall=w, threads=t)
                if not b:
                    cells.append("–")
                    continue
                e = b["extra_info"]
                per = e["steps_per_round"] * e["fluid"]
                cells.append(f"{b['stats']['median'] / per * 1e9:.1f} [{b['stats']['min'] / per * 1e9:.1f}]")
            srows.append([w, t] + cells)
    cover = []
    for b in bench.group("steps"):
        e = b["extra_info"]
        cover.append(sum(e["profile_seconds"].values()) / b["stats"]["total"])
    return "\n".join([
        "## Per-stage profile",
        "",
        "The library times its own stages (`sph_world_profile`): *neighbours* (particle box, cell list, "
        "Eq. 7 pressures, packed copy), *fluid* (the particle–particle rates), *wall* (the wall method's "
        "hooks), *integrate* (renormalisation, gravity, the time step, the update), *check* (blow-up "
        "checks). Nanoseconds per fluid particle-step over the timed rounds of the whole-step benchmarks "
        f"(the stages cover {100 * min(cover):.1f}–{100 * max(cover):.1f}% of the rounds' time):" if cover else "",
        "",
        table(["wall", "threads"] + stages + ["sum"], rows),
        "The stage benchmarks (`test_bench_stages.py`): the library has no entry point per stage, so each "
        "one runs whole steps with the library's clock of that stage as pytest-benchmark's timer "
        "(`speed.StageClock`): its statistics are those of the stage alone. Median [best] ns per "
        "particle-step:",
        "",
        table(["wall", "threads"] + stages, srows),
        "![per-stage profile](profile.png)",
        "",
    ]) + "\n"


def walls_section(bench: Bench, methods: list[str]) -> str:
    if not bench.group("steps"):
        return ""
    rows = []
    for t in (1, 2):
        ref = bench.one("steps", wall=TARGET_WALL, threads=t)
        if not ref:
            continue
        rw = ref["extra_info"]["stage_s_per_particle_step"]["wall"]
        rs = ns_pps(ref)
        for w in methods:
            b = bench.one("steps", wall=w, threads=t)
            if not b:
                continue
            e = b["extra_info"]
            sw = e["stage_s_per_particle_step"]["wall"]
            nb = e["stage_s_per_particle_step"]["neighbours"]
            rows.append([w, t, f"{(e['particles'] - e['fluid']) / e['fluid']:.2f}", f"{sw * 1e9:.1f}",
                         f"{sw / rw:.1f}", f"{nb * 1e9:.1f}", f"{ns_pps(b):.1f}", f"{ns_pps(b) / rs:.2f}"])
    return "\n".join([
        "## The particle walls per fluid particle, beside the non-discrete wall",
        "",
        "The wall stage's cost and the whole step's, per fluid particle-step (np = 10,082; wall particles "
        "per fluid particle in the third column: they also enter the cell list and the packed copy, "
        "the *neighbours* stage):",
        "",
        table(["wall", "threads", "wall particles per fluid particle", "wall stage ns", "× non-discrete",
               "neighbours ns", "whole step ns", "× non-discrete"], rows),
    ]) + "\n"


def scaling_data(bench: Bench) -> dict:
    """(wall, threads) -> [(np, median ns, best ns, the size's record)] by np, from the interleaved rounds of
    test_scaling (extra_info["sizes"]); an older JSON has one benchmark per size."""
    out: dict = {}
    for b in bench.group("scaling"):
        e = b["extra_info"]
        key = (e["wall"], e["threads"])
        if "sizes" in e:
            for r in e["sizes"]:
                per = 1e9 / (r["steps_per_round"] * r["fluid"])
                out.setdefault(key, []).append(
                    (r["fluid"], statistics.median(r["round_seconds"]) * per, min(r["round_seconds"]) * per, r))
        else:
            out.setdefault(key, []).append((e["fluid"], ns_pps(b), ns_pps(b, "min"), e))
    for v in out.values():
        v.sort(key=lambda r: r[0])
    return out


def growth(v: list) -> float:
    """The cost per particle-step's largest growth over the smallest world's, best rounds (issue 17's bound)."""
    return max(r[2] for r in v) / v[0][2]


def l2_kib(bench: Bench) -> int | None:
    kib = bench.d["machine_info"].get("sphwall", {}).get("l2_kib")
    if kib is None:  # an older JSON: this machine's
        sys.path.insert(0, str(Path(__file__).parent))
        try:
            from speed import cache_kib  # noqa: PLC0415
        except ImportError:
            return None
        kib = cache_kib(2)
    return kib


def flatness(bench: Bench, data: dict) -> str:
    """Cost per particle-step of the largest worlds against the smallest (non-discrete, 1 thread)."""
    v = data.get((TARGET_WALL, 1), [])
    if len(v) < 4:
        return ""
    small = statistics.median(r[2] for r in v[:len(v) // 2])
    large = statistics.median(r[2] for r in v[-2:])
    kib = l2_kib(bench)
    per = 8 * (FLUID_COLUMNS + RATE_COLUMNS)
    fit = (f" ({kib:,} KiB: those of about {kib * 1024 // per:,} particles at {per} bytes each)"
           if kib else "")
    return (f"On one thread with the non-discrete wall the median over the smaller half of the sizes is "
            f"{small:.0f} ns per particle-step and over the two largest {large:.0f} ns ({large / small:.2f} times). "
            "It grows where the packed copy and the rates stop fitting in the core's L2" + fit + ", and the "
            "loop's runs read them from further out. Between "
            "neighbouring sizes the best rounds also move with the host's clock, which this VM does not hold "
            "still (the peak benchmark's clock is printed below).")


def scaling_section(bench: Bench, methods: list[str]) -> str:
    data = scaling_data(bench)
    if not data:
        return ""
    keys = [(w, t) for w in methods for t in (1, 2) if (w, t) in data]
    sizes = sorted({r[0] for v in data.values() for r in v})
    rows = []
    for n in sizes:
        row = [f"{n:,}"]
        for k in keys:
            r = [x for x in data[k] if x[0] == n]
            row.append(f"{r[0][2]:.0f} ({r[0][1]:.0f})" if r else "–")
        rows.append(row)
    rows.append([f"largest / {sizes[0]:,}, best rounds"] + [f"**{growth(data[k]):.2f}**" for k in keys])
    for label, i in (("largest / smallest, best rounds", 2), ("largest / smallest, medians", 1)):
        ratio_row = [label]
        for k in keys:
            c = [x[i] for x in data[k]]
            ratio_row.append(f"{max(c) / min(c):.2f}")
        rows.append(ratio_row)
    big = [x for x in data.get((TARGET_WALL, 1), []) if x[0] == sizes[-1]]
    e = bench.group("scaling")[0]["extra_info"]
    first = data[keys[0]][0][3]
    interleaved = "sizes" in e
    return "\n".join([
        "## Cost against np",
        "",
        f"The n² = 2 column with a finer d0, {sizes[0]:,} to {sizes[-1]:,} fluid particles; each world "
        f"starts from rest and is timed after {e['warm_steps']} steps and an untimed round (the state is "
        "the lattice's, nearly at rest: this is the cost of the data structures, not of the flow). "
        f"{e['rounds']} rounds of about {first['steps_per_round'] * first['fluid']:,} particle-steps (at least one "
        "step)" + (", the sizes of one wall and thread count taking their rounds in turn (round r of every size "
                   "before round r + 1 of any), so that a slow spell of this host's clock spreads over the sizes "
                   "instead of reading as the cost of one" if interleaved else "") + ". "
        "ns per fluid particle-step, best round (median); the cost per particle-step should stay "
        f"flat. The first ratio row is issue 17's bound ({COST_GROWTH}): the largest cost over np against the "
        f"smallest world's; the others are the largest over the smallest value. The best "
        "rounds are the measure of the code here: on this shared machine a median can take in a burst of "
        "someone else's work.",
        "",
        table(["np"] + [f"{w}, {t} thr." for w, t in keys], rows),
        (f"At {sizes[-1]:,} particles a step takes {big[0][2] * sizes[-1] * 1e-9:.2f} s on one thread (best round)."
         if big else ""),
        flatness(bench, data),
        "",
        "![cost per particle-step against np, and the parallel efficiency](scaling.png)",
        "",
    ]) + "\n"


def efficiency_section(bench: Bench, methods: list[str]) -> str:
    if not bench.group("steps"):
        return ""
    rows = []
    for w in methods:
        b1, b2 = bench.one("steps", wall=w, threads=1), bench.one("steps", wall=w, threads=2)
        if not (b1 and b2):
            continue
        st1, st2 = b1["extra_info"]["stage_s_per_particle_step"], b2["extra_info"]["stage_s_per_particle_step"]
        rows.append([w, f"{rate(b2) / (2 * rate(b1)):.2f}", f"{rate(b2, 'min') / (2 * rate(b1, 'min')):.2f}"]
                    + [f"{st1[s] / (2 * st2[s]):.2f}" if st2[s] > 0 else "–" for s in STAGE_COLOURS])
    data = scaling_data(bench)
    srows = []
    for w in methods:
        one, two = dict((r[0], r) for r in data.get((w, 1), [])), dict((r[0], r) for r in data.get((w, 2), []))
        common = sorted(set(one) & set(two))
        if common:
            eff = [one[n][2] / (2 * two[n][2]) for n in common]
            srows.append([w, f"{min(eff):.2f} – {max(eff):.2f}", f"{eff[0]:.2f}", f"{eff[-1]:.2f}"])
    c1, c2 = bench.one("c-driver", threads=1, wait="default"), bench.one("c-driver", threads=2, wait="default")
    cl = ""
    if c1 and c2:
        cl = ("The C driver (default wait policy): "
              f"{c2['extra_info']['best_particle_steps_per_second'] / (2 * c1['extra_info']['best_particle_steps_per_second']):.2f}"
              " (best runs)")
        p1, p2 = bench.one("c-driver", threads=1, wait="passive"), bench.one("c-driver", threads=2, wait="passive")
        if p1 and p2:
            e_default = (c2['extra_info']['best_particle_steps_per_second']
                         / (2 * c1['extra_info']['best_particle_steps_per_second']))
            e_passive = (p2['extra_info']['best_particle_steps_per_second']
                         / (2 * p1['extra_info']['best_particle_steps_per_second']))
            cl += f"; with `OMP_WAIT_POLICY=passive`: {e_passive:.2f}. "
            cl += ("Here the passive wait wins: on a shared machine the spinning of GOMP's default wait costs the "
                   "second thread most of its time; `OMP_WAIT_POLICY=passive make bench` runs the whole suite that way"
                   if e_passive > e_default else
                   "Here the default wait wins: a passive wait puts the other thread to sleep at the end of every "
                   "parallel region, and waking it costs more than a short region's work (docs/hardening.md, L7, "
                   "has a measurement); on a machine whose cores other work "
                   "keeps busy the spinning costs more, and `OMP_WAIT_POLICY=passive make bench` runs the suite "
                   "that way")
        cl += "."
    return "\n".join([
        "## Parallel efficiency (1 and 2 threads)",
        "",
        "E = rate on 2 threads / (2 × rate on 1 thread); 1 is perfect. At np = 10,082, from the median "
        "rounds and from the best rounds, and per stage (from the profile). On this machine, with other "
        "processes on the cores, these measure the sharing of the machine more than the code: the stages "
        "made of short parallel loops (integrate, check: a barrier each, little work) lose the most.",
        "",
        table(["wall", "E (median)", "E (best)"] + [f"E {s}" for s in STAGE_COLOURS], rows),
        cl,
        "",
        "Against np (scaling benchmarks, best rounds):",
        "",
        table(["wall", "E over np", f"E at the smallest np", "E at the largest np"], srows) if srows else "",
        second_thread_table(bench),
    ]) + "\n"


def second_thread_table(bench: Bench) -> str:
    st = second_thread_data(bench)
    if not st:
        return ""
    n = next(iter(st.values()))["fluid"]
    rows = [[w, f"{g['paired']:.2f}", f"{g['best']:.2f}", f"{g['paired'] / 2:.2f}", fmt(g["other"], 2)]
            for w, g in st.items()]
    return "\n".join([
        f"At np = {n:,} (test_second_thread: worlds on 1 and 2 threads from the same warmed state, their rounds "
        "alternating), the second thread's gain, rate on 2 threads over rate on 1:",
        "",
        table(["wall", "gain (median of paired rounds)", "gain (best against best)", "E", "other cores busy"],
              rows),
    ])


def memory_section(bench: Bench, methods: list[str]) -> str:
    rows = []
    for w in methods:
        b = bench.one("memory", wall=w)
        if not b:
            continue
        e = b["extra_info"]
        rows.append([w, f"{e['bytes_per_fluid_particle']:.0f}", f"{e['bytes_per_particle']:.0f}",
                     f"{e['created_bytes_per_fluid_particle']:.0f}", f"{e['state_bytes_per_particle']:.0f}",
                     f"{(e['large']['rss_stepped'] - e['large']['rss_before']) / 2 ** 20:.0f}",
                     f"{b['stats']['median'] * 1e3:.1f}"])
    if not rows:
        return ""
    e = bench.group("memory")[0]["extra_info"]
    return "\n".join([
        "## Memory per particle",
        "",
        f"Resident memory (/proc/self/statm) that a world adds, created and stepped 3 times, in a fresh "
        f"process, at {e['small']['fluid']:,} and {e['large']['fluid']:,} fluid particles; the difference "
        "over the difference in particles (what does not grow with np cancels). tracemalloc would not see "
        "the library's allocations.",
        "",
        table(["wall", "bytes per fluid particle", "per particle (fluid + wall)", "after creation only",
               "checkpoint state per particle", f"MiB at {e['large']['fluid']:,}",
               f"creating {e['small']['fluid']:,}: ms"], rows),
        "![bytes per particle](memory.png)",
        "",
    ]) + "\n"


def roofline_data(bench: Bench) -> dict | None:
    peak = (bench.group("machine") and next((b for b in bench.group("machine") if b["name"] == "test_peak"), None))
    loop = bench.d.get("sphwall_fluid_loop", {})
    b1 = bench.one("steps", wall=TARGET_WALL, threads=1)
    if not (peak and loop and b1):
        return None
    p = peak["extra_info"]
    e = b1["extra_info"]
    lanes_it, width = loop["lanes_per_iteration"], loop["vector_width"]
    per_lane = width / lanes_it  # each vector instruction works on `width` lanes
    arith = (loop["add"] + loop["mul"]) * per_lane
    flops = arith + (loop["div"] + loop["sqrt"]) * per_lane
    l1_bytes = (loop["loads"] + loop["stores"]) * 8 * width / lanes_it
    # the run's lanes: its in-support pairs over the measured share of lanes in support
    lanes = e["fluid_pairs"] / 2 / e["inside_fraction"]
    fluid_s = e["profile_seconds"]["fluid"]
    ns_lane = fluid_s / lanes * 1e9
    peak_v = p["avx256_mul_add"]["gflops_1"]
    t_arith = arith / peak_v  # ns per lane at the mul+add peak
    t_div = (loop["div"] * p["ns_vdivpd_throughput"] + loop["sqrt"] * p["ns_vsqrtpd_throughput"]) / lanes_it
    evals = e["rate_evaluations"]
    out = dict(p=p, loop=loop, e=e, arith=arith, flops=flops, l1_bytes=l1_bytes, lanes=lanes, ns_lane=ns_lane,
               gflops=flops * lanes / fluid_s * 1e-9, peak_v=peak_v, t_arith=t_arith, t_div=t_div,
               lanes_per_particle=lanes / (evals * e["fluid"]), fluid_ns_pp=fluid_s / (evals * e["fluid"]) * 1e9)
    # the largest world of the scaling: does the fluid stage reach DRAM's limit?
    sizes = scaling_data(bench).get((TARGET_WALL, 1))
    if sizes:
        _, median_ns, _, be = sizes[-1]
        out["big"] = dict(fluid=be["fluid"],
                          fluid_ns_pp=be["profile_seconds"]["fluid"] / (be["rate_evaluations"] * be["fluid"]) * 1e9,
                          step_ns_pp=median_ns)
    return out


def roofline_section(bench: Bench) -> str:
    r = roofline_data(bench)
    if not r:
        return ""
    p, loop, e = r["p"], r["loop"], r["e"]
    c = bench.d.get("sphwall_fluid_loop_c", {})
    mrows = [
        ["core clock (dependent integer adds)", f"{p['clock_ghz']:.2f} GHz", "moves with the host's load"],
        ["scalar mul+add", f"{p['scalar_mul_add']['gflops_1']:.1f} GFLOP/s", "8 mul and 8 add chains"],
        ["256-bit mul+add (what the fluid loop is compiled to)", f"**{r['peak_v']:.1f} GFLOP/s**",
         f"{p['avx256_mul_add']['flops_per_cycle']:.1f} flops per clock"],
    ]
    if "avx512_mul_add" in p:  # AVX-512 builds only (peak.c)
        mrows.append(["512-bit mul+add", f"{p['avx512_mul_add']['gflops_1']:.1f} GFLOP/s", ""])
    if "avx256_fma" in p:
        mrows.append(["256-bit FMA (not used: -std=c11 does not contract)",
                      f"{p['avx256_fma']['gflops_1']:.1f} GFLOP/s", ""])
    mrows += [
        ["both cores, 256-bit mul+add", f"{p['avx256_mul_add']['gflops_n']:.1f} GFLOP/s",
         "shared with the other processes"],
        ["vdivpd (4 lanes)", f"{p['cycles_vdivpd_throughput']:.1f} clocks per instruction, "
                             f"{p['cycles_vdivpd_latency']:.1f} latency", f"{p['ns_vdivpd_throughput']:.2f} ns"],
        ["vsqrtpd (4 lanes)", f"{p['cycles_vsqrtpd_throughput']:.1f} clocks per instruction, "
                              f"{p['cycles_vsqrtpd_latency']:.1f} latency", f"{p['ns_vsqrtpd_throughput']:.2f} ns"],
        ["L1, triad on 3 × 8 KiB (C)", f"{p['l1_triad_gbs_1']:.0f} GB/s", "1 thread"],
        ["L2, triad on 3 × 256 KiB (C)", f"{p['l2_triad_gbs_1']:.0f} GB/s", "1 thread"],
        ["memory, copy (C)", f"{p['copy_gbs_1']:.1f} GB/s (1 thread), {p['copy_gbs_n']:.1f} (2)",
         f"{p['mem_array_mib']:.0f} MiB arrays"],
        ["memory, triad a = b + s c (C)", f"**{p['triad_gbs_1']:.1f} GB/s** (1 thread), {p['triad_gbs_n']:.1f} (2)",
         "bytes read + written"],
    ]
    for name in ("test_numpy_copy", "test_numpy_add"):
        b = next((x for x in bench.group("machine") if x["name"] == name), None)
        if b:
            mrows.append([f"memory, numpy {name.split('_')[-1]}",
                          f"{b['extra_info']['bytes'] / b['stats']['min'] * 1e-9:.1f} GB/s (best), "
                          f"{b['extra_info']['bytes'] / b['stats']['median'] * 1e-9:.1f} (median)", "1 thread"])
    per_lane = loop["vector_width"] / loop["lanes_per_iteration"]
    lrows = []
    for name, lp in (("extension (the benchmarks)", loop), ("Makefile build (`build/libsph.so`)", c)):
        if not lp or "add" not in lp:
            continue
        q = lp["vector_width"] / lp["lanes_per_iteration"]
        lrows.append([name, lp["lanes_per_iteration"], f"{lp['add'] * q:.0f}", f"{lp['mul'] * q:.0f}",
                      f"{lp['div'] * q:.0f}", f"{lp['sqrt'] * q:.0f}", f"{(lp['add'] + lp['mul'] + lp['div'] + lp['sqrt']) * q:.0f}",
                      f"{lp['loads'] * 8 * lp['vector_width'] / lp['lanes_per_iteration']:.0f}",
                      f"{lp['stores'] * 8 * lp['vector_width'] / lp['lanes_per_iteration']:.0f}",
                      f"{lp['stack_accesses'] * q:.1f}", lp["gathers"], lp["instructions"]])
    inside = e["inside_fraction"]
    frac_arith = r["t_arith"] / r["ns_lane"]
    frac_div = r["t_div"] / r["ns_lane"]
    lim = max(r["t_arith"], r["t_div"])
    s = [
        "## How far from the machine's limit",
        "",
        "### The machine",
        "",
        "`build/bench/peak` (benchmarks/peak.c, compiled by mk/bench.mk with the project's flags): "
        "independent multiply chains and add chains (no FMA: `-std=c11` keeps a*b+c a mul and an add, as "
        "in the fluid loop) in 256- and 512-bit vectors, chains of dependent and independent `vdivpd` and "
        "`vsqrtpd`, and copy/triad over arrays far larger than the caches; best of 5. Clocks are those of a "
        "chain of dependent integer adds (one per clock), measured next to each kernel.",
        "",
        table(["", "measured", "note"], mrows),
        "### One pair interaction",
        "",
        "The loop is `fluid_pairs_half` (libsph/src/fluid.c) with the eddy viscosity, the default: for a "
        "particle it runs over the rest of its row up to 4 narrow cells on, then over the cells of the row above "
        "under the chord of its support, 4 lanes at a time with each run rounded up to whole vectors, and "
        "computes every lane whether or not it is inside the support (the others are masked to zero). Its instructions per lane, counted in the disassembly of the loop (`objdump`; "
        "`speed.fluid_loop_instructions`), for the extension and for the Makefile's build:",
        "",
        table(["build", "lanes per iteration", "add/sub", "mul", "div", "sqrt", "flops", "bytes loaded",
               "bytes stored", "constants/spills from the stack", "gathers", "instructions per iteration"],
              lrows),
        f"So one candidate lane is **{r['flops']:.0f} flops** ({r['arith']:.0f} adds and multiplies, "
        f"{(loop['div'] * per_lane):.0f} divisions, {(loop['sqrt'] * per_lane):.0f} square roots: "
        "1/(q (r²+ε²) (ρi+ρj)), one division standing for three; √r² for q and Eq. 10's |v|/r) and "
        f"**{r['l1_bytes']:.0f} bytes** of L1 traffic in the extension's loop: the 7 columns of the "
        "packed arrays read, the 4 accumulators of the neighbour read and written. At the benchmark's final state "
        f"{100 * inside:.0f}% of the lanes are inside the support (measured: the lanes of the runs "
        f"counted from the positions, `speed.candidates`, against the pairs of the next evaluation), so one "
        f"pair inside the support costs **{r['flops'] / inside:.0f} flops and {r['l1_bytes'] / inside:.0f} "
        f"bytes**; there are {r['lanes_per_particle']:.1f} lanes per particle and evaluation.",
        "",
        "### The fluid stage against those limits",
        "",
        f"Non-discrete wall, np = {e['fluid']:,}, 1 thread: the fluid stage takes "
        f"{r['fluid_ns_pp']:.1f} ns per particle and evaluation, **{r['ns_lane']:.2f} ns per lane**, "
        f"{r['gflops']:.1f} GFLOP/s counting the masked lanes ({r['gflops'] * inside:.1f} on the lanes "
        "inside the support).",
        "",
        table(["limit", "ns per lane", "share of the measured time"], [
            [f"adds and multiplies at the 256-bit mul+add peak ({r['peak_v']:.1f} GFLOP/s)",
             f"{r['t_arith']:.2f}", f"{100 * frac_arith:.0f}%"],
            ["divisions and square roots at their measured throughput", f"{r['t_div']:.2f}",
             f"{100 * frac_div:.0f}%"],
            [f"its L1 traffic at the L1 triad bandwidth ({p['l1_triad_gbs_1']:.0f} GB/s)",
             f"{r['l1_bytes'] / p['l1_triad_gbs_1']:.2f}",
             f"{100 * r['l1_bytes'] / p['l1_triad_gbs_1'] / r['ns_lane']:.0f}%"],
        ]),
        f"The loop runs at **{100 * lim / r['ns_lane']:.0f}% of its compute limit** (the larger of the "
        "two limits, as if the divider and the other units overlapped perfectly; "
        f"{100 * (r['t_arith'] + r['t_div']) / r['ns_lane']:.0f}% counting their sum, as if they did not overlap at all): "
        f"it takes {r['ns_lane'] / lim:.1f} times the time its "
        + ("divisions and square roots" if r["t_div"] >= r["t_arith"] else "adds and multiplies")
        + " need; the rest is the loop's overhead for short runs of lanes (two runs, "
        f"{r['lanes_per_particle']:.0f} lanes per particle in all, a few vectors each, and the setting up "
        "of each run)"
        + (", and the gathers and scatters of the extension's build" if loop.get("gathers") else "") + ".",
        "",
    ]
    # memory
    tri = p["triad_gbs_1"]
    s += [
        f"Memory: at np = {e['fluid']:,} the fluid stage's data ({FLUID_COLUMNS} packed columns and "
        f"{RATE_COLUMNS} rates, {8 * (FLUID_COLUMNS + RATE_COLUMNS) * e['fluid'] / 2 ** 20:.1f} MiB) stays in "
        f"the core's L2 ({l2_kib(bench) or '?'} KiB): DRAM is not the limit. Per particle and evaluation the stage must at least read "
        f"its data and update its rates once ({COMPULSORY_BYTES} bytes; the loop reads them again as a "
        f"neighbour, from the caches). At the triad bandwidth ({tri:.1f} GB/s) that takes "
        f"{COMPULSORY_BYTES / tri:.1f} ns per particle, against the {r['fluid_ns_pp']:.0f} ns measured",
    ]
    if "big" in r:
        bg = r["big"]
        s[-1] += (f"; at np = {bg['fluid']:,}, where nothing fits in the caches, the stage takes "
                  f"{bg['fluid_ns_pp']:.0f} ns per particle: the compulsory traffic would be "
                  f"{100 * COMPULSORY_BYTES / tri / bg['fluid_ns_pp']:.0f}% of the bandwidth")
    s[-1] += ". The fluid loop is bound by its arithmetic and its data movement in the caches, not by DRAM."
    mem = bench.one("memory", wall=TARGET_WALL)
    if mem:
        bpp = mem["extra_info"]["bytes_per_fluid_particle"]
        b1 = bench.one("steps", wall=TARGET_WALL, threads=1)
        gbs = bpp * rate(b1) * 1e-9
        s += ["", f"A whole step touching the whole world once ({bpp:.0f} bytes per particle) at the measured "
                  f"{mega(rate(b1))} M particle-steps/s would move {gbs:.2f} GB/s, "
                  f"{100 * gbs / tri:.0f}% of the triad bandwidth."]
    s += ["", "![roofline of the fluid loop](roofline.png)", ""]
    return "\n".join(s) + "\n"


def baseline_section(bench: Bench, methods: list[str]) -> str:
    rows = []
    for fluid in ("default", *FLUID_SECTIONS):
        for w in methods:
            for t in (1, 2):
                # runs made before the fluids were benchmarked have no fluid_model: the defaults'
                b = next((b for b in bench.group("baseline") if b["extra_info"]["wall"] == w
                          and b["extra_info"]["threads"] == t
                          and b["extra_info"].get("fluid_model", "default") == fluid), None)
                if not b:
                    continue
                e = b["extra_info"]
                pps = e["steps_per_round"] * e["fluid"]
                rows.append([fluid, w, t, mega(pps / e["baseline_median"]), mega(pps / e["this_median"]),
                             f"**{e['speedup']:.2f}**", f"{e['speedup_best']:.2f}",
                             fmt(e["load"]["other_cores"], 2)])
    if not rows:
        return ("## Against a baseline\n\nNot run this time: `make bench BASELINE=<git ref>` builds the ref in a "
                "temporary git worktree and runs the whole-step benchmark with it and with this tree in "
                "alternating rounds (`test_bench_baseline.py`), so that the speed-up is a ratio measured in "
                "one run, under one load.\n\n")
    ref = bench.group("baseline")[0]["extra_info"]["baseline_ref"]
    return "\n".join([
        f"## Against the baseline `{ref}`",
        "",
        f"`make bench BASELINE={ref}`: the ref built in a temporary git worktree (its own "
        "bindings/sphwall_build.py), two worker processes (`benchmarks/worker.py`), one importing each "
        "build, stepping the same warmed column in alternating rounds. Speed-up = median round of the "
        "baseline / median round of this tree (and the same for the best rounds). M particle-steps/s:",
        "",
        table(["fluid", "wall", "threads", "baseline", "this tree", "speed-up", "speed-up (best rounds)",
               "other cores busy"], rows),
    ]) + "\n"


def footer(bench: Bench) -> str:
    return "\n".join([
        "## How this is made",
        "",
        "```",
        "make bench                    # all of it: benchmarks/ -> reports/speed/bench.json -> this README + figures",
        "make bench BASELINE=<ref>     # and the whole-step benchmark of <ref>, round by round beside this tree",
        "make bench-summary            # this README and the figures again from bench.json",
        "```",
        "",
        "| file | benchmarks |",
        "|---|---|",
        "| `test_bench_steps.py` | whole steps of the column, each wall method (from `sphwall.wall_methods()`), "
        "1 and 2 threads; the profile and the lanes of the fluid loop in extra_info; the C driver |",
        "| `test_bench_stages.py` | each stage alone, timed by the library's clock of that stage |",
        "| `test_bench_scaling.py` | cost against np, 2,592 to 1,002,528 particles |",
        "| `test_bench_memory.py` | resident bytes per particle (`memory.py` in a fresh process) |",
        "| `test_bench_machine.py` | the machine's peak (`peak.c`) and numpy's memory bandwidth |",
        "| `test_bench_baseline.py` | this tree against `BASELINE` (`worker.py`) |",
        "",
        "The paper's claim that its C++ code ran more than 10 times faster than SPHysics on this case "
        "cannot be checked here (SPHysics is not available on this machine); the baseline comparison "
        "measures speed-ups against earlier versions of this code instead. Results of the library do not "
        "depend on the thread count (tested in the C and Python suites), so every thread count here "
        "computes the same flow.",
        "",
    ])


# -- figures ------------------------------------------------------------------------------


def fig_throughput(bench: Bench, methods: list[str], out: Path) -> None:
    if not bench.group("steps"):
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    x = range(len(methods))
    for k, t in enumerate((1, 2)):
        bs = [bench.one("steps", wall=w, threads=t) for w in methods]
        med = [rate(b) / 1e6 if b else 0 for b in bs]
        lo = [(rate(b) - rate(b, "max")) / 1e6 if b else 0 for b in bs]
        hi = [(rate(b, "min") - rate(b)) / 1e6 if b else 0 for b in bs]
        pos = [i + (k - 0.5) * 0.38 for i in x]
        axes[0].bar(pos, med, 0.36, yerr=[lo, hi], capsize=3, color=THREAD_COLOURS[t], label=f"{t} thread(s)")
        pairs = [b["extra_info"]["pairs_per_second"] / 1e6 if b else 0 for b in bs]
        axes[1].bar(pos, pairs, 0.36, color=THREAD_COLOURS[t], label=f"{t} thread(s)")
        if TARGET_WALL in methods:
            i = methods.index(TARGET_WALL)
            axes[0].plot([i - 0.45 + 0.45 * k, i + 0.45 * k], [TARGETS[t] / 1e6] * 2, "--", color=THREAD_COLOURS[t],
                         lw=1.5)
    if TARGET_WALL in methods:
        i = methods.index(TARGET_WALL)
        for k, t in enumerate((1, 2)):
            for wait, mk in (("default", "x"), ("passive", "+")):
                c = bench.one("c-driver", threads=t, wait=wait)
                if c:
                    axes[0].plot([i + (k - 0.5) * 0.38], [c["extra_info"]["best_particle_steps_per_second"] / 1e6],
                                 mk, color="black", ms=9, label=f"C driver, best, {wait} wait" if k == 0 else None)
    axes[0].set_ylabel("million fluid particle-steps / s")
    axes[0].set_title("whole steps (median; bars: slowest..fastest round;\ndashed: the targets)", fontsize=10)
    axes[1].set_ylabel("million pair interactions / s (fluid stage)")
    axes[1].set_title("ordered fluid pairs per second of the fluid stage", fontsize=10)
    for ax in axes:
        ax.set_xticks(list(x), methods)
        ax.legend(fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    e = (bench.one("steps") or {}).get("extra_info", {})
    fig.suptitle(f"Martin & Moyce column, n² = 2, np = {e.get('fluid', 0):,}", fontsize=11)
    fig.tight_layout()
    fig.savefig(out / "throughput.png", dpi=110)
    plt.close(fig)


def fig_profile(bench: Bench, methods: list[str], out: Path) -> None:
    if not bench.group("steps"):
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for ax, t in zip(axes, (1, 2)):
        labels, data = [], []
        for w in methods:
            b = bench.one("steps", wall=w, threads=t)
            if b:
                labels.append(w)
                data.append(b["extra_info"]["stage_s_per_particle_step"])
        left = [0.0] * len(labels)
        for s_, col in STAGE_COLOURS.items():
            v = [d[s_] * 1e9 for d in data]
            ax.barh(range(len(labels)), v, left=left, color=col, label=s_)
            left = [a_ + b_ for a_, b_ in zip(left, v)]
        ax.set_yticks(range(len(labels)), labels)
        ax.invert_yaxis()
        ax.set_xlabel("ns per fluid particle-step")
        ax.set_title(f"{t} thread{'s' if t > 1 else ''}", fontsize=10)
        ax.grid(axis="x", alpha=0.3)
    h, l = axes[0].get_legend_handles_labels()
    fig.legend(h, l, ncol=len(l), fontsize=8, loc="lower center")
    fig.suptitle("per-stage profile of a step (the library's own clocks), np = "
                 f"{bench.group('steps')[0]['extra_info']['fluid']:,}", fontsize=11)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(out / "profile.png", dpi=110)
    plt.close(fig)


def fig_scaling(bench: Bench, methods: list[str], out: Path) -> None:
    data = scaling_data(bench)
    if not data:
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    marks = dict(zip(methods, "osd^v"))
    for (w, t), v in sorted(data.items()):
        n = [r[0] for r in v]
        axes[0].plot(n, [r[2] for r in v], marker=marks.get(w, "o"), color=THREAD_COLOURS[t],
                     ls="-" if w == TARGET_WALL else "--", label=f"{w}, {t} thr.")
    for w in methods:
        one, two = dict((r[0], r[2]) for r in data.get((w, 1), [])), dict((r[0], r[2]) for r in data.get((w, 2), []))
        common = sorted(set(one) & set(two))
        axes[1].plot(common, [one[n] / (2 * two[n]) for n in common], marker=marks.get(w, "o"), label=w)
    axes[0].set_xscale("log")
    axes[0].set_yscale("log")
    axes[0].set_xlabel("fluid particles np")
    axes[0].set_ylabel("ns per fluid particle-step (best round)")
    axes[0].set_title("cost per particle-step against np", fontsize=10)
    axes[1].set_xscale("log")
    axes[1].set_ylim(0, 1.1)
    axes[1].axhline(1.0, color="grey", lw=0.8)
    axes[1].set_xlabel("fluid particles np")
    axes[1].set_ylabel("parallel efficiency, 2 threads")
    axes[1].set_title("rate on 2 threads / (2 × rate on 1), best rounds", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "scaling.png", dpi=110)
    plt.close(fig)


def fig_memory(bench: Bench, methods: list[str], out: Path) -> None:
    bs = [(w, bench.one("memory", wall=w)) for w in methods]
    bs = [(w, b) for w, b in bs if b]
    if not bs:
        return
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    x = range(len(bs))
    tot = [b["extra_info"]["bytes_per_fluid_particle"] for _, b in bs]
    st = [b["extra_info"]["state_bytes_per_particle"] * b["extra_info"]["large"]["particles"]
          / b["extra_info"]["large"]["fluid"] for _, b in bs]
    ax.bar(x, st, 0.6, color="#4c72b0", label="the state (checkpoint size)")
    ax.bar(x, [a - b for a, b in zip(tot, st)], 0.6, bottom=st, color="#dd8452",
           label="rates, cell list, packed copy, scratch")
    for i, v in enumerate(tot):
        ax.text(i, v, f"{v:.0f}", ha="center", va="bottom", fontsize=9)
    ax.set_xticks(list(x), [w for w, _ in bs])
    ax.set_ylabel("bytes per fluid particle (resident)")
    ax.set_title("memory per particle (difference of 100k and 1M worlds)", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "memory.png", dpi=110)
    plt.close(fig)


def fig_roofline(bench: Bench, out: Path) -> None:
    r = roofline_data(bench)
    if not r:
        return
    p = r["p"]
    fig, ax = plt.subplots(figsize=(7, 4.6))
    ai = [10 ** (k / 20) for k in range(-40, 41)]
    bw = p["triad_gbs_1"]
    peak = r["peak_v"]
    for name, b, ls in (("DRAM", bw, "-"), ("L2", p["l2_triad_gbs_1"], "-."), ("L1", p["l1_triad_gbs_1"], ":")):
        ax.plot(ai, [min(peak, b * a) for a in ai], color="black", ls=ls, lw=1.2,
                label=f"{name} triad {b:.0f} GB/s" + (f", 256-bit mul+add {peak:.1f} GFLOP/s" if name == "DRAM" else ""))
    # the ceiling of this instruction mix: arithmetic and divider in parallel
    mix = r["flops"] / max(r["t_arith"], r["t_div"])
    ax.axhline(mix, color="grey", ls="--", lw=1, label=f"this loop's mix (div/sqrt throughput): {mix:.1f} GFLOP/s")
    l1 = r["flops"] / r["l1_bytes"]
    ax.plot([l1], [r["gflops"]], "o", color="#dd8452", ms=9, label=f"fluid loop, L1 bytes ({r['gflops']:.1f} GFLOP/s)")
    dram_ai = r["flops"] * r["lanes_per_particle"] / COMPULSORY_BYTES
    ax.plot([dram_ai], [r["gflops"]], "s", color="#4c72b0", ms=8, label="fluid loop, compulsory DRAM bytes")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("arithmetic intensity (flop / byte)")
    ax.set_ylabel("GFLOP/s, one core")
    ax.set_title(f"fluid loop (eddy viscosity), np = {r['e']['fluid']:,}, 1 thread", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(out / "roofline.png", dpi=110)
    plt.close(fig)


def main(argv: list[str]) -> None:
    src = Path(argv[1]) if len(argv) > 1 else Path("reports/speed/bench.json")
    out = Path(argv[2]) if len(argv) > 2 else src.parent
    out.mkdir(parents=True, exist_ok=True)
    bench = Bench(src)
    methods = methods_of(bench)
    text = (header(bench) + done_when_section(bench, methods) + targets_section(bench) + steps_section(bench, methods) + "".join(fluid_section(bench, methods, f) for f in FLUID_SECTIONS)
            + section_3d(bench) + profile_section(bench, methods)
            + walls_section(bench, methods) + efficiency_section(bench, methods) + scaling_section(bench, methods)
            + memory_section(bench, methods) + roofline_section(bench) + baseline_section(bench, methods)
            + footer(bench))
    (out / "README.md").write_text(text)
    fig_throughput(bench, methods, out)
    fig_profile(bench, methods, out)
    fig_scaling(bench, methods, out)
    fig_memory(bench, methods, out)
    fig_roofline(bench, out)
    print(f"wrote {out / 'README.md'} and figures")


if __name__ == "__main__":
    main(sys.argv)
