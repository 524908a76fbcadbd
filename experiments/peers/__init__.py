"""The reference codes run side by side with libsph on one case (issue 14, items 2 and 3).

`python -m experiments peers` (or `python -m experiments.peers`, `make peers`)
runs each side (SPHysics 2D, PySPH, libsph) on each wall it has (case.SIDE_WALLS;
libsph has all) of each case of case.py, one run at a
time on one thread, into experiments/runs/peers/<case>/<side>-<wall>/ (libsph:
one run per variant of libsph_side.VARIANTS, <case>/libsph-<wall>-<variant>/,
its settings recorded in result.json's `variant`; series.csv, then
result.json: a folder with result.json is finished and is not run again), and
then writes reports/fidelity/ (report.py). A side that cannot be built or run
here (no source tree given, no compiler, a failed build, pysph not installed)
is reported with the reason, and the report keeps its last measured figures.
"""
from __future__ import annotations

import json
import time

import numpy as np
from dataclasses import dataclass
from pathlib import Path

from .. import folder_runs
from . import series
from .case import SIDE_WALLS, WALLS, PeerCase

RUNS = folder_runs.RUNS / "peers"
BUILD = folder_runs.ROOT / "build" / "peers"
SIDES = ("sphysics2d", "pysph", "dualsphysics", "libsph")


@dataclass(frozen=True)
class Spec:
    side: str
    wall: str
    variant: str = ""  # libsph: a name in libsph_side.VARIANTS (default "defaults"); the peers have none

    def __post_init__(self):
        if self.side == "libsph" and not self.variant:
            object.__setattr__(self, "variant", "defaults")
        if self.variant:
            from .libsph_side import VARIANTS

            if self.side != "libsph":
                raise ValueError(f"{self.side}: only libsph has variants (got {self.variant!r})")
            if self.variant not in VARIANTS:
                raise ValueError(f"libsph variant {self.variant!r}: known variants are {', '.join(VARIANTS)}")

    @property
    def name(self) -> str:
        return f"{self.side}-{self.wall}" + (f"-{self.variant}" if self.variant else "")

    def variant_key(self) -> dict | None:
        """The variant's settings, as its run's result records them (None for a peer)."""
        if not self.variant:
            return None
        from .libsph_side import VARIANTS

        return VARIANTS[self.variant].key(self.wall)


def specs(sides=SIDES, walls=WALLS, variants=None, case: PeerCase | None = None) -> list[Spec]:
    """Per wall: the runs of the peers that have it, then libsph's, one per variant that runs with
    that wall (and, given a case, with the case: pysph_side.supports, Variant.runs)."""
    from .libsph_side import variants_for
    from .pysph_side import supports

    out = []
    for w in walls:
        for s in sides:
            if s == "libsph":
                out += [Spec(s, w, v.name) for v in variants_for(w, variants, case)]
            elif w in SIDE_WALLS[s] and not (s == "pysph" and case is not None and supports(case)):
                out.append(Spec(s, w))
    return out


def _same_case(result: dict, case: PeerCase) -> bool:
    return result.get("case") == json.loads(json.dumps(case.key()))


def same_run(result: dict, spec: Spec, case: PeerCase) -> bool:
    """The result is this spec's run of this case: the case's settings and the variant's match."""
    return _same_case(result, case) and result.get("variant") == json.loads(json.dumps(spec.variant_key()))


def _series_current(path: Path) -> bool:
    try:
        series.read(path / "series.csv")
        return True
    except (OSError, ValueError):
        return False


def folder(spec: Spec, case: PeerCase, root: Path = RUNS) -> Path:
    return root / case.name / spec.name


def load(spec: Spec, case: PeerCase, root: Path = RUNS) -> dict | None:
    """The finished run's result for this case, or None."""
    r = folder_runs.read_result(folder(spec, case, root))
    return r if r is not None and same_run(r, spec, case) else None


def reread(spec: Spec, case: PeerCase, root: Path = RUNS) -> bool:
    """Read a finished SPHysics run's series again from the output it left in build/peers
    (after series.py changed); False when there is nothing to read."""
    done = load(spec, case, root)
    if done is None or spec.side not in ("sphysics2d", "pysph") or not done.get("case_dir"):
        return False
    if spec.side == "pysph":
        from . import pysph_side

        try:
            rows, _ = pysph_side.read_series(case, Path(done["case_dir"]))
        except (OSError, ValueError):
            return False
        if rows[-1]["step"] != done["steps"]:
            return False  # the folder holds another run's output
        series.write(folder(spec, case, root) / "series.csv", rows)
        return True
    from . import sphysics2d as sph

    case_dir = Path(done["case_dir"])
    if not (case_dir / "INDAT").is_file():
        return False
    rows, _ = sph.read_series(case, case_dir)
    if max(int(r["step"]) for r in rows) != done["steps"]:
        return False  # the folder holds another run's output
    series.write(folder(spec, case, root) / "series.csv", rows)
    return True


def run(spec: Spec, case: PeerCase, root: Path = RUNS, *, sources: dict | None = None, n_threads: int = 1,
        log=print) -> dict:
    """Run `spec` unless it has finished for this case; returns its result.
    A peer that cannot be built or run raises sphysics2d.PeerUnavailable."""
    from .sphysics2d import PeerUnavailable

    done = load(spec, case, root)
    out = folder(spec, case, root)
    if done is not None and not _series_current(out):
        if reread(spec, case, root):
            log(f"{case.name}/{spec.name}: finished before ({done['date']}); its series read again from its output")
        else:
            log(f"{case.name}/{spec.name}: finished before, but its series has old columns and no output to read: "
                "run again")
            done = None
    if done is not None:
        log(f"{case.name}/{spec.name}: finished before ({done['date']}), not redone")
        return done
    out.mkdir(parents=True, exist_ok=True)
    (out / folder_runs.RESULT_NAME).unlink(missing_ok=True)  # a result for another case
    sources = sources or {}
    log(f"{case.name}/{spec.name}: running {case.until:g} s of flow ...")
    began = time.time()
    if spec.side == "libsph":
        from . import libsph_side

        t0 = time.perf_counter()
        rows, info = libsph_side.run(case, spec.wall, n_threads=n_threads,
                                     variant=libsph_side.VARIANTS[spec.variant or "defaults"])
        info["wall_s"] = time.perf_counter() - t0
        if spec.variant == "as-dualsphysics":  # DualSPHysics is timed on 1 and 2 threads: so is libsph here
            t0 = time.perf_counter()
            rows2, _ = libsph_side.run(case, spec.wall, n_threads=2, variant=libsph_side.VARIANTS[spec.variant])
            info["wall_s_2threads"] = time.perf_counter() - t0
            info["same_on_2threads"] = all(a["Z"] == b["Z"] and a["total"] == b["total"] for a, b in zip(rows, rows2))
        info.update(folder_runs.source_state())
    elif spec.side == "sphysics2d":
        from . import sphysics2d as sph

        src = sph.find_source(sources.get("sphysics2d"))
        fc = sph.find_compiler()
        build = BUILD / "sphysics2d"
        gen = sph.build_generator(src, build, fc)
        prep = sph.prepare(case, spec.wall, src, gen, build / case.name / spec.wall, fc)
        timing = sph.run_solver(prep)
        rows, info = sph.read_series(case, prep.case_dir)
        info.update(timing)
        info["status"] = "ok" if timing["returncode"] == 0 and rows[-1]["t"] >= case.until - 2 * case.out_every \
            else "failed"
        info["steps"] = max(int(r["step"]) for r in rows)
        info["t"] = rows[-1]["t"]
        info["n_threads"] = 1
        info["commit"] = sph.source_commit(src)
        info["source"] = str(src)
        info["tree_sha"] = sph.tree_sha(src)
        info["case_dir"] = str(prep.case_dir)  # PART files kept there (build/, ignored): re-readable
    elif spec.side == "pysph":
        from . import pysph_side

        why = pysph_side.supports(case)
        if why:
            raise PeerUnavailable(why)
        case_dir = BUILD / "pysph" / case.name / spec.wall
        timing = pysph_side.run_app(case, spec.wall, case_dir, log=log)
        rows, info = pysph_side.read_series(case, case_dir)
        info.update(timing)
        info["status"] = "ok" if timing["returncode"] == 0 and rows[-1]["t"] >= case.until - 1e-9 else "failed"
        info["steps"] = rows[-1]["step"]
        info["t"] = rows[-1]["t"]
        info["n_threads"] = 1
        info["commit"] = f"pysph {timing['version']}"
        info["case_dir"] = str(case_dir)  # its output kept there (build/, ignored): re-readable
    elif spec.side == "dualsphysics":
        from . import dualsphysics as dsph

        src = dsph.find_source(sources.get("dualsphysics"))
        rows, info = dsph.run(case, spec.wall, src, BUILD, n_threads=1, log=log)
        # the same run on two threads: its time to solution, and whether its front is the same
        rows2, info2 = dsph.run(case, spec.wall, src, BUILD, n_threads=2, log=log)
        info["wall_s_2threads"], info["steps_2threads"] = info2["wall_s"], info2["steps"]
        info["status_2threads"] = info2["status"]
        info["rms_Z_1v2threads"] = series.rms_between({k: np.array([r[k] for r in rows2]) for k in ("t", "Z")},
                                                      {k: np.array([r[k] for r in rows]) for k in ("t", "Z")})
    else:
        raise ValueError(f"side {spec.side!r}: known sides are {', '.join(SIDES)}")
    series.write(out / "series.csv", rows)
    result = {"name": spec.name, "side": spec.side, "wall": spec.wall, "case": case.key(), "variant": None,
              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(began)), **info}
    folder_runs.write_result(out, result)
    log(f"{case.name}/{spec.name}: {result['status']}, {result['steps']} steps to t = {result['t']:.4f} s, "
        f"{result['wall_s']:.1f} s of wall time" + (f": {result['message']}" if result.get("message") else ""))
    return result


__all__ = ["RUNS", "BUILD", "SIDES", "Spec", "specs", "folder", "load", "run", "reread", "PeerCase"]
