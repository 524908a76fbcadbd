"""The `sphwall` command: list wall methods, write cases, run, sweep and resume them."""
from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy
import tomli_w

from . import builtin as builtins
from . import builtin3d
from .cases import INTEGRATORS, KERNELS, Case, martin_moyce, set_field
from .checkpoint import read_checkpoint
from .driver import Outcome, Start
from .errors import SphError
from .library import version
from .runner import CHECKPOINT_NAME, PVD_NAME, SERIES_COLUMNS, SERIES_NAME, run_to_folder
from .simulation import Simulation, wall_methods
from .suite import GRIDS, MAIN_METRIC, run_suite, scorecard, stored_results, suite_points, write_scorecard
from .sweep import ResultStore, SweepError, case_points, case_task, run_sweep

BUILTIN = "martin-moyce"


def builtin_cases() -> dict[str, builtins.Builtin]:
    """Every built-in case by name: sphwall.builtin's (the suite's), then the 3D ones (sphwall.builtin3d)."""
    return {**builtins.CASES, **builtin3d.CASES_3D}


def _builtin(name: str) -> builtins.Builtin:
    cases = builtin_cases()
    if name not in cases:
        raise ValueError(f"case = {name!r}: unknown built-in case (known: {', '.join(cases)}; or give a .toml file)")
    return cases[name]


DESCRIPTION = """\
sphwall runs weakly compressible SPH cases over libsph and compares solid-wall
methods: the non-discrete wall of Petkovsek et al. (2010) and boundary particles.

  sphwall methods                                  list the wall methods
  sphwall cases                                    list the built-in cases
  sphwall run hydrostatic --wall adami --out runs/h   a built-in case, scored (scores.csv)
  sphwall suite --grid quick --out runs/suite      every built-in case x wall: scorecard.csv
  sphwall case martin-moyce --n2 4 -o mm4.toml     write a case file to edit
  sphwall run martin-moyce --n2 2 --np 5000 --wall nondiscrete --until 0.3 --out runs/mm2
  sphwall run mm4.toml --out runs/mm4 --checkpoint-every 2000
  sphwall resume runs/mm4/checkpoint.npz --out runs/mm4
  sphwall sweep martin-moyce --np 200 --until 0.2 --vary solver.wall_method=nondiscrete,dynamic \\
      --vary walls.roughness=0.003,0.01 --store runs/sweep.sqlite

All quantities are SI: m, s, kg, Pa.
"""

RUN_EPILOG = f"""\
output in DIR:
  case.toml        the case as run (every solver field explicit)
  {SERIES_NAME:<16} {', '.join(SERIES_COLUMNS)}
                   (t, dt [s]; front, height [m] from/at the upstream wall; energies [J];
                   max_speed [m/s]; behind_walls: fluid particles behind a wall line, deepest [m]
                   the deepest of them); one row every --every steps and at the end
  {PVD_NAME:<16} ParaView collection of snapshots/step_*.vtp (points with
                   velocity, pressure, density, fluid=1/wall=0), every --snapshot-every steps
  {CHECKPOINT_NAME:<16} with --checkpoint-every N: the latest state, for `sphwall resume`

  scores.csv       a built-in case (sphwall cases): its metrics against its reference
                   (metric, value, reference, status, unit, doc)

exit status: 0 done, 1 bad input, 2 the run failed (blow-up), written up to the failure.
"""


SWEEP_EPILOG = """\
the store: one row a run, keyed by a hash of the case as run and the library
version; a run already stored is not run again. Read it with
  sphwall.sweep.ResultStore(FILE).frame()     (a DataFrame: the varied fields, status, steps)
  sphwall.sweep.ResultStore(FILE).rows()      (each run's case and series)
With --checkpoint-every N a run cut off midway goes on from its checkpoint.

exit status: 0 done (a blow-up is a result: status "failed"), 1 bad input, 2 some runs raised.
"""


SUITE_EPILOG = """\
writes DIR/scorecard.csv: case, wall, resolution (particles across the depth), d0, metric,
value, reference, status (pass/fail against the metric's target, info, failed), unit, lost
(fluid particles behind a wall at the end), cpu_s, particle_steps_per_s (fluid particles x
steps per CPU second), run_status. The quick grid: one coarse resolution a case, every case
x every wall in under 3 minutes on 2 cores.

exit status: 0 done, 1 bad input, 2 some runs raised.
"""


def _comma_list(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def _mm_group(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("Martin & Moyce column (CASE = martin-moyce or martin-moyce-3d)")
    g.add_argument("--n2", type=float, help="column height / width (default 2, or --height/--width)")
    g.add_argument("--np", type=int, help="particles in the column, nx*ny with nx = width/d0 (paper: 2500/5000/10000); "
                                          "martin-moyce-3d's and still-tank-3d's: nx*ny*nz")
    g.add_argument("--width", type=float, help="column width W0 [m] (default 0.05715)")
    g.add_argument("--height", type=float, help="column height H0 [m] (default n2*W0)")
    g.add_argument("--tank-length", type=float, help="floor length to the downstream wall [m] (default 16 W0)")
    g.add_argument("--wall-height", type=float, help="height of the side walls [m] (default 2 H0)")


def _common_group(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("case overrides (any case)")
    g.add_argument("--d0", type=float, help="lattice spacing [m] (martin-moyce default: W0/50)")
    g.add_argument("--wall", choices=[m.name for m in wall_methods()], help="wall method")
    g.add_argument("--a", type=float, help="fluid eddy viscosity coefficient a of Eq. 10 (default 0.01)")
    g.add_argument("--b", type=float, help="wall roughness b of Eq. 14, set on every wall (default 0.01)")
    g.add_argument("--integrator", choices=INTEGRATORS, help="time integrator")
    g.add_argument("--kernel", choices=KERNELS, help="smoothing kernel (default cubic, the paper's)")
    g.add_argument("--sound-speed", type=float, help="c of Eq. 7 [m/s] (default 10 sqrt(2 g H0))")
    g.add_argument("--threads", type=int, help="OpenMP threads (default: OpenMP's)")
    g.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="set any case field, VALUE in TOML syntax, e.g. --set solver.cfl=0.1 "
                        "--set 'solver.gravity=[0, -9.81]' (repeatable)")


def _run_group(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("run control")
    g.add_argument("--until", type=float, help="end time [s]")
    g.add_argument("--every", type=int, help="steps between series rows (and snapshots)")
    g.add_argument("--snapshot-every", type=int, help="steps between particle snapshots (default --every)")
    g.add_argument("--checkpoint-every", type=int, help="steps between checkpoints (default: none)")
    g.add_argument("--max-steps", type=int, help="stop after this many steps in all")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sphwall", description=DESCRIPTION,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"sphwall (libsph {version()})")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    pm = sub.add_parser("methods", help="list the wall methods with their docs",
                        description="List the wall methods the library provides, with their one-line docs.")
    pm.add_argument("--params", action="store_true",
                    help="with each method's parameters: default, allowed values, meaning "
                         "(set in a case as [solver.METHOD] NAME = VALUE)")
    pm.add_argument("--markdown", action="store_true", help="the same as a Markdown page (docs/wall-methods.md)")

    pc = sub.add_parser("case", help="write a case file (TOML) to start from",
                        description="Write the built-in Martin & Moyce case, or a case file with the "
                                    "overrides applied, as TOML.")
    pc.add_argument("case", metavar="CASE", help="a built-in case (sphwall cases) or a case file (.toml)")
    pc.add_argument("-o", "--output", type=Path, help="file to write (default: standard output)")
    pc.add_argument("--resolved", action="store_true", help="write every solver field, defaults included")
    _mm_group(pc)
    _common_group(pc)
    _run_group(pc)

    pr = sub.add_parser("run", help="run a case", epilog=RUN_EPILOG,
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Run a case file or the built-in Martin & Moyce collapse; flags "
                                    "override the case's fields.")
    pr.add_argument("case", metavar="CASE", help="a built-in case (sphwall cases) or a case file (.toml)")
    pr.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder (created)")
    pr.add_argument("--quiet", action="store_true", help="no progress bar")
    _mm_group(pr)
    _common_group(pr)
    _run_group(pr)

    pw = sub.add_parser("sweep", help="run a case over a grid of field values into a result store",
                        epilog=SWEEP_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Run a case for every combination of the --vary values, in parallel, "
                                    "each result stored as it finishes; rerun to resume a sweep that was stopped.")
    pw.add_argument("case", metavar="CASE", help="a built-in case (sphwall cases) or a case file (.toml)")
    pw.add_argument("--vary", action="append", required=True, metavar="FIELD=V1,V2,...",
                    help="an axis of the grid: a field as for --set (or walls.KEY: every wall) and its values, "
                         "in TOML syntax (a bare word is a string), e.g. --vary solver.wall_method=nondiscrete,dynamic "
                         "--vary 'walls.roughness=[0.003, 0.01]' (repeatable)")
    pw.add_argument("--store", type=Path, required=True, metavar="FILE", help="the result store (SQLite, created)")
    pw.add_argument("--jobs", type=int, help="runs at a time (default: one a core)")
    pw.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler: run on that cluster instead")
    pw.add_argument("--quiet", action="store_true", help="no progress bar")
    _mm_group(pw)
    _common_group(pw)
    _run_group(pw)

    pl = sub.add_parser("cases", help="list the built-in cases", description="List the built-in cases, one line each.")
    pl.set_defaults()

    pu = sub.add_parser("suite", help="every built-in case x wall method x resolution, scored",
                        epilog=SUITE_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Run the built-in cases for the wall methods on a grid of resolutions "
                                    "through a result store (resumable: rerun to go on), and write scorecard.csv.")
    pu.add_argument("--cases", type=_comma_list, metavar="A,B", help="built-in cases (default: all)")
    pu.add_argument("--walls", type=_comma_list, metavar="A,B",
                    help="wall methods, and the variants adami-safety, mdbc-rho0 (default: all)")
    pu.add_argument("--grid", choices=GRIDS, default="quick", help="resolutions (default: quick)")
    pu.add_argument("--out", type=Path, default=Path("runs/suite"), metavar="DIR",
                    help="folder of scorecard.csv (default runs/suite)")
    pu.add_argument("--store", type=Path, metavar="FILE", help="the result store (default DIR/suite.sqlite)")
    pu.add_argument("--jobs", type=int, help="runs at a time (default: one a core)")
    pu.add_argument("--threads", type=int, help="OpenMP threads per run (default: fill the cores)")
    pu.add_argument("--quiet", action="store_true", help="no progress bar")

    ps = sub.add_parser("resume", help="continue a run from a checkpoint",
                        description="Continue from a checkpoint written by `run --checkpoint-every`. "
                                    "The result is bitwise the run that was not interrupted. With --out "
                                    "the run's folder, rows and snapshots after the checkpoint are redone.")
    ps.add_argument("checkpoint", type=Path, metavar="CHECKPOINT")
    ps.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    ps.add_argument("--threads", type=int, help="OpenMP threads (does not change the results)")
    ps.add_argument("--quiet", action="store_true", help="no progress bar")
    _run_group(ps)
    return parser


def _set_path(case: Case, dotted: str, value) -> Case:
    """case with the field at `dotted` (cases.set_field) set to value, revalidated."""
    data = case.to_dict()
    try:
        set_field(data, dotted, value)
    except ValueError as e:
        raise ValueError(f"--set {e}") from None
    return Case.from_dict(data)


def make_case(args) -> Case:
    """The case named by args.case with the command line's overrides applied."""
    mm = {k: getattr(args, k) for k in ("n2", "np", "width", "height", "tank_length", "wall_height")}
    builtin_names = [k for k in builtin_cases() if k != BUILTIN]
    if args.case in builtin_names:
        takes = builtin3d.CLI_FLAGS_3D.get(args.case, ())  # a 3D case's own flags (particle count, column)
        given = [k for k, v in mm.items() if v is not None and k not in takes]
        if given:
            takers = [BUILTIN] + [k for k, v in builtin3d.CLI_FLAGS_3D.items() if given[0] in v]
            raise ValueError(f"--{given[0].replace('_', '-')} applies to {', '.join(map(repr, takers))} only")
        kw = {key: getattr(args, flag) for flag, key in (("d0", "d0"), ("wall", "wall"), ("a", "a"), ("b", "b"),
                                                           ("integrator", "integrator"))
              if getattr(args, flag) is not None}
        kw.update({k: mm[k] for k in takes if mm[k] is not None})
        case = _builtin(args.case).build(**kw)
    elif args.case == BUILTIN:
        kw = {k: v for k, v in mm.items() if v is not None}
        for flag, key in (("d0", "d0"), ("wall", "wall"), ("a", "a"), ("b", "b"), ("integrator", "integrator")):
            if getattr(args, flag) is not None:
                kw[key] = getattr(args, flag)
        case = martin_moyce(**kw)
    else:
        given = [k for k, v in mm.items() if v is not None]
        if given:
            raise ValueError(f"--{given[0].replace('_', '-')} applies to '{BUILTIN}' only; edit the case file")
        if not args.case.endswith(".toml") and not Path(args.case).exists():
            _builtin(args.case)  # names the built-in cases
        case = Case.load(args.case)
        if args.d0 is not None:
            case = dataclasses.replace(case, d0=args.d0)
        if args.b is not None:
            case = dataclasses.replace(case, walls=[dataclasses.replace(w, roughness=args.b) for w in case.walls])
        solver = {"wall_method": args.wall, "eddy_a": args.a, "integrator": args.integrator}
        case = _replace_section(case, "solver", solver)
    case = _replace_section(case, "solver", {"sound_speed": args.sound_speed, "n_threads": args.threads,
                                             "kernel": args.kernel})
    case = _apply_run_flags(case, args)
    for item in args.set:
        key, eq, text = item.partition("=")
        if not eq:
            raise ValueError(f"--set {item!r}: expected SECTION.KEY=VALUE")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text  # a bare word is a string: --set solver.wall_method=dynamic
        case = _set_path(case, key.strip(), value)
    case.validate()
    return case


def _replace_section(case: Case, section: str, changes: dict) -> Case:
    changes = {k: v for k, v in changes.items() if v is not None}
    if not changes:
        return case
    return dataclasses.replace(case, **{section: dataclasses.replace(getattr(case, section), **changes)})


def _apply_run_flags(case: Case, args) -> Case:
    return _replace_section(case, "run", {k: getattr(args, k) for k in
                                          ("until", "every", "snapshot_every", "checkpoint_every", "max_steps")})


def _print_result(sim: Simulation, outcome: Outcome, folder: Path, out) -> None:
    front, height = sim.probes()
    wall_s = outcome.spent.wall_s
    rate = outcome.steps / wall_s if wall_s > 0 else float("nan")
    print(f"{sim!r}", file=out)
    print(f"{outcome.steps} steps in {wall_s:.2f} s ({rate:.0f} steps/s, {sim.thread_count} threads); "
          f"t = {sim.time:.6g} s, front = {front:.6g} m, height = {height:.6g} m", file=out)
    print(f"wrote {folder / SERIES_NAME}, {folder / PVD_NAME}", file=out)


def cmd_methods(args) -> int:
    methods = wall_methods()
    if args.markdown:
        sys.stdout.write(methods_markdown(methods))
        return 0
    width = max(len(m.name) for m in methods)
    for m in methods:
        print(f"{m.name:<{width}}  {m.doc}")
        if args.params:
            for p in m.params:
                print(f"{'':<{width}}    {p.name} = {_toml_value(p.default)}  [{_param_range(p)}]  {p.doc}")
    return 0


def _toml_value(v) -> str:
    return tomli_w.dumps({"v": v})[4:].strip()


def _param_range(p) -> str:
    """'0.05 <= x', '1..16 layers', 'joukowsky | joukowsky-hl': what a parameter takes, with its unit."""
    if p.kind == "choice":
        return " | ".join(p.choices)
    if p.kind == "flag":
        return "true | false"
    low = f"{p.min:g} {'<' if p.min_exclusive else '<='} "
    high = f" <= {p.max:g}" if math.isfinite(p.max) else ""
    kind = "whole number" if p.kind == "int" else "x"
    return f"{low}{kind}{high}" + (f", in {p.unit}" if p.unit else "")


def methods_markdown(methods) -> str:
    """docs/wall-methods.md: the methods and their parameters, from the library."""
    out = ["# Wall methods\n",
           "Written by `sphwall methods --markdown` from the library's own list (`sph_wall_method_*`);",
           "a test checks that it is up to date. A case sets a method's parameters in its own table,",
           "`[solver.<method>]`, and may carry tables for several methods: the one of",
           "`solver.wall_method` is used.\n"]
    for m in methods:
        out.append(f"## `{m.name}`\n\n{m.doc}.\n")
        if not m.params:
            out.append("No parameters.\n")
            continue
        out.append("| parameter | default | allowed | meaning |\n|---|---|---|---|")
        for p in m.params:
            cells = (f"`{p.name}`", f"`{_toml_value(p.default)}`", _param_range(p), p.doc)
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")  # a | inside a cell ends it
        table = "".join(f"{p.name} = {_toml_value(p.default)}\n" for p in m.params)
        out.append(f"\n```toml\n[solver.{m.name}]\n{table}```\n")
    return "\n".join(out)


def cmd_case(args) -> int:
    case = make_case(args)
    text = (case.resolved() if args.resolved else case).to_toml()
    if args.output is None:
        sys.stdout.write(text)
    else:
        args.output.write_text(text)
    return 0


def _run(start: Start, args) -> int:
    outcome = run_to_folder(start, args.out, progress=not args.quiet)
    _print_result(start.sim, outcome, args.out, sys.stdout)
    _write_scores(start.sim, args.out, outcome.status == "failed")
    if outcome.status == "failed":
        print(f"sphwall: run failed: {outcome.message}", file=sys.stderr)
        return 2
    return 0


SCORE_COLUMNS = ("metric", "value", "reference", "status", "unit", "doc")


def _write_scores(sim: Simulation, folder: Path, failed: bool) -> None:
    """scores.csv of a built-in case's run, from its series.csv and final state."""
    name = sim.case.info.get("case") if sim.case is not None else None
    if name not in builtin_cases():
        return
    with open(folder / SERIES_NAME, newline="") as f:
        rows = list(csv.DictReader(f))
    series = {k: [float(r[k]) if r[k] not in ("", "nan") else math.nan for r in rows] for k in rows[0]}
    if name in builtins.CASES:
        scores = builtins.score(sim.case, series, sim)
    else:
        scores = builtin3d.CASES_3D[name].score(sim.case, {k: numpy.asarray(v) for k, v in series.items()}, sim)
    with open(folder / "scores.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(SCORE_COLUMNS)
        for s in scores:
            w.writerow([s.metric, "" if failed else f"{s.value:.6g}", f"{s.reference:.6g}",
                        "failed" if failed else s.status, s.unit, s.doc])
    for s in scores:
        print(f"  {s.metric:<14} {s.value:>12.6g}  (reference {s.reference:.6g} {s.unit}; {s.status})")
    print(f"wrote {folder / 'scores.csv'}")


def cmd_cases(args) -> int:
    cases = builtin_cases()
    width = max(len(n) for n in cases)
    for name, b in cases.items():
        print(f"{name:<{width}}  {b.doc}")
    return 0


def cmd_suite(args) -> int:
    points = suite_points(args.cases, args.walls, args.grid)  # refuses bad names before anything runs
    store_path = args.store or args.out / "suite.sqlite"
    started = time.perf_counter()
    with ResultStore(store_path) as store:
        try:
            s = run_suite(points, store, jobs=args.jobs, threads=args.threads, progress=not args.quiet)
        except SweepError as e:
            print(f"sphwall: {e}", file=sys.stderr)
            return 2
        rows = scorecard(stored_results(points, store))
    write_scorecard(args.out / "scorecard.csv", rows)
    print(f"{s.total} runs: {s.ran} run now, {s.skipped} already in {store_path}"
          + (f" ({s.jobs} at a time, {s.n_threads} threads each)" if s.ran else "")
          + f"; {time.perf_counter() - started:.0f} s")
    for r in rows:
        if r["metric"] == MAIN_METRIC.get(r["case"]):
            print(f"  {r['case']:<14} {r['wall']:<12} {r['resolution']:>4} across  {r['metric']:<13} "
                  f"{r['value']:>10.4g}  ({r['status']}, lost {r['lost']})")
    print(f"wrote {args.out / 'scorecard.csv'}")
    return 0


def cmd_run(args) -> int:
    return _run(Start(Simulation(make_case(args))), args)


def _axis(item: str) -> tuple[str, list]:
    key, eq, text = item.partition("=")
    if not eq or not text.strip():
        raise ValueError(f"--vary {item!r}: expected FIELD=V1,V2,...")
    try:
        values = tomllib.loads(f"v = {text if text.lstrip().startswith('[') else '[' + text + ']'}")["v"]
    except tomllib.TOMLDecodeError:
        values = [v.strip() for v in text.split(",")]  # bare words are strings
    return key.strip(), values


def cmd_sweep(args) -> int:
    case = make_case(args)
    axes = dict(_axis(item) for item in args.vary)
    points = case_points(case, axes)
    with ResultStore(args.store) as store:
        try:
            s = run_sweep(case_task, points, store, jobs=args.jobs, threads=args.threads, scheduler=args.scheduler,
                          progress=not args.quiet)
        except SweepError as e:
            print(f"sphwall: {e}", file=sys.stderr)
            return 2
        print(f"{s.total} runs: {s.ran} run now, {s.skipped} already in {args.store}"
              + (f" ({s.jobs} at a time, {s.n_threads} threads each)" if s.ran else ""))
    return 0


def cmd_resume(args) -> int:
    sim, progress = read_checkpoint(args.checkpoint, n_threads=args.threads)
    sim.case = _apply_run_flags(sim.case, args)
    sim.case.validate()
    return _run(Start(sim, progress), args)


COMMANDS = {"methods": cmd_methods, "cases": cmd_cases, "case": cmd_case, "run": cmd_run, "sweep": cmd_sweep,
            "resume": cmd_resume, "suite": cmd_suite}


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except (ValueError, OSError) as e:
        # Bad input (case fields, files): a message, not a traceback.
        print(f"sphwall: error: {e}", file=sys.stderr)
        return 1
    except SphError as e:
        print(f"sphwall: libsph: {e.message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sphwall: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
