"""reports/fidelity/: each reference code against libsph on the peers' case.

    README.md                   per case: the settings, what differs, the table per wall, the figures
    fronts_<case>.png           front Z and heights H against T, each side overlaid, with the measured front
    energy_<case>.png           total energy (kinetic + potential + compressive) against T, relative to its start
    series/<case>/<run>.csv     each run's series (series.py columns)
    results/<case>/<run>.json   each run's result (status, steps, wall time, the code that ran)

Every number comes from the run folders. A peer that could not be run this
time keeps the figures of its last run (series/ and results/ here), with the
date and the reference's commit they were measured at, and the README says why
it was not run again.
"""
from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np

from .. import folder_runs
from . import RUNS, Spec, folder, load, same_run, series, specs
from .case import SIDE_WALLS, WALLS, Differences, PeerCase
from .libsph_side import VARIANTS

OUT = folder_runs.ROOT / "reports" / "fidelity"
LABELS = {"sphysics2d": "SPHysics 2D", "libsph": "libsph", "dualsphysics": "DualSPHysics", "pysph": "PySPH"}
COLOURS = {"sphysics2d": "black", "pysph": "tab:brown", "dualsphysics": "tab:gray", "libsph": "tab:red"}
VARIANT_COLOURS = {"defaults": "tab:red", "tait-xsph": "tab:orange", "as-sphysics": "tab:green",
                   "as-sphysics-nofloor": "tab:purple", "as-pysph": "tab:olive",
                   "as-pysph-nonnegative": "tab:pink", "as-dualsphysics": "gold",
                   "as-dualsphysics-libsph-forms": "goldenrod", "as-sphysics-dt": "darkgreen",
                   "nonnegative": "tab:cyan", "safety": "tab:blue", "as-pysph-safety": "darkolivegreen",
                   "as-dualsphysics-libsph-forms-rho0": "darkgoldenrod"}
ALL_SIDES = ("sphysics2d", "pysph", "dualsphysics", "libsph")
MAIN_SIDES = ("sphysics2d", "pysph", "libsph")  # the main tables; DualSPHysics has its own (dsph_section)


def _label(spec: Spec) -> str:
    return LABELS[spec.side] + (f" ({spec.variant})" if spec.variant else "")


def _colour(spec: Spec) -> str:
    return VARIANT_COLOURS.get(spec.variant, "tab:gray") if spec.variant else COLOURS[spec.side]


def _fmt(v, spec=".3f") -> str:
    return "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def gather(case: PeerCase, root: Path, out: Path, sides, variants=None) -> dict[str, dict]:
    """Each run's result and series: from its run folder when finished for this case (then
    copied into out/), else the copy kept in out/ from its last run (marked kept)."""
    got = {}
    (out / "series" / case.name).mkdir(parents=True, exist_ok=True)
    (out / "results" / case.name).mkdir(parents=True, exist_ok=True)
    for spec in specs(sides, WALLS, variants):
        kept_r = out / "results" / case.name / f"{spec.name}.json"
        kept_s = out / "series" / case.name / f"{spec.name}.csv"
        r = load(spec, case, root)
        if r is not None:
            shutil.copy(folder(spec, case, root) / "series.csv", kept_s)
            kept_r.write_text(json.dumps(r, indent=1) + "\n")
            got[spec.name] = {"result": r, "series": series.read(kept_s), "kept": False}
        elif kept_r.is_file() and kept_s.is_file():
            r = json.loads(kept_r.read_text())
            if same_run(r, spec, case):
                got[spec.name] = {"result": r, "series": series.read(kept_s), "kept": True}
    return got


def reference_front():
    """(label, T, Z) of the n2 = 2 front series of experiments/reference.py (LS-PINN Table 2 first)."""
    from ..reference import points, sources

    out = []
    for src in sources(2, "front"):
        p = points(src)
        out.append((src.id, src.label, p["T"].to_numpy(), p["value"].to_numpy()))
    return out


def _stopped(r: dict, case: PeerCase) -> str:
    """Where and how a libsph run stopped, from its result (libsph_side._crossing)."""
    st = r.get("stopped")
    if not st:
        return ""
    return (f"particle {st['particle']} crossed wall {st['wall']} at t = {st['t']:.4g} s, at (x, y) = "
            f"({st['x'] / case.d0:.2f}, {st['y'] / case.d0:.2f}) d0, v = ({st['vx']:.2f}, {st['vy']:.2f}) m/s")


def _without_wall(s: dict) -> tuple[float, float] | None:
    """energy_drift of kinetic + potential + compressive alone, where the wall holds energy: the
    quantity SPHysics' column gives (it writes no repulsive potential); None where the wall holds none."""
    if not np.any(s["wall"] != 0.0):
        return None
    return series.energy_drift({**s, "total": s["total"] - s["wall"]})


def summary(case: PeerCase, got: dict, variants=None) -> list[dict]:
    refs = reference_front()
    rows = []
    for wall in WALLS:
        theirs = got.get(Spec("sphysics2d", wall).name) if wall in SIDE_WALLS["sphysics2d"] else None
        pysph = got.get(Spec("pysph", wall).name) if wall in SIDE_WALLS["pysph"] else None
        for spec in specs(MAIN_SIDES, (wall,), variants):
            side = spec.side
            g = got.get(spec.name)
            if g is None:
                continue
            s, r = g["series"], g["result"]
            rms_t2, n_t2 = series.rms_against_points(s, refs[0][2], refs[0][3])
            rise, last = series.energy_drift(s)
            row = {"wall": wall, "side": side, "variant": spec.variant, "label": _label(spec),
                   "stopped": _stopped(r, case), "e_wall_max": (None if side != "libsph"  # not in the peers' output
                                  else float(np.max(np.abs(s["wall"]))) / abs(s["total"][0]) * 100),
                   "status": r["status"], "steps": r["steps"], "t_end": s["t"][-1],
                   "Z1": series.at_T(s, 1.0), "Z_end": s["Z"][-1], "rms_t2": rms_t2, "n_t2": n_t2,
                   "lost_box": int(s["lost_box"].max()), "lost_line": int(s["lost_line"].max()),
                   "first_loss_box": series.first_loss(s, "lost_box"),
                   "first_loss_line": series.first_loss(s, "lost_line"),
                   # past a run's end there is no gap to read (np.interp would repeat its last row)
                   "gap_008": float(np.interp(0.08, s["t"], s["gap_up"])) if s["t"][-1] >= 0.08 else math.nan,
                   "gap_max_008": float(np.interp(0.08, s["t"], s["gap_up_max"])) if s["t"][-1] >= 0.08 else math.nan,
                   "e_rise": rise, "e_last": last, "e_without_wall": _without_wall(s),
                   "wall_s": r.get("wall_s"), "stepping_s": r.get("stepping_s"),
                   "cpu_s": r.get("cpu_s"),
                   "threads": r.get("n_threads"), "date": r["date"], "kept": g["kept"],
                   "code": r.get("commit", "unknown"), "message": r.get("message", "")}
            if side != "sphysics2d" and theirs is not None:
                row["rms_vs_sphysics"] = series.rms_between(s, theirs["series"], "Z", case.until)
                row["rms_H_vs_sphysics"] = series.rms_between(s, theirs["series"], "H_off3", case.until)
                row["rms_Hwall_vs_sphysics"] = series.rms_between(s, theirs["series"], "H_wall", case.until)
                row["rms_gap_vs_sphysics"] = series.rms_between(s, theirs["series"], "gap_up", case.until)
            if side == "libsph" and pysph is not None:
                row["rms_vs_pysph"] = series.rms_between(s, pysph["series"], "Z", case.until)
                row["rms_H_vs_pysph"] = series.rms_between(s, pysph["series"], "H_off3", case.until)
            rows.append(row)
    return rows


def figures(case: PeerCase, got: dict, out: Path, variants=None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    refs = reference_front()
    fig, axes = plt.subplots(2, len(WALLS), figsize=(5.5 * len(WALLS), 7.5), sharex=True, squeeze=False)
    T_end = case.until * case.time_scale
    for j, wall in enumerate(WALLS):
        az, ah = axes[0][j], axes[1][j]
        for k, (sid, label, T, Z) in enumerate(refs):
            keep = T <= T_end
            az.plot(T[keep], Z[keep], "os"[k % 2], mfc="none", color="tab:blue", label=label)
        for spec in specs(ALL_SIDES, (wall,), variants):
            g = got.get(spec.name)
            if g is None:
                continue
            s = g["series"]
            lab = _label(spec) + (" (kept from " + g["result"]["date"] + ")" if g["kept"] else "")
            if g["result"].get("status") != "ok":
                lab += f", stopped at t = {s['t'][-1]:.4f} s"
            az.plot(s["T"], s["Z"], "-", color=_colour(spec), label=lab)
            ah.plot(s["T"], s["H_off3"], "-", color=_colour(spec), label=_label(spec) + ", 3 to 5 d0 off the wall")
            ah.plot(s["T"], s["H_wall"], ":", color=_colour(spec), label=_label(spec) + ", 0 to 2 d0")
        az.set_title(f"{wall} wall")
        az.set_ylabel("front Z = x / W0")
        ah.set_ylabel("height H / H0 at the upstream wall")
        if ah.get_legend_handles_labels()[0]:
            ah.legend(fontsize=7)
        ah.set_xlabel("T = sqrt(n2) t sqrt(g / W0)")
        if az.get_legend_handles_labels()[0]:
            az.legend(fontsize=8)
        az.grid(alpha=0.3)
        ah.grid(alpha=0.3)
    fig.tight_layout()
    fig.suptitle(f"case {case.name}: {case.viscosity} viscosity, c0 = {case.sound_speed:.4g} m/s, "
                 f"h = {case.h_over_d0:.3f} d0", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / f"fronts_{case.name}.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(WALLS), figsize=(5.5 * len(WALLS), 3.8), squeeze=False)
    for j, wall in enumerate(WALLS):
        ax = axes[0][j]
        for spec in specs(ALL_SIDES, (wall,), variants):
            g = got.get(spec.name)
            if g is None:
                continue
            s = g["series"]
            ax.plot(s["T"], (s["total"] / s["total"][0] - 1.0) * 100.0, color=_colour(spec), label=_label(spec))
        ax.set_title(f"{wall} wall")
        ax.set_xlabel("T")
        ax.set_ylabel("total energy change [% of E0] (libsph: with the wall's potential)")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / f"energy_{case.name}.png", dpi=110)
    plt.close(fig)


def pysph_section(cases) -> list[str]:
    """PySPH's schemes and settings, and where libsph's `as-pysph` still differs from them."""
    from . import pysph_side

    L = ["## PySPH", "", pysph_side.SUMMARY, "", "| wall | PySPH scheme | settings |", "|---|---|---|"]
    for case in cases:
        if pysph_side.supports(case):
            continue
        for wall in pysph_side.WALLS:
            st = pysph_side.settings(case, wall)
            L.append(f"| {wall} | `{st['scheme']}` | case {case.name}: {pysph_side.describe(st)} |")
    skipped = [pysph_side.supports(c) for c in cases if pysph_side.supports(c)]
    if skipped:
        L += ["", "Not run with PySPH: " + "; ".join(w[len(pysph_side.NAME) + 2:] for w in skipped) + "."]
    L += ["", "Where libsph `as-pysph` and PySPH still differ:", "", "| item | PySPH 1.0b2 | libsph (as-pysph) |",
          "|---|---|---|"]
    L += [f"| {item} | {theirs} | {ours} |" for item, theirs, ours in pysph_side.DIFFERENCES]
    return L + [""]


def dsph_summary(case: PeerCase, got: dict, variants=None) -> list[dict]:
    """DualSPHysics' runs (DBC, mDBC) and libsph's on the same walls: RMS Z_libsph - Z_DSPH at
    DualSPHysics' rows, losses, steps, time to solution on 1 and 2 threads."""
    rows = []
    for wall in SIDE_WALLS["dualsphysics"]:
        theirs = got.get(Spec("dualsphysics", wall).name)
        for spec in specs(("dualsphysics", "libsph"), (wall,), variants):
            g = got.get(spec.name)
            if g is None:
                continue
            s, r = g["series"], g["result"]
            row = {"wall": wall, "label": _label(spec), "side": spec.side, "status": r["status"],
                   "stopped": _stopped(r, case) if spec.side == "libsph" else "", "message": r.get("message", ""),
                   "steps": r["steps"], "t_end": s["t"][-1], "Z1": series.at_T(s, 1.0), "Z_end": s["Z"][-1],
                   "lost_box": int(s["lost_box"].max()), "lost_line": int(s["lost_line"].max()),
                   "first_loss": series.first_loss(s, "lost_line"), "e": series.energy_drift(s),
                   "wall_s": r.get("wall_s"), "wall_s_2": r.get("wall_s_2threads"),
                   "same_2": r.get("same_on_2threads"), "rms_1v2": r.get("rms_Z_1v2threads"),
                   "date": r["date"], "kept": g["kept"],
                   # an exported tree has no commit: its sources' sha names the code that ran
                   "code": (r.get("commit") if r.get("commit", "unknown") != "unknown" or not r.get("tree_sha")
                            else "src " + r["tree_sha"]),
                   "build_s": r.get("build_s")}
            if spec.side == "libsph" and theirs is not None:
                row["rms_vs_dsph"] = series.rms_between(s, theirs["series"], "Z", case.until)
                row["rms_H_vs_dsph"] = series.rms_between(s, theirs["series"], "H_off3", case.until)
            rows.append(row)
    return rows


def dsph_section(case: PeerCase, rows: list[dict]) -> list[str]:
    if not any(r["side"] == "dualsphysics" for r in rows):  # no DualSPHysics run of this case, now or kept
        return []
    L = [f"### Case `{case.name}`: DualSPHysics beside libsph", "",
         "DualSPHysics 5.4 CPU, built from source by its Makefile_cpu (Chrono, wave generation and MoorDyn+ "
         "off), on a case written without GenCase (experiments/peers/dualsphysics.py: libsph's initial particles, "
         "GenCase's boundary layout, mDBC normals to the boundary limit): "
         + case.settings().split(", Verlet")[0] + ", Tait gamma 7, symplectic, no Shepard filter, no density "
         "diffusion (DensityDT 0), no shifting, CFL 0.2, mDBC slip mode vel0. libsph `as-dualsphysics` has the "
         "same and DualSPHysics' code's pair forms and step: (P_i + P_j)/(rho_i rho_j), rho_i/rho_j in the "
         "continuity, Monaghan's (2000) tensile correction with its cubic spline (JSphCpu.cpp, "
         "JSphCpu::InteractionForcesFluid, fsph::GetKernelCubic_Tensil) and dt_rule = dualsphysics "
         "(JSphCpu::DtVariable, at each step's first evaluation); `as-dualsphysics-libsph-forms` keeps libsph's "
         "Eqs. 8-9 and its own step. Left different: libsph's `dynamic` wall has SPHysics' two staggered rows "
         "where DualSPHysics' DBC has GenCase's square rows; DualSPHysics computes in single precision.", "",
         "| wall | code | status | steps | t end [s] | Z(T=1) | Z end | RMS Z_libsph − Z_DSPH | RMS ΔH_off3 vs DSPH "
         "| lost box / line (first, s) | energy: max rise / end [%] | wall time 1 / 2 threads [s] "
         "| 2 threads same? | run date, code |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lost = f"{r['lost_box']} / {r['lost_line']}" + (f" ({r['first_loss']:.3f})" if math.isfinite(
            r["first_loss"]) else "")
        status = r["status"] + (f": {r['stopped']}" if r["stopped"] else (f": {r['message']}" if r["message"]
                                                                          else ""))
        same = ("yes" if r["same_2"] else "no") if r["same_2"] is not None else (
            f"RMS ΔZ {r['rms_1v2']:.2g}" if r["rms_1v2"] is not None else "—")
        code = str(r["code"])[:16] + (" (kept)" if r["kept"] else "")
        L.append(f"| {r['wall']} | {r['label']} | {status} | {r['steps']} | {r['t_end']:.4f} | {_fmt(r['Z1'])} | "
                 f"{_fmt(r['Z_end'])} | {_fmt(r.get('rms_vs_dsph'))} | {_fmt(r.get('rms_H_vs_dsph'))} | {lost} | "
                 f"{r['e'][0]:+.2f} / {r['e'][1]:+.2f} | {_fmt(r['wall_s'], '.1f')} / {_fmt(r['wall_s_2'], '.1f')} | "
                 f"{same} | {r['date']}, {code} |")
    b = [r["build_s"] for r in rows if r.get("build_s")]
    if b:
        L += ["", f"DualSPHysics' build (make -f Makefile_cpu -j2 here): {b[0]:.0f} s."]
    L += ["", "RMS Z_libsph − Z_DSPH: at DualSPHysics' rows, libsph interpolated in t, over the time both cover. "
          "DualSPHysics' lost: particles it excluded (left the domain, or density outside 700..1300: "
          "RhopOutMin/Max), missing from its Part files, counted both ways. \"2 threads same?\": libsph, the "
          "series on 2 threads identical to that on 1; DualSPHysics, the RMS of Z(2 threads) − Z(1 thread).", ""]
    return L


def write_report(cases: list[PeerCase], root: Path = RUNS, out: Path = OUT, *, sides=ALL_SIDES,
                 variants=None, unavailable: dict[str, str] | None = None, command: str = "") -> Path:
    out.mkdir(parents=True, exist_ok=True)
    unavailable = unavailable or {}
    per_case = []
    for case in cases:
        got = gather(case, root, out, sides, variants)
        figures(case, got, out, variants)
        per_case.append((case, summary(case, got, variants), dsph_summary(case, got, variants)))
    L = ["# Reference codes side by side with libsph (issue 14)", "",
         "Made by `" + (command or "python -m experiments peers") + "` (`make peers` with SPHYSICS2D_SRC set); "
         "every number below comes from the runs (experiments/runs/peers/, copied to series/ and results/ "
         "here). [findings.md](findings.md) says what they show.", "",
         "## How the sides are measured", "",
         "The n2 = 2 Martin & Moyce column, 50 x 100 particles, d0 = W0/50 = 0.001143 m (W0 = 0.05715 m, "
         "H0 = 2 W0), tank 16 W0 long, side walls 2 H0 high, 0.3 s of flow unless the table says otherwise, a "
         "row every 0.0025 s. SPHysics' positions are read in libsph's frame (shifted by d0/2: "
         "experiments/peers/case.py), so that the front and height are measured from the same wall line "
         "(half way between the fluid and the first wall row) by the same code (experiments/peers/series.py).", "",
         "Front Z = largest fluid x / W0 and T = sqrt(n2) t sqrt(g/W0), as experiments/martin_moyce.py; height = "
         "highest fluid y 3 to 5 d0 from the upstream wall (H_off3, where the paper read the particle walls' "
         "height: particles stuck to the wall do not count), / H0, and within 0 to 2 d0 (H_wall). Gap: "
         "sphwall.artefacts.wall_gap at the upstream wall (mean over the wetted wall, in d0), at t = 0.08 s "
         "interpolated between rows. Energy = kinetic + potential (from the "
         "floor line) + compressive from each side's own equation of state (Tait for SPHysics with its B = "
         "c0^2 rho0/7; for libsph its run's EOS, linear or Tait with the same B, the library's Diagnostics.internal) "
         "+ the wall's potential where the wall has one: libsph's repulsive wall's (Diagnostics.wall, the "
         "integral of its force; the `wall potential` column gives its largest size). SPHysics writes no "
         "repulsive potential in its output, so its repulsive energy is without it (kinetic + potential + "
         "compressive only); its dynamic wall and libsph's hold none. Max rise: the largest total above its "
         "start, in % of the start. Lost: `box` is SPHysics' test (outside the "
         "boundary particles' bounding box, check_limits_2D.f), `line` is behind a wall line (libsph's test, "
         "which stops a libsph run: its status is then `failed`, with the particle, the time, its place in d0 and "
         "its velocity as it stopped; its figures cover the time up to there, and those it never reached are —; "
         "SPHysics takes a lost particle out and goes on).", "",
         "Time to solution: one run each, one after the other on the same machine, one thread on both sides "
         "(SPHysics 2D is serial Fortran, built -O3 by its own makefile; libsph with n_threads = 1). SPHysics' "
         "wall time includes its output (a PART file every row); libsph's `stepping` is the wall time inside "
         "`advance`, its wall time includes building the case and reading the rows. CPU time is the solver "
         "process's (SPHysics: the child process's user + system time; libsph: this process's while it steps "
         "and reads rows). The machine that made this report is shared (2 cores, other work running), so the "
         "wall times carry its load; the CPU times are the fairer comparison.", "",
         "## libsph's variants", "",
         "libsph runs once per variant (experiments/peers/libsph_side.py `VARIANTS`); each is its own run, "
         "its settings recorded in its result's `variant` (a run with other settings is not taken for it).", "",
         "| variant | walls | settings added to the shared ones |", "|---|---|---|"]
    shown = [v for v in VARIANTS.values() if variants is None or v.name in variants]
    for v in shown:
        added = [f"{k} = {val!r}" for k, val in sorted(v.solver.items())]
        added += [f"[solver.{w}] {k} = {val!r}" for w in v.walls for k, val in sorted(v.wall_params.get(w, {}).items())]
        L.append(f"| `{v.name}` | {', '.join(v.walls)} | {v.label}" + (f" ({', '.join(added)})" if added else "") + " |")
    L += ["", "## Settings that still differ (every case)", "",
          "| item | SPHysics 2D | libsph (defaults) | taken away by the variants |", "|---|---|---|---|"]
    for item, theirs, ours in Differences().items:
        gone = ", ".join(f"`{v.name}`" for v in shown if item in v.removes) or "none: differs in every variant"
        L.append(f"| {item} | {theirs} | {ours} | {gone} |")
    L += [""]
    L += pysph_section(cases)
    if unavailable:
        L += ["## Not run this time", ""]
        for side, why in unavailable.items():
            name = LABELS.get(side, side)
            why = why.replace("\n", " ").strip()
            why = why[len(name) + 2:] if why.startswith(name + ": ") else why
            kept = any(r["side"] == side and r["kept"] for _, rows, drows in per_case for r in rows + drows)
            L.append(f"- **{name}**: " + why.rstrip(".") + "." + (
                " The figures below for it are those of its last run (date and commit in the tables)."
                if kept else " No earlier figures of it are kept."))
        L.append("")
    for case, rows, drows in per_case:
        from .pysph_side import supports

        with_pysph = not supports(case)
        L += [f"## Case `{case.name}`", "", ("SPHysics and libsph (but its `as-pysph` variant): " if with_pysph
                                             else "Both sides: ") + case.settings() + "." + (
              " PySPH and libsph `as-pysph`: the settings of [PySPH's section](#pysph) (the same c0, h, alpha, "
              "kernel)." if with_pysph else ""), "",
              "| wall | code | status | steps | t end [s] | Z(T=1) | RMS ΔZ vs LS-PINN T2 (pts) "
              "| RMS Z − Z_SPHysics | RMS ΔH_off3 / ΔH_wall vs SPHysics | RMS Z_libsph − Z_PySPH / ΔH_off3 "
              "| gap at 0.08 s, mean / max [d0] "
              "| RMS Δgap vs SPHysics [d0] | lost box / line (first, s) | energy: max rise / end [%] (libsph repulsive: "
              "also without the wall's potential, as SPHysics') "
              "| wall potential, largest [% of E0] "
              "| wall / CPU time [s] (threads) | run date, code |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lost = f"{r['lost_box']} / {r['lost_line']}"
            if r["lost_box"] or r["lost_line"]:
                lost += f" ({_fmt(r['first_loss_box'], '.3f')}, {_fmt(r['first_loss_line'], '.3f')})"
            wall = f"{_fmt(r['wall_s'], '.1f')} / {_fmt(r.get('cpu_s'), '.1f')}"
            if r.get("stepping_s") is not None:
                wall += f" (stepping {r['stepping_s']:.1f})"
            wall += f" ({r['threads']})"
            status = r["status"] + (f": {r['stopped']}" if r["stopped"] else (f": {r['message']}" if r["message"]
                                                                               else ""))
            code = str(r["code"])
            code = (code[:10] if re.fullmatch(r"[0-9a-f]{11,}", code) else code) + (" (kept)" if r["kept"] else "")
            energy = f"{r['e_rise']:+.2f} / {r['e_last']:+.2f}"
            # a stopped run's comparisons cover its time only: said where they are shown
            upto = f" (to {r['t_end']:.4f} s)" if r["status"] != "ok" and r.get("rms_vs_sphysics") is not None else ""
            if r["e_without_wall"] is not None:
                energy += " (without the wall's: {:+.2f} / {:+.2f})".format(*r["e_without_wall"])
            L.append(f"| {r['wall']} | {r['label']} | {status} | {r['steps']} | {r['t_end']:.4f} | "
                     f"{_fmt(r['Z1'])} | {_fmt(r['rms_t2'])} ({r['n_t2']}) | {_fmt(r.get('rms_vs_sphysics'))}{upto} | "
                     f"{_fmt(r.get('rms_H_vs_sphysics'))} / {_fmt(r.get('rms_Hwall_vs_sphysics'))} | "
                     f"{_fmt(r.get('rms_vs_pysph'))} / {_fmt(r.get('rms_H_vs_pysph'))} | "
                     f"{_fmt(r['gap_008'], '.2f')} / {_fmt(r['gap_max_008'], '.2f')} | "
                     f"{_fmt(r.get('rms_gap_vs_sphysics'), '.2f')} | {lost} | {energy} | {_fmt(r['e_wall_max'], '.2f')} | {wall} | {r['date']}, {code} |")
        if not rows:
            L.append("| (no finished runs) |" + " |" * 16)
        L += [""] + dsph_section(case, drows)
        L += ["", f"![fronts and heights, case {case.name}](fronts_{case.name}.png)", "",
              f"![energy, case {case.name}](energy_{case.name}.png)", ""]
    L += ["RMS ΔZ vs LS-PINN T2: against the 15-point n2 = 2 front of experiments/reference.py "
          "(`lspinn_table2`) up to min(T at the run's end, 5.6), as experiments/fidelity/leak_probe.py; "
          "RMS Z_libsph − Z_SPHysics (and ΔH, Δgap): at SPHysics' rows, libsph interpolated in t, over the time "
          "both cover.", ""]
    (out / "README.md").write_text("\n".join(L))
    return out / "README.md"
