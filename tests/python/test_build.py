"""The public header goes to cffi as it is, and the extension exposes all of it."""
import re
import sys
from pathlib import Path

import cffi
import pytest

import sphwall
from sphwall import ffi, lib

ROOT = Path(__file__).resolve().parents[2]
HEADER = ROOT / "libsph" / "include" / "sph" / "sph.h"
sys.path.insert(0, str(ROOT / "bindings"))
import sphwall_build  # noqa: E402


def test_cdef_is_the_header_less_preprocessor_lines():
    text = HEADER.read_text()
    cdef = sphwall_build.cdef_source(text)
    src, out = text.splitlines(), cdef.splitlines()
    assert len(src) == len(out)  # line numbers kept for cffi's error messages
    for a, b in zip(src, out):
        if a.lstrip().startswith("#"):
            assert b == "" or re.fullmatch(r"#define [A-Z_0-9]+ \d+", b), (a, b)
        else:
            assert a == b
    assert "#define SPH_DEF_COOKIE 1397770308" in out
    assert not any(line.lstrip().startswith(("#include", "#ifndef", "#endif")) for line in out)


def test_header_parses_under_a_fresh_ffi():
    f = cffi.FFI()
    f.cdef(sphwall_build.cdef_source(HEADER.read_text()))
    fields = {name for name, _ in f.typeof("sph_world_def").fields}
    assert {"d0", "walls", "n_walls", "pos", "vel", "rho", "wall_method", "cookie"} <= fields
    # constants need no symbols: the process itself serves as the library
    assert f.dlopen(None).SPH_DEF_COOKIE == int(re.search(r"SPH_DEF_COOKIE (\d+)", HEADER.read_text())[1])


def test_every_declared_function_is_in_the_extension():
    names = set(re.findall(r"\b(sph_[a-z0-9_]+)\s*\(", sphwall_build.cdef_source(HEADER.read_text())))
    assert "sph_world_step" in names and len(names) > 30
    missing = [n for n in sorted(names) if not hasattr(lib, n)]
    assert not missing


def test_default_def_carries_the_cookie_and_version_matches_header():
    d = lib.sph_default_world_def()
    assert d.cookie == lib.SPH_DEF_COOKIE
    assert sphwall.version() == f"{lib.SPH_VERSION_MAJOR}.{lib.SPH_VERSION_MINOR}.{lib.SPH_VERSION_PATCH}"
    assert ffi.sizeof("sph_wall_segment") == 16 * 8  # a, b, normal, velocity, roughness, span (3D)


def _simd_loops(path: Path, functions: tuple) -> list:
    """The line of each `for` after a `#pragma omp simd` inside the named functions."""
    lines, found, inside = path.read_text().splitlines(), [], None
    for no, line in enumerate(lines, 1):
        m = re.match(r"static .*\b(\w+)\(", line)
        if m:
            inside = m.group(1)
        if inside in functions and line.strip() == "#pragma omp simd":
            found.append(no + 1)
    return found


def test_the_fluid_loops_lanes_vectorise_with_the_projects_flags():
    """The fluid's pair loops must compile to vector code on this machine's ISA with
    mk/flags.mk's flags, in 2D (fluid.c) and in 3D (fluid3d.c), both taking
    fluid_lanes.h's pair kernel and SPS's strain pass: without -fno-trapping-math GCC 12 left them scalar
    on AVX2 (2x the fluid stage's time, bitwise the same results, so no other test
    sees it)."""
    import os
    import shutil
    import subprocess

    cc = os.environ.get("CC", "cc")
    if not shutil.which(cc):
        pytest.skip(f"no C compiler {cc}")
    version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
    if "Free Software Foundation" not in version:
        pytest.skip("the check reads GCC's -fopt-info report")
    src = ROOT / "libsph" / "src"
    lanes = _simd_loops(src / "fluid_lanes.h", ("fluid_pairs_half",))
    strain = _simd_loops(src / "fluid_lanes.h", ("strain_pairs_half",))  # SPS's strain pass, 2D and 3D
    assert len(lanes) == 1 and len(strain) == 1
    f = sphwall_build.FLAGS
    # each compiled file, and the loops (file, line) it must vectorise
    both = [("fluid_lanes.h", lanes[0]), ("fluid_lanes.h", strain[0])]
    for unit, loops in (("fluid.c", both), ("fluid3d.c", both)):
        args = [cc, *f["CSTD"], *f["OPT"], *sphwall_build.ARCH, *f["MATH"], *f["OMP"],
                *(f"-I{d}" for d in sphwall_build.INCLUDE_DIRS), "-c", str(src / unit), "-o", os.devnull,
                "-fopt-info-vec-optimized"]
        report = subprocess.run(args, capture_output=True, text=True, check=True).stderr
        vectorised = {(name, int(no)) for name, no in
                      re.findall(r"(fluid\w*\.[ch]):(\d+):\d+: optimized: loop vectorized", report)}
        # GCC gives the loop's place as its for line or the first line of its body
        missed = [(name, no) for name, no in loops if not vectorised & {(name, no), (name, no + 1)}]
        assert not missed, (unit, missed, sorted(vectorised))
