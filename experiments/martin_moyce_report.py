"""The report of the reproduction, from the finished runs: reports/martin_moyce/.

    README.md              the report: set-up, sources, figures, error tables, what the runs gave, the runs
    fig_n2-{1,2,4}.png     front and height against T, measured points and each run (the paper's Figs. 2-4)
    snapshots_n2-*.png     the fluid of each run at a few T
    energy.png             total energy of each run against T
    errors.csv / .md       error against the measurements, per run and source
    runs.csv               each run: parameters, status, the library's message, steps, wall time
    parameters.csv         the solver parameters of each run, as run (every field explicit)
    series.parquet         every run's series (step, t, T, Z, H, energies)

Every number comes from the run folders; nothing here is typed in.
"""
from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy  # noqa: E402
import pandas  # noqa: E402

from . import martin_moyce as mm  # noqa: E402
from .analysis import compare  # noqa: E402
from .folder_runs import ROOT  # noqa: E402
from .reference import SOURCES, points, sources  # noqa: E402

OUT = ROOT / "reports" / "martin_moyce"

COLOURS = {"nondiscrete": "tab:blue", "nondiscrete-printed": "tab:purple", "repulsive": "tab:red",
           "dynamic": "tab:green", "adami": "tab:orange", "mdbc": "tab:brown", "adami-safety": "tab:olive",
           "mdbc-rho0": "tab:pink", "repulsive-sphysics": "salmon", "dynamic-sphysics": "yellowgreen",
           "repulsive-guide": "darkred", "nondiscrete-walllaw": "tab:cyan", "nondiscrete-walllaw-spalding": "navy"}
STYLES = {"verlet": "-", "predictor-corrector": "--", "symplectic": ":"}
# the particle walls: every variant whose wall is not the non-discrete one
PARTICLE_WALLS = [k for k, v in mm.VARIANTS.items() if v.wall != "nondiscrete"]
MARKERS = ["o", "s", "^", "D"]


# ----------------------------------------------------------------------------
# loading


class Run:
    """One experiment with what its folder holds (result None: not run yet)."""

    def __init__(self, exp: mm.Experiment, root: Path):
        self.exp = exp
        self.folder = exp.folder(root)
        self.result = mm.load_result(exp, root)
        self.series = mm.read_series(exp, root) if self.result is not None else None

    @property
    def done(self) -> bool:
        return self.result is not None

    def snapshots(self) -> dict[float, dict]:
        out = {}
        for T in mm.SNAPSHOT_T:
            p = self.folder / f"snap_T{T:g}.npz"
            if p.exists():
                with numpy.load(p) as d:
                    out[T] = {k: d[k] for k in d.files}
        return out

    def solver(self) -> dict:
        return tomllib.loads((self.folder / "case.toml").read_text())["solver"]


def load(root: Path) -> list[Run]:
    return [Run(e, root) for e in mm.experiments()]


# ----------------------------------------------------------------------------
# tables


def error_table(runs: list[Run]) -> pandas.DataFrame:
    rows = []
    for r in runs:
        if not r.done:
            continue
        e = r.exp
        for src in sources(e.n2):
            cols = [None]
            if src.quantity == "height" and e.height_column != "H_off3":
                cols.append("H_off3")  # the particle walls' band too, to see what the band does
            for col in cols:
                c = compare(r.series, e, src, col)
                # primary: the reading the paper used for this wall (the other band is extra)
                rows.append({"n2": e.n2, "run": e.name, "label": e.label, "variant": e.variant,
                             "integrator": e.integrator, "status": r.result["status"], "primary": col is None, **c})
    return pandas.DataFrame(rows)


def run_table(runs: list[Run]) -> pandas.DataFrame:
    rows = []
    for r in runs:
        e = r.exp
        row = {"run": e.name, "n2": e.n2, "label": e.label, "wall": mm.VARIANTS[e.variant].wall,
               "variant": e.variant, "integrator": e.integrator, "folder": r.folder.name}
        if r.done:
            res = r.result
            row.update({k: res[k] for k in ("status", "stop", "message", "steps", "t", "T", "wall_s", "cpu_s",
                                            "n_threads", "fluid_particles", "wall_particles", "d0", "h",
                                            "sound_speed", "commit", "solver_sha", "extension_sha", "tree_changed",
                                            "same_code_throughout")})
            row["resumes"] = len(res["segments"]) - 1
            row["Z_end"] = float(r.series["Z"].iloc[-1])
            row["particle_steps_per_s"] = res["steps"] * res["fluid_particles"] / res["cpu_s"]
            # particles in play behind a wall line (series rows only; runs before the column: unknown)
            if "deepest" in r.series:
                row["behind_max"] = int(r.series["behind_walls"].max())
                row["deepest_d0"] = float(r.series["deepest"].max()) / res["d0"]
        else:
            row["status"] = "not run"
        rows.append(row)
    return pandas.DataFrame(rows)


def _flat(solver: dict) -> dict:
    """A case's solver table with each wall method's table as columns METHOD.KEY."""
    out = {}
    for k, v in solver.items():
        if isinstance(v, dict):
            out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            out[k] = v
    return out


def parameter_table(runs: list[Run]) -> pandas.DataFrame:
    rows = []
    for r in runs:
        if r.done:
            s = _flat(r.solver())
            rows.append({"run": r.exp.name, **{k: (json.dumps(v) if isinstance(v, list) else v)
                                                for k, v in s.items()}})
    return pandas.DataFrame(rows)


def markdown(df: pandas.DataFrame) -> str:
    """A pipe table (pandas' to_markdown needs tabulate)."""
    head = "| " + " | ".join(map(str, df.columns)) + " |"
    rule = "|" + "|".join("---:" if pandas.api.types.is_numeric_dtype(df[c]) else "---" for c in df.columns) + "|"
    body = ["| " + " | ".join("" if (isinstance(v, float) and math.isnan(v)) else str(v) for v in row) + " |"
            for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def fmt(v, digits=3, signed=False) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{v:+.{digits}f}" if signed else f"{v:.{digits}f}"


def error_markdown(errors: pandas.DataFrame, runs: list[Run], n2: int) -> str:
    """One row per run of this n2; for each source RMS and largest d (signed, at T)."""
    srcs = sources(n2)
    rows = []
    for r in runs:
        if r.exp.n2 != n2:
            continue
        row = {"run": r.exp.label}
        if not r.done:
            row["status"] = "not run"
            rows.append(row)
            continue
        res = r.result
        row["status"] = res["status"] if res["status"] == "finished" else "**failed** (blow-up)"
        row["T reached"] = fmt(res["T"], 2)
        for src in srcs:
            c = errors[(errors.run == r.exp.name) & (errors.reference == src.id) & errors.primary]
            sym = "dZ" if src.quantity == "front" else "dH"
            if c.empty or c.iloc[0]["n"] == 0:
                row[f"{sym} RMS ({src.short})"] = "–"
                row[f"{sym} max ({src.short})"] = "–"
                continue
            c = c.iloc[0]
            partial = "" if c["n"] == c["n_measured"] else f" ({int(c['n'])}/{int(c['n_measured'])} pts)"
            row[f"{sym} RMS ({src.short})"] = fmt(c["rms"]) + partial
            row[f"{sym} max ({src.short})"] = f"{fmt(c['max_signed'], signed=True)} @T={c['T_at_max']:.2f}"
        row["height band"] = BAND_TEXT[r.exp.height_column]
        rows.append(row)
    return markdown(pandas.DataFrame(rows).fillna("–"))


BAND_TEXT = {col: f"{lo:g}–{hi:g} d0" for col, (lo, hi) in mm.HEIGHT_BANDS.items()}


# ----------------------------------------------------------------------------
# figures


def figure(runs: list[Run], n2: int, path: Path) -> None:
    fig, (axz, axh) = plt.subplots(1, 2, figsize=(13, 5.2))
    for q, ax in (("front", axz), ("height", axh)):
        for k, src in enumerate(sources(n2, q)):
            p = points(src)
            ax.plot(p["T"], p["value"], MARKERS[k], mfc="none", mec="black", ms=6, mew=1.2, ls="none",
                    label=f"measured: {src.label}", zorder=5)
    for r in runs:
        if r.exp.n2 != n2 or not r.done:
            continue
        s, e = r.series, r.exp
        kw = dict(color=COLOURS[e.variant], ls=STYLES[e.integrator], lw=1.6)
        failed = r.result["status"] != "finished"
        label = e.label + (" (blew up)" if failed else "")
        axz.plot(s["T"], s["Z"], label=label, **kw)
        axh.plot(s["T"], s[e.height_column], label=f"{label}, {BAND_TEXT[e.height_column]}", **kw)
        if failed:
            for ax, col in ((axz, "Z"), (axh, e.height_column)):
                ax.plot(s["T"].iloc[-1], s[col].iloc[-1], "x", color=COLOURS[e.variant], ms=10, mew=2)
    axz.set(xlabel="T = n t (g/W0)^1/2", ylabel="Z = front / W0", title=f"a) surge front, n² = H0/W0 = {n2}")
    axh.set(xlabel="T = n t (g/W0)^1/2", ylabel="H / H0 at the upstream wall",
            title=f"b) residual height, n² = {n2}")
    axz.set_xlim(0, mm.T_END)
    axh.set_xlim(0, mm.T_END)
    axh.set_ylim(0, 1.25)  # room for what particle walls throw up the wall; the spray beyond is cut
    for ax in (axz, axh):
        ax.grid(alpha=0.3)
    axz.legend(fontsize=8, loc="upper left")
    axh.legend(fontsize=7.5, loc="upper right")
    if not sources(n2):
        axz.text(0.98, 0.03, "no measured series for n² = 4:\nthe methods are compared with each other only",
                 transform=axz.transAxes, ha="right", va="bottom", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def snapshot_figure(runs: list[Run], n2: int, path: Path) -> None:
    rs = [r for r in runs if r.exp.n2 == n2 and r.done]
    snaps = [r.snapshots() for r in rs]
    times = [T for T in mm.SNAPSHOT_T if any(T in s for s in snaps)]
    if not times:
        return
    W = mm.W0
    # each column as wide as the farthest front at its time, so the aspect stays true
    widths = [max(float(s[T]["x"].max()) / W for s in snaps if T in s) + 0.4 for T in times]
    top = n2 + 0.3
    fig, axs = plt.subplots(len(rs), len(times), figsize=(16, 0.9 + len(rs) * 16 * top / sum(widths) * 1.05),
                            gridspec_kw={"width_ratios": widths}, squeeze=False)
    for i, (r, s) in enumerate(zip(rs, snaps)):
        for j, T in enumerate(times):
            ax = axs[i][j]
            if T in s:
                d = s[T]
                ax.scatter(d["x"] / W, d["y"] / W, s=0.3, color=COLOURS[r.exp.variant], linewidths=0)
                if d["wall_x"].size:
                    ax.scatter(d["wall_x"] / W, d["wall_y"] / W, s=0.15, color="black", linewidths=0)
                ax.set_title(f"{r.exp.label}, T = {float(d['T']):.2f}", fontsize=7)
            else:
                ax.set_title(f"{r.exp.label}: ended before T = {T:g}", fontsize=7)
            ax.axhline(0, color="black", lw=0.6)
            ax.axvline(0, color="black", lw=0.6)
            ax.set_xlim(-0.2, widths[j] - 0.2)
            ax.set_ylim(-0.15, top)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6)
    fig.suptitle(f"n² = {n2}: fluid particles (colour) and wall particles (black); x and y in W0", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def energy_figure(runs: list[Run], path: Path) -> None:
    fig, axs = plt.subplots(1, len(mm.N2), figsize=(15, 4.2))
    for ax, n2 in zip(axs, mm.N2):
        for r in runs:
            if r.exp.n2 != n2 or not r.done:
                continue
            s = r.series
            ax.plot(s["T"], s["total"] / s["total"].iloc[0], color=COLOURS[r.exp.variant],
                    ls=STYLES[r.exp.integrator], lw=1.4, label=r.exp.label)
        ax.set(xlabel="T", ylabel="(kinetic + potential + internal + wall) / initial", title=f"n² = {n2}")
        ax.grid(alpha=0.3)
    for ax in axs:  # one legend, on the first panel with curves
        if ax.lines:
            ax.legend(fontsize=7.5)
            break
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------
# what the runs gave, in words (every number from the tables)


def _best(errors: pandas.DataFrame, n2: int, ref: str) -> pandas.DataFrame:
    e = errors[(errors.n2 == n2) & (errors.reference == ref) & (errors.n > 0) & errors.primary]
    return e.sort_values("rms")


def findings(errors: pandas.DataFrame, runs: list[Run], n2: int) -> list[str]:
    """Rankings and verdicts over the runs that cover every measured point;
    runs that ended earlier are listed apart (their RMS is over fewer points)."""
    out = []
    if errors.empty:
        return out
    for src in sources(n2):
        e = _best(errors, n2, src.id)
        if e.empty:
            continue
        sym = "dZ" if src.quantity == "front" else "dH"
        full, part = e[e.n == e.n_measured], e[e.n < e.n_measured]
        out.append(f"- **{src.label}** ({src.quantity}, {int(e.n_measured.iloc[0])} points, "
                   f"T {points(src)['T'].min():.2f}–{points(src)['T'].max():.2f}): RMS {sym}, best first: "
                   + ", ".join(f"{x.label} {x.rms:.3f}" for x in full.itertuples()) + "."
                   + ("" if part.empty else " Ended before the last point (RMS over fewer points): "
                      + ", ".join(f"{x.label} {x.rms:.3f} over {x.n}/{x.n_measured}" for x in part.itertuples())
                      + "."))
        nd = full[full.variant == "nondiscrete"]
        particles = full[full.variant.isin(PARTICLE_WALLS)]
        if not nd.empty and not particles.empty:
            best_nd, best_p = nd.iloc[0], particles.iloc[0]
            worse = particles[particles.rms > best_nd.rms]
            if len(worse) == len(particles):
                verdict = f"beats every particle wall (all {len(particles)} of their runs)"
            else:
                verdict = (f"does **not** beat the particle walls (closer: {len(particles) - len(worse)} of their "
                           f"{len(particles)} runs)")
            out.append(f"  The non-discrete wall {verdict}: RMS {sym} {best_nd.rms:.3f} ({best_nd.label}) against "
                       f"{best_p.rms:.3f} for the best particle wall ({best_p.label}).")
        elif (part.variant == "nondiscrete").any():
            out.append("  The non-discrete wall ended before the last measured point, so it is not ranked "
                       "over the whole range (see its RMS over fewer points above).")
        if src.quantity == "front" and not full.empty:
            out.append("  Mean dZ (+: the simulated front is ahead of the measured one): "
                       + ", ".join(f"{x.label} {x.mean:+.3f}" for x in full.itertuples()) + ".")
    return out


def printed_vs_corrected(errors: pandas.DataFrame, runs: list[Run], n2: int) -> list[str]:
    by = {(r.exp.variant, r.exp.integrator): r for r in runs if r.exp.n2 == n2 and r.done}
    cor, pri = by.get(("nondiscrete", "verlet")), by.get(("nondiscrete-printed", "verlet"))
    if cor is None or pri is None:
        return []
    out = []
    res = pri.result
    if res["status"] != "finished":
        out.append(f"- n² = {n2}: the printed form **blew up** at T = {res['T']:.3f} (step {res['steps']}); "
                   f"the library says: `{res['message']}`")
    else:
        out.append(f"- n² = {n2}: the printed form ran to T = {res['T']:.3f} ({res['stop']}).")
    sc, sp = cor.series, pri.series
    T = sp["T"][sp["T"] <= sc["T"].iloc[-1]]
    if len(T):
        dz = numpy.interp(T, sc["T"], sc["Z"]) - sp["Z"][: len(T)]
        dh = numpy.interp(T, sc["T"], sc["H_wall"]) - sp["H_wall"][: len(T)]
        k, kh = int(numpy.argmax(numpy.abs(dz))), int(numpy.argmax(numpy.abs(dh)))
        out.append(f"  Corrected minus printed, over T ≤ {T.iloc[-1]:.2f}: front dZ up to {dz.iloc[k]:+.3f} "
                   f"(at T = {T.iloc[k]:.2f}), height dH up to {dh.iloc[kh]:+.3f} (at T = {T.iloc[kh]:.2f}).")
    for src in sources(n2):
        e = errors[(errors.n2 == n2) & (errors.reference == src.id) & errors.primary]
        a = e[e.run == cor.exp.name]
        b = e[e.run == pri.exp.name]
        if len(a) and len(b) and a.iloc[0].n and b.iloc[0].n:
            out.append(f"  Against {src.label}: RMS {a.iloc[0].rms:.3f} corrected, {b.iloc[0].rms:.3f} printed"
                       + ("" if a.iloc[0].n == b.iloc[0].n else
                          f" (over {a.iloc[0].n} and {b.iloc[0].n} points)") + ".")
    return out


def concurrency(runs: list[Run]) -> int:
    """The largest number of runs that were running at the same moment."""
    events = sorted((t, d) for r in runs if r.done for s in r.result["segments"] for t, d in ((s[0], 1), (s[1], -1)))
    now = most = 0
    for _, d in events:
        now += d
        most = max(most, now)
    return most


def wall_time(runs: list[Run]) -> tuple[float, float]:
    """(sum of the runs' wall times, length of the union of their time intervals):
    the second is the elapsed time of the whole reproduction, over all resumes."""
    total, segs = 0.0, []
    for r in runs:
        if r.done:
            total += r.result["wall_s"]
            segs += [(s[0], s[1]) for s in r.result["segments"]]
    segs.sort()
    union, end = 0.0, -math.inf
    for a, b in segs:
        if b > end:
            union += b - max(a, end)
            end = b
    return total, union


# ----------------------------------------------------------------------------
# the report


def write_report(root: Path = mm.RUNS, out: Path = OUT) -> Path:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = load(root)
    done = [r for r in runs if r.done]
    errors = error_table(runs)
    rt = run_table(runs)
    errors.to_csv(out / "errors.csv", index=False, float_format="%.6g")
    rt.to_csv(out / "runs.csv", index=False, float_format="%.6g")
    params = parameter_table(runs)
    params.to_csv(out / "parameters.csv", index=False)
    if done:
        pandas.concat([r.series.assign(run=r.exp.name) for r in done]).to_parquet(
            out / "series.parquet", index=False, compression="zstd")
    for n2 in mm.N2:
        figure(runs, n2, out / f"fig_n2-{n2}.png")
        snapshot_figure(runs, n2, out / f"snapshots_n2-{n2}.png")
    energy_figure(runs, out / "energy.png")
    tables = {n2: error_markdown(errors, runs, n2) if not errors.empty else "" for n2 in mm.N2}
    (out / "errors.md").write_text("".join(f"## n² = {n2}\n\n{t}\n\n" for n2, t in tables.items()))
    (out / "README.md").write_text(readme(runs, errors, rt, params, tables))
    return out


def _common_and_varying(params: pandas.DataFrame) -> tuple[dict, pandas.DataFrame]:
    p = params.set_index("run")
    common = {c: p[c].iloc[0] for c in p.columns if p[c].nunique(dropna=False) == 1}
    varying = p[[c for c in p.columns if c not in common]]
    return common, varying


def readme(runs, errors, rt, params, tables) -> str:
    done = [r for r in runs if r.done]
    L = []
    w = L.append
    n_walls = len({v.wall for v in mm.VARIANTS.values()})
    w(f"# Martin & Moyce (1952) collapse: the paper's Figs. 2–4 with {n_walls} wall methods\n")
    w("Written by `make report` (`python -m experiments martin_moyce`) from the runs in `experiments/runs/`; "
      "every number below comes from those runs. Petkovšek et al. (2010) compare their non-discrete wall "
      "with SPHysics' repulsive and dynamic particle walls against Martin & Moyce's measurements of a "
      "collapsing column (Figs. 2–4); this reproduces that comparison with `libsph`, and adds the walls "
      "users compare against today: the generalized wall of Adami et al. (2012) and mDBC (English et al. 2022).\n")
    if len(done) < len(runs):
        w(f"**Incomplete: {len(runs) - len(done)} of {len(runs)} runs have not finished.** "
          "Run `make report` again to go on.\n")
    w("## Code\n")
    key = lambda r: (r.result["commit"], r.result["solver_sha"], r.result["extension_sha"], r.result["tree_changed"])
    for commit, sha, ext, changed in sorted({key(r) for r in done}):
        n = sum(1 for r in done if key(r) == (commit, sha, ext, changed))
        w(f"- {n} run(s) at commit `{commit[:12]}`, libsph sources sha256 `{sha}`, extension build `{ext}`"
          + (" (the working tree differed from that commit in libsph/, bindings/, experiments/ or the build files)"
             if changed else "") + ".")
    mixed = [r.exp.label + f", n² = {r.exp.n2}" for r in done if not r.result["same_code_throughout"]]
    if mixed:
        w(f"- Resumed under other code than they started with: {'; '.join(mixed)}.")
    if done:
        w(f"- libsph {done[0].result['library']}.\n")

    w("## Set-up\n")
    d0 = mm.W0 / mm.ACROSS
    w(f"- Column W0 = {mm.W0:g} m (2.25 in) wide, H0 = n² W0 high, n² = {', '.join(map(str, mm.N2))}; "
      f"d0 = W0/{mm.ACROSS} = {d0:.6g} m, h = 1.2 d0; np = "
      + ", ".join(f"{mm.ACROSS ** 2 * n2:,}" for n2 in mm.N2) + " (Tables 1 and 2).")
    w(f"- Tank: floor from the upstream wall x = 0 to a downstream wall at x = {mm.TANK_LENGTH / mm.W0:g} W0 = "
      f"{mm.TANK_LENGTH:.4g} m; side walls 2 H0 high, no lid. The fluid starts on the lattice "
      "(i + ½) d0 from the corner, hydrostatic.")
    w("- Runs: the non-discrete wall with Verlet, as the paper ran it (Table 1: eddy viscosity a = 0.01, wall "
      "roughness b = 0.01, Eq. 16 flux 0.4), with the project's defaults (γ renormalisation and hydrostatic "
      "density flux) and as printed in the paper (`nondiscrete.renormalise = false, diffusion_hydrostatic = 0`). "
      "The particle walls with the SPHysics-like fluid of Table 2 (laminar + SPS viscosity, Shepard filter every "
      "30 steps, no Eq. 16 flux: SPHysics has none, its filter treats the density):")
    w("  - the repulsive wall as SPHysics 2D's code has it (monaghanBC_2D.f: its receding A, eps(z) from the wall "
      "particle, A scaled by beta = coef/10; `[solver.repulsive] receding, eps_z = wall, scale = swl`), its "
      "receding drag taken implicitly (`drag = implicit`, libsph's one departure: SPHysics' explicit drag loses "
      "particles through the corner; reports/fidelity), and the dynamic wall, each with Verlet and with "
      "predictor–corrector (Table 2's two);")
    w("  - the Adami and the mDBC walls with the same fluid, so that only the wall differs: at their defaults, as "
      "their reference codes (PySPH, DualSPHysics), with Verlet and with the integrator of that code "
      "(predictor–corrector for Adami's, symplectic for mDBC), and with issue 14's remedies for the film that "
      "their defaults let through the upstream wall or the floor (Adami: `[solver.adami] safety = 0.01`, a push "
      "from the wall line; mDBC: `[solver.mdbc] rho_min = rho0`);")
    w("  - at n² = 2, the repulsive and the dynamic walls with SPHysics 2D's own defaults (its example's: "
      "artificial viscosity α = 0.1, c0 = 10 (g H0)^½, h = 0.92 √2 d0, Tait, XSPH 0.5, Shepard every 30, "
      "Verlet), the settings of reports/fidelity's case `sphysics`.")
    w(f"- Each run stops at T = {mm.T_END:g} (past the last measured point) or when its front reaches "
      f"Z = {mm.Z_STOP:g}, one W0 from the downstream wall, whichever comes first; "
      "a blow-up ends a run and is kept as its result, with the library's message.")
    w("- Time: T = n t (g/W0)^½ (Eq. 17), g = 9.81 m/s². Front: Z = (largest x of the fluid)/W0, from the "
      "upstream wall; it starts at 1 − ½ d0/W0 = 0.99 (the particle centres).")
    w("- Height: H/H0 = the highest fluid particle in a band next to the upstream wall, over H0. For the "
      f"non-discrete wall the band is x in [{BAND_TEXT['H_wall'].replace('–', ', ').replace(' d0', '')}] d0 "
      "(the first two lattice columns). For the particle walls the paper left the 3 spacings next to the wall "
      "out, since particles stick there (its Fig. 7): their band is x in "
      f"[{BAND_TEXT['H_off3'].replace('–', ', ').replace(' d0', '')}] d0. Both bands are in every series; "
      "errors.csv also gives the non-discrete wall in the particle walls' band. A band with no particle "
      "reads 0.")
    w("- The measured heights are tabulated against τ = t (g/a)^½; they are plotted and compared at T = n τ.")
    w(f"- Series rows every {mm.ROW_EVERY} steps; errors: the run's curve interpolated linearly at each "
      "measured T, minus the measured value, over the measured points with 0 < T ≤ the run's last T. "
      "RMS and the largest (signed) difference.\n")
    if not params.empty:
        common, varying = _common_and_varying(params)
        w("Solver parameters, as run (`parameters.csv` has all of them per run). The same in every run:\n")
        w(markdown(pandas.DataFrame({"parameter": list(common), "value": [str(v) for v in common.values()]})))
        w("\nDifferent between runs:\n")
        w(markdown(varying.reset_index()))
        w("")

    w("## Measured data\n")
    w("From `reference_data/` (copied rows; `reference_data/PROVENANCE.md`):\n")
    for s in SOURCES:
        p = points(s)
        w(f"- n² = {s.n2}, {s.quantity}: `{s.id}`, {len(p)} points, T {p['T'].min():.2f}–{p['T'].max():.2f}. "
          f"{s.note}.")
    w("- n² = 4: no measured series was found, so for n² = 4 the methods are compared with each other only.\n")

    for n2 in mm.N2:
        w(f"## n² = {n2}\n")
        w(f"![n2 = {n2}](fig_n2-{n2}.png)\n")
        if sources(n2):
            w("Error against the measurements (simulated − measured; RMS over the points inside the run's range, "
              "largest difference with its sign and T):\n")
            w(tables[n2] + "\n")
            w("What the runs gave:\n")
            w("\n".join(findings(errors, runs, n2)) + "\n")
        else:
            w("No measured series: the curves compare the methods with each other only.\n")
            w(n2_4_spread(runs, n2) + "\n")
        w(f"The fluid at a few times: [snapshots_n2-{n2}.png](snapshots_n2-{n2}.png).\n")

    w("## The non-discrete wall as printed vs with the project's corrections\n")
    for n2 in mm.N2:
        w("\n".join(printed_vs_corrected(errors, runs, n2)))
    w("")
    w("## Reading these results\n")
    w("- The height is the highest fluid particle in a narrow band: a single particle thrown up the wall counts. "
      "Where a particle wall throws fluid up the upstream wall, the height curve follows that spray, not the "
      "column (see the snapshots).")
    w("- The particle walls run with Table 2's fluid model (laminar + SPS, Shepard filter; at n² = 2 also with "
      "SPHysics' own defaults), the non-discrete wall with Table 1's (eddy viscosity, Eq. 16): as in the paper, a "
      "difference between them is the wall and the fluid model together. The integrator is the one difference "
      "within a particle-wall variant.")
    w("- Adami's and mDBC's walls at their defaults are their reference codes' (PySPH's, whose own run lets film "
      "particles through the upstream wall too, and DualSPHysics'; reports/fidelity): where such a run stops on a "
      "crossing, its row in the runs table gives the library's message, and the remedied variant beside it "
      "(`safety`, `rho_min`) is the one that covers the whole flow.")
    w("- The n² = 2 front after T = 3.3 is compared with digitised points only; the n² = 1 heights have an "
      "unstated time axis (see Measured data).")
    w("- Nothing was tuned: every run uses the parameters above, set before any comparison was made.\n")
    w("## Energy\n")
    w("![energy](energy.png)\n")
    w(energy_text(runs) + "\n")

    w("## Runs\n")
    total, union = wall_time(runs)
    cpu = sum(r.result["cpu_s"] for r in done)
    threads = sorted({r.result["n_threads"] for r in done})
    w(f"{len(done)} of {len(runs)} runs done, at most {concurrency(runs)} at a time, "
      f"{', '.join(map(str, threads))} OpenMP "
      f"thread(s) each. Wall time: {union / 60:.1f} min elapsed for the whole reproduction (the union of the "
      f"runs' running intervals, over all resumes), {total / 60:.1f} min summed over the runs, "
      f"{cpu / 60:.1f} min of CPU time summed over the runs. The machine was shared with other work while they "
      "ran, so the wall times include waiting; the CPU times are each run's own.\n")
    for col in ("behind_max", "deepest_d0"):
        if col not in rt:
            rt[col] = float("nan")
    show = rt[["label", "n2", "status", "T", "Z_end", "steps", "fluid_particles", "wall_particles", "wall_s",
               "cpu_s", "particle_steps_per_s", "behind_max", "deepest_d0", "resumes", "stop"]].copy() if done else rt
    if done:
        show["T"] = show["T"].map(lambda v: fmt(v, 3))
        show["Z_end"] = show["Z_end"].map(lambda v: fmt(v, 2))
        show["wall_s"] = show["wall_s"].map(lambda v: fmt(v, 0))
        show["cpu_s"] = show["cpu_s"].map(lambda v: fmt(v, 0))
        show["behind_max"] = show["behind_max"].map(lambda v: "–" if math.isnan(v) else f"{v:.0f}")
        show["deepest_d0"] = show["deepest_d0"].map(lambda v: "–" if math.isnan(v) else f"{v:.3f}")
        show["particle_steps_per_s"] = show["particle_steps_per_s"].map(
            lambda v: "–" if isinstance(v, float) and math.isnan(v) else f"{v / 1e6:.2f} M")
        show = show.rename(columns={"wall_s": "wall time [s]", "cpu_s": "CPU time [s]",
                                    "particle_steps_per_s": "fluid particle-steps per CPU s",
                                    "Z_end": "Z at end", "T": "T at end",
                                    "behind_max": "most particles behind a wall line",
                                    "deepest_d0": "deepest behind a line [d0]"})
    w(markdown(show.fillna("–")))
    w("\nA particle is lost (and the run stops) once it is behind the wall particles' first row, d0/2 behind "
      "the wall line for every particle wall here (the line itself for the non-discrete wall; `solver.loss`). "
      "The two columns before the last say how many particles were in play behind a line at a series row, "
      "and how deep the deepest was (– for runs made before the series had them).")
    msgs = [r for r in done if r.result["message"]]
    if msgs:
        w("\nThe library's messages:\n")
        for r in msgs:
            w(f"- {r.exp.label}, n² = {r.exp.n2}: `{r.result['message']}`")
    w("\n## Files\n")
    w("`errors.csv`, `errors.md` (the tables above), `runs.csv`, `parameters.csv`, `series.parquet` (all series: "
      "step, t, T, dt, Z, H_wall, H_off3, front [m], mass, kinetic, potential, internal, total [J] (with the wall's own energy), max_speed), "
      "the figures. `make report` resumes unfinished runs and never redoes a finished one; `make report-clean` "
      "removes the runs so that the next `make report` runs everything again.")
    return "\n".join(L) + "\n"


def n2_4_spread(runs, n2) -> str:
    rs = [r for r in runs if r.exp.n2 == n2 and r.done]
    if not rs:
        return ""
    T_common = min(float(r.series["T"].iloc[-1]) for r in rs)
    Ts = [t for t in (1.0, 2.0, 3.0, 5.0, 8.0) if t <= T_common]
    rows = []
    for r in rs:
        row = {"run": r.exp.label}
        for t in Ts:
            row[f"Z at T={t:g}"] = f"{numpy.interp(t, r.series['T'], r.series['Z']):.2f}"
        for t in Ts:
            row[f"H at T={t:g}"] = f"{numpy.interp(t, r.series['T'], r.series[r.exp.height_column]):.3f}"
        rows.append(row)
    return ("Front and height of each run at a few T (inside every run's range, T ≤ "
            f"{T_common:.2f}):\n\n" + markdown(pandas.DataFrame(rows)))


def energy_text(runs) -> str:
    lines = []
    for r in runs:
        if not r.done:
            continue
        s = r.series
        e = s["total"] / s["total"].iloc[0]
        early = s["T"] <= 0.5
        lines.append(f"{r.exp.label}, n² = {r.exp.n2}: largest E/E0 {e.max():.3f} (at T = {s['T'][e.idxmax()]:.2f}), "
                     f"by T = 0.5 {e[early].iloc[-1]:.3f}, at the end {e.iloc[-1]:.3f}")
    return ("Total energy over its initial value (a wall that only takes energy out keeps it ≤ 1):\n\n"
            + "\n".join(f"- {x}" for x in lines))
