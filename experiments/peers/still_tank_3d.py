"""The 3D still tank side by side: DualSPHysics' DBC and libsph's dynamic wall (issue 19).

    python -m experiments.peers.still_tank_3d --dualsphysics-src DIR [--until 2] [--layers 3]

libsph's still-tank-3d (sphwall.builtin3d: 0.2 x 0.1 x 0.1 m of water, 14 across
the depth) with the settings both codes have: artificial viscosity alpha = 0.01,
Tait (gamma 7, B = c0^2 rho0 / 7), the density diffusion of Fourtakas et al. 2019
on every fluid pair (DualSPHysics DensityDT 3, delta 0.1; libsph diffusion 0.2, as
DualSPHysics' term is 2 delta h c0 and libsph's `diffusion` h c0: JSph.cpp sets
DDTkh = KernelSize delta, KernelSize = 2h), Verlet with an Euler step every 40
(VerletSteps), cfl 0.2, the cubic spline at h = 1.2 d0. DualSPHysics gets libsph's
initial fluid (the lattice and its hydrostatic Tait density) and GenCase's solid:
every node (i + 1/2) d0 of the walls' `layers` deep, at rho0 (the case written
without GenCase, as experiments/peers/dualsphysics.py writes the 2D one, with
data2d false). libsph runs its dynamic wall in each layout (wall_dynamic.c:
`lattice`, its 3D default, and SPHysics' `staggered` sheets). Scored as the suite
scores the case: the RMS of p - rho0 g (H - z) over the fluid, / rho0 g H, every
0.05 s. Nothing is kept between invocations: the runs take minutes.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from . import dualsphysics as dsph
from . import jbinarydata as jbd

RHO0, GAMMA, G = dsph.RHO0, dsph.GAMMA, 9.81
# the shared settings, in libsph's names (case [solver]) and DualSPHysics' (<parameter>)
LIBSPH = {"viscosity": "artificial", "artificial_alpha": 0.01, "eos": "tait", "tait_gamma": GAMMA,
          "diffusion": 0.2, "diffusion_hydrostatic": True, "integrator": "verlet", "verlet_euler_every": 40,
          "cfl": 0.2, "kernel": "cubic", "h_over_d0": 1.2}
DUALSPHYSICS = {"SavePosDouble": 1, "Boundary": 1, "StepAlgorithm": 1, "VerletSteps": 40, "Kernel": 1,
                "ViscoTreatment": 1, "Visco": 0.01, "ViscoBoundFactor": 1, "DensityDT": 3, "DensityDTvalue": 0.1,
                "Shifting": 0, "RigidAlgorithm": 1, "DtIni": 1e-5, "DtMin": 1e-7, "CoefDtMin": 0.05,
                "DtAllParticles": 0, "RhopOutMin": 700, "RhopOutMax": 1300}
EVERY = 0.05  # s between scored states


def case(until: float, wall: str = "dynamic", **wall_params):
    from sphwall.builtin3d import still_tank_3d
    return still_tank_3d(wall=wall, until=until, **LIBSPH, **({wall: wall_params} if wall_params else {}))


def p_rms(z: np.ndarray, p: np.ndarray, depth: float) -> float:
    """the case's own score (sphwall.builtin3d, score_still_tank_3d), over the whole fluid"""
    from sphwall.scores import hydrostatic_errors
    return hydrostatic_errors(z, p, np.zeros(len(z), bool), RHO0, G, depth)[0]


def solid_lattice(size: tuple, wall_height: float, d0: float, layers: int) -> np.ndarray:
    """GenCase's solid box (no lid): the nodes (i + 1/2) d0 within `layers` of the fluid's box
    [0, L] x [0, W] x [0, wall_height], outside it."""
    L, W = size[0], size[1]
    axes = [(np.arange(-layers, round(s / d0) + layers) + 0.5) * d0 for s in (L, W)]
    axes.append((np.arange(-layers, round(wall_height / d0)) + 0.5) * d0)
    X, Y, Z = (a.ravel() for a in np.meshgrid(*axes, indexing="ij"))
    inside = (X > 0.0) & (X < L) & (Y > 0.0) & (Y < W) & (Z > 0.0)
    return np.stack([X[~inside], Y[~inside], Z[~inside]], axis=1)


def write_case(folder: Path, until: float, layers: int, casename: str = "Case") -> dict:
    """DualSPHysics' case (<casename>.xml, .bi4) of the tank: libsph's fluid, GenCase's solid."""
    import sphwall
    c = case(until)
    sim = sphwall.Simulation(c, n_threads=1)
    nf, d0, h, c0 = sim.fluid_count, c.d0, sim.h, sim.sound_speed
    fluid = np.column_stack([sim.field(k)[:nf] for k in "xyz"])
    size = (c.info["length"], c.info["width"], c.info["depth"])
    wall_height = max(w.a[2] + w.span[2] for w in c.walls)
    solid = solid_lattice(size, wall_height, d0, layers)
    nb = solid.shape[0]
    pos = np.concatenate([solid, fluid])  # boundary first (JPartsLoad4::CheckSortParticles)
    parts = dsph.Particles(pos=pos, vel=np.zeros_like(pos), rho=np.concatenate([np.full(nb, RHO0), sim.field("rho")[:nf]]),
                           nbound=nb, normals=None)
    B, mass = c0 ** 2 * RHO0 / GAMMA, RHO0 * d0 ** 3
    consts = {"gravity": (0.0, 0.0, -G), "cflnumber": LIBSPH["cfl"], "gamma": GAMMA, "rhop0": RHO0, "dp": d0, "h": h,
              "b": B, "massbound": mass, "massfluid": mass}
    folder.mkdir(parents=True, exist_ok=True)
    params = {**DUALSPHYSICS, "TimeMax": until, "TimeOut": EVERY}
    (folder / f"{casename}.xml").write_text(dsph.xml_text(consts, params, nb, parts.n, data2d=False))
    jbd.write(folder / f"{casename}.bi4", dsph.case_item(parts, casename, consts, data2d=False))
    return {"fluid": nf, "boundary": nb, "B": B, "depth": size[2], "d0": d0}


def read_scores(folder: Path, info: dict) -> list[dict]:
    """p_rms of each Part file (excluded particles are missing from it: `fluid` counts those left)."""
    rows = []
    for f in sorted((folder / "out" / "data").glob("Part_[0-9][0-9][0-9][0-9].bi4")):
        part = dsph.read_part(f)
        fl = part["idp"] >= info["boundary"]
        p = part["B"] * ((part["rho"][fl] / part["rho0"]) ** part["gamma"] - 1.0)
        rows.append({"t": part["t"], "p_rms": p_rms(part["z"][fl], p, info["depth"]), "fluid": int(fl.sum())})
    return rows


def run_libsph(until: float, **wall_params) -> dict:
    import sphwall
    c = case(until, **wall_params)
    sim = sphwall.Simulation(c, n_threads=1)
    rows, t0 = [], time.perf_counter()
    while sim.time < until - 1e-9:
        sim.advance(min(until, sim.time + EVERY))
        nf = sim.fluid_count
        rows.append({"t": sim.time, "p_rms": p_rms(sim.field("z")[:nf], sim.field("p")[:nf], c.info["depth"])})
    return {"rows": rows, "wall_s": time.perf_counter() - t0, "wall_particles": sim.particle_count - sim.fluid_count}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dualsphysics-src", help=f"a DualSPHysics tree (default ${dsph.ENV})")
    ap.add_argument("--until", type=float, default=2.0)
    ap.add_argument("--layers", type=int, default=3, help="GenCase's solid, nodes deep (default 3)")
    ap.add_argument("--build", type=Path, default=Path("build/peers"))
    ap.add_argument("--out", type=Path, default=Path("experiments/runs/peers/still_tank_3d"))
    a = ap.parse_args(argv)
    src = dsph.find_source(a.dualsphysics_src)
    exe, _ = dsph.build(src, a.build / "dualsphysics", dsph.find_compiler())
    folder = a.out / f"dualsphysics-dbc-l{a.layers}"
    info = write_case(folder, a.until, a.layers)
    timing = dsph.run_solver(exe, folder, 1)
    results = {"dualsphysics dbc": {"rows": read_scores(folder, info), "wall_particles": info["boundary"],
                                    **{k: timing[k] for k in ("returncode", "wall_s")},
                                    "commit": dsph.source_commit(src)}}
    for layout in ("lattice", "staggered"):
        results[f"libsph dynamic, layout = {layout}"] = run_libsph(a.until, layout=layout)
    (a.out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    print(f"{'side':40s} {'wall particles':>14s} {'p_rms at the end':>16s} {'mean over the last 0.5 s':>24s} {'wall s':>7s}")
    for name, r in results.items():
        last = [row["p_rms"] for row in r["rows"] if row["t"] >= a.until - 0.5 - 1e-9]
        print(f"{name:40s} {r['wall_particles']:14d} {r['rows'][-1]['p_rms']:16.4f} {np.mean(last):24.4f} "
              f"{r['wall_s']:7.0f}")


if __name__ == "__main__":
    main()
