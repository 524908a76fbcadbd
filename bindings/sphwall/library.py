"""The libsph this package was built with, for modules that must not import
the Simulation (the checkpoint format, sweep keys): its version string."""
from ._sph import ffi, lib


def version() -> str:
    """libsph's version string."""
    return ffi.string(lib.sph_version()).decode()
