"""libsph on the peers' case, with the settings the sides share (case.py).

With SPHysics' settings the case is built as experiments/fidelity/leak_probe.py builds it:
sphwall.martin_moyce(n2=2, np=5000, wall=..., sound_speed=10.59, h_over_d0=1.301,
viscosity="artificial", artificial_alpha=0.1, shepard_every=30, diffusion=0.0,
integrator="verlet"), and read into the same series as the peers' output
(series.py), at the same output interval, on one thread.
"""
from __future__ import annotations

import math
import time

import numpy as np

import re
from dataclasses import dataclass, field

from . import series
from .case import SIDE_WALLS, WALLS, PeerCase


@dataclass(frozen=True)
class Variant:
    """libsph with some of SPHysics' settings taken over: Solver fields and the wall method's
    parameters added to the case's shared settings. `removes` names the rows of
    case.Differences it takes away (the report's `Settings that still differ` table)."""

    name: str
    label: str
    solver: dict = field(default_factory=dict)
    wall_params: dict = field(default_factory=dict)  # wall -> {parameter: value}
    walls: tuple = SIDE_WALLS["sphysics2d"]  # the walls it is run with
    removes: tuple = ()
    # > 0: dt_fixed = this * h / c0, the case's (a step fixed as the peer's, which depends on the case)
    dt_h_c0: float = 0.0
    viscosities: tuple = ("artificial", "laminar-sps")  # the cases' viscosities it is run with

    def runs(self, case: PeerCase) -> bool:
        return case.viscosity in self.viscosities

    def key(self, wall: str) -> dict:
        """What the run's result records and must match to count as this variant's run."""
        key = {"name": self.name, "solver": dict(sorted(self.solver.items())),
               "wall_params": dict(sorted(self.wall_params.get(wall, {}).items()))}
        if self.dt_h_c0 > 0:
            key["dt_h_c0"] = self.dt_h_c0
        return key


# SPHysics' settings (case.Differences): Tait with gamma 7 and B = c0^2 rho0 / 7 (EoS_Tait_2D.f,
# SPHYSICSgen_2D.f's B), XSPH eps = 0.5 (SPHYSICSgen_2D.f), the repulsive wall's receding A
# (monaghanBC_2D.f), and for the dynamic wall no density floor (step_verlet_2D.f has none).
_AS_SPHYSICS = {"eos": "tait", "tait_gamma": 7.0, "xsph": 0.5}
_REPULSIVE_AS_SPHYSICS = {"receding": True, "eps_z": "wall", "scale": "swl", "drag": "implicit"}
# DualSPHysics' settings but its pair forms and step (the as-dualsphysics variants' comment below)
_AS_DSPH_LIBSPH_FORMS = {"eos": "tait", "tait_gamma": 7.0, "integrator": "symplectic", "shepard_every": 0}
# PySPH's (pysph_side.py; the as-pysph variants' comment below)
_AS_PYSPH = {"eos": "tait", "tait_gamma": 7.0, "xsph": 0.5, "integrator": "predictor-corrector", "shepard_every": 0}
VARIANTS = {v.name: v for v in (
    Variant("defaults", "libsph's defaults", walls=WALLS),
    Variant("tait-xsph", "eos = tait, xsph = 0.5", solver=_AS_SPHYSICS, walls=("repulsive",),
            removes=("equation of state", "XSPH", "initial density")),
    # the repulsive wall as SPHysics' monaghanBC_2D.f: the receding A, eps(z) from the wall particle, A scaled by
    # beta = coef/10 (getdata_2D.f); its receding drag implicit, where SPHysics' explicit one loses particles
    # (step_verlet_2D.f, check_limits_2D.f): libsph stops on the first, so this is the variant's one departure
    Variant("as-sphysics", "as SPHysics: eos = tait, xsph = 0.5, repulsive receding = true, eps_z = wall, "
            "scale = swl, drag = implicit",
            solver=_AS_SPHYSICS, wall_params={"repulsive": dict(_REPULSIVE_AS_SPHYSICS)},
            walls=("repulsive", "dynamic"),
            removes=("equation of state", "XSPH", "initial density", "repulsive receding", "repulsive eps(z)",
                     "repulsive A's scale")),
    # and with SPHysics' own time-step rule (variable_time_step_2D.f, libsph dt_rule = "sphysics")
    Variant("as-sphysics-dt", "as SPHysics, with its time-step rule (dt_rule = sphysics)",
            solver={**_AS_SPHYSICS, "dt_rule": "sphysics"},
            wall_params={"repulsive": dict(_REPULSIVE_AS_SPHYSICS)}, walls=("repulsive", "dynamic"),
            removes=("equation of state", "XSPH", "initial density", "repulsive receding", "time step",
                     "repulsive eps(z)", "repulsive A's scale")),
    Variant("as-sphysics-nofloor", "as SPHysics and dynamic rho_min = none", solver=_AS_SPHYSICS,
            wall_params={"dynamic": {"rho_min": "none"}}, walls=("dynamic",),
            removes=("equation of state", "XSPH", "initial density", "dynamic wall density floor")),
    # PySPH's settings (pysph_side.py): Tait gamma 7, XSPH eps 0.5 (XSPHCorrection), its predictor-corrector
    # (PECIntegrator + WCSPHStep: a half step, then the whole step from the start with the mid rates, as
    # libsph's predictor-corrector), its fixed dt = 0.125 h / c0, no Shepard filter (neither scheme has one);
    # the adami wall's signed pressure and ghost-velocity continuity are PySPH's already (wall_adami.c)
    Variant("as-pysph", "as PySPH: eos = tait, xsph = 0.5, predictor-corrector, dt = 0.125 h/c0, no Shepard",
            solver=_AS_PYSPH, dt_h_c0=0.125, walls=("adami", "dynamic"), viscosities=("artificial",)),
    # not PySPH's: the wall pressure floored at 0, to see whether the signed pressure is what pulls the film
    # draining down the upstream wall through its line (as-pysph stops there at 0.28 s, PySPH lets it through)
    Variant("as-pysph-nonnegative", "as PySPH, with the adami wall's pressure floored at 0",
            solver=_AS_PYSPH, wall_params={"adami": {"wall_pressure": "nonnegative"}}, dt_h_c0=0.125,
            walls=("adami",), viscosities=("artificial",)),
    # libsph's defaults with the adami wall's pressure floored at 0 (not PySPH's): the signed one pulls a particle of
    # the film left on the upstream wall through its line in table2 at 0.134 s, as PySPH's does in case sphysics
    Variant("nonnegative", "libsph's defaults, with the adami wall's pressure floored at 0",
            wall_params={"adami": {"wall_pressure": "nonnegative"}}, walls=("adami",)),
    # the crossing remedies (off by default): the adami wall's safety push from the wall line (wall_particles.c
    # sph_wall_safety_force; 0.01 stops the creep into the upstream wall in the Martin & Moyce runs), libsph's
    # defaults otherwise, and with PySPH's settings
    Variant("safety", "libsph's defaults, with the adami wall's safety push (safety = 0.01)",
            wall_params={"adami": {"safety": 0.01}}, walls=("adami",)),
    Variant("as-pysph-safety", "as PySPH, with the adami wall's safety push (safety = 0.01; not PySPH's)",
            solver=_AS_PYSPH, wall_params={"adami": {"safety": 0.01}}, dt_h_c0=0.125, walls=("adami",),
            viscosities=("artificial",)),
    # DualSPHysics' settings (dualsphysics.py): Tait gamma 7 (JSph: CteB, Gamma), symplectic (StepAlgorithm 2),
    # no Shepard filter (5.4 has none), no XSPH, no density diffusion (DensityDT 0), and its code's pair forms
    # and step (JSphCpu::InteractionForcesFluid: (P_i + P_j)/(rho_i rho_j), rho_i/rho_j in the continuity, the
    # tensile correction with its cubic spline; JSphCpu::DtVariable); mDBC vel0 and the DBC floor rho0 are
    # libsph's defaults already (wall_mdbc.c, wall_dynamic.c)
    Variant("as-dualsphysics", "as DualSPHysics: eos = tait, symplectic, no Shepard filter, its pair forms "
            "(rho-product, density-ratio, tensile) and dt_rule = dualsphysics",
            solver={"eos": "tait", "tait_gamma": 7.0, "integrator": "symplectic", "shepard_every": 0,
                    "momentum_form": "rho-product", "continuity_form": "density-ratio", "tensile": True,
                    "dt_rule": "dualsphysics"},
            walls=("dynamic", "mdbc"), viscosities=("artificial",),
            removes=("equation of state", "initial density")),
    # the same with libsph's own pair forms and step: what those two change
    Variant("as-dualsphysics-libsph-forms", "as DualSPHysics but libsph's pair forms (Eqs. 8-9) and dt rule",
            solver=_AS_DSPH_LIBSPH_FORMS,
            walls=("dynamic", "mdbc"), viscosities=("artificial",), removes=("equation of state", "initial density")),
    # the same with mDBC's density floor (not DualSPHysics': wall_mdbc.c rho_min = rho0), as the remedy for the one
    # particle `as-dualsphysics-libsph-forms` lets behind a wall line in case sphysics (it still lets one 0.014 d0
    # behind the floor line, for one row: reports/fidelity/findings.md)
    Variant("as-dualsphysics-libsph-forms-rho0", "as DualSPHysics but libsph's pair forms and dt rule, with mDBC's "
            "rho_min = rho0 (not DualSPHysics')",
            solver=_AS_DSPH_LIBSPH_FORMS,
            wall_params={"mdbc": {"rho_min": "rho0"}}, walls=("mdbc",), viscosities=("artificial",),
            removes=("equation of state", "initial density")),
)}


def variants_for(wall: str, names=None, case: PeerCase | None = None) -> list[Variant]:
    """The variants run with `wall` (all known, or those named), in VARIANTS' order; with a case,
    only those run with its viscosity."""
    names = list(VARIANTS) if names is None else list(names)
    bad = [n for n in names if n not in VARIANTS]
    if bad:
        raise ValueError(f"libsph variant {', '.join(bad)}: known variants are {', '.join(VARIANTS)}")
    return [VARIANTS[n] for n in names if wall in VARIANTS[n].walls and (case is None or VARIANTS[n].runs(case))]


def build(case: PeerCase, wall: str, variant: Variant = VARIANTS["defaults"]):
    import sphwall

    visc = ({"artificial_alpha": case.alpha} if case.viscosity == "artificial" else {"laminar_nu": case.nu})
    # the shared settings, then the variant's over them
    kw = {"sound_speed": case.sound_speed, "h_over_d0": case.h_over_d0, "viscosity": case.viscosity,
          "shepard_every": case.shepard_every, "diffusion": 0.0, "integrator": "verlet", **visc, **variant.solver}
    if variant.wall_params.get(wall):
        kw[wall] = dict(variant.wall_params[wall])
    # the kernel as the case names it: SPHysics' i_kernel (sphysics2d.py), libsph's solver.kernel
    kw.setdefault("kernel", case.kernel)
    if kw["kernel"] != "cubic":  # DualSPHysics' tensile correction goes with its cubic spline only (tker == KERNEL_Cubic)
        kw.pop("tensile", None)
    if variant.dt_h_c0 > 0:
        kw["dt_fixed"] = variant.dt_h_c0 * case.h_over_d0 * case.d0 / case.sound_speed
    return sphwall.martin_moyce(n2=case.n2, np=case.particles, wall=wall, until=case.until,
                                tank_length=case.tank_length, wall_height=case.wall_heights * case.height, **kw)


def run(case: PeerCase, wall: str, n_threads: int = 1, variant: Variant = VARIANTS["defaults"]
        ) -> tuple[list[dict], dict]:
    """Run to case.until; a row every case.out_every s. A blow-up or a particle through a wall
    line ends the run: the rows up to it are kept and the info says so (status "failed", the
    library's message, and where the particle it names was, how fast it went)."""
    import sphwall
    from sphwall.errors import SphError

    sim = sphwall.Simulation(build(case, wall, variant), n_threads=n_threads)
    nf = sim.fluid_count
    wx, wy = np.array(sim.x[nf:]), np.array(sim.y[nf:])
    box = series.Box(length=case.tank_length, box_xmin=float(wx.min()), box_xmax=float(wx.max()),
                     box_ymin=float(wy.min()))
    rho0 = sim.case.solver.rho0 if sim.case.solver.rho0 is not None else sphwall.cases.library_defaults()["rho0"]
    c0 = sim.sound_speed

    def one():
        # the library's own compressive energy (linear Eq. 7 or Tait, as the run's EOS) and the
        # potential held by the wall method's forces (the repulsive wall's; 0 for the dynamic one)
        d = sim.diagnostics()
        return series.row(case, box, sim.step_count, sim.time, sim.x[:nf], sim.y[:nf], sim.vx[:nf], sim.vy[:nf],
                          sim.mass[:nf], d.internal, wall_energy=d.wall)

    rows = [one()]
    status, message, stopped = "ok", "", None
    stepping = 0.0
    cpu0 = time.process_time()  # one thread: the process's CPU time is the run's
    k = 1
    while sim.time < case.until - 1e-12:
        t_next = min(k * case.out_every, case.until)
        k += 1
        if t_next <= sim.time:
            continue
        t0 = time.perf_counter()
        try:
            sim.advance(t_next)
        except SphError as e:
            stepping += time.perf_counter() - t0
            status, message = "failed", e.message
            stopped = _crossing(e.message, sim)
            rows.append(one())
            break
        stepping += time.perf_counter() - t0
        rows.append(one())
    info = {"status": status, "message": message, "steps": sim.step_count, "t": sim.time, "stepping_s": stepping,
            "cpu_s": time.process_time() - cpu0,
            "n_threads": sim.thread_count, "fluid": nf, "wall_particles": sim.particle_count - nf, "h": sim.h,
            "c0": c0, "wall_params": {k: v for k, v in sim.wall_params.items()}, "box": box.__dict__,
            "version": getattr(sphwall, "__version__", "unknown"), "variant": variant.key(wall),
            "eos": sim.case.solver.eos or "linear", "kernel": sim.case.solver.kernel or "cubic", "rho0": rho0}
    if stopped is not None:
        info["stopped"] = stopped
    if not math.isfinite(rows[-1]["Z"]):
        info["status"] = "failed"
    return rows, info


def _crossing(message: str, sim) -> dict | None:
    """The particle a "particle i crossed wall k ... (t = ...)" message names: its place and velocity
    as the run stopped (step.c check_state), so that the report says where and how."""
    m = re.search(r"particle (\d+) crossed wall (\d+) at step (\d+) \(t = ([0-9.eE+-]+) s\)", message)
    if m is None:
        return None
    i = int(m.group(1))
    return {"particle": i, "wall": int(m.group(2)), "step": int(m.group(3)), "t": float(m.group(4)),
            "x": float(sim.x[i]), "y": float(sim.y[i]), "vx": float(sim.vx[i]), "vy": float(sim.vy[i])}

