/* Tests of kernel.c: the cubic spline and Wendland C2 kernels and the wall
 * integrals of the non-discrete wall (Eqs. 11-12 of Petkovsek et al. 2010).
 *
 * The wall integrals are checked against reference quadratures written here
 * that integrate sph_kernel_w itself, in long double, with a Gauss-Legendre
 * rule computed here (not the library's tables), on panels split where the
 * distance to the particle is h or 2h (the kernel's kinks) and graded toward
 * the foot of the perpendicular. Nothing of kernel.c's closed forms is used.
 * Positions are in units of h as in sph.h: q = l/h, u, v along the wall. */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "internal.h" /* sph_kernel_moment */
#include "sph/sph.h"
#include "test.h"

#define PI_L 3.141592653589793238462643383279502884L
#define PI_D 3.14159265358979323846

/* ---------------------------------------------------------------- helpers */

/* 20-point Gauss-Legendre on [-1, 1], by Newton's iteration on P_20 */
#define NG 20
static long double gl_x[NG], gl_w[NG];

static void gl_init(void)
{
    static int done = 0;
    if (done) return;
    for (int i = 0; i < NG; i++) {
        long double x = cosl(PI_L * (i + 0.75L) / (NG + 0.5L)), dp = 1.0L;
        for (int it = 0; it < 100; it++) {
            long double p0 = 1.0L, p1 = x;
            for (int k = 2; k <= NG; k++) {
                long double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = NG * (x * p1 - p0) / (x * x - 1.0L);
            long double dx = p1 / dp;
            x -= dx;
            if (fabsl(dx) < 1e-19L) break;
        }
        gl_x[i] = x;
        gl_w[i] = 2.0L / ((1.0L - x * x) * dp * dp);
    }
    done = 1;
}

/* splitmix64: a fixed-seed generator, so that every run tests the same points */
static uint64_t rng_state = 0x5eed2010u;
static double rng_uniform(double lo, double hi)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    z ^= z >> 31;
    return lo + (hi - lo) * ((double)(z >> 11) / 9007199254740992.0);
}

static void sort_ld(long double *a, int n)
{
    for (int i = 1; i < n; i++) {
        long double c = a[i];
        int j = i - 1;
        while (j >= 0 && a[j] > c) { a[j + 1] = a[j]; j--; }
        a[j + 1] = c;
    }
}

/* relative error, with a floor only for an exact zero */
static double rel_err(double got, long double want)
{
    if (want == 0.0L) return got == 0.0 ? 0.0 : INFINITY;
    return (double)(fabsl((long double)got - want) / fabsl(want));
}

/* The integrand of the references: h^dim W(h r) at r = sqrt(Q2 + s^2)
 * (so that a line integral in units of h is WI * h in 2D, and a double one
 * in 3D). mode 0: sph_kernel_w itself. mode 1: the spline written out here in
 * long double with 2 - r = (d2 - s^2) / (2 + r), d2 = 4 - Q2 given exactly,
 * for q so close to 2 (2 - q < 1e-6) that even r in long double is not
 * accurate enough (the Wendland kernel likewise, (w/2)^4 (5 - 2w), w = 2 - r). */
typedef struct ref_ctx {
    int dim, mode;
    double h;
    sph_kernel kernel; /* cubic when left out */
} ref_ctx;

static long double ref_w(const ref_ctx *c, long double Q2, long double d2, long double s)
{
    long double r = sqrtl(Q2 + s * s);
    if (c->mode == 0) {
        /* W near 2h is ill-conditioned in r (relative: 3r/(2h - r)), so the
         * rounding of r to double is undone to first order with dW/dr */
        long double rh = r * c->h;
        double rd = (double)rh, hd = pow(c->h, c->dim);
        return (long double)hd * (sph_kernel_w_of(c->kernel, c->dim, rd, c->h) +
                                  (long double)sph_kernel_dwdr_of(c->kernel, c->dim, rd, c->h) * (rh - rd));
    }
    if (c->kernel == SPH_KERNEL_WENDLAND) {
        long double alpha = c->dim == 2 ? 7.0L / (4.0L * PI_L) : 21.0L / (16.0L * PI_L);
        long double w = (d2 - s * s) / (2.0L + r), w2 = 0.25L * w * w;
        return w > 0.0L ? alpha * w2 * w2 * (5.0L - 2.0L * w) : 0.0L;
    }
    long double sig = c->dim == 2 ? 10.0L / (7.0L * PI_L) : 1.0L / PI_L;
    if (r < 1.0L) return sig * (1.0L - 1.5L * r * r + 0.75L * r * r * r);
    long double w = (d2 - s * s) / (2.0L + r);
    return w > 0.0L ? sig * 0.25L * w * w * w : 0.0L;
}

/* int_a^b ref_w ds along a line at distance sqrt(Q2) (a <= b, infinite ends
 * allowed): clipped to the support, split at s = 0 and where r = 1, graded
 * toward s = 0 (panels ending at +-sqrt(Q2) 2^k: the integrand's branch
 * points are s = +-i sqrt(Q2)), no panel longer than 1/4, 20 points each. */
static long double ref_line(const ref_ctx *c, long double Q2, long double d2, double a, double b)
{
    if (!(d2 > 0.0L)) return 0.0L;
    long double s2 = sqrtl(d2), lo = a, hi = b;
    if (lo < -s2) lo = -s2;
    if (hi > s2) hi = s2;
    if (!(lo < hi)) return 0.0L;
    long double cut[128];
    int nc = 0;
    cut[nc++] = lo;
    cut[nc++] = hi;
    cut[nc++] = 0.0L;
    if (Q2 < 1.0L) {
        cut[nc++] = sqrtl(1.0L - Q2);
        cut[nc++] = -sqrtl(1.0L - Q2);
    }
    long double Q = sqrtl(Q2);
    if (Q > 0.0L)
        for (long double g = Q; g < 0.25L && nc < 124; g *= 2.0L) {
            cut[nc++] = g;
            cut[nc++] = -g;
        }
    sort_ld(cut, nc);
    long double sum = 0.0L;
    for (int i = 0; i + 1 < nc; i++) {
        long double p0 = cut[i] < lo ? lo : cut[i], p1 = cut[i + 1] > hi ? hi : cut[i + 1];
        if (!(p1 > p0)) continue;
        int m = (int)ceill((p1 - p0) / 0.25L);
        long double len = (p1 - p0) / m;
        for (int j = 0; j < m; j++) {
            long double a0 = p0 + j * len, mid = a0 + 0.5L * len, part = 0.0L;
            for (int k = 0; k < NG; k++) part += gl_w[k] * ref_w(c, Q2, d2, mid + 0.5L * len * gl_x[k]);
            sum += 0.5L * len * part;
        }
    }
    return sum;
}

/* ref_line for a wall at distance q itself */
static long double ref_line_q(const ref_ctx *c, double q, double a, double b)
{
    return ref_line(c, (long double)q * q, (2.0L - q) * (2.0L + q), a, b);
}

/* int over [lo, hi] of fn(u) after u = lo + (hi - lo)(3t^2 - 2t^3), which
 * turns end singularities (u_c - u)^(k + 1/2) into odd powers of t;
 * t in 4 equal parts (more for long panels), 20 points each. */
typedef long double (*ref_fn)(const void *ctx, long double u);
static long double ref_panel_smooth(ref_fn fn, const void *ctx, long double lo, long double hi)
{
    long double len = hi - lo, sum = 0.0L;
    int m = 4 + (int)(len / 0.25L);
    for (int j = 0; j < m; j++) {
        long double t0 = (long double)j / m, dt = 1.0L / m, part = 0.0L;
        for (int k = 0; k < NG; k++) {
            long double t = t0 + 0.5L * dt * (1.0L + gl_x[k]);
            long double u = lo + len * t * t * (3.0L - 2.0L * t);
            part += gl_w[k] * 6.0L * len * t * (1.0L - t) * fn(ctx, u);
        }
        sum += 0.5L * dt * part;
    }
    return sum;
}

/* int_a^b fn(u) du over a line u through the foot, for an integrand even in
 * u whose kinks are at the given |u| points (plus u = 0): split there and at
 * +-q 2^k (grading toward u = 0, where the branch points are u = +-iq),
 * smoothstep panels. */
static long double ref_outer(ref_fn fn, const void *ctx, double q, const long double *kinks, int nk,
                             long double umax, double a, double b)
{
    long double lo = a, hi = b;
    if (lo < -umax) lo = -umax;
    if (hi > umax) hi = umax;
    if (!(lo < hi)) return 0.0L;
    long double cut[160];
    int nc = 0;
    cut[nc++] = lo;
    cut[nc++] = hi;
    cut[nc++] = 0.0L;
    for (int i = 0; i < nk; i++) {
        cut[nc++] = kinks[i];
        cut[nc++] = -kinks[i];
    }
    if (q > 0.0)
        for (long double g = q; g < 0.25L && nc < 156; g *= 2.0L) {
            cut[nc++] = g;
            cut[nc++] = -g;
        }
    sort_ld(cut, nc);
    long double sum = 0.0L;
    for (int i = 0; i + 1 < nc; i++) {
        long double p0 = cut[i] < lo ? lo : cut[i], p1 = cut[i + 1] > hi ? hi : cut[i + 1];
        if (p1 > p0) sum += ref_panel_smooth(fn, ctx, p0, p1);
    }
    return sum;
}

/* Reference rectangle: int du int dv h^3 W, the inner integral by ref_line */
typedef struct rect_ctx {
    ref_ctx rc;
    double q, v0, v1;
} rect_ctx;

static long double rect_inner(const void *ctx, long double u)
{
    const rect_ctx *c = ctx;
    long double q = c->q;
    return ref_line(&c->rc, q * q + u * u, (2.0L - q) * (2.0L + q) - u * u, c->v0, c->v1);
}

/* for either kernel, mode as ref_w's */
static long double ref_rect_of(sph_kernel kernel, int mode, double q, double u0, double u1, double v0, double v1)
{
    rect_ctx c = {{3, mode, 1.0, kernel}, q, v0, v1};
    long double ql = q, kinks[6];
    int nk = 0;
    double vs[3] = {0.0, v0, v1};
    for (int r2 = 1; r2 <= 4; r2 += 3)
        for (int i = 0; i < 3; i++) {
            long double x = r2 - ql * ql - (long double)vs[i] * vs[i];
            if (x > 0.0L) kinks[nk++] = sqrtl(x);
        }
    return ref_outer(rect_inner, &c, q, kinks, nk, sqrtl((2.0L - ql) * (2.0L + ql)), u0, u1);
}

static long double ref_rect(double q, double u0, double u1, double v0, double v1)
{
    return ref_rect_of(SPH_KERNEL_CUBIC, 0, q, u0, u1, v0, v1);
}

/* the q values of the sweeps: a grid in [0, 2) and the delicate points */
static int sweep_q(double *qs)
{
    static const double special[] = {1e-300, 1e-12, 1e-8, 1e-4, 0.01, 0.7, 0.999999, 1.0,
                                     1.000001, 1.7, 1.99, 1.999, 1.9999};
    int n = 0;
    for (int i = 0; i < 200; i++) qs[n++] = i / 100.0;
    for (size_t i = 0; i < sizeof special / sizeof special[0]; i++) qs[n++] = special[i];
    return n;
}

/* ------------------------------------------------------------------ tests */

void test_kernel_normalisation(void)
{
    gl_init();
    const double hs[2] = {1.0, 1.2 * 0.001143};
    double worst = 0.0;
    for (int ih = 0; ih < 2; ih++) {
        double h = hs[ih];
        /* radial quadrature of 2 pi r W (2D) and 4 pi r^2 W (3D) on [0,h], [h,2h]:
         * the integrand is a polynomial on each, so 20 points are exact */
        long double i2 = 0.0L, i3 = 0.0L;
        for (int p = 0; p < 2; p++)
            for (int k = 0; k < NG; k++) {
                long double r = h * (p + 0.5L * (1.0L + gl_x[k])), wgt = 0.5L * h * gl_w[k];
                i2 += wgt * 2.0L * PI_L * r * sph_kernel_w(2, (double)r, h);
                i3 += wgt * 4.0L * PI_L * r * r * sph_kernel_w(3, (double)r, h);
            }
        CHECK(fabsl(i2 - 1.0L) < 1e-12L, "2D integral of W = %.17Lg (h = %g)", i2, h);
        CHECK(fabsl(i3 - 1.0L) < 1e-12L, "3D integral of W = %.17Lg (h = %g)", i3, h);
        if (fabsl(i2 - 1.0L) > worst) worst = (double)fabsl(i2 - 1.0L);
        if (fabsl(i3 - 1.0L) > worst) worst = (double)fabsl(i3 - 1.0L);

        CHECK_REL(sph_kernel_w(2, 0.0, h), 10.0 / (7.0 * PI_D * h * h), 1e-15, 0.0);
        CHECK_REL(sph_kernel_w(3, 0.0, h), 1.0 / (PI_D * h * h * h), 1e-15, 0.0);
        for (int dim = 2; dim <= 3; dim++) {
            CHECK(sph_kernel_w(dim, 2.0 * h, h) == 0.0, "W(2h) = %g", sph_kernel_w(dim, 2.0 * h, h));
            CHECK(sph_kernel_w(dim, 2.5 * h, h) == 0.0, "W beyond 2h");
            CHECK(sph_kernel_w(dim, INFINITY, h) == 0.0, "W(inf)");
            CHECK(sph_kernel_w(dim, 1.999 * h, h) > 0.0, "W > 0 inside the support");
            /* continuous at r = h: both branches give sigma / 4 */
            CHECK_REL(sph_kernel_w(dim, h * (1.0 - 1e-14), h), sph_kernel_w(dim, h * (1.0 + 1e-14), h),
                      1e-12, 0.0);
        }
    }
    MEASURED("kernel normalisation |integral - 1| <= %.2g (2D and 3D, h = 1 and 1.2 d0)", worst);

    CHECK(isnan(sph_kernel_w(1, 0.5, 1.0)), "dim 1");
    CHECK(isnan(sph_kernel_w(4, 0.5, 1.0)), "dim 4");
    CHECK(isnan(sph_kernel_w(2, 0.5, 0.0)), "h = 0");
    CHECK(isnan(sph_kernel_w(2, 0.5, -1.0)), "h < 0");
    CHECK(isnan(sph_kernel_w(3, 0.5, NAN)), "h NaN");
    CHECK(isnan(sph_kernel_w(2, -0.5, 1.0)), "r < 0");
    CHECK(isnan(sph_kernel_w(3, NAN, 1.0)), "r NaN");
}

void test_kernel_gradient(void)
{
    const double hs[2] = {1.0, 1.2 * 0.001143};
    double worst = 0.0;
    for (int dim = 2; dim <= 3; dim++)
        for (int ih = 0; ih < 2; ih++) {
            double h = hs[ih], scale = sph_kernel_w(dim, 0.0, h) / h, d = 1e-5 * h;
            int positive = 0;
            for (int i = 0; i < 1000; i++) {
                double r = 2.2 * h * (i + 0.5) / 1000.0;
                double g = sph_kernel_dwdr(dim, r, h);
                if (g > 0.0) positive++;
                if (r <= d) continue;
                double fd = (sph_kernel_w(dim, r + d, h) - sph_kernel_w(dim, r - d, h)) / (2.0 * d);
                double e = fabs(fd - g) / scale;
                if (e > worst) worst = e;
                CHECK(e < 1e-8, "dim %d h %g r/h %g: dW/dr %.17g, difference %.17g", dim, h, r / h,
                      g, fd);
            }
            CHECK(positive == 0, "dW/dr > 0 at %d points (dim %d)", positive, dim);
            /* continuous at h (both branches give -0.75 sigma/h) and at 2h (zero) */
            CHECK_REL(sph_kernel_dwdr(dim, h * (1.0 - 1e-12), h), -0.75 * scale, 1e-10, 0.0);
            CHECK_REL(sph_kernel_dwdr(dim, h * (1.0 + 1e-12), h), -0.75 * scale, 1e-10, 0.0);
            CHECK(fabs(sph_kernel_dwdr(dim, 2.0 * h * (1.0 - 1e-9), h)) < 1e-15 * scale,
                  "dW/dr at 2h-");
            CHECK(sph_kernel_dwdr(dim, 2.0 * h, h) == 0.0, "dW/dr at 2h");
            CHECK(sph_kernel_dwdr(dim, 3.0 * h, h) == 0.0, "dW/dr beyond 2h");
            CHECK(sph_kernel_dwdr(dim, 0.0, h) == 0.0, "dW/dr at 0");
        }
    MEASURED("dW/dr vs central difference (step 1e-5 h): worst %.2g of sigma/h", worst);
    CHECK(isnan(sph_kernel_dwdr(1, 0.5, 1.0)), "dim 1");
    CHECK(isnan(sph_kernel_dwdr(2, 0.5, 0.0)), "h = 0");
    CHECK(isnan(sph_kernel_dwdr(3, -1.0, 1.0)), "r < 0");
    CHECK(isnan(sph_kernel_dwdr(2, NAN, 1.0)), "r NaN");
}

/* integrand of the 2D-3D cross-check: 0.7 WI_2D(sqrt(q^2 + u^2)) */
static long double wi2_of_u(const void *ctx, long double u)
{
    double q = *(const double *)ctx;
    return 0.7L * sph_wall_integral(2, (double)sqrtl((long double)q * q + u * u));
}

void test_wall_integral_infinite_2d(void)
{
    gl_init();
    double qs[256];
    int nq = sweep_q(qs);
    const ref_ctx kern = {2, 0, 1.0, SPH_KERNEL_CUBIC};
    double worst = 0.0, worst_q = 0.0;
    for (int i = 0; i < nq; i++) {
        double q = qs[i];
        long double ref = ref_line_q(&kern, q, -INFINITY, INFINITY);
        double got = sph_wall_integral(2, q), e = rel_err(got, ref);
        if (e > worst) { worst = e; worst_q = q; }
        CHECK(e < 1e-10, "q %.17g: %.17g, reference %.17Lg, rel %.3g", q, got, ref, e);
    }
    MEASURED("2D infinite wall vs quadrature of sph_kernel_w: worst rel %.2g (q = %.9g, %d q)", worst,
             worst_q, nq);

    /* the same for h = 1.2 d0: WI * h = h^2 int W(h sqrt(q^2 + u^2)) du */
    const ref_ctx kern_h = {2, 0, 1.2 * 0.001143, SPH_KERNEL_CUBIC};
    const double qh[5] = {0.0, 0.4, 1.0, 1.3, 1.9};
    for (int i = 0; i < 5; i++) {
        double q = qh[i];
        long double ref = ref_line_q(&kern_h, q, -INFINITY, INFINITY);
        CHECK(rel_err(sph_wall_integral(2, q), ref) < 1e-12, "h = 1.2 d0, q %g", q);
    }

    /* q within 1e-6 .. 1e-12 of 2: reference with the long double spline */
    const ref_ctx careful = {2, 1, 1.0, SPH_KERNEL_CUBIC};
    double worst2 = 0.0;
    for (int k = 6; k <= 12; k++) {
        double q = 2.0 - pow(10.0, -k);
        long double ref = ref_line_q(&careful, q, -INFINITY, INFINITY);
        double e = rel_err(sph_wall_integral(2, q), ref);
        if (e > worst2) worst2 = e;
        CHECK(e < 1e-10, "q = 2 - 1e-%d: %.17g vs %.17Lg", k, sph_wall_integral(2, q), ref);
    }
    MEASURED("2D infinite wall at q = 2 - 1e-6 .. 2 - 1e-12: worst rel %.2g", worst2);

    /* the check values of docs/method.md: 15/(7 pi) at q = 0, 0 at q = 2 with zero
     * slope: WI(2 - d) -> (10/(7 pi)) (16/35) d^3.5, so WI(2 - d)/d ~ d^2.5 */
    CHECK_REL(sph_wall_integral(2, 0.0), 15.0 / (7.0 * PI_D), 1e-14, 0.0);
    CHECK(sph_wall_integral(2, 2.0) == 0.0, "q = 2");
    CHECK(sph_wall_integral(2, 3.0) == 0.0, "q = 3");
    CHECK(sph_wall_integral(2, INFINITY) == 0.0, "q = inf");
    for (int k = 2; k <= 5; k++) {
        double d = pow(10.0, -k), wi = sph_wall_integral(2, 2.0 - d);
        double lead = 10.0 / (7.0 * PI_D) * 16.0 / 35.0 * pow(d, 3.5);
        CHECK(wi / d < 0.3 * pow(d, 2.5), "slope at 2 - %g: WI/d = %g", d, wi / d);
        CHECK(fabs(wi / lead - 1.0) < 2.0 * d, "WI(2 - %g) = %.17g, leading term %.17g", d, wi, lead);
    }

    /* cross-check against the paper's 3D formula: the plane is a stack of
     * lines, so Eq. 12 = (7/10) int WI_2D(sqrt(q^2 + u^2)) du (sigma_3 /
     * sigma_2 = 7/10). The integrand has kinks where sqrt(q^2 + u^2) = 1, 2. */
    double worst3 = 0.0;
    for (int i = 0; i <= 38; i++) {
        double q = i / 20.0;
        long double ql = q, kinks[1];
        int nk = 0;
        if (q < 1.0) kinks[nk++] = sqrtl(1.0L - ql * ql);
        long double umax = sqrtl((2.0L - ql) * (2.0L + ql));
        long double stack = ref_outer(wi2_of_u, &q, q, kinks, nk, umax, -INFINITY, INFINITY);
        double e = rel_err(sph_wall_integral(3, q), stack);
        if (e > worst3) worst3 = e;
        CHECK(e < 1e-10, "q %g: Eq. 12 %.17g, stacked 2D lines %.17Lg", q, sph_wall_integral(3, q),
              stack);
    }
    MEASURED("Eq. 12 vs the 2D wall integral stacked over the plane: worst rel %.2g", worst3);

    CHECK(isnan(sph_wall_integral(2, -1e-300)), "q < 0");
    CHECK(isnan(sph_wall_integral(2, NAN)), "q NaN");
    CHECK(isnan(sph_wall_integral(1, 0.5)), "dim 1");
    CHECK(isnan(sph_wall_integral(4, 0.5)), "dim 4");
}

/* integrand of the 3D reference: 2 pi rho W(sqrt(q^2 + rho^2)) */
typedef struct radial_ctx {
    ref_ctx rc;
    double q;
} radial_ctx;
static long double radial(const void *ctx, long double rho)
{
    const radial_ctx *c = ctx;
    long double q = c->q;
    return 2.0L * PI_L * fabsl(rho) * ref_w(&c->rc, q * q, (2.0L - q) * (2.0L + q), rho);
}

/* Eq. 12 as printed */
static double eq12(double q)
{
    if (q < 1.0) return 0.7 - q * q * (1.0 - 0.75 * q * q + 0.3 * q * q * q);
    if (q < 2.0) return 0.8 - q * q * (2.0 - 2.0 * q + 0.75 * q * q - 0.1 * q * q * q);
    return 0.0;
}

void test_wall_integral_infinite_3d(void)
{
    gl_init();
    double qs[256];
    int nq = sweep_q(qs);
    double worst = 0.0, worst_q = 0.0, worst_eq = 0.0;
    const double hs[2] = {1.0, 1.2 * 0.001143};
    for (int ih = 0; ih < 2; ih++)
        for (int i = 0; i < nq; i++) {
            double q = qs[i];
            if (ih == 1 && i % 10) continue;
            /* the plane in polar coordinates about the foot, radius rho */
            radial_ctx c = {{3, 0, hs[ih], SPH_KERNEL_CUBIC}, q};
            long double ql = q, kinks[1];
            int nk = 0;
            if (q < 1.0) kinks[nk++] = sqrtl(1.0L - ql * ql);
            long double umax = sqrtl((2.0L - ql) * (2.0L + ql));
            long double ref = 0.5L * ref_outer(radial, &c, q, kinks, nk, umax, -INFINITY, INFINITY);
            double got = sph_wall_integral(3, q), e = rel_err(got, ref);
            if (e > worst) { worst = e; worst_q = q; }
            CHECK(e < 1e-10, "h %g q %.17g: %.17g, reference %.17Lg, rel %.3g", hs[ih], q, got, ref, e);
            /* the printed Eq. 12 agrees to rounding (absolutely: it cancels near 2) */
            double de = fabs(got - eq12(q));
            if (de > worst_eq) worst_eq = de;
            CHECK(de < 1e-14, "q %.17g: %.17g vs printed Eq. 12 %.17g", q, got, eq12(q));
        }
    MEASURED("3D infinite wall vs quadrature of sph_kernel_w: worst rel %.2g (q = %.9g)", worst,
             worst_q);
    MEASURED("3D infinite wall vs Eq. 12 as printed: worst abs %.2g", worst_eq);

    /* Eq. 12 values, and its two branches meeting at q = 1 */
    CHECK_REL(sph_wall_integral(3, 0.0), 0.7, 1e-15, 0.0);
    CHECK_REL(sph_wall_integral(3, 0.5), 0.4875, 1e-15, 0.0);
    CHECK_REL(sph_wall_integral(3, 1.0), 0.15, 1e-15, 0.0);
    CHECK_REL(sph_wall_integral(3, nextafter(1.0, 0.0)), 0.15, 1e-14, 0.0);
    CHECK_REL(sph_wall_integral(3, 1.5), 0.0125, 1e-14, 0.0);
    /* near 2 it is (2-q)^4 (2q+1)/20 to full relative accuracy */
    CHECK_REL(sph_wall_integral(3, 2.0 - 1e-6), 1e-24 * (5.0 - 2e-6) / 20.0, 1e-9, 0.0);
    CHECK(sph_wall_integral(3, 2.0) == 0.0, "q = 2");
    CHECK(sph_wall_integral(3, 7.0) == 0.0, "q = 7");
    CHECK(isnan(sph_wall_integral(3, -0.1)), "q < 0");
    CHECK(isnan(sph_wall_integral(3, NAN)), "q NaN");
}

/* one segment compared against the reference; returns the relative error */
static double check_segment(double q, double u0, double u1, int mode)
{
    const ref_ctx c = {2, mode, 1.0, SPH_KERNEL_CUBIC};
    long double ref = ref_line_q(&c, q, u0, u1);
    double got = sph_wall_integral_segment(q, u0, u1), e = rel_err(got, ref);
    CHECK(e < 1e-10, "q %.17g [%.17g, %.17g]: %.17g, reference %.17Lg, rel %.3g", q, u0, u1, got,
          ref, e);
    return e;
}

void test_wall_integral_segment_2d(void)
{
    gl_init();
    rng_state = 0x5e6e2010u;
    double qs[64];
    static const double fixed[] = {0.0,  1e-300, 1e-8, 1e-4,     0.01, 0.3, 0.5,   0.7,   0.9,
                                   0.999999, 1.0, 1.000001, 1.2, 1.5, 1.7, 1.9, 1.999, 1.9999};
    int nq = 0;
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++) qs[nq++] = fixed[i];
    for (int i = 0; i < 20; i++) qs[nq++] = rng_uniform(0.0, 2.0);

    double worst = 0.0, worst_add = 0.0;
    int count = 0;
    for (int i = 0; i < nq; i++) {
        double q = qs[i];
        double s1 = q < 1.0 ? sqrt(1.0 - q * q) : 0.0, s2 = sqrt((2.0 - q) * (2.0 + q));
        /* segments of every kind: inside the inner disc, across the foot,
         * starting or ending inside the support, on one side, infinite */
        double segs[][2] = {{0.0, s1},           {-s1, s1},         {0.3 * s1, 0.6 * s1},
                            {0.5 * s1, 0.9 * s2}, {-0.9 * s2, -0.2}, {s1, s2},
                            {0.99 * s2, INFINITY}, {-INFINITY, -0.3}, {0.2, INFINITY},
                            {-INFINITY, 0.0},   {-INFINITY, INFINITY}, {-0.1, 0.25}};
        for (size_t k = 0; k < sizeof segs / sizeof segs[0]; k++) {
            if (!(segs[k][0] < segs[k][1])) continue;
            double e = check_segment(q, segs[k][0], segs[k][1], 0);
            if (e > worst) worst = e;
            count++;
        }
        for (int k = 0; k < 30; k++) {
            double a = rng_uniform(-2.6, 2.6), b = rng_uniform(-2.6, 2.6), c = rng_uniform(-2.6, 2.6);
            if (a > b) { double t = a; a = b; b = t; }
            if (b > c) { double t = b; b = c; c = t; }
            if (a > b) { double t = a; a = b; b = t; }
            double e = check_segment(q, a, c, 0);
            if (e > worst) worst = e;
            count++;
            /* pieces add up */
            double ab = sph_wall_integral_segment(q, a, b), bc = sph_wall_integral_segment(q, b, c);
            double ac = sph_wall_integral_segment(q, a, c);
            double ea = ac == 0.0 ? fabs(ab + bc) : fabs(ab + bc - ac) / ac;
            if (ea > worst_add) worst_add = ea;
            CHECK(ea < 1e-12, "q %g: [%g,%g] + [%g,%g] = %.17g, [%g,%g] = %.17g", q, a, b, b, c,
                  ab + bc, a, c, ac);
            /* mirror symmetry, to the bit */
            CHECK(sph_wall_integral_segment(q, -c, -a) == ac, "q %g: [%g,%g] mirrored", q, a, c);
        }
        /* the whole line is the infinite wall */
        CHECK_REL(sph_wall_integral_segment(q, -INFINITY, INFINITY), sph_wall_integral(2, q), 1e-15,
                  0.0);
        CHECK(sph_wall_integral_segment(q, 0.7, 0.7) == 0.0, "empty segment");
        CHECK(sph_wall_integral_segment(q, s2 * (1.0 + 1e-15), INFINITY) == 0.0, "beyond the support");
        CHECK(sph_wall_integral_segment(q, -INFINITY, -INFINITY) == 0.0, "at -inf");
    }
    MEASURED("2D segments vs quadrature of sph_kernel_w: worst rel %.2g over %d segments", worst,
             count);
    MEASURED("2D segments: [a,b] + [b,c] vs [a,c]: worst rel %.2g", worst_add);

    /* q within 1e-6 .. 1e-10 of 2, against the long double spline */
    double worst2 = 0.0;
    for (int k = 6; k <= 10; k += 2) {
        double q = 2.0 - pow(10.0, -k), s2 = sqrt((2.0 - q) * (2.0 + q));
        double segs[][2] = {
            {-INFINITY, INFINITY}, {-0.5 * s2, 0.3 * s2}, {0.2 * s2, 0.9 * s2}, {0.0, 1.0}};
        for (int j = 0; j < 4; j++) {
            double e = check_segment(q, segs[j][0], segs[j][1], 1);
            if (e > worst2) worst2 = e;
        }
    }
    MEASURED("2D segments at q = 2 - 1e-6 .. 2 - 1e-10: worst rel %.2g", worst2);

    CHECK(sph_wall_integral_segment(2.0, -1.0, 1.0) == 0.0, "q = 2");
    CHECK(sph_wall_integral_segment(INFINITY, -1.0, 1.0) == 0.0, "q = inf");
    CHECK(isnan(sph_wall_integral_segment(-0.5, -1.0, 1.0)), "q < 0");
    CHECK(isnan(sph_wall_integral_segment(0.5, 1.0, -1.0)), "u0 > u1");
    CHECK(isnan(sph_wall_integral_segment(NAN, -1.0, 1.0)), "q NaN");
    CHECK(isnan(sph_wall_integral_segment(0.5, NAN, 1.0)), "u0 NaN");
    CHECK(isnan(sph_wall_integral_segment(0.5, -1.0, NAN)), "u1 NaN");
}

void test_wall_integral_rect_3d(void)
{
    gl_init();
    rng_state = 0x3ec72010u;
    static const double fixed[] = {0.0, 1e-6, 0.01, 0.3, 0.7, 0.99, 1.0, 1.01, 1.5, 1.9, 1.999};
    double qs[32];
    int nq = 0;
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++) qs[nq++] = fixed[i];
    for (int i = 0; i < 6; i++) qs[nq++] = rng_uniform(0.0, 2.0);

    double worst = 0.0, worst_rel = 0.0, worst_swap = 0.0;
    int count = 0;
    for (int i = 0; i < nq; i++) {
        double q = qs[i];
        double rects[7][4] = {{-INFINITY, INFINITY, -0.4, 0.9}, {0.0, INFINITY, 0.0, INFINITY},
                              {-0.3, 0.5, -1.1, 0.2},           {0.4, 1.3, 0.2, INFINITY},
                              {0, 0, 0, 0},                     {0, 0, 0, 0}, {0, 0, 0, 0}};
        for (int k = 4; k < 7; k++) {
            double a = rng_uniform(-2.6, 2.6), b = rng_uniform(-2.6, 2.6);
            double c = rng_uniform(-2.6, 2.6), d = rng_uniform(-2.6, 2.6);
            rects[k][0] = fmin(a, b); rects[k][1] = fmax(a, b);
            rects[k][2] = fmin(c, d); rects[k][3] = fmax(c, d);
        }
        for (int k = 0; k < 7; k++) {
            double *r = rects[k];
            long double ref = ref_rect(q, r[0], r[1], r[2], r[3]);
            double got = sph_wall_integral_rect(q, r[0], r[1], r[2], r[3]), e = rel_err(got, ref);
            if (e > worst) worst = e;
            count++;
            CHECK(e < 1e-10, "q %.17g [%g,%g]x[%g,%g]: %.17g, reference %.17Lg, rel %.3g", q, r[0],
                  r[1], r[2], r[3], got, ref, e);
            /* u <-> v is the same rectangle turned over */
            double sw = sph_wall_integral_rect(q, r[2], r[3], r[0], r[1]);
            double es = got == 0.0 ? fabs(sw) : fabs(sw - got) / got;
            if (es > worst_swap) worst_swap = es;
            CHECK(es < 1e-12, "q %g: u <-> v %.17g vs %.17g", q, sw, got);
            /* mirror in u, to the bit */
            CHECK(sph_wall_integral_rect(q, -r[1], -r[0], r[2], r[3]) == got, "mirror u");
            /* pieces add up (split at a point inside, in u and in v) */
            if (isfinite(r[0]) && isfinite(r[1]) && isfinite(r[2]) && isfinite(r[3]) && got > 0.0) {
                double um = 0.5 * (r[0] + r[1]), vm = 0.3 * r[2] + 0.7 * r[3];
                double su = sph_wall_integral_rect(q, r[0], um, r[2], r[3]) +
                            sph_wall_integral_rect(q, um, r[1], r[2], r[3]);
                double sv = sph_wall_integral_rect(q, r[0], r[1], r[2], vm) +
                            sph_wall_integral_rect(q, r[0], r[1], vm, r[3]);
                CHECK(fabs(su - got) < 1e-12 * got && fabs(sv - got) < 1e-12 * got,
                      "q %g: pieces %.17g, %.17g vs %.17g", q, su, sv, got);
            }
        }
    }
    MEASURED("3D rectangles vs quadrature of sph_kernel_w: worst rel %.2g over %d rectangles", worst,
             count);
    MEASURED("3D rectangles: u <-> v worst rel %.2g", worst_swap);

    /* the whole plane is Eq. 12, a quadrant a quarter of it, a half plane half */
    double qs2[256];
    int nq2 = sweep_q(qs2);
    for (int i = 0; i < nq2; i += 3) {
        double q = qs2[i], wi = sph_wall_integral(3, q);
        double all = sph_wall_integral_rect(q, -INFINITY, INFINITY, -INFINITY, INFINITY);
        double e = rel_err(all, wi);
        if (e > worst_rel) worst_rel = e;
        CHECK(e < 1e-12, "q %.17g: plane %.17g, Eq. 12 %.17g", q, all, wi);
        CHECK_REL(sph_wall_integral_rect(q, 0.0, INFINITY, 0.0, INFINITY), 0.25 * wi, 1e-12, 1e-300);
        CHECK_REL(sph_wall_integral_rect(q, -INFINITY, INFINITY, -INFINITY, 0.0), 0.5 * wi, 1e-12,
                  1e-300);
    }
    MEASURED("3D whole plane vs Eq. 12: worst rel %.2g", worst_rel);

    CHECK(sph_wall_integral_rect(2.0, -1.0, 1.0, -1.0, 1.0) == 0.0, "q = 2");
    CHECK(sph_wall_integral_rect(0.5, 2.0, 3.0, -1.0, 1.0) == 0.0, "outside the support");
    CHECK(sph_wall_integral_rect(0.5, 0.3, 0.3, -1.0, 1.0) == 0.0, "empty");
    CHECK(isnan(sph_wall_integral_rect(-0.5, -1.0, 1.0, -1.0, 1.0)), "q < 0");
    CHECK(isnan(sph_wall_integral_rect(0.5, 1.0, -1.0, -1.0, 1.0)), "u0 > u1");
    CHECK(isnan(sph_wall_integral_rect(0.5, -1.0, 1.0, 1.0, -1.0)), "v0 > v1");
    CHECK(isnan(sph_wall_integral_rect(NAN, -1.0, 1.0, -1.0, 1.0)), "q NaN");
    CHECK(isnan(sph_wall_integral_rect(0.5, -1.0, 1.0, NAN, 1.0)), "v0 NaN");
}

/* ------------------------------------------------------- Wendland C2 kernel */

/* Wendland C2 written out here in long double: f_w(q) = (1 - q/2)^4 (2q + 1) */
static long double wendland_ld(int dim, long double r, long double h)
{
    long double q = r / h;
    if (!(q < 2.0L)) return 0.0L;
    long double a = dim == 2 ? 7.0L / (4.0L * PI_L * h * h) : 21.0L / (16.0L * PI_L * h * h * h);
    long double t = 1.0L - 0.5L * q;
    return a * t * t * t * t * (2.0L * q + 1.0L);
}

void test_wendland_kernel(void)
{
    gl_init();
    const sph_kernel wk = SPH_KERNEL_WENDLAND;
    const double hs[2] = {1.0, 1.2 * 0.001143};
    double worst = 0.0, worst_fd = 0.0, worst_ld = 0.0;
    for (int ih = 0; ih < 2; ih++) {
        const double h = hs[ih];
        /* 2 pi r W and 4 pi r^2 W are polynomials of degree 6 and 7 on [0, 2h]:
         * 20 points on two panels are exact */
        long double i2 = 0.0L, i3 = 0.0L;
        for (int p = 0; p < 2; p++)
            for (int k = 0; k < NG; k++) {
                long double r = h * (p + 0.5L * (1.0L + gl_x[k])), wgt = 0.5L * h * gl_w[k];
                i2 += wgt * 2.0L * PI_L * r * sph_kernel_w_of(wk, 2, (double)r, h);
                i3 += wgt * 4.0L * PI_L * r * r * sph_kernel_w_of(wk, 3, (double)r, h);
            }
        /* measured: 2.2e-16 */
        CHECK(fabsl(i2 - 1.0L) < 1e-13L, "2D integral of W = %.17Lg (h = %g)", i2, h);
        CHECK(fabsl(i3 - 1.0L) < 1e-13L, "3D integral of W = %.17Lg (h = %g)", i3, h);
        worst = fmax(worst, (double)fmaxl(fabsl(i2 - 1.0L), fabsl(i3 - 1.0L)));
        CHECK_REL(sph_kernel_w_of(wk, 2, 0.0, h), 7.0 / (4.0 * PI_D * h * h), 1e-15, 0.0);
        CHECK_REL(sph_kernel_w_of(wk, 3, 0.0, h), 21.0 / (16.0 * PI_D * h * h * h), 1e-15, 0.0);
        for (int dim = 2; dim <= 3; dim++) {
            const double scale = sph_kernel_w_of(wk, dim, 0.0, h) / h, d = 1e-5 * h;
            CHECK(sph_kernel_w_of(wk, dim, 2.0 * h, h) == 0.0, "W(2h)");
            /* the polynomial is positive again beyond 2h: it must not leak out */
            CHECK(sph_kernel_w_of(wk, dim, 2.5 * h, h) == 0.0, "W beyond 2h");
            CHECK(sph_kernel_dwdr_of(wk, dim, 2.5 * h, h) == 0.0, "dW/dr beyond 2h");
            CHECK(sph_kernel_w_of(wk, dim, INFINITY, h) == 0.0, "W(inf)");
            CHECK(sph_kernel_dwdr_of(wk, dim, 0.0, h) == 0.0, "dW/dr at 0");
            int positive = 0;
            for (int i = 0; i < 1000; i++) {
                const double r = 2.2 * h * (i + 0.5) / 1000.0;
                const double g = sph_kernel_dwdr_of(wk, dim, r, h);
                if (g > 0.0) positive++;
                /* against the peak: near 2h, W is ill-conditioned in r (the rounding of q = r/h) */
                const long double want = wendland_ld(dim, r, h);
                worst_ld = fmax(worst_ld, (double)(fabsl(sph_kernel_w_of(wk, dim, r, h) - want) / wendland_ld(dim, 0.0L, h)));
                if (r <= d) continue;
                const double fd = (sph_kernel_w_of(wk, dim, r + d, h) - sph_kernel_w_of(wk, dim, r - d, h)) / (2.0 * d);
                const double e = fabs(fd - g) / scale;
                worst_fd = fmax(worst_fd, e);
                /* measured: 1.2e-10 of alpha/h (the difference's own error, d^2 f''') */
                CHECK(e < 1e-8, "dim %d h %g r/h %g: dW/dr %.17g, difference %.17g", dim, h, r / h, g, fd);
            }
            CHECK(positive == 0, "dW/dr > 0 at %d points (dim %d)", positive, dim);
            /* the slope's peak: f_w' = -5q(1 - q/2)^3 is least at q = 2/3: -5 (2/3) (2/3)^3 */
            CHECK_REL(sph_kernel_dwdr_of(wk, dim, 2.0 / 3.0 * h, h), -5.0 * pow(2.0 / 3.0, 4.0) * scale, 1e-14, 0.0);
        }
    }
    MEASURED("Wendland normalisation |integral - 1| <= %.2g (2D and 3D, h = 1 and 1.2 d0)", worst);
    MEASURED("Wendland dW/dr vs central difference (step 1e-5 h): worst %.2g of alpha/h", worst_fd);
    MEASURED("Wendland W vs the long double form: worst %.2g of W(0)", worst_ld);
    /* measured: 2.2e-16 */
    CHECK(worst_ld < 1e-14, "W vs the long double form: %.3g of W(0)", worst_ld);

    /* the mass within q h per radian (the non-discrete wall's initial gamma) */
    double worst_m = 0.0;
    for (int i = 0; i <= 200; i++) {
        const double q = i / 100.0;
        long double ref = 0.0L; /* int_0^q f_w(p) p dp, exact by 20 points (degree 6) */
        for (int k = 0; k < NG; k++) {
            long double p = 0.5L * q * (1.0L + gl_x[k]);
            ref += 0.5L * q * gl_w[k] * p * wendland_ld(2, p, 1.0L) / (7.0L / (4.0L * PI_L));
        }
        const double got = sph_kernel_moment(wk, q);
        const double e = q == 0.0 ? fabs(got) : rel_err(got, ref);
        worst_m = fmax(worst_m, e);
        /* measured: 2.4e-16 */
        CHECK(e < 1e-14, "Wendland moment at q %g: %.17g vs %.17Lg", q, got, ref);
    }
    MEASURED("Wendland kernel moment vs quadrature: worst rel %.2g", worst_m);
    CHECK_REL(2.0 * PI_D * 7.0 / (4.0 * PI_D) * sph_kernel_moment(wk, 2.0), 1.0, 1e-15, 0.0);

    CHECK(isnan(sph_kernel_w_of((sph_kernel)2, 2, 0.5, 1.0)), "unknown kernel");
    CHECK(isnan(sph_kernel_dwdr_of((sph_kernel)-1, 2, 0.5, 1.0)), "unknown kernel");
    CHECK(isnan(sph_kernel_w_of(wk, 4, 0.5, 1.0)), "dim 4");
    CHECK(isnan(sph_kernel_w_of(wk, 2, 0.5, 0.0)), "h = 0");
    CHECK(isnan(sph_kernel_dwdr_of(wk, 2, NAN, 1.0)), "r NaN");
    /* the cubic's entry points are the cubic's */
    CHECK(sph_kernel_w_of(SPH_KERNEL_CUBIC, 2, 0.7, 1.1) == sph_kernel_w(2, 0.7, 1.1), "cubic");
    CHECK(strcmp(sph_kernel_name(SPH_KERNEL_WENDLAND), "wendland") == 0 && sph_kernel_name(2) == NULL &&
              sph_kernel_doc(SPH_KERNEL_CUBIC) != NULL && sph_kernel_doc(-1) == NULL,
          "names");
}

/* The bound against the long-double reference: 1e-12 where long double
 * carries its extra digits at run time; valgrind computes long double in
 * double, and the reference itself is then good to about 1e-10 near q = 2
 * (measured: 1.3e-10 at q = 1.9999, segments), so the bound there is 1e-9. */
static double reference_bound(void)
{
    volatile long double one = 1.0L, tiny = LDBL_EPSILON;
    return one + tiny != one && LDBL_MANT_DIG > DBL_MANT_DIG ? 1e-12 : 1e-9;
}

/* one Wendland segment against the reference; returns the relative error */
static double check_wendland_segment(double q, double u0, double u1, int mode)
{
    const ref_ctx c = {2, mode, 1.0, SPH_KERNEL_WENDLAND};
    long double ref = ref_line_q(&c, q, u0, u1);
    double got = sph_wall_integral_segment_of(SPH_KERNEL_WENDLAND, q, u0, u1), e = rel_err(got, ref);
    CHECK(e < reference_bound(), "q %.17g [%.17g, %.17g]: %.17g, reference %.17Lg, rel %.3g", q, u0, u1, got, ref, e);
    return e;
}

/* The Wendland wall integrals against quadrature of sph_kernel_w_of itself:
 * the infinite line and plane, segments of every kind, q -> 0 and q -> 2. */
void test_wendland_wall_integrals(void)
{
    gl_init();
    const sph_kernel wk = SPH_KERNEL_WENDLAND;
    double qs[256];
    int nq = sweep_q(qs);
    const ref_ctx kern = {2, 0, 1.0, SPH_KERNEL_WENDLAND};
    double worst = 0.0, worst_q = 0.0;
    for (int i = 0; i < nq; i++) {
        const double q = qs[i];
        long double ref = ref_line_q(&kern, q, -INFINITY, INFINITY);
        double got = sph_wall_integral_of(wk, 2, q), e = rel_err(got, ref);
        if (e > worst) { worst = e; worst_q = q; }
        CHECK(e < reference_bound(), "q %.17g: %.17g, reference %.17Lg, rel %.3g", q, got, ref, e);
    }
    MEASURED("Wendland 2D infinite wall vs quadrature of sph_kernel_w_of: worst rel %.2g (q = %.9g, %d q)", worst,
             worst_q, nq);
    /* q = 0: 2 alpha h int_0^2 f_w = 2 (7 / 4 pi) (2/3) = 7 / (3 pi) */
    CHECK_REL(sph_wall_integral_of(wk, 2, 0.0), 7.0 / (3.0 * PI_D), 1e-14, 0.0);
    CHECK(sph_wall_integral_of(wk, 2, 2.0) == 0.0 && sph_wall_integral_of(wk, 2, 5.0) == 0.0, "q >= 2");

    /* q within 1e-4 .. 1e-12 of 2: the value goes like (7/4pi)(32/63) d^4.5 */
    const ref_ctx careful = {2, 1, 1.0, SPH_KERNEL_WENDLAND};
    double worst2 = 0.0;
    for (int k = 4; k <= 12; k++) {
        const double q = 2.0 - pow(10.0, -k), d = 2.0 - q; /* d exact */
        long double ref = ref_line_q(&careful, q, -INFINITY, INFINITY);
        const double got = sph_wall_integral_of(wk, 2, q), e = rel_err(got, ref);
        worst2 = fmax(worst2, e);
        CHECK(e < reference_bound(), "q = 2 - 1e-%d: %.17g vs %.17Lg", k, got, ref);
        const double lead = 7.0 / (4.0 * PI_D) * 32.0 / 63.0 * pow(d, 4.5);
        MEASURED("WI(2 - %g) / leading term - 1 = %.3g", d, got / lead - 1.0);
        /* measured: -0.58 d, the next order */
        CHECK(fabs(got / lead - 1.0) < d, "WI(2 - %g) = %.17g, leading term %.17g", d, got, lead);
    }
    MEASURED("Wendland 2D infinite wall at q = 2 - 1e-4 .. 2 - 1e-12: worst rel %.2g", worst2);

    /* segments */
    rng_state = 0x3e4d2010u;
    static const double fixed[] = {0.0,      1e-300, 1e-8, 1e-4,     0.01, 0.3, 0.5,   0.7,   0.9,  0.999999,
                                   1.0,      1.000001, 1.2, 1.5,     1.7,  1.9, 1.999, 1.9999};
    double qq[64];
    int n = 0;
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++) qq[n++] = fixed[i];
    for (int i = 0; i < 20; i++) qq[n++] = rng_uniform(0.0, 2.0);
    double worst_s = 0.0, worst_add = 0.0;
    int count = 0;
    for (int i = 0; i < n; i++) {
        const double q = qq[i];
        const double s1 = q < 1.0 ? sqrt(1.0 - q * q) : 0.0, s2 = sqrt((2.0 - q) * (2.0 + q));
        double segs[][2] = {{0.0, s1},           {-s1, s1},         {0.3 * s1, 0.6 * s1},
                            {0.5 * s1, 0.9 * s2}, {-0.9 * s2, -0.2}, {s1, s2},
                            {0.99 * s2, INFINITY}, {-INFINITY, -0.3}, {0.2, INFINITY},
                            {-INFINITY, 0.0},   {-INFINITY, INFINITY}, {-0.1, 0.25}};
        for (size_t k = 0; k < sizeof segs / sizeof segs[0]; k++) {
            if (!(segs[k][0] < segs[k][1])) continue;
            worst_s = fmax(worst_s, check_wendland_segment(q, segs[k][0], segs[k][1], 0));
            count++;
        }
        for (int k = 0; k < 30; k++) {
            double a = rng_uniform(-2.6, 2.6), b = rng_uniform(-2.6, 2.6), c = rng_uniform(-2.6, 2.6);
            if (a > b) { double t = a; a = b; b = t; }
            if (b > c) { double t = b; b = c; c = t; }
            if (a > b) { double t = a; a = b; b = t; }
            worst_s = fmax(worst_s, check_wendland_segment(q, a, c, 0));
            count++;
            const double ab = sph_wall_integral_segment_of(wk, q, a, b), bc = sph_wall_integral_segment_of(wk, q, b, c);
            const double ac = sph_wall_integral_segment_of(wk, q, a, c);
            const double ea = ac == 0.0 ? fabs(ab + bc) : fabs(ab + bc - ac) / ac;
            worst_add = fmax(worst_add, ea);
            CHECK(ea < 1e-12, "q %g: [%g,%g] + [%g,%g] = %.17g, [%g,%g] = %.17g", q, a, b, b, c, ab + bc, a, c, ac);
            CHECK(sph_wall_integral_segment_of(wk, q, -c, -a) == ac, "q %g: [%g,%g] mirrored", q, a, c);
        }
        CHECK_REL(sph_wall_integral_segment_of(wk, q, -INFINITY, INFINITY), sph_wall_integral_of(wk, 2, q), 1e-15, 0.0);
        CHECK(sph_wall_integral_segment_of(wk, q, s2 * (1.0 + 1e-15), INFINITY) == 0.0, "beyond the support");
    }
    for (int k = 6; k <= 10; k += 2) {
        const double q = 2.0 - pow(10.0, -k), s2 = sqrt((2.0 - q) * (2.0 + q));
        double segs[][2] = {{-INFINITY, INFINITY}, {-0.5 * s2, 0.3 * s2}, {0.2 * s2, 0.9 * s2}, {0.0, 1.0}};
        for (int j = 0; j < 4; j++) worst_s = fmax(worst_s, check_wendland_segment(q, segs[j][0], segs[j][1], 1));
    }
    MEASURED("Wendland 2D segments vs quadrature: worst rel %.2g over %d segments", worst_s, count);
    MEASURED("Wendland 2D segments: [a,b] + [b,c] vs [a,c]: worst rel %.2g", worst_add);

    /* the plane (3D), in polar coordinates about the foot */
    double worst3 = 0.0;
    for (int i = 0; i < nq; i++) {
        const double q = qs[i];
        radial_ctx c = {{3, 0, 1.0, SPH_KERNEL_WENDLAND}, q};
        long double ql = q, kinks[1];
        int nk = 0;
        if (q < 1.0) kinks[nk++] = sqrtl(1.0L - ql * ql);
        long double umax = sqrtl((2.0L - ql) * (2.0L + ql));
        long double ref = 0.5L * ref_outer(radial, &c, q, kinks, nk, umax, -INFINITY, INFINITY);
        const double got = sph_wall_integral_of(wk, 3, q), e = rel_err(got, ref);
        worst3 = fmax(worst3, e);
        CHECK(e < 1e-12, "3D q %.17g: %.17g, reference %.17Lg", q, got, ref);
    }
    MEASURED("Wendland 3D infinite wall vs quadrature: worst rel %.2g", worst3);
    CHECK_REL(sph_wall_integral_of(wk, 3, 0.0), 0.75, 1e-15, 0.0); /* (21/8)(2/7) */

    /* the cubic's entry points keep meaning the cubic's */
    CHECK(sph_wall_integral_of(SPH_KERNEL_CUBIC, 2, 0.4) == sph_wall_integral(2, 0.4), "cubic 2D");
    CHECK(sph_wall_integral_segment_of(SPH_KERNEL_CUBIC, 0.4, -0.3, 1.0) == sph_wall_integral_segment(0.4, -0.3, 1.0),
          "cubic segment");
    CHECK(isnan(sph_wall_integral_of((sph_kernel)5, 2, 0.5)), "unknown kernel");
    CHECK(isnan(sph_wall_integral_segment_of((sph_kernel)5, 0.5, 0.0, 1.0)), "unknown kernel");
    CHECK(isnan(sph_wall_integral_of(wk, 2, -0.1)) && isnan(sph_wall_integral_of(wk, 1, 0.5)), "q < 0, dim 1");
    CHECK(isnan(sph_wall_integral_segment_of(wk, 0.5, 1.0, -1.0)), "u0 > u1");
}

/* --------------------------------------- 3D rectangles of either kernel */

static const sph_kernel rect_kernels[2] = {SPH_KERNEL_CUBIC, SPH_KERNEL_WENDLAND};

static double rect_of(sph_kernel k, double q, double u0, double u1, double v0, double v1)
{
    return sph_wall_integral_rect_of(k, q, u0, u1, v0, v1);
}

/* (a) A rectangle that covers the support is the plane (sph_wall_integral_of,
 * Eq. 12 and its Wendland analogue); a half plane half of it, a quadrant a
 * quarter. The Wendland kernel returns the plane itself once the rectangle
 * covers the support's bounding square, so a square just inside that one
 * (whose corners' caps beyond it are below 1e-30 of the plane) checks its
 * edge sum. */
void test_wall_integral_rect_of_plane(void)
{
    double qs[256];
    int nq = sweep_q(qs);
    double worst[2] = {0.0, 0.0}, worst_part[2] = {0.0, 0.0}, worst_edges = 0.0;
    for (int k = 0; k < 2; k++) {
        const sph_kernel K = rect_kernels[k];
        for (int i = 0; i < nq; i++) {
            if (K == SPH_KERNEL_CUBIC && i % 3) continue; /* its adaptive rule is slow */
            const double q = qs[i], plane = sph_wall_integral_of(K, 3, q);
            const double big[5][4] = {{-1e3, 1e3, -1e3, 1e3},
                                      {-INFINITY, INFINITY, -INFINITY, INFINITY},
                                      {-1e3, INFINITY, -INFINITY, 1e3},
                                      {-5.0, 2.0, -2.0, 1e300},
                                      {-1e300, 1e300, -3.0, 3.0}};
            for (int j = 0; j < 5; j++) {
                const double got = rect_of(K, q, big[j][0], big[j][1], big[j][2], big[j][3]);
                const double e = rel_err(got, plane);
                worst[k] = fmax(worst[k], e);
                /* measured: cubic 8.8e-16, Wendland 0 (the plane itself) */
                CHECK(e < 1e-13, "kernel %d q %.17g [%g,%g]x[%g,%g]: %.17g, plane %.17g", (int)K, q, big[j][0],
                      big[j][1], big[j][2], big[j][3], got, plane);
            }
            const double parts[3] = {rect_of(K, q, 0.0, INFINITY, 0.0, INFINITY) / 0.25,
                                     rect_of(K, q, -INFINITY, 0.0, -INFINITY, INFINITY) / 0.5,
                                     rect_of(K, q, -INFINITY, INFINITY, 0.0, INFINITY) / 0.5};
            for (int j = 0; j < 3; j++) {
                worst_part[k] = fmax(worst_part[k], rel_err(parts[j], plane));
                /* measured: cubic 8.8e-16, Wendland 3.8e-16 */
                CHECK(rel_err(parts[j], plane) < 1e-13, "kernel %d q %.17g: quadrant or half plane %d: %.17g of %.17g",
                      (int)K, q, j, parts[j], plane);
            }
            if (K == SPH_KERNEL_WENDLAND) {
                const double s = sqrt((2.0 - q) * (2.0 + q)) * (1.0 - 1e-6);
                const double got = rect_of(K, q, -s, s, -s, s), e = rel_err(got, plane);
                worst_edges = fmax(worst_edges, e);
                /* measured: 3.5e-16 */
                CHECK(e < 1e-14, "q %.17g: square inside the support's box %.17g, plane %.17g", q, got, plane);
            }
        }
    }
    MEASURED("rectangles covering the support vs the plane: cubic worst rel %.2g, Wendland %.2g", worst[0], worst[1]);
    MEASURED("a quadrant (x4) and half planes (x2) vs the plane: cubic worst rel %.2g, Wendland %.2g", worst_part[0],
             worst_part[1]);
    MEASURED("Wendland square just inside the support's box (edge sums) vs the plane: worst rel %.2g", worst_edges);

    for (int k = 0; k < 2; k++) {
        const sph_kernel K = rect_kernels[k];
        CHECK(rect_of(K, 2.0, -1.0, 1.0, -1.0, 1.0) == 0.0 && rect_of(K, INFINITY, -1.0, 1.0, -1.0, 1.0) == 0.0,
              "q >= 2");
        CHECK(rect_of(K, 0.5, 2.0, 3.0, -1.0, 1.0) == 0.0, "outside the support");
        CHECK(rect_of(K, 0.5, 0.3, 0.3, -1.0, 1.0) == 0.0 && rect_of(K, 0.5, -1.0, 1.0, 0.2, 0.2) == 0.0, "empty");
        CHECK(rect_of(K, 0.5, -INFINITY, -INFINITY, -1.0, 1.0) == 0.0, "at -inf");
        CHECK(isnan(rect_of(K, -0.5, -1.0, 1.0, -1.0, 1.0)), "q < 0");
        CHECK(isnan(rect_of(K, 0.5, 1.0, -1.0, -1.0, 1.0)), "u0 > u1");
        CHECK(isnan(rect_of(K, 0.5, -1.0, 1.0, 1.0, -1.0)), "v0 > v1");
        CHECK(isnan(rect_of(K, NAN, -1.0, 1.0, -1.0, 1.0)), "q NaN");
        CHECK(isnan(rect_of(K, 0.5, NAN, 1.0, -1.0, 1.0)) && isnan(rect_of(K, 0.5, -1.0, 1.0, -1.0, NAN)), "bound NaN");
    }
    CHECK(isnan(rect_of((sph_kernel)2, 0.5, -1.0, 1.0, -1.0, 1.0)), "unknown kernel");
    CHECK(isnan(rect_of((sph_kernel)-1, 0.5, -1.0, 1.0, -1.0, 1.0)), "unknown kernel");
}

/* (b) Against the reference quadrature of sph_kernel_w_of itself (ref_rect_of:
 * lines of constant u, each clipped to the support and split where r = h, 2h,
 * graded toward the foot, all in long double): named cases of every kind, then
 * random rectangles. */
typedef struct rect_case {
    double q, u0, u1, v0, v1;
    const char *what;
} rect_case;

static const rect_case rect_cases[] = {
    {0.5, -0.3, 0.4, -0.2, 0.5, "inside the support, foot inside"},
    {1.2, -0.25, 0.3, 0.1, 0.4, "inside the support, foot outside"},
    {0.8, -1.0, 1.5, -0.6, 2.5, "crossing the support's edge"},
    {0.3, -2.5, 2.5, -0.5, 0.4, "a strip across the support"},
    {1.0, 0.0, 0.9, 0.0, 1.3, "one corner at the foot"},
    {0.0, 0.0, 1.0, 0.0, 1.0, "one corner at the foot, q = 0"},
    {0.7, 0.2, 1.1, -0.4, 0.6, "foot outside, beside an edge"},
    {0.9, 0.5, 1.4, 0.3, 1.0, "foot outside, beyond a corner"},
    {0.4, 1.3, 1.7, 0.2, 0.5, "foot outside, far from it"},
    {0.6, -1.5, -1.4, -0.2, 0.1, "a thin strip far out"},
    {1e-9, -0.3, 0.5, 0.2, 0.7, "q near 0, foot outside"},
    {1e-12, -0.6, 0.6, -0.6, 0.6, "q near 0, foot inside"},
    {0.999999, -0.2, 0.4, 0.0, 0.5, "q near 1"},
    {1.999, -0.03, 0.05, -0.06, 0.02, "q near 2"},
    {1.5, -0.1, INFINITY, -INFINITY, 0.2, "infinite bounds"},
};

/* 5e-14 (where long double carries its extra digits; see reference_bound) */
static double rect_reference_bound(void) { return reference_bound() < 1e-10 ? 5e-14 : 1e-9; }

void test_wall_integral_rect_of_quadrature(void)
{
    gl_init();
    double worst[2] = {0.0, 0.0}, worst_near2 = 0.0;
    for (int k = 0; k < 2; k++) {
        const sph_kernel K = rect_kernels[k];
        for (size_t i = 0; i < sizeof rect_cases / sizeof rect_cases[0]; i++) {
            const rect_case *r = &rect_cases[i];
            const long double ref = ref_rect_of(K, 0, r->q, r->u0, r->u1, r->v0, r->v1);
            const double got = rect_of(K, r->q, r->u0, r->u1, r->v0, r->v1), e = rel_err(got, ref);
            worst[k] = fmax(worst[k], e);
            /* measured: cubic 5.7e-16, Wendland 1.1e-15 */
            CHECK(e < rect_reference_bound(), "kernel %d, %s: q %.17g [%g,%g]x[%g,%g]: %.17g, reference %.17Lg, rel %.3g",
                  (int)K, r->what, r->q, r->u0, r->u1, r->v0, r->v1, got, ref, e);
        }
        /* q within 1e-5 .. 1e-9 of 2, the reference with the kernel written out in
         * long double (ref_w mode 1); c = sqrt(4 - q^2) is the support's radius */
        for (int j = 5; j <= 9; j += 2) {
            const double q = 2.0 - pow(10.0, -j), c = sqrt((2.0 - q) * (2.0 + q));
            const double rects[3][4] = {{-0.3 * c, 0.5 * c, -0.2 * c, 0.8 * c},
                                        {0.2 * c, 0.9 * c, -2.0 * c, 2.0 * c},
                                        {0.0, INFINITY, 0.0, 0.4 * c}};
            for (int n = 0; n < 3; n++) {
                const double *b = rects[n];
                const long double ref = ref_rect_of(K, 1, q, b[0], b[1], b[2], b[3]);
                const double got = rect_of(K, q, b[0], b[1], b[2], b[3]), e = rel_err(got, ref);
                worst_near2 = fmax(worst_near2, e);
                /* measured: 3.8e-16 */
                CHECK(e < rect_reference_bound(), "kernel %d q = 2 - 1e-%d [%g,%g]x[%g,%g]: %.17g, reference %.17Lg", (int)K,
                      j, b[0], b[1], b[2], b[3], got, ref);
            }
        }
    }
    MEASURED("3D rectangles, named cases vs quadrature of sph_kernel_w_of: cubic worst rel %.2g, Wendland %.2g", worst[0],
             worst[1]);
    MEASURED("3D rectangles at q = 2 - 1e-5 .. 2 - 1e-9 vs the long double kernel: worst rel %.2g", worst_near2);

    /* Random rectangles in [-2.6, 2.6]^2 (their corners reach beyond the
     * support), Wendland (the cubic's are test_wall_integral_rect_3d's). Where
     * the rectangle holds only a sliver at the support's edge, the rounding of
     * 4 - q^2 - u^2 - v^2 there sets the relative error (for either kernel):
     * hence a relative bound and, separately, one against the plane. */
    rng_state = 0x3ec8201au;
    const sph_kernel wk = SPH_KERNEL_WENDLAND;
    static const double fixed[] = {0.0, 1e-6, 0.01, 0.3, 0.7, 0.99, 1.0, 1.01, 1.5, 1.9, 1.999};
    double worst_rel = 0.0, worst_abs = 0.0;
    int count = 0;
    for (int i = 0; i < 17; i++) {
        const double q = i < 11 ? fixed[i] : rng_uniform(0.0, 2.0), plane = sph_wall_integral_of(wk, 3, q);
        for (int n = 0; n < 10; n++) {
            double a = rng_uniform(-2.6, 2.6), b = rng_uniform(-2.6, 2.6), c = rng_uniform(-2.6, 2.6),
                   d = rng_uniform(-2.6, 2.6);
            const double u0 = fmin(a, b), u1 = fmax(a, b), v0 = fmin(c, d), v1 = fmax(c, d);
            const long double ref = ref_rect_of(wk, 0, q, u0, u1, v0, v1);
            const double got = rect_of(wk, q, u0, u1, v0, v1);
            const double e = ref == 0.0L && got == 0.0 ? 0.0 : rel_err(got, ref);
            const double ea = (double)fabsl((long double)got - ref) / plane;
            worst_rel = fmax(worst_rel, e);
            worst_abs = fmax(worst_abs, ea);
            count++;
            /* measured: 2e-14 relative (a sliver at the support's edge), 7.4e-16 of the plane */
            CHECK(e < 1e-10 && ea < 2e-14, "q %.17g [%.17g,%.17g]x[%.17g,%.17g]: %.17g, reference %.17Lg, rel %.3g",
                  q, u0, u1, v0, v1, got, ref, e);
        }
    }
    MEASURED("Wendland 3D rectangles vs quadrature: worst rel %.2g, worst %.2g of the plane, over %d random", worst_rel,
             worst_abs, count);
}

/* (c) additivity and (d) symmetry: a rectangle split at a point in u or in v
 * adds up; u -> -u and v -> -v give the same bits; u <-> v (the rectangle
 * turned over) the same value to rounding. */
void test_wall_integral_rect_of_symmetry(void)
{
    rng_state = 0xadd52010u;
    double worst_add[2] = {0.0, 0.0}, worst_swap[2] = {0.0, 0.0};
    int mirror_fail[2] = {0, 0};
    for (int k = 0; k < 2; k++) {
        const sph_kernel K = rect_kernels[k];
        for (int i = 0; i < (K == SPH_KERNEL_CUBIC ? 60 : 400); i++) {
            const double q = i % 5 == 0 ? pow(10.0, rng_uniform(-9.0, -1.0)) : rng_uniform(0.0, 2.0);
            const double plane = sph_wall_integral_of(K, 3, q);
            double a = rng_uniform(-2.6, 2.6), b = rng_uniform(-2.6, 2.6), c = rng_uniform(-2.6, 2.6),
                   d = rng_uniform(-2.6, 2.6);
            double u0 = fmin(a, b), u1 = fmax(a, b), v0 = fmin(c, d), v1 = fmax(c, d);
            if (i % 7 == 1) u1 = INFINITY;
            if (i % 11 == 2) v0 = -INFINITY;
            const double got = rect_of(K, q, u0, u1, v0, v1);
            /* split at a point inside, and at the foot where it lies inside */
            const double us[2] = {isfinite(u1) ? rng_uniform(u0, u1) : u0 + 0.7, 0.0};
            const double vs[2] = {isfinite(v0) ? rng_uniform(v0, v1) : v1 - 0.4, 0.0};
            for (int j = 0; j < 2; j++) {
                if (us[j] > u0 && us[j] < u1) {
                    const double sum = rect_of(K, q, u0, us[j], v0, v1) + rect_of(K, q, us[j], u1, v0, v1);
                    worst_add[k] = fmax(worst_add[k], fabs(sum - got) / plane);
                    /* measured: cubic 3.2e-16, Wendland 3.8e-16 of the plane */
                    CHECK(fabs(sum - got) < 1e-14 * plane, "kernel %d q %.17g [%g,%g,%g]x[%g,%g]: %.17g vs %.17g",
                          (int)K, q, u0, us[j], u1, v0, v1, sum, got);
                }
                if (vs[j] > v0 && vs[j] < v1) {
                    const double sum = rect_of(K, q, u0, u1, v0, vs[j]) + rect_of(K, q, u0, u1, vs[j], v1);
                    worst_add[k] = fmax(worst_add[k], fabs(sum - got) / plane);
                    CHECK(fabs(sum - got) < 1e-14 * plane, "kernel %d q %.17g [%g,%g]x[%g,%g,%g]: %.17g vs %.17g",
                          (int)K, q, u0, u1, v0, vs[j], v1, sum, got);
                }
            }
            const double mu = rect_of(K, q, -u1, -u0, v0, v1), mv = rect_of(K, q, u0, u1, -v1, -v0);
            if (memcmp(&mu, &got, sizeof got) || memcmp(&mv, &got, sizeof got)) mirror_fail[k]++;
            const double sw = rect_of(K, q, v0, v1, u0, u1);
            worst_swap[k] = fmax(worst_swap[k], fabs(sw - got) / plane);
            /* measured: cubic 5.6e-16, Wendland 0 (the same sums) of the plane */
            CHECK(fabs(sw - got) < 1e-14 * plane, "kernel %d q %.17g: u <-> v %.17g vs %.17g", (int)K, q, sw, got);
        }
        CHECK(mirror_fail[k] == 0, "kernel %d: %d rectangles change bits under u -> -u or v -> -v", (int)K,
              mirror_fail[k]);
    }
    MEASURED("3D rectangles split in two vs whole: cubic worst %.2g, Wendland %.2g of the plane", worst_add[0],
             worst_add[1]);
    MEASURED("3D rectangles u <-> v: cubic worst %.2g, Wendland %.2g of the plane", worst_swap[0], worst_swap[1]);
}

/* The cubic spline's rectangle did not change: sph_wall_integral_rect_of with
 * the cubic kernel is sph_wall_integral_rect to the bit, and both give the
 * values of the code before sph_wall_integral_rect_of existed (commit 3f6a96b,
 * x86-64 glibc; printed with %a). Those are held to 4 units in the last place,
 * not to the bit, because another libm may round log1p otherwise; on the
 * machine that made them all of them agree to the bit (counted below), and a
 * scratch comparison of 10^6 random arguments, infinite bounds among them,
 * found no bit changed. */
static const double rect_cubic_before[][6] = {
        {0x0p+0, -0x1.999999999999ap-2, 0x1.ccccccccccccdp-1, -0x1.199999999999ap+0, 0x1.999999999999ap-3, 0x1.2f5245fd5f4adp-2},
        {0x1.3333333333333p-2, -INFINITY, INFINITY, -0x1.999999999999ap-2, 0x1.ccccccccccccdp-1, 0x1.b9afcd5f1a8fap-2},
        {0x1.6666666666666p-1, 0x0p+0, INFINITY, 0x0p+0, INFINITY, 0x1.5bce4217d284ap-4},
        {0x1.fae147ae147aep-1, -0x1.3333333333333p-2, 0x1p-1, -0x1.199999999999ap+0, 0x1.999999999999ap-3, 0x1.ab16141d7a35cp-5},
        {0x1p+0, 0x1.999999999999ap-2, 0x1.4cccccccccccdp+0, 0x1.999999999999ap-3, INFINITY, 0x1.834a802a297f8p-7},
        {0x1.028f5c28f5c29p+0, -0x1.4p+1, -0x1.999999999999ap-3, 0x1.3333333333333p-2, 0x1p+1, 0x1.e09395bcac6c5p-7},
        {0x1.8p+0, -0x1.6666666666666p-1, 0x1.6666666666666p-1, -0x1.999999999999ap-4, 0x1.3333333333333p-1, 0x1.80539afcf7531p-8},
        {0x1.e666666666666p+0, -0x1.999999999999ap-3, 0x1.3333333333333p-2, -0x1p-1, 0x1p-1, 0x1.33a42907ec9a3p-16},
        {0x1.ffbe76c8b4396p+0, -0x1.47ae147ae147bp-7, 0x1.999999999999ap-5, -0x1.eb851eb851eb8p-5, 0x0p+0, 0x1.7ced9ad24181p-44},
        {0x1.0c6f7a0b5ed8dp-20, 0x1.999999999999ap-5, 0x1.999999999999ap-1, -0x1.3333333333333p-2, 0x1.3333333333333p-2, 0x1.ad5ac76e4b166p-4},
        {0x1p-2, 0x1.3333333333333p+0, 0x1.999999999999ap+0, 0x1.999999999999ap-2, 0x1.ccccccccccccdp-1, 0x1.98b0fedfca791p-10},
        {0x1.3333333333333p-1, -0x1.8p+0, -0x1.6666666666666p+0, -0x1.999999999999ap-3, 0x1.999999999999ap-4, 0x1.8be89abc44a3bp-13},
        {0x1.3333333333333p+0, 0x1.999999999999ap-4, 0x1.9999b4718c345p-4, -0x1p-1, 0x1p-1, 0x1.e64831fce3ac1p-29},
        {0x1.ccccccccccccdp-2, -0x1.f4p+9, 0x1.f4p+9, -0x1.f4p+9, 0x1.f4p+9, 0x1.0ba1cde5d180ap-1},
        {0x1.999999999999ap-1, -0x1.999999999999ap-5, 0x1.999999999999ap-5, -0x1.999999999999ap-5, 0x1.999999999999ap-5, 0x1.60f713a30cb9p-10},
        {0x1.b333333333333p+0, 0x0p+0, 0x1.3333333333333p-1, 0x0p+0, 0x1.3333333333333p-1, 0x1.98f4b5b31670ap-12},
        {0x1.999999999999ap-5, -0x1p+1, 0x1p+1, 0x1p+0, 0x1.e666666666666p+0, 0x1.ab86fd608a098p-6},
        {0x1.4cccccccccccdp+0, -0x1.ccccccccccccdp-1, -0x1.999999999999ap-3, -0x1.ccccccccccccdp-1, -0x1.999999999999ap-3, 0x1.20ad5ddb4118p-8},
};

/* distance in units of the last place (same sign, finite) */
static double ulps_apart(double a, double b)
{
    if (a == b) return 0.0;
    return fabs(a - b) / (nextafter(fmax(a, b), INFINITY) - fmax(a, b));
}

void test_wall_integral_rect_cubic_unchanged(void)
{
    int same = 0, n = (int)(sizeof rect_cubic_before / sizeof rect_cubic_before[0]);
    for (int i = 0; i < n; i++) {
        const double *r = rect_cubic_before[i];
        const double got = sph_wall_integral_rect(r[0], r[1], r[2], r[3], r[4]);
        if (memcmp(&got, &r[5], sizeof got) == 0) same++;
        CHECK(ulps_apart(got, r[5]) <= 4.0, "q %a [%a,%a]x[%a,%a]: %a, before %a", r[0], r[1], r[2], r[3], r[4], got,
              r[5]);
    }
    MEASURED("cubic rectangles equal to the bit to the values before sph_wall_integral_rect_of: %d of %d", same, n);
    rng_state = 0xb17b17u;
    int differ = 0;
    for (int i = 0; i < 20000; i++) {
        const double q = i % 9 == 0 ? 2.0 - rng_uniform(0.0, 0.01) : rng_uniform(0.0, 2.2);
        double a = rng_uniform(-3.0, 3.0), b = rng_uniform(-3.0, 3.0), c = rng_uniform(-3.0, 3.0), d = rng_uniform(-3.0, 3.0);
        if (i % 13 == 0) a = -INFINITY;
        if (i % 17 == 0) d = INFINITY;
        const double x = sph_wall_integral_rect(q, fmin(a, b), fmax(a, b), fmin(c, d), fmax(c, d));
        const double y = sph_wall_integral_rect_of(SPH_KERNEL_CUBIC, q, fmin(a, b), fmax(a, b), fmin(c, d), fmax(c, d));
        if (memcmp(&x, &y, sizeof x)) differ++;
    }
    CHECK(differ == 0, "%d of 20000 rectangles: sph_wall_integral_rect_of(cubic) differs from sph_wall_integral_rect",
          differ);
}

/* (e) The kernel mass within q h, in 3D: 4 pi norm h^3 moment3(q) against a
 * radial quadrature of sph_kernel_w_of itself, on [0, min(q, 1)] and [1, q]
 * (20 points: exact for the polynomials of either branch), the whole support
 * 1, and increasing. */
void test_kernel_moment3(void)
{
    gl_init();
    const double hs[2] = {1.0, 1.2 * 0.001143};
    double worst_norm = 0.0;
    for (int k = 0; k < 2; k++) {
        const sph_kernel K = rect_kernels[k];
        const double whole = sph_kernel_moment3(K, 2.0);
        for (int ih = 0; ih < 2; ih++) {
            const double h = hs[ih], scale = 4.0 * PI_D * sph_kernel_w_of(K, 3, 0.0, h) * h * h * h;
            /* scale = 4 pi norm h^3 (f(0) = 1); measured: 2.2e-16 */
            worst_norm = fmax(worst_norm, fabs(scale * whole - 1.0));
            CHECK(fabs(scale * whole - 1.0) < 1e-14, "kernel %d h %g: 4 pi norm h^3 moment3(2) = %.17g", (int)K, h,
                  scale * whole);
        }
        double worst = 0.0, prev = -1.0;
        int decreasing = 0;
        for (int i = 0; i <= 2000; i++) {
            const double q = i / 1000.0, got = sph_kernel_moment3(K, q);
            if (got < prev) decreasing++;
            prev = got;
            if (i % 25) continue;
            long double ref = 0.0L; /* int_0^q r^2 W(r) dr / norm, h = 1 */
            const double norm = sph_kernel_w_of(K, 3, 0.0, 1.0);
            const double cut[3] = {0.0, fmin(q, 1.0), q};
            for (int p = 0; p < 2; p++) {
                const long double lo = cut[p], len = (long double)cut[p + 1] - cut[p];
                for (int j = 0; j < NG && len > 0.0L; j++) {
                    const long double r = lo + 0.5L * len * (1.0L + gl_x[j]);
                    ref += 0.5L * len * gl_w[j] * r * r * sph_kernel_w_of(K, 3, (double)r, 1.0) / norm;
                }
            }
            const double e = q == 0.0 ? fabs(got) : rel_err(got, ref);
            worst = fmax(worst, e);
            /* measured: 2.2e-16 (cubic), 3.6e-16 (Wendland) */
            CHECK(e < 1e-14, "kernel %d moment3(%g) = %.17g, quadrature %.17Lg", (int)K, q, got, ref);
        }
        MEASURED("kernel %d moment3 vs radial quadrature of sph_kernel_w_of: worst rel %.2g", (int)K, worst);
        CHECK(decreasing == 0, "kernel %d: moment3 decreases at %d of 2000 steps", (int)K, decreasing);
        /* the two forms meet at q = 1; beyond 2 the whole */
        CHECK_REL(sph_kernel_moment3(K, nextafter(1.0, 0.0)), sph_kernel_moment3(K, nextafter(1.0, 2.0)), 1e-15, 0.0);
        CHECK(sph_kernel_moment3(K, 0.0) == 0.0 && sph_kernel_moment3(K, 3.0) == whole, "kernel %d: ends", (int)K);
        /* the mass beyond 2 - d, whole - moment3, to rounding of the whole:
         * cubic E^4 (1/4 - E/5 + E^2/24), Wendland (E^5/16)(4 - 14E/3 + ...) */
        for (int j = 2; j <= 4; j++) {
            const double d = pow(10.0, -j), beyond = whole - sph_kernel_moment3(K, 2.0 - d);
            const double lead = K == SPH_KERNEL_CUBIC ? 0.25 * d * d * d * d : 0.25 * d * d * d * d * d;
            /* relative to the leading term: the next order (about d) plus rounding of the whole / lead */
            CHECK(fabs(beyond - lead) < 2.0 * d * lead + 1e-16, "kernel %d: beyond 2 - %g is %.17g, leading %.17g",
                  (int)K, d, beyond, lead);
        }
    }
    MEASURED("4 pi norm h^3 moment3(2) - 1: worst %.2g (both kernels, h = 1 and 1.2 d0)", worst_norm);
    CHECK(sph_kernel_moment3(SPH_KERNEL_CUBIC, 2.0) == 0.25 && sph_kernel_moment3(SPH_KERNEL_WENDLAND, 2.0) == 4.0 / 21.0,
          "whole supports 1/4 and 4/21");
}
