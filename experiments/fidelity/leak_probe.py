"""Reproduce and dissect the dynamic-wall leak of issue 14 (SPHysics' settings).

python -m experiments.fidelity.leak_probe [--until T] [--wall dynamic|repulsive] [--set key=value ...]
    [--params key=value ...]   (the wall method's parameters; --dynamic is the same)
Prints the blow-up, then for the particle that failed: its track over the last
steps, and the wall particles within 2h of it (density, pressure) at each of them.
"""
import argparse
import collections
import math
import sys
import time

import numpy as np

import sphwall
from sphwall.errors import SphError


def build(until, dyn, extra, wall="dynamic"):
    kw = dict(n2=2, np=5000, wall=wall, sound_speed=10.59, h_over_d0=1.301, viscosity="artificial",
              artificial_alpha=0.1, shepard_every=30, diffusion=0.0, integrator="verlet", until=until)
    kw.update(extra)
    if dyn:
        kw[wall] = dyn
    return sphwall.martin_moyce(**kw)


def report_front(series, e0, emax):
    import pandas
    from experiments.reference import sources, points
    W = 0.05715
    t, f, e = (np.array(c) for c in zip(*series))
    T, Z = math.sqrt(2.0) * t * math.sqrt(9.81 / W), f / W
    out = [f"Z(T=1) {np.interp(1.0, T, Z):.3f}", f"T_last {T[-1]:.2f}",
           f"energy: max rise {(emax - e0) / abs(e0) * 100:.2f}% of |E0|, last {(e[-1] - e0) / abs(e0) * 100:.2f}%"]
    for src in sources(2, "front"):
        ref = points(src)
        ref = ref[ref["T"] <= min(T[-1], 5.6)]
        d = np.interp(ref["T"], T, Z) - ref["value"].to_numpy()
        out.append(f"RMS dZ vs {src.id} ({len(ref)} pts) {math.sqrt(np.mean(d * d)):.3f}")
    print("FRONT:", "; ".join(out))


def parse(kv):
    out = {}
    for s in kv:
        k, v = s.split("=", 1)
        try:
            v = int(v)
        except ValueError:
            try:
                v = float(v)
            except ValueError:
                v = {"true": True, "false": False}.get(v, v)
        out[k] = v
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--until", type=float, default=0.1)
    ap.add_argument("--wall", default="dynamic")
    ap.add_argument("--dynamic", "--params", nargs="*", default=[], help="the wall method's parameters, key=value")
    ap.add_argument("--set", nargs="*", default=[])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--keep", type=int, default=60, help="steps of history kept")
    ap.add_argument("--every", type=float, default=0.01, help="print a summary every this many s")
    a = ap.parse_args(argv)
    case = build(a.until, parse(a.dynamic), parse(a.set), a.wall)
    sim = sphwall.Simulation(case) if a.threads == 0 else sphwall.Simulation(case, n_threads=a.threads)
    nf = sim.fluid_count
    h = case.d0 * 1.301
    print(f"fluid {nf}, wall {sim.particle_count - nf}, d0 {case.d0:.6g}, h {h:.6g}, params {sim.wall_params}")
    hist = collections.deque(maxlen=a.keep)
    t0 = time.time()
    next_print = a.every
    wmin_rho = math.inf
    err = None
    series = []
    e0 = sim.diagnostics().total
    emax = e0
    gap_done = False
    while sim.time < a.until:
        try:
            sim.step()
        except SphError as e:
            err = e
            break
        x, y, rho, p = sim.x, sim.y, sim.rho, sim.p
        hist.append((sim.step_count, sim.time, x.copy(), y.copy(), sim.vx.copy(), sim.vy.copy(), rho.copy(), p.copy()))
        if sim.step_count % 20 == 0:
            dg = sim.diagnostics()
            emax = max(emax, dg.total)
            series.append((sim.time, sim.front(), dg.total))
        if not gap_done and sim.time >= 0.08:
            gap_done = True
            from sphwall.artefacts import wall_gap
            g = wall_gap(x[:nf], y[:nf], case.walls[1], case.d0)
            print(f"GAP upstream wall at t={sim.time:.4f}: mean {g.mean / case.d0:.2f} d0, max {g.max / case.d0:.2f} d0 "
                  f"over {g.bins} bins")
        wr = rho[nf:]
        wmin_rho = min(wmin_rho, wr.min())
        if sim.time >= next_print:
            next_print += a.every
            yf = y[:nf]
            print(f"t={sim.time:.4f} step={sim.step_count} front={sim.front():.5f} min fluid y/d0={yf.min()/case.d0:.3f} "
                  f"wall rho [{wr.min():.2f},{wr.max():.2f}] wall p<0: {(p[nf:] < 0).sum()} "
                  f"min fluid p {p[:nf].min():.1f} ({time.time()-t0:.0f}s)", flush=True)
    report_front(series, e0, emax)
    if err is None:
        print(f"RAN TO t={sim.time:.4f} steps={sim.step_count}; min wall rho ever {wmin_rho:.3f}")
        return 0
    print("BLOWUP:", err.message)
    import re
    m = re.search(r"particle (\d+)", err.message)
    if not m:
        return 1
    i = int(m.group(1))
    # state at failure
    x, y, vx, vy, rho, p = sim.x, sim.y, sim.vx, sim.vy, sim.rho, sim.p
    print(f"failed particle {i} at ({x[i]/case.d0:.3f}, {y[i]/case.d0:.3f}) d0, v=({vx[i]:.3f},{vy[i]:.3f}) rho={rho[i]:.2f} p={p[i]:.1f}")
    print("history of the particle (last steps):")
    print(" step      t        x/d0    y/d0     vx      vy     rho     p    | wall nbrs: n, min rho, mean rho, min p, mean p, sum p*W")
    for k, (st, t, xs, ys, vxs, vys, rs, ps) in enumerate(hist):
        if k % max(1, len(hist) // 20) and k != len(hist) - 1:
            continue
        dx, dy = xs[nf:] - xs[i], ys[nf:] - ys[i]
        r = np.hypot(dx, dy)
        nb = np.nonzero(r < 2 * h)[0]
        wr, wp = rs[nf:][nb], ps[nf:][nb]
        fd = np.hypot(xs[:nf] - xs[i], ys[:nf] - ys[i])
        fn = np.nonzero((fd < 2 * h) & (fd > 0))[0]
        print(f"{st:6d} {t:.6f} {xs[i]/case.d0:7.3f} {ys[i]/case.d0:7.3f} {vxs[i]:7.3f} {vys[i]:7.3f} {rs[i]:7.2f} {ps[i]:7.1f} |"
              f" {len(nb):2d} {wr.min() if len(nb) else 0:8.2f} {wr.mean() if len(nb) else 0:8.2f} "
              f"{wp.min() if len(nb) else 0:8.1f} {wp.mean() if len(nb) else 0:8.1f} | fluid nbrs {len(fn)} "
              f"mean rho {rs[:nf][fn].mean() if len(fn) else 0:.2f}")
    st, t, xs, ys, vxs, vys, rs, ps = hist[-1]
    dx, dy = xs[nf:] - xs[i], ys[nf:] - ys[i]
    r = np.hypot(dx, dy)
    nb = np.argsort(r)[:8]
    print("nearest wall particles at the last good step: (dx/d0, dy/d0, rho, p)")
    for q in nb:
        print(f"   {dx[q]/case.d0:7.3f} {dy[q]/case.d0:7.3f} {rs[nf+q]:8.2f} {ps[nf+q]:8.1f}")
    return 1


if __name__ == "__main__":
    sys.exit(main())
