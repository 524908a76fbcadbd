"""python -m experiments.peers [options]: run the reference codes and libsph on the peers'
case (experiments/peers/case.py), then write reports/fidelity/."""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from . import RUNS, SIDES, run, specs
from .case import CASES, WALLS, PeerCase
from .libsph_side import VARIANTS
from .sphysics2d import ENV as SPHYSICS2D_ENV
from .sphysics2d import PeerUnavailable


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sphysics2d-src", default=None,
                   help=f"SPHysics 2D source tree (default ${SPHYSICS2D_ENV}); without one it is not run")
    p.add_argument("--dualsphysics-src", default=None,
                   help="DualSPHysics source tree (default $DUALSPHYSICS_SRC); without one it is not run")
    p.add_argument("--sides", default=",".join(SIDES), help=f"which codes, comma-separated (default {','.join(SIDES)})")
    p.add_argument("--walls", default=",".join(WALLS), help=f"which walls (default {','.join(WALLS)})")
    p.add_argument("--variants", default=",".join(VARIANTS),
                   help=f"libsph's variants, comma-separated (default {','.join(VARIANTS)}; "
                        "each runs with the walls experiments/peers/libsph_side.py gives it)")
    p.add_argument("--cases", default=",".join(CASES), help=f"which cases (default {','.join(CASES)})")
    p.add_argument("--until", type=float, default=PeerCase.until, help="seconds of flow (default %(default)s)")
    p.add_argument("--runs", type=Path, default=RUNS, help="runs folder (default experiments/runs/peers)")
    p.add_argument("--out", type=Path, default=None, help="report folder (default reports/fidelity)")
    p.add_argument("--report-only", action="store_true", help="write the report from the finished runs only")


def _split(text: str, known, what: str) -> list[str]:
    got = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in got if s not in known]
    if bad or not got:
        raise SystemExit(f"--{what}: {', '.join(bad) or 'none given'}; known: {', '.join(known)}")
    return got


def main_args(args, argv_text: str = "") -> Path:
    sides = _split(args.sides, SIDES, "sides")
    walls = _split(args.walls, WALLS, "walls")
    names = _split(args.cases, list(CASES), "cases")
    variants = _split(args.variants, list(VARIANTS), "variants")
    if args.until <= 0:
        raise SystemExit(f"--until {args.until}: must be > 0")
    cases = [dataclasses.replace(CASES[n], until=args.until) for n in names]
    unavailable: dict[str, str] = {}
    sources = {"sphysics2d": args.sphysics2d_src, "dualsphysics": args.dualsphysics_src}
    if not args.report_only:
        os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
        for case in cases:
            for spec in specs(sides, walls, variants, case):
                if spec.side in unavailable:
                    continue
                try:
                    run(spec, case, args.runs, sources=sources, log=lambda m: print(m, file=sys.stderr, flush=True))
                except PeerUnavailable as e:
                    unavailable[spec.side] = str(e)
                    print(f"{spec.name}: not run: {e}", file=sys.stderr)
    if "sphysics2d" in sides and "sphysics2d" not in unavailable:
        from . import sphysics2d as sph

        try:  # said in the report even when only the report is written
            sph.find_source(args.sphysics2d_src)
            sph.find_compiler()
        except PeerUnavailable as e:
            unavailable["sphysics2d"] = str(e)
    if "pysph" in sides and "pysph" not in unavailable:
        from . import pysph_side

        try:  # said in the report even when only the report is written
            pysph_side.find_pysph()
        except PeerUnavailable as e:
            unavailable["pysph"] = str(e)
        skipped = [pysph_side.supports(c) for c in cases if pysph_side.supports(c)]
        if skipped:
            print("; ".join(skipped), file=sys.stderr)
    from . import dualsphysics, report

    if "dualsphysics" in sides and "dualsphysics" not in unavailable:
        why = dualsphysics.status(args.dualsphysics_src)  # said in the report even when only the report is written
        if why:
            unavailable["dualsphysics"] = why
            print(why, file=sys.stderr)

    return report.write_report(cases, args.runs, args.out or report.OUT, sides=sides, variants=variants,
                               unavailable=unavailable,
                               command=argv_text or "python -m experiments peers")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m experiments.peers", description=__doc__)
    add_arguments(p)
    args = p.parse_args(argv)
    out = main_args(args, "python -m experiments peers " + " ".join(argv if argv is not None else sys.argv[1:]))
    print(f"report written to {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
