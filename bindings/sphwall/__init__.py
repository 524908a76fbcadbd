"""sphwall: Python front of libsph, a weakly compressible SPH library with
interchangeable solid-wall methods (Petkovsek et al. 2010 non-discrete wall,
repulsive and dynamic boundary particles).

    >>> import sphwall
    >>> case = sphwall.martin_moyce(n2=2, np=200, wall="nondiscrete")
    >>> sim = sphwall.Simulation(case)
    >>> sim.advance(0.01)                      # doctest: +SKIP
    >>> sim.front(), sim.diagnostics().kinetic  # doctest: +SKIP
"""
try:
    from ._sph import ffi, lib
except ImportError as e:  # the extension is built by `pip install -e .` / `make setup`
    raise ImportError(f"sphwall's C extension is not built ({e}); run `make setup`") from e

from .cases import Case, FluidBlock, Probes, Run, Solver, Wall, martin_moyce, wall_method_names
from .errors import Blowup, FailedState, InvalidInput, OutOfMemory, SphError, Unsupported
from .library import version
from .simulation import FIELDS, Diagnostics, Simulation, Snapshot, WallMethod, wall_methods

__version__ = "0.3.0"

__all__ = [
    "Case", "FluidBlock", "Probes", "Run", "Solver", "Wall", "martin_moyce", "wall_method_names",
    "SphError", "InvalidInput", "OutOfMemory", "Unsupported", "Blowup", "FailedState",
    "Simulation", "Snapshot", "Diagnostics", "WallMethod", "wall_methods", "version", "FIELDS",
    "ffi", "lib",
]
