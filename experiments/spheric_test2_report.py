"""SPHERIC benchmark 2's report from the runs of spheric_test2.py: reports/spheric_test2/
(README.md with the tables, results.csv, sensors.png, side_view.png), made from the run folders only.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy

from sphwall.builtin3d import (ST2_BOX, ST2_H4_TARGET, ST2_IMPACT, ST2_P1_TARGET, ST2_RMS_UNTIL, pressure_impulse,
                               spheric_test2_measured, spheric_test2_series_scores)

from .folder_runs import ROOT, source_line
from .spheric_test2 import RUNS, SNAPSHOT_TIMES, Job, load_result, snapshot_path, world_memory

OUT = ROOT / "reports" / "spheric_test2"
SHOWN = ("P1", "P3", "H2", "H4")  # the sensors the issue compares
COLUMNS = ("method", "across", "d0", "fluid_particles", "status", "t", "peak_P1", "peak_P1_error", "peak_t_P1",
           "peak_P3", "peak_P3_error", "peak_t_P3", "impulse_P1", "impulse_P1_error", "impulse_P3",
           "impulse_P3_error", "rms_P1", "rms_P3", "rms_H2", "rms_H4", "rms_until", "lost", "steps",
           "wall_s", "particle_steps_per_s", "n_threads", "world_bytes", "bytes_per_particle", "maxrss_bytes",
           "library", "commit", "tree_changed")


def _score(r: dict, metric: str) -> float:
    s = r.get("scores", {}).get(metric)
    return math.nan if s is None or s["value"] is None else float(s["value"])


def _reference(r: dict, metric: str) -> float:
    return float(r["scores"][metric]["reference"])


def _row(job: Job, r: dict, root: Path) -> dict:
    """A run's figures: its cost from result.json, its metrics computed anew from its series.csv
    (the scoring as it is now; the particles lost from result.json)."""
    out = {c: r.get(c, "") for c in COLUMNS}
    scores = {s.metric: s for s in spheric_test2_series_scores(job.case(), series_of(job, root))}
    for m in ("peak_P1", "peak_t_P1", "peak_P3", "peak_t_P3", "impulse_P1", "impulse_P3", "rms_P1", "rms_P3", "rms_H2",
              "rms_H4", "rms_until"):
        out[m] = scores[m].value
    out["lost"] = _score(r, "lost")
    r["scores"].update({m: {"value": s.value, "reference": s.reference, "status": s.status, "unit": s.unit}
                        for m, s in scores.items()})
    for m in ("peak_P1", "peak_P3", "impulse_P1", "impulse_P3"):
        out[f"{m}_error"] = out[m] / _reference(r, m) - 1.0
    mem = world_memory(job, root)
    out["world_bytes"] = mem["world_bytes"]
    out["bytes_per_particle"] = mem["world_bytes"] / mem["particles"]
    return out


def series_of(job: Job, root: Path) -> dict[str, numpy.ndarray]:
    d = numpy.genfromtxt(job.folder(root) / "series.csv", delimiter=",", names=True)
    return {k: numpy.atleast_1d(d[k]) for k in d.dtype.names}


def _fmt(x, spec: str) -> str:
    return "n/a" if x == "" or x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def plot_sensors(jobs: list[Job], root: Path, path: Path, until: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = spheric_test2_measured()
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), constrained_layout=True)
    w = ref["t_s"] <= until
    colours = {}
    for ax, name in zip(axes.ravel(), SHOWN):
        col = f"{name}_Pa" if name.startswith("P") else f"{name}_m"
        scale = 1e-3 if name.startswith("P") else 1.0
        ax.plot(ref["t_s"][w], ref[col][w] * scale, color="black", lw=1.2, label="measured (Kleefsman et al. 2005)")
        for j in jobs:
            s = series_of(j, root)
            key = f"p_{name}" if name.startswith("P") else f"eta_{name}"
            c = colours.setdefault(j.method, f"C{len(colours)}")
            ls = "-" if j.across == max(k.across for k in jobs) else "--"
            ax.plot(s["t"], numpy.nan_to_num(s[key], nan=0.0) * scale, color=c, ls=ls, lw=0.9,
                    label=f"{j.method}, {j.across} across (d0 = {1000.0 / j.across:.1f} mm)")
        ax.set_xlim(0.0, until)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{name} [kPa]" if name.startswith("P") else f"{name} [m]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle("SPHERIC benchmark 2: pressure on the box (P1, P3) and water heights (H2, H4)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_side_view(jobs: list[Job], root: Path, path: Path, t: float) -> None:
    """The fluid at time t seen from the side (x, z), coloured by pressure: a panel a wall, at the
    finest resolution it was run at."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    finest = {}
    for j in jobs:
        if snapshot_path(j.folder(root), t).exists() and j.across > finest.get(j.method, (0, None))[0]:
            finest[j.method] = (j.across, j)
    have = [j for _, j in finest.values()]
    if not have:
        return
    fig, axes = plt.subplots(len(have), 1, figsize=(10, 2.2 * len(have)), constrained_layout=True, squeeze=False)
    (x0, _, _), (x1, _, z1) = ST2_BOX
    for ax, j in zip(axes[:, 0], have):
        with numpy.load(snapshot_path(j.folder(root), t)) as d:
            sc = ax.scatter(d["x"], d["z"], c=d["p"] * 1e-3, s=0.3, cmap="viridis", vmin=0.0, vmax=6.0)
        ax.add_patch(plt.Rectangle((x0, 0.0), x1 - x0, z1, color="grey"))
        ax.set_xlim(0.0, 3.22)
        ax.set_ylim(0.0, 0.8)
        ax.set_aspect("equal")
        ax.set_title(f"{j.method}, {j.across} across, t = {t:g} s", fontsize=9)
        fig.colorbar(sc, ax=ax, label="p [kPa]", shrink=0.8)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def write_report(jobs: list[Job], root: Path = RUNS, out: Path = OUT) -> Path:
    pairs = [(j, load_result(j, root)) for j in jobs]
    pairs = [(j, r) for j, r in pairs if r is not None]
    results = [r for _, r in pairs]
    out.mkdir(parents=True, exist_ok=True)
    rows = [_row(j, r, root) for j, r in pairs]
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for row in rows:
            w.writerow([row[c] for c in COLUMNS])
    until = max((r["until"] for r in results), default=ST2_RMS_UNTIL)
    if pairs:
        plot_sensors([j for j, _ in pairs], root, out / "sensors.png", until)
        plot_side_view([j for j, _ in pairs], root, out / "side_view.png", 0.4 if 0.4 in SNAPSHOT_TIMES else until)
    ref = spheric_test2_measured()
    ref_p1 = float(numpy.max(ref["P1_Pa"][ref["t_s"] <= ST2_IMPACT]))
    ref_imp = {k: pressure_impulse(ref["t_s"], ref[f"{k}_Pa"], ST2_IMPACT) for k in ("P1", "P3")}
    lines = [
        "# SPHERIC benchmark 2: the dam break against a box (Kleefsman et al. 2005)",
        "",
        "The MARIN experiment: 1.228 m x 1 m x 0.55 m of water against the far wall of a tank 3.22 m x 1 m "
        "(1 m tall, open), released at t = 0 towards a box 0.161 m x 0.403 m x 0.161 m on the floor; pressure "
        "sensors P1-P4 on the box's face towards the water and P5-P8 on its top, water heights H1-H4 along "
        "the tank (`sphwall run spheric-test2`, `bindings/sphwall/builtin3d.py`; the positions and the "
        "measured series with their provenance: `reference_data/PROVENANCE.md`). Each wall method that steps "
        "in 3D, at the library's defaults otherwise, at two resolutions. Made by "
        "`experiments/spheric_test2.py` and `experiments/spheric_test2_report.py`:",
        "",
        "```",
        "make report-spheric          # = python -m experiments spheric_test2 --jobs 1 --threads 2",
        "```",
        "",
        f"- **peak**: the largest reading for t <= {ST2_IMPACT:g} s (the impact on the box), and its time; "
        f"measured: P1 {ref_p1 / 1000:.2f} kPa. The issue's bound for the non-discrete wall: P1 within "
        f"{100 * ST2_P1_TARGET:.0f} %.",
        f"- **impulse**: the integral of the reading over 0 <= t <= {ST2_IMPACT:g} s, the momentum the water "
        "gives the face per unit area in the peak's window (the impact and the flow against the face after it); "
        f"measured: P1 {ref_imp['P1']:.0f} Pa s, P3 {ref_imp['P3']:.0f} Pa s. Not one of the "
        "issue's bounds: it tells a peak too tall and short from a blow too hard.",
        f"- **RMS**: of the run's series less the measured one over 0 < t <= {ST2_RMS_UNTIL:g} s (*RMS to*: "
        "over a shorter time where the run stopped before), the run interpolated linearly at the measured times "
        f"(about 1 kHz). The issue's bound for H4: {ST2_H4_TARGET:g} m. The metrics are computed from each "
        "run's series.csv by the scoring of this commit.",
        "- The pressure sensors read the fluid h in front of the box (sphwall.probes: Shepard interpolation "
        "of the fluid's pressure with the cubic spline), the heights the highest z where the fluid's kernel "
        "sum is 0.5 on a vertical line; the same for every wall method.",
        "- **cost**: the run's wall time on its threads (2-core machine, one run at a time), fluid "
        "particle-steps per second, and the world's memory: the resident memory it adds, created and stepped "
        "3 times in a fresh process (the fluid's and the wall's particles; the run's own peak RSS also holds "
        "Python, numpy and the series).",
        "",
        "| method | across (d0) | fluid particles | status | P1 peak [kPa] (error) | t [s] | P3 peak [kPa] "
        "(error) | t [s] | P1 impulse [Pa s] (error) | P3 impulse [Pa s] (error) | RMS P1 [kPa] | RMS P3 [kPa] "
        "| RMS H2 [m] | RMS H4 [m] | RMS to [s] | lost |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['method']} | {row['across']} ({1000 * row['d0']:.1f} mm) | {row['fluid_particles']:,} | "
            f"{row['status']} | {_fmt(row['peak_P1'] / 1000, '.2f')} ({_fmt(100 * row['peak_P1_error'], '+.0f')} %) "
            f"| {_fmt(row['peak_t_P1'], '.3f')} | {_fmt(row['peak_P3'] / 1000, '.2f')} "
            f"({_fmt(100 * row['peak_P3_error'], '+.0f')} %) | {_fmt(row['peak_t_P3'], '.3f')} "
            f"| {_fmt(row['impulse_P1'], '.0f')} ({_fmt(100 * row['impulse_P1_error'], '+.0f')} %) "
            f"| {_fmt(row['impulse_P3'], '.0f')} ({_fmt(100 * row['impulse_P3_error'], '+.0f')} %) "
            f"| {_fmt(row['rms_P1'] / 1000, '.2f')} | {_fmt(row['rms_P3'] / 1000, '.2f')} "
            f"| {_fmt(row['rms_H2'], '.3f')} | {_fmt(row['rms_H4'], '.3f')} | {_fmt(row['rms_until'], '.2f')} "
            f"| {_fmt(row['lost'], '.0f')} |")
    if results:
        r0 = results[0]
        lines += ["", f"Measured: P1 peak {_reference(r0, 'peak_P1') / 1000:.2f} kPa at "
                      f"{_reference(r0, 'peak_t_P1'):.3f} s, P3 peak {_reference(r0, 'peak_P3') / 1000:.2f} kPa at "
                      f"{_reference(r0, 'peak_t_P3'):.3f} s."]
    lines += [
        "",
        "| method | across | steps | wall time [s] | threads | particle-steps/s | world memory [MB] | bytes a particle "
        "| peak RSS [MB] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(f"| {row['method']} | {row['across']} | {row['steps']:,} | {row['wall_s']:.0f} | "
                     f"{row['n_threads']} | {_fmt(row['particle_steps_per_s'], ',.0f')} | "
                     f"{row['world_bytes'] / 1e6:.1f} | "
                     f"{_fmt(row['bytes_per_particle'], '.0f')} | {row['maxrss_bytes'] / 1e6:.0f} |")
    lines += ["", "![sensors](sensors.png)", "", "![side view at t = 0.4 s](side_view.png)"]
    missing = [j.name for j in jobs if load_result(j, root) is None]
    if missing:
        lines += ["", "Not run yet: " + ", ".join(missing) + "."]
    for r in results:
        if r["status"] != "finished":
            lines += ["", f"{r['method']} at {r['across']} across stopped at t = {r['t']:.4f} s: {r['message']}"]
    # the code of each run: one line, or one a build with the runs it made
    made = {}
    for r in results:
        made.setdefault(source_line(r), []).append(f"{r['method']} at {r['across']}")
    if len(made) == 1:
        lines += ["", next(iter(made))]
    elif made:
        lines += ["", "Made with:"] + [f"- {line[:-1]}: {', '.join(runs)}" for line, runs in made.items()]
    (out / "README.md").write_text("\n".join(lines) + "\n")
    return out

