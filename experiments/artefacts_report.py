"""The report of the wall artefacts (Figs. 5-7) from the runs of artefacts.py:
reports/artefacts/ (README with the table and the closing note, metrics.csv,
one snapshot figure per paper figure), made from the run folders only.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy

from sphwall import artefacts as A

from . import martin_moyce as mm
from .artefacts import RUNS, SNAP_TIMES, VARIANTS, Job, jobs, load_result, load_snapshot
from .folder_runs import ROOT

OUT = ROOT / "reports" / "artefacts"

# The paper's figures: (name, n2, t [s], what it shows).
FIGURES = [
    ("fig5", 2, 0.08, "particles pushed away from the upstream wall"),
    ("fig6", 2, 0.3, "a disturbed free surface of the collapsing column"),
    ("fig7", 1, 0.44, "groups seceding at the front, particles stuck to the wall"),
]
SPEED_SCALE = math.sqrt(mm.G * mm.W0)  # sqrt(g W0) [m/s], the speed scale of Eq. 17
STUCK_SPEED = A.STUCK_SPEED * SPEED_SCALE

# How a difference is judged in the closing note, stated in the report:
GAP_TOL = 0.25  # [d0]: a mean gap this much above another's (or the ideal's) is a gap
ROUGH_RATIO = 1.2  # a surface this many times rougher than the non-discrete wall's is disturbed


# ----------------------------------------------------------------------------
# the metrics


def upstream_index(walls) -> int:
    """The upstream wall of the collapse: the one at x = 0 facing +x."""
    for k, w in enumerate(walls):
        if tuple(w.normal) == (1.0, 0.0) and w.a[0] == 0.0 and w.b[0] == 0.0:
            return k
    raise ValueError("the case has no upstream wall at x = 0 with normal (1, 0)")


def measure_job(job: Job, root: Path = RUNS) -> tuple[list[dict], dict]:
    """The metrics of each snapshot of one run (rows), and the per-snapshot
    details the figures need (masks of stuck and seceding particles)."""
    exp = job.experiment
    case = exp.case()
    walls = case.walls
    up = upstream_index(walls)
    result = load_result(job, root)
    rows, details = [], {}
    snaps = {t: load_snapshot(job, t, root) for t in job.times}
    stuck_of = {}
    for t in job.times:
        s = snaps[t]
        if s is None:
            continue
        a = A.measure(s["x"], s["y"], s["vx"], s["vy"], s["mass"], walls, case.d0, gap_wall=up, speed=STUCK_SPEED)
        labels, _ = A.components(s["x"], s["y"], A.LINK * case.d0)
        # the seceding particles, for the figures: as seceding_groups() selects them (direction +x)
        centroid = numpy.bincount(labels, weights=s["x"]) / numpy.bincount(labels)
        seceding = (labels > 0) & (centroid[labels] >= a.groups.front - A.FRONT_ZONE * case.d0)
        stuck_of[t] = a.stuck
        details[t] = {"artefacts": a, "seceding": seceding, "snapshot": s}
        row = {"n2": job.n2, "variant": job.variant, "label": mm.VARIANTS[job.variant].label,
               "t_snapshot": t, "t_s": float(s["t"]), "T": float(s["T"]), "step": int(s["step"]),
               "Z_main": a.groups.front / mm.W0, **a.row()}
        rows.append(row)
    # "stay": of the particles stuck at one snapshot, those stuck at the next one of the run too
    for row in rows:
        later = [t for t in job.times if t > row["t_snapshot"] and t in stuck_of]
        row["still_stuck_at"] = later[0] if later else math.nan
        row["still_stuck"] = (int(A.still_stuck(stuck_of[row["t_snapshot"]], stuck_of[later[0]]).sum()) if later
                              else math.nan)
    run_info = {"status": result["status"] if result else "not run", "message": result["message"] if result else "",
                "result": result}
    for row in rows:
        row["run_status"] = run_info["status"]
    return rows, {"details": details, "run": run_info}


# ----------------------------------------------------------------------------
# the report


def snapshot_figure(title, n2, t, what, per_job, path: Path) -> None:
    import matplotlib.pyplot as plt

    W, d0 = mm.W0, mm.W0 / mm.ACROSS
    panels = []
    for job in [j for j in jobs() if j.n2 == n2]:
        det = per_job[job]["details"]
        key = next((k for k in det if abs(k - t) < 1e-9), None)
        panels.append((job, det.get(key) if key is not None else None, per_job[job]["run"]))
    shown = [p[1]["snapshot"] for p in panels if p[1] is not None]
    if not shown:
        return
    xmax = max(float(s["x"].max()) for s in shown) / W + 0.15
    ymax = min(max(float(s["y"].max()) for s in shown) / W + 0.1, n2 + 0.2)
    p_all = numpy.concatenate([s["p"] for s in shown])
    vmin, vmax = 0.0, float(numpy.percentile(p_all, 99.5))
    xr, yr = xmax + 0.1, ymax + 0.05
    ncols = 2 if xr / yr < 2.5 else 1  # a tall column side by side, a long thin flow one under the other
    nrows = math.ceil(len(panels) / ncols)
    panel_w = 13.0 / ncols
    fig, axs = plt.subplots(nrows, ncols, figsize=(14.0, nrows * (panel_w * yr / xr + 0.7) + 0.8), squeeze=False)
    marker = 0.8 * (panel_w * 72.0 * d0 / (xr * W)) ** 2  # a disc about d0 across [pt^2]
    sc = None
    for ax in axs.ravel()[len(panels):]:
        ax.set_visible(False)
    for ax, (job, det, info) in zip(axs.ravel(), panels):
        label = mm.VARIANTS[job.variant].label
        if det is None:
            why = info["status"] + (f": {info['message'][:100]}" if info["message"] else "")
            ax.set_title(f"{label}: no snapshot at t = {t:g} s (run {why})", fontsize=7.5, wrap=True)
        else:
            s, a = det["snapshot"], det["artefacts"]
            sc = ax.scatter(s["x"] / W, s["y"] / W, c=s["p"], s=marker, cmap="viridis", vmin=vmin, vmax=vmax,
                            linewidths=0, rasterized=True)
            if s["wall_x"].size:
                ax.scatter(s["wall_x"] / W, s["wall_y"] / W, s=0.5 * marker, color="black", linewidths=0,
                           rasterized=True)
            st, se = a.stuck, det["seceding"]
            ring = max(4.0 * marker, 6.0)
            ax.scatter(s["x"][st] / W, s["y"][st] / W, s=ring, facecolors="none", edgecolors="red", linewidths=0.5)
            ax.scatter(s["x"][se] / W, s["y"][se] / W, s=ring, facecolors="none", edgecolors="magenta",
                       linewidths=0.5)
            r = a.row()
            ax.set_title(f"{label}, t = {float(s['t']):.3f} s: wall gap {r['gap_mean_d0']:.2f} d0 (largest "
                         f"{r['gap_max_d0']:.2f}), roughness {r['roughness_rms_d0']:.2f} d0,\n{r['stuck']} stuck "
                         f"(red), {r['seceding_groups']} seceding groups (magenta), {r['penetrating']} behind a wall",
                         fontsize=7.5)
        for seg in job.experiment.case().walls:
            ax.plot([seg.a[0] / W, seg.b[0] / W], [seg.a[1] / W, seg.b[1] / W], color="0.4", lw=0.8)
        ax.set_xlim(-0.1, xmax)
        ax.set_ylim(-0.05, ymax)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
        ax.set_ylabel("y / W0", fontsize=7)
    for ax in axs[-1]:
        ax.set_xlabel("x / W0", fontsize=7)
    fig.suptitle(f"{title}: 50 x {50 * n2} particles at t = {t:g} s, {what}; "
                 f"colour: pressure [Pa]; black: wall particles; d0 = {d0 * 1000:.3f} mm", fontsize=9)
    fig.tight_layout(rect=(0, 0, 0.93, 0.97))
    if sc is not None:
        cax = fig.add_axes((0.94, 0.1, 0.012, 0.8))
        fig.colorbar(sc, cax=cax).ax.tick_params(labelsize=7)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def gap_profile_figure(per_job, path: Path) -> None:
    """Fig. 5 as a curve: the gap per bin along the upstream wall, for each wall."""
    import matplotlib.pyplot as plt

    d0 = mm.W0 / mm.ACROSS
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, t in zip(axs, SNAP_TIMES[2]):
        for job in [j for j in jobs() if j.n2 == 2]:
            det = per_job[job]["details"]
            key = next((k for k in det if abs(k - t) < 1e-9), None)
            if key is None:
                continue
            g = det[key]["artefacts"].gap
            wall = next(w for w in job.experiment.case().walls if tuple(w.normal) == (1.0, 0.0))
            height = (wall.a[1] - g.s) / d0  # s runs down the wall from its top end a
            ax.plot(g.gap / d0, height, lw=1, label=mm.VARIANTS[job.variant].label)
        ax.axvline(0.5, color="black", lw=0.7, ls=":", label="ideal d0/2")
        ax.set_title(f"n² = 2, t = {t:g} s", fontsize=9)
        ax.set_xlabel("gap between the upstream wall and the fluid [d0]", fontsize=8)
        ax.tick_params(labelsize=7)
    axs[0].set_ylabel("height along the wall [d0]", fontsize=8)
    axs[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


TABLE_COLUMNS = [
    ("figure", "figure"), ("label", "wall"), ("t_s", "t [s]"), ("run_status", "run"),
    ("gap_mean_d0", "gap mean [d0]"), ("gap_max_d0", "gap max [d0]"), ("gap_ideal_d0", "ideal [d0]"),
    ("roughness_rms_d0", "roughness RMS [d0]"), ("roughness_max_d0", "roughness max [d0]"),
    ("stuck", "stuck"), ("still_stuck", "still stuck later"), ("seceding_groups", "seceding groups"),
    ("seceding_mass_frac", "seceding mass [%]"), ("detached_groups", "detached groups"),
    ("detached_mass_frac", "detached mass [%]"), ("penetrating", "behind a wall"), ("Z_main", "front Z"),
]


def _cell(col, v):
    if isinstance(v, float) and math.isnan(v):
        return "–"
    if col.endswith("_frac"):
        return f"{100 * v:.2f}"
    if col in ("gap_mean_d0", "gap_max_d0", "gap_ideal_d0", "roughness_rms_d0", "roughness_max_d0"):
        return f"{v:.2f}"
    if col == "Z_main":
        return f"{v:.2f}"
    if col == "t_s":
        return f"{v:.3f}"
    if col == "still_stuck":
        return f"{int(v)}"
    return str(v)


def markdown_table(metrics) -> str:
    cols = TABLE_COLUMNS
    lines = ["| " + " | ".join(h for _, h in cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, r in metrics.iterrows():
        lines.append("| " + " | ".join(_cell(c, r[c]) for c, _ in cols) + " |")
    return "\n".join(lines)


def findings(metrics, per_job) -> list[str]:
    """The closing note: each claim of the paper against the numbers, by the rules stated."""
    out = []

    def at(n2, t, variant):
        r = metrics[(metrics["n2"] == n2) & (metrics["t_snapshot"] == t) & (metrics["variant"] == variant)]
        return None if r.empty else r.iloc[0]

    particle = [v for v in VARIANTS if mm.VARIANTS[v].wall != "nondiscrete"]
    lab = lambda v: mm.VARIANTS[v].label
    # Fig. 5: the gap
    nd = at(2, 0.08, "nondiscrete")
    if nd is not None:
        parts = []
        for v in particle:
            r = at(2, 0.08, v)
            if r is None:
                parts.append(f"{lab(v)}: no snapshot")
                continue
            pushed = r["gap_mean_d0"] > nd["gap_mean_d0"] + GAP_TOL
            parts.append(f"{lab(v)} {r['gap_mean_d0']:.2f} d0 (largest {r['gap_max_d0']:.2f}): "
                         + ("pushed off, the claim holds" if pushed else "not pushed off, the claim does not hold"))
        nd_ok = abs(nd["gap_mean_d0"] - nd["gap_ideal_d0"]) <= GAP_TOL
        out.append(f"- **Fig. 5, fluid pushed off the upstream wall (n² = 2, t = 0.08 s).** Mean gap of the "
                   f"non-discrete wall {nd['gap_mean_d0']:.2f} d0 (largest {nd['gap_max_d0']:.2f} d0) against the "
                   f"ideal {nd['gap_ideal_d0']:.2f} d0: "
                   + ("none of it, as the paper says" if nd_ok else "a gap too, unlike what the paper says")
                   + "; " + "; ".join(parts) + ".")
    # Fig. 6: the surface
    nd = at(2, 0.3, "nondiscrete")
    if nd is not None:
        parts = []
        for v in particle:
            r = at(2, 0.3, v)
            if r is None:
                parts.append(f"{lab(v)}: no snapshot")
                continue
            ratio = r["roughness_rms_d0"] / nd["roughness_rms_d0"]
            parts.append(f"{lab(v)} {r['roughness_rms_d0']:.2f} d0 ({ratio:.2f} times, largest "
                         f"{r['roughness_max_d0']:.2f} d0): "
                         + ("disturbed, the claim holds" if ratio > ROUGH_RATIO else
                            "not measurably more disturbed, the claim does not hold"))
        out.append(f"- **Fig. 6, a disturbed free surface (n² = 2, t = 0.3 s).** RMS roughness of the non-discrete "
                   f"wall's surface {nd['roughness_rms_d0']:.2f} d0 (largest {nd['roughness_max_d0']:.2f} d0); "
                   + "; ".join(parts) + ".")
    # Fig. 7: seceding groups and stuck particles
    nd = at(1, 0.44, "nondiscrete")
    if nd is not None:
        parts = []
        for v in particle:
            r = at(1, 0.44, v)
            if r is None:
                parts.append(f"{lab(v)}: no snapshot")
                continue
            sec = r["seceding_groups"] > nd["seceding_groups"]
            stk = r["stuck"] > nd["stuck"]
            later = "" if math.isnan(r["still_stuck"]) else f", {int(r['still_stuck'])} of them still stuck at t = {r['still_stuck_at']:g} s"
            parts.append(f"{lab(v)}: {r['seceding_groups']} seceding groups ({100 * r['seceding_mass_frac']:.2f} % of "
                         f"the mass), {r['stuck']} stuck particles{later}: seceding groups "
                         + ("hold" if sec else "do not hold") + ", stuck particles " + ("hold" if stk else "do not hold"))
        later = "" if math.isnan(nd["still_stuck"]) else f", {int(nd['still_stuck'])} still stuck at t = {nd['still_stuck_at']:g} s"
        out.append(f"- **Fig. 7, groups seceding at the front and particles stuck to the wall (n² = 1, t = 0.44 s).** "
                   f"Non-discrete wall: {nd['seceding_groups']} seceding groups "
                   f"({100 * nd['seceding_mass_frac']:.2f} % of the mass), {nd['stuck']} stuck particles{later}; "
                   + "; ".join(parts) + ".")
    # Later: does the front of the non-discrete wall stay whole, do the stuck particles stay?
    t_later = SNAP_TIMES[1][-1]
    later = [(v, at(1, t_later, v)) for v in VARIANTS]
    later = [(v, r) for v, r in later if r is not None]
    if later:
        out.append(f"- **Later (n² = 1, t = {t_later:g} s).** " + "; ".join(
            f"{lab(v)}: {r['seceding_groups']} seceding groups ({100 * r['seceding_mass_frac']:.2f} % of the mass), "
            f"{r['stuck']} stuck particles" for v, r in later) + "."
            + (" The non-discrete wall's front breaks up too by then: at this resolution it breaks up later than "
               "with the particle walls, not never." if any(v == "nondiscrete" and r["seceding_groups"] > 0
                                                          for v, r in later) else ""))
    # Penetration
    total = int(metrics["penetrating"].sum())
    failed = [(j, per_job[j]["run"]) for j in per_job if per_job[j]["run"]["status"] == "failed"]
    txt = (f"- **Penetration.** {total} fluid particles behind a wall line in the {len(metrics)} snapshots"
           + (" (zero)" if total == 0 else " (in play: in front of the wall particles' first row, `solver.loss`)")
           + ".")
    if failed:
        txt += " The library stops a run at the first particle that crosses a wall (behind its particles' " \
               "first row, or its line for the non-discrete wall), so a crossing shows as a blow-up: " + "; ".join(f"{mm.VARIANTS[j.variant].label}, n² = {j.n2}: {info['message']}"
                                        for j, info in failed) + "."
    else:
        txt += " No run stopped on a wall crossing (the library's own check, every step)."
    out.append(txt)
    return out


def write_report(root: Path = RUNS, out: Path = OUT) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import pandas

    out.mkdir(parents=True, exist_ok=True)
    per_job, rows = {}, []
    for job in jobs():
        r, info = measure_job(job, root)
        per_job[job] = info
        rows += r
    metrics = pandas.DataFrame(rows)
    if metrics.empty:
        raise RuntimeError(f"no snapshots under {root}: run `python -m experiments artefacts` first")
    fig_of = {(n2, t): name for name, n2, t, _ in FIGURES}
    metrics.insert(0, "figure", [next((f"Fig. {v[3:]}" for (n2, t), v in fig_of.items()
                                       if n2 == r.n2 and t == r.t_snapshot), "later") for r in metrics.itertuples()])
    # the paper's order: n2 = 2 (Figs. 5, 6) before n2 = 1 (Fig. 7), then time, then the variants as listed
    metrics["_variant"] = metrics["variant"].map({v: k for k, v in enumerate(VARIANTS)})
    metrics = metrics.sort_values(["n2", "t_snapshot", "_variant"], ascending=[False, True, True])
    metrics = metrics.drop(columns="_variant").reset_index(drop=True)
    metrics.to_csv(out / "metrics.csv", index=False, float_format="%.6g")
    for name, n2, t, what in FIGURES:
        snapshot_figure(f"The paper's Fig. {name[3:]}", n2, t, what, per_job, out / f"{name}.png")
    t_later = SNAP_TIMES[1][-1]
    snapshot_figure("After Fig. 7", 1, t_later, "later: do the stuck particles stay?", per_job,
                    out / f"fig7_t{t_later:g}.png")
    gap_profile_figure(per_job, out / "fig5_gap_profile.png")
    (out / "README.md").write_text(readme(metrics, per_job))
    return out / "README.md"


def readme(metrics, per_job) -> str:
    L = []
    w = L.append
    d0 = mm.W0 / mm.ACROSS
    results = [info["run"]["result"] for info in per_job.values() if info["run"]["result"]]
    w("# The wall artefacts of Figs. 5–7, measured\n")
    w("Written by `python -m experiments artefacts` from the runs in `experiments/runs/artefacts/`; every number "
      "below comes from those runs. Petkovšek et al. (2010) show pictures of the Martin & Moyce collapse with "
      "SPHysics' particle walls: fluid pushed off the upstream wall (Fig. 5, 50 × 100 particles, t = 0.08 s), a "
      "disturbed free surface (Fig. 6, t = 0.3 s), groups of particles seceding at the front and particles stuck "
      "to the wall (Fig. 7, 50 × 50, t = 0.44 s), and say the non-discrete wall shows none of it. Here each is a "
      "number, for each wall method, measured by `sphwall.artefacts` (its docstring has the definitions; "
      "`tests/python/test_artefact_metrics.py` checks each on particle sets with a known answer).\n")
    if len(results) < len(per_job):
        w(f"**Incomplete: {len(per_job) - len(results)} of {len(per_job)} runs have not finished.**\n")
    w("## Code\n")
    keys = sorted({(r["commit"], r["solver_sha"], r["extension_sha"], r["tree_changed"]) for r in results})
    for commit, sha, ext, changed in keys:
        n = sum(1 for r in results if (r["commit"], r["solver_sha"], r["extension_sha"], r["tree_changed"]) ==
                (commit, sha, ext, changed))
        w(f"- {n} run(s) at commit `{commit[:12]}`, libsph sources sha256 `{sha}`, extension build `{ext}`"
          + (" (the working tree differed from that commit in libsph/, bindings/, experiments/ or the build files)"
             if changed else "") + ".")
    if results:
        w(f"- libsph {results[0]['library']}.\n")
    w("## Runs\n")
    w(f"The cases of the reproduction (`experiments/martin_moyce.py`, see `reports/martin_moyce/`): column "
      f"W0 = {mm.W0:g} m, d0 = W0/50 = {d0:g} m, tank floor {mm.TANK_LENGTH / mm.W0:g} W0, the wall variants "
      "with Verlet: the non-discrete wall as the project runs it and as printed (Table 1), the repulsive, "
      "dynamic, Adami and mDBC particle walls with the SPHysics-like settings of Table 2. Each is run to the "
      "paper's times and "
      f"n² = 1 on to t = {SNAP_TIMES[1][-1]:g} s, to see whether stuck particles stay; a snapshot is the first "
      "step at or past the time.\n")
    w("| run | status | steps | t reached [s] | snapshots [s] | wall time [s] | CPU [s] | message |")
    w("|---|---|---:|---:|---|---:|---:|---|")
    for job, info in per_job.items():
        r = info["run"]["result"]
        if r is None:
            w(f"| {job.name} | not run | | | | | | |")
            continue
        w(f"| {r['name']} | {r['status']} | {r['steps']} | {r['t']:.4f} | {', '.join(f'{t:g}' for t in r['snapshots'])}"
          f" | {r['wall_s']:.0f} | {r['cpu_s']:.0f} | {r['message']} |")
    w("")
    w("## What is measured\n")
    w(f"Lengths in d0 = {d0 * 1000:.3f} mm. The thresholds are the defaults of `sphwall.artefacts`.\n")
    w(f"- **Main body**: fluid particles are linked when at most {A.LINK:g} d0 apart (past the lattice diagonal "
      "1.41 d0); the main body is the largest connected component.")
    w(f"- **Wall gap** (Fig. 5): along the upstream wall, in bins of 1 d0 of height over the wetted wall (where the "
      f"main body is found {A.GAP_BAND[0]:g}–{A.GAP_BAND[1]:g} d0 off the wall), the distance from the wall of the "
      "nearest fluid particle; the mean and the largest over the bins, against the ideal d0/2 of a fluid that fills "
      "its volume up to the wall.")
    w(f"- **Roughness** (Fig. 6): the topmost particle of the main body in each column 1 d0 wide, against its "
      f"centred moving average over {A.ROUGHNESS_WINDOW} columns; the RMS and the largest distance, over the columns "
      "with a full window. It includes the shape of the surface where that bends within a few d0 (the nose of "
      "the front, the column's corner at early times), the same for every wall.")
    w(f"- **Stuck particles** (Fig. 7): within {A.STUCK_DISTANCE:g} d0 of a wall that is not a floor, slower than "
      f"{A.STUCK_SPEED:g} √(g W0) = {STUCK_SPEED:.4f} m/s, with no fluid particle within {A.STUCK_PROBE_RADIUS:g} d0 "
      f"of the point {A.STUCK_PROBE:g} d0 from it into the fluid (the flow has left that part of the wall). "
      "*Still stuck later*: of those, the particles stuck at the run's next snapshot too (same particle index).")
    w(f"- **Seceding groups** (Fig. 7): components other than the main body whose centroid is ahead of the main "
      f"body's front less {A.FRONT_ZONE:g} d0; their count and their share of the fluid mass. *Detached groups*: "
      "every component other than the main body, wherever it is.")
    w("- **Behind a wall**: fluid particles on the back side of their nearest wall segment (the library's rule, "
      "measured again from the snapshot). *front Z*: the main body's front over W0.")
    w("")
    w("## Metrics\n")
    w("`metrics.csv` has every column; here the ones the claims rest on.\n")
    w(markdown_table(metrics))
    w("")
    w("## Figures\n")
    for name, n2, t, what in FIGURES:
        w(f"- `{name}.png`: 50 × {50 * n2} particles at t = {t:g} s ({what}), the wall variants one under the "
          "other, coloured by pressure; stuck particles ringed red, seceding groups ringed magenta; the metrics in "
          "each title.")
    t_later = SNAP_TIMES[1][-1]
    w(f"- `fig7_t{t_later:g}.png`: the same at t = {t_later:g} s (n² = 1), where stuck particles that stay are "
      "still on the wall.")
    w(f"- `fig5_gap_profile.png`: the gap along the upstream wall, per bin, at t = "
      f"{' and '.join(f'{t:g}' for t in SNAP_TIMES[2])} s (n² = 2).\n")
    for name, *_ in FIGURES:
        w(f"![{name}]({name}.png)\n")
    w(f"![after Fig. 7](fig7_t{t_later:g}.png)\n")
    w("![gap profile](fig5_gap_profile.png)\n")
    w("## Do the paper's claims hold in this solver?\n")
    w(f"Judged by these rules: a wall pushes the fluid off when its mean gap exceeds the non-discrete wall's by more "
      f"than {GAP_TOL:g} d0; a surface is disturbed when its RMS roughness is more than {ROUGH_RATIO:g} times the "
      "non-discrete wall's at the same time; seceding groups and stuck particles are there when a wall has more of "
      "them than the non-discrete wall.\n")
    L.extend(findings(metrics, per_job))
    w("")
    return "\n".join(L) + "\n"
