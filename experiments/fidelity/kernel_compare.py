"""The Martin & Moyce n2 = 2 column with the cubic spline and with the Wendland C2 kernel.

python -m experiments.fidelity.kernel_compare [--wall nondiscrete] [--np 5000] [--until 0.3]
    [--kernels cubic,wendland] [--set key=value ...]

Each kernel on the paper's Table 1 settings (sphwall.martin_moyce's defaults: a = b = 0.01,
h = 1.2 d0, Verlet) on one thread, one after the other in this process: the front Z(T) against
the n2 = 2 measurements of experiments/reference.py (RMS dZ to T <= min(T at the end, 5.6), as
experiments/peers/series.rms_against_points), and the cost per particle-step from the library's
own stage profile (the same machine, the same run, so their ratio is the kernel's cost).
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

import sphwall
from sphwall.errors import SphError


def run(kernel: str, wall: str, np_: int, until: float, extra: dict, out_every: float = 0.0025) -> dict:
    case = sphwall.martin_moyce(n2=2, np=np_, wall=wall, until=until, kernel=kernel, n_threads=1, **extra)
    sim = sphwall.Simulation(case)
    width = case.info.get("width", sphwall.cases.MM_WIDTH)
    t, z = [sim.time], [sim.front()]
    status, wall_s = "ok", 0.0
    k = 1
    while sim.time < until - 1e-12:
        t0 = time.perf_counter()
        try:
            sim.advance(min(k * out_every, until))
        except SphError as e:
            status = e.message
            wall_s += time.perf_counter() - t0
            break
        wall_s += time.perf_counter() - t0
        k += 1
        t.append(sim.time)
        z.append(sim.front())
    prof = sim.profile()
    n = sim.particle_count
    T = math.sqrt(2.0) * np.asarray(t) * math.sqrt(9.81 / width)  # Eq. 17, n = sqrt(n2)
    return {"kernel": kernel, "status": status, "steps": sim.step_count, "t": sim.time, "T": T,
            "Z": np.asarray(z) / width, "wall_s": wall_s, "profile": prof, "particles": n,
            "us_per_particle_step": prof.total / (n * max(prof.steps, 1)) * 1e6,
            "fluid_us_per_particle_step": prof.seconds["fluid"] / (n * max(prof.steps, 1)) * 1e6,
            "wall_us_per_particle_step": prof.seconds["wall"] / (n * max(prof.steps, 1)) * 1e6}


def interleaved_cost(kernels, wall: str, np_: int, extra: dict, rounds: int = 6, steps: int = 200) -> dict:
    """Seconds per particle-step of each kernel, the runs taking turns for `rounds` bursts of
    `steps` steps from the same start (so that a change in the machine's load hits both); the
    least burst of each, since other work only ever adds time."""
    sims = {k: sphwall.Simulation(sphwall.martin_moyce(n2=2, np=np_, wall=wall, kernel=k, n_threads=1, **extra))
            for k in kernels}
    best = {k: math.inf for k in kernels}
    for _ in range(rounds):
        for k, sim in sims.items():
            t0 = time.perf_counter()
            sim.step(steps)
            best[k] = min(best[k], (time.perf_counter() - t0) / (steps * sim.particle_count))
    return best


def main(argv=None) -> int:
    from experiments.peers.series import rms_against_points
    from experiments.reference import points, sources

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--wall", default="nondiscrete")
    p.add_argument("--np", type=int, default=5000)
    p.add_argument("--until", type=float, default=0.3)
    p.add_argument("--kernels", default="cubic,wendland")
    p.add_argument("--cost-only", action="store_true", help="only the interleaved cost measurement")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a Solver field (numbers)")
    a = p.parse_args(argv)
    extra = {}
    for item in a.set:
        key, _, value = item.partition("=")
        try:
            extra[key] = float(value)
        except ValueError:
            extra[key] = value
    kernels = a.kernels.split(",")
    cost = interleaved_cost(kernels, a.wall, a.np, extra)
    print("interleaved, least of 6 bursts of 200 steps from t = 0: " +
          ", ".join(f"{k} {v * 1e6:.4f} us per particle-step" for k, v in cost.items()) +
          (f"; ratio {cost[kernels[1]] / cost[kernels[0]]:.3f}" if len(kernels) == 2 else ""))
    if a.cost_only:
        return 0
    results = [run(k, a.wall, a.np, a.until, extra) for k in kernels]
    refs = [(s.id, points(s)) for s in sources(2, "front")]
    for r in results:
        s = {"T": r["T"], "Z": r["Z"]}
        rms = ", ".join(f"{sid} {v:.4f} ({m} pts)" for sid, ref in refs
                        for v, m in [rms_against_points(s, ref["T"], ref["value"])])
        print(f"{a.wall} kernel {r['kernel']}: {r['status']}, {r['steps']} steps to t = {r['t']:.4f} s "
              f"(T = {r['T'][-1]:.2f}), Z(T=1) {np.interp(1.0, r['T'], r['Z']):.4f}, "
              f"Z(T=3) {np.interp(3.0, r['T'], r['Z']):.4f}, Z(end) {r['Z'][-1]:.4f}")
        print(f"  RMS dZ: {rms}")
        print(f"  cost: {r['us_per_particle_step']:.4f} us per particle-step (fluid {r['fluid_us_per_particle_step']:.4f}, "
              f"wall {r['wall_us_per_particle_step']:.4f}), {r['particles']} particles, stepping {r['wall_s']:.1f} s, "
              f"{r['profile'].fluid_pairs / max(r['profile'].rate_evaluations, 1):.0f} pairs an evaluation")
    if len(results) == 2:
        c, w = results
        print(f"cost ratio {w['kernel']}/{c['kernel']}: whole step {w['us_per_particle_step'] / c['us_per_particle_step']:.3f}, "
              f"fluid stage {w['fluid_us_per_particle_step'] / c['fluid_us_per_particle_step']:.3f}, "
              f"wall stage {w['wall_us_per_particle_step'] / max(c['wall_us_per_particle_step'], 1e-30):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
