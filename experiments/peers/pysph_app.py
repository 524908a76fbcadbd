"""The PySPH side's program: a pysph.solver.application.Application that runs
the peers' case as experiments/peers/pysph_side.py wrote it (its case.npz and
settings.json), run by pysph_side.run in a subprocess:

    python experiments/peers/pysph_app.py --case-dir DIR -d DIR/output [PySPH's options]

Written from PySPH's documented API (pysph 1.0b2: pysph/solver/application.py
`Application`, pysph/sph/scheme.py `AdamiHuAdamsScheme` and `WCSPHScheme`,
pysph/base/kernels.py `CubicSpline`); nothing of PySPH's is copied here. Only
numpy and pysph are imported, so that it runs without the project's packages.
"""
from __future__ import annotations

import json
import os
import sys

import numpy as np
from pysph.base.kernels import CubicSpline
from pysph.base.utils import get_particle_array
from pysph.solver.application import Application
from pysph.sph.integrator import PECIntegrator
from pysph.sph.scheme import AdamiHuAdamsScheme, WCSPHScheme


class PeerColumn(Application):
    """The Martin & Moyce column with the wall particles libsph lays out (pysph_side.write_case)."""

    def __init__(self, case_dir: str, **kw):
        # read before Application.__init__, which calls create_scheme
        with open(os.path.join(case_dir, "settings.json")) as f:
            self.settings = json.load(f)
        with np.load(os.path.join(case_dir, "case.npz")) as a:
            self.case_arrays = {k: a[k] for k in a.files}
        super().__init__(**kw)

    def create_scheme(self):
        s = self.settings
        if s["scheme"] == "AdamiHuAdamsScheme":
            # Adami, Hu & Adams (2012) walls: SolidWallPressureBC (Eq. 27, wall density by
            # rho0 (p/B + 1)), SetWallVelocity (Eqs. 22-23), ContinuitySolid with the ghost
            # velocity; nu = 0: the artificial viscosity alone, so SolidWallNoSlipBC is not in
            # the equations (scheme.py adds it only for nu > 0)
            return AdamiHuAdamsScheme(["fluid"], ["solid"], dim=2, rho0=s["rho0"], c0=s["c0"], nu=0.0, h0=s["h"],
                                      gy=-s["g"], gamma=s["gamma"], alpha=s["alpha"], p0=0.0)
        if s["scheme"] == "WCSPHScheme":
            # dynamic boundary particles: continuity and Tait EOS on the solid, the
            # Hughes-Graham floor rho >= rho0 on it (hg_correction), XSPH eps = 0.5
            return WCSPHScheme(["fluid"], ["solid"], dim=2, rho0=s["rho0"], c0=s["c0"], h0=s["h"],
                               hdx=s["h"] / s["d0"], gamma=s["gamma"], gy=-s["g"], alpha=s["alpha"], beta=0.0,
                               hg_correction=s["hg_correction"], update_h=False, tensile_correction=False,
                               delta_sph=False, summation_density=False)
        raise ValueError(f"settings.json: scheme {s['scheme']!r} is neither AdamiHuAdamsScheme nor WCSPHScheme")

    def configure_scheme(self):
        s = self.settings
        # the cubic spline (libsph's kernel) in place of the schemes' default quintic; a fixed step
        # (libsph's variant as-pysph takes the same), output at the series' instants
        self.scheme.configure_solver(kernel=CubicSpline(dim=2), integrator_cls=PECIntegrator, dt=s["dt"],
                                     tf=s["until"], adaptive_timestep=False, n_damp=0,
                                     output_at_times=s["output_at_times"], pfreq=10 ** 9)

    def create_particles(self):
        a, s = self.case_arrays, self.settings
        fluid = get_particle_array(name="fluid", x=a["fluid_x"], y=a["fluid_y"], m=a["fluid_m"],
                                   rho=a["fluid_rho"], h=np.full(a["fluid_x"].size, s["h"]))
        solid = get_particle_array(name="solid", x=a["solid_x"], y=a["solid_y"], m=a["solid_m"],
                                   rho=a["solid_rho"], h=np.full(a["solid_x"].size, s["h"]))
        self.scheme.setup_properties([fluid, solid])
        if s["scheme"] == "AdamiHuAdamsScheme":
            # VolumeSummation sets V (the inverse volume) before the first use; rho0 is the
            # WCSPHStep's saved density, not the reference
            fluid.add_output_arrays(["p", "V"])
        for pa in (fluid, solid):
            pa.add_output_arrays(["p"])
        return [fluid, solid]


def main(argv: list[str]) -> None:
    import argparse

    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--case-dir", required=True,
                   help="folder with case.npz and settings.json (experiments/peers/pysph_side.py)")
    own, rest = p.parse_known_args(argv)  # the rest are PySPH's options
    PeerColumn(own.case_dir, fname="column").run(rest)


if __name__ == "__main__":
    main(sys.argv[1:])
