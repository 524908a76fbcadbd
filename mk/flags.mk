# libsph's compiler flags, the one list: the Makefile includes this file and
# bindings/sphwall_build.py reads it (plain `NAME = value` lines; `?=` where
# the environment may override). Both builds then compile the same code.

# -std=c11, not gnu11: keeps floating-point contraction off, so that no loop's
# results depend on the compiler fusing a*b+c into an FMA there and not elsewhere.
CSTD  = -std=c11
OPT   = -O3
# -fno-math-errno: sqrt need not set errno, which lets the fluid loop vectorise.
# -fno-trapping-math: no operation may raise a floating-point trap (libsph
# enables none), so a lane's masked-off arithmetic may run. Without it GCC 12
# vectorises the fluid loop only with AVX-512's masks: on AVX2 (AMD Zen, most
# desktops) it ran scalar, 3-4x slower. It changes no result: the operations
# and their order are the same, each lane's IEEE arithmetic exact as before.
# -fno-wrapv: undoes the -fwrapv that Python's own flags add to an extension;
# under it the fluid loop's loads become gathers (1.3x slower).
MATH  = -fno-math-errno -fno-trapping-math -fno-wrapv
# The host's vector units. ARCH= (make) or SPHWALL_ARCH= (pip, the extension)
# builds a portable binary; results may then differ in the last bits.
ARCH ?= -march=native
# the Makefile's builds only (bindings/sphwall_build.py says why)
WARN  = -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes
OMP   = -fopenmp
