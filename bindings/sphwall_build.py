"""cffi build of sphwall._sph: API mode, out of line.

The public header libsph/include/sph/sph.h is fed to cdef() as it is, less
what cdef cannot read (preprocessor lines); `#define NAME <integer>` lines are
kept, cffi turns them into integer constants. All of libsph/src/*.c is
compiled into the extension, so the package needs no separately built library.

Used by setup.py (cffi_modules) during `pip install`, and runnable by hand:
`python bindings/sphwall_build.py` builds the extension into bindings/sphwall/.
"""
import os
import re
import sys
from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parent.parent
HEADER = ROOT / "libsph" / "include" / "sph" / "sph.h"
SRC_DIR = ROOT / "libsph" / "src"
INCLUDE_DIRS = [ROOT / "libsph" / "include", SRC_DIR]
FLAGS_FILE = ROOT / "mk" / "flags.mk"

_ASSIGN = re.compile(r"^([A-Za-z_]\w*)\s*\??=\s*(.*)$")


def read_flags(path: Path = FLAGS_FILE) -> dict:
    """The `NAME = value` lines of mk/flags.mk, the Makefile's list (why each
    flag is there is said in that file), each value split into arguments."""
    flags = {}
    for line in path.read_text().splitlines():
        m = _ASSIGN.match(line.strip())
        if m:
            flags[m.group(1)] = m.group(2).split()
    return flags


FLAGS = read_flags()
# SPHWALL_ARCH="" builds a portable extension, as ARCH= does for make
ARCH = os.environ["SPHWALL_ARCH"].split() if "SPHWALL_ARCH" in os.environ else FLAGS["ARCH"]
# After Python's own flags, so that -O3 and -fno-wrapv win over its -O2 and
# -fwrapv. Not WARN: the Makefile's build checks libsph's sources, and cffi's
# generated module trips -Wpedantic some 300 times.
COMPILE_ARGS = [*FLAGS["CSTD"], *FLAGS["OPT"], *ARCH, *FLAGS["MATH"], *FLAGS["OMP"]]
LINK_ARGS = [*FLAGS["OMP"]]

_INT_DEFINE = re.compile(r"#\s*define\s+[A-Za-z_]\w*\s+[-+]?(0[xX][0-9a-fA-F]+|\d+)[uUlL]*\s*(/\*.*\*/)?\s*$")


def cdef_source(header_text: str) -> str:
    """The header with its preprocessor lines removed, integer #defines kept."""
    lines = header_text.splitlines()
    out = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.lstrip().startswith("#"):
            # Join continuation lines so a multi-line directive goes as a whole.
            directive = line
            while directive.endswith("\\") and i + 1 < len(lines):
                i += 1
                directive = directive[:-1] + lines[i]
            if _INT_DEFINE.match(directive.strip()):
                # cdef accepts `#define NAME 123` but not trailing comments.
                out.append(re.sub(r"/\*.*\*/", "", directive).rstrip())
            else:
                out.append("")  # keep line numbers, so cffi's errors point at sph.h lines
        else:
            out.append(line)
        i += 1
    return "\n".join(out) + "\n"


def make_ffibuilder(relative: bool = True) -> FFI:
    """The FFI builder. setuptools wants source paths relative to the folder it
    runs in (relative=True); cffi's own compile() changes into its temporary
    folder, so the in-place build below uses absolute paths."""

    def path(p: Path) -> str:
        return os.path.relpath(p, os.getcwd()) if relative else str(p)

    builder = FFI()
    builder.cdef(cdef_source(HEADER.read_text()))
    builder.set_source(
        "sphwall._sph",
        '#include "sph/sph.h"\n',
        sources=[path(p) for p in sorted(SRC_DIR.glob("*.c"))],
        # Headers are not sources; listing them makes build_ext rebuild when they change.
        depends=[path(p) for p in sorted(SRC_DIR.glob("*.h"))] + [path(HEADER)],
        include_dirs=[path(p) for p in INCLUDE_DIRS],
        extra_compile_args=COMPILE_ARGS,
        extra_link_args=LINK_ARGS,
        libraries=["m"],
    )
    return builder


ffibuilder = make_ffibuilder()

if __name__ == "__main__":
    # In-place build for development: the extension lands next to the package.
    tmp = ROOT / "build" / "cffi"
    so = make_ffibuilder(relative=False).compile(tmpdir=str(tmp), verbose="-v" in sys.argv)
    package = ROOT / "bindings" / "sphwall"
    for old in package.glob("_sph*.so"):
        old.unlink()  # an older build under another suffix (abi3) would shadow or be shadowed
    target = package / Path(so).name
    os.replace(so, target)
    print(target)
