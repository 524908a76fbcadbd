/* Fuzz target: the kernels and the wall integrals of the public API (either
 * kernel; the 3D rectangles are the cubic spline's only), with arbitrary
 * doubles, against properties that hold for every input:
 *   - W >= 0 and dW/dr <= 0 (never NaN) for dim 2 or 3, h > 0, r >= 0; zero
 *     for r >= 2h; NaN for anything else, as sph.h documents;
 *   - the wall integrals lie between 0 and the integral over the whole
 *     infinite wall at the same distance, that one decreases with distance,
 *     and a segment split in two adds up to the whole segment;
 *   - NaN exactly for the inputs sph.h calls invalid.
 * A violated property aborts (the fuzzer reports it with the input). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "fuzz_input.h"
#include "sph/sph.h"

static void fail(const char *what, double a, double b, double c, double d, double got)
{
    fprintf(stderr, "fuzz_kernel: %s: inputs %.17g %.17g %.17g %.17g gave %.17g\n", what, a, b, c, d, got);
    abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_input in = {data, size};
    const int dim = 1 + fuzz_below(&in, 4);
    const double r = fuzz_double(&in), h = fuzz_double(&in);
    const double q = fuzz_double(&in), q2 = fuzz_double(&in);
    double u0 = fuzz_double(&in), u1 = fuzz_double(&in), v0 = fuzz_double(&in), v1 = fuzz_double(&in);
    /* read last, so that the inputs of before keep their meaning (cubic when the bytes run out) */
    const sph_kernel kern = (sph_kernel)fuzz_below(&in, 2);

    /* the kernel */
    const int valid_k = (dim == 2 || dim == 3) && h > 0.0 && r >= 0.0; /* false for NaN */
    const double w = sph_kernel_w_of(kern, dim, r, h), dw = sph_kernel_dwdr_of(kern, dim, r, h);
    if (!valid_k) {
        if (!isnan(w) || !isnan(dw)) fail("kernel of an invalid input is not NaN", dim, r, h, 0, w);
    } else {
        if (!(w >= 0.0)) fail("W < 0 or NaN", dim, r, h, 0, w);
        if (!(dw <= 0.0)) fail("dW/dr > 0 or NaN", dim, r, h, 0, dw);
        if (r >= 2.0 * h && (w != 0.0 || dw != 0.0)) fail("W outside the support", dim, r, h, 0, w);
    }

    /* the infinite wall */
    const int wdim = 2 + (dim & 1);
    const double wi = sph_wall_integral_of(kern, wdim, q), wi2 = sph_wall_integral_of(kern, wdim, q2);
    if (!(q >= 0.0)) {
        if (!isnan(wi)) fail("wall integral of q < 0 is not NaN", wdim, q, 0, 0, wi);
        return 0;
    }
    if (!(wi >= 0.0 && wi <= sph_wall_integral_of(kern, wdim, 0.0))) fail("wall integral out of range", wdim, q, 0, 0, wi);
    if (q2 >= q && !(wi2 <= wi * (1.0 + 1e-15))) fail("wall integral grows with distance", wdim, q, q2, 0, wi2);

    /* a segment of the 2D line */
    if (u0 > u1) {
        const double t = u0;
        u0 = u1;
        u1 = t;
    }
    const double full = sph_wall_integral_of(kern, 2, q);
    const double seg = sph_wall_integral_segment_of(kern, q, u0, u1);
    if (isnan(u0) || isnan(u1)) {
        if (!isnan(seg)) fail("segment with a NaN bound is not NaN", q, u0, u1, 0, seg);
        return 0;
    }
    if (!(seg >= 0.0 && seg <= full * (1.0 + 1e-13))) fail("segment outside [0, whole line]", q, u0, u1, 0, seg);
    /* split at a point inside: the halves add up (to rounding of the larger) */
    double m = 0.5 * u0 + 0.5 * u1;
    if (isfinite(v0) && v0 >= u0 && v0 <= u1) m = v0;
    m = m < u0 ? u0 : (m > u1 ? u1 : m); /* the midpoint of two denormals can round past them */
    if (isfinite(m)) {
        const double a = sph_wall_integral_segment_of(kern, q, u0, m), b = sph_wall_integral_segment_of(kern, q, m, u1);
        if (!(fabs(a + b - seg) <= 1e-13 * full + 1e-300)) fail("segment halves do not add up", q, u0, m, u1, a + b - seg);
    }

    /* a rectangle of the 3D plane (the cubic spline's only) */
    if (kern != SPH_KERNEL_CUBIC) return 0;
    if (v0 > v1) {
        const double t = v0;
        v0 = v1;
        v1 = t;
    }
    const double rect = sph_wall_integral_rect(q, u0, u1, v0, v1);
    if (isnan(v0) || isnan(v1)) {
        if (!isnan(rect)) fail("rectangle with a NaN bound is not NaN", q, u0, u1, v0, rect);
        return 0;
    }
    const double plane = sph_wall_integral(3, q);
    if (!(rect >= 0.0 && rect <= plane * (1.0 + 1e-12))) fail("rectangle outside [0, whole plane]", q, u0, u1, v0, rect);
    return 0;
}
