/* The cubic spline kernel (Monaghan & Lattanzio 1985), the Wendland C2 kernel
 * (Wendland 1995; DualSPHysics' default) and the wall integrals
 * of the non-discrete wall: Petkovsek, Dzebo, Cetina, Zagar (2010),
 * "Application of Non-Discrete Boundaries with Friction to Smoothed Particle
 * Hydrodynamics", J. Mech. Eng. 56, Eqs. 11-12 (docs/method.md derives the 2D integral).
 *
 * Everything is in units of h: q = l/h is the particle's distance from the
 * wall, s, u, v are positions along the wall measured from the foot of the
 * perpendicular, rho = sqrt(q^2 + s^2) is the distance to a wall point, and
 * f is the spline of internal.h (W = sigma f(r/h)), or f_w of the Wendland
 * kernel (W = alpha f_w(r/h)). WI * h is then sigma h^dim (alpha h^dim)
 * times an integral of f (f_w) over the wall in these units. */
#include <math.h>

#include "internal.h"


/* Outside the support (and at r = 0 for the slope) the value is exactly 0,
 * decided before sigma multiplies: for an h so small that sigma overflows,
 * inf * 0 would be NaN. Inside, such an h gives an infinite W, which it is. */
double sph_kernel_w_of(sph_kernel kernel, int dim, double r, double h)
{
    if ((dim != 2 && dim != 3) || !(h > 0.0) || !(r >= 0.0) || !sph_kernel_name((int)kernel)) return NAN;
    const double q = r / h;
    if (!(q < 2.0)) return 0.0; /* also r / h = inf */
    return sph_kernel_norm(kernel, dim, h) * sph_kernel_f(kernel, q);
}

double sph_kernel_dwdr_of(sph_kernel kernel, int dim, double r, double h)
{
    if ((dim != 2 && dim != 3) || !(h > 0.0) || !(r >= 0.0) || !sph_kernel_name((int)kernel)) return NAN;
    const double q = r / h;
    if (!(q < 2.0) || q == 0.0) return 0.0;
    return sph_kernel_norm(kernel, dim, h) / h * sph_kernel_df(kernel, q);
}

double sph_kernel_w(int dim, double r, double h) { return sph_kernel_w_of(SPH_KERNEL_CUBIC, dim, r, h); }

double sph_kernel_dwdr(int dim, double r, double h) { return sph_kernel_dwdr_of(SPH_KERNEL_CUBIC, dim, r, h); }

/* sph_kernel's names and docs, in its order */
static const char *const kernel_names[] = {"cubic", "wendland"};
static const char *const kernel_docs[] = {
    "cubic spline (Monaghan & Lattanzio 1985), the paper's kernel",
    "Wendland C2 (Wendland 1995): W = alpha (1 - q/2)^4 (2q + 1), alpha = 7/(4 pi h^2) in 2D; DualSPHysics' default"};

const char *sph_kernel_name(int k)
{
    return SPH_NAME_IN(kernel_names, k);
}

const char *sph_kernel_doc(int k) { return sph_kernel_name(k) ? kernel_docs[k] : NULL; }

/* int_0^q f(p) p dp. Cubic: the two branches' antiderivatives. Wendland:
 * f_w(p) p = e^4/16 (10 - 9e + 2e^2) in e = 2 - p, so the moment beyond q is
 * E^5/16 (2 - 1.5E + 2E^2/7), E = 2 - q (exact as q -> 2), and the whole
 * support holds 2/7 (2 pi alpha h^2 2/7 = 1); below q = 1 the polynomial in
 * p, p^2/2 - 5p^4/8 + p^5/2 - 5p^6/32 + p^7/56, does not cancel. */
double sph_kernel_moment(sph_kernel k, double q) { return sph_kernel_moment_lanes(k, q); }

/* int_0^q f(p) p^2 dp (derived here, as sph_kernel_moment: the branches'
 * antiderivatives). Cubic: q^3/3 - 0.3 q^5 + q^6/8 below q = 1; beyond, in
 * e = 2 - p, f p^2 = e^3 (2 - e)^2 / 4 = e^3 - e^4 + e^5/4, so the moment beyond
 * q is E^4 (1/4 - E/5 + E^2/24), E = 2 - q, and the whole support holds 1/4
 * (4 pi sigma h^3 / 4 = 1). Wendland: f_w p^2 = p^2 - 5p^4/2 + 5p^5/2 -
 * 15p^6/16 + p^7/8 below q = 1; beyond, (e^4/16)(5 - 2e)(2 - e)^2 =
 * (e^4/16)(20 - 28e + 13e^2 - 2e^3), so the moment beyond q is
 * (E^5/16)(4 - 14E/3 + 13E^2/7 - E^3/4), and the support holds 4/21
 * (4 pi alpha h^3 4/21 = 1). As in sph_kernel_moment the part beyond q is
 * formed in E, exact as q -> 2, so that whole - moment3 is the mass beyond q to
 * rounding of the whole (what 1 - gamma needs); below 1 the polynomials in q do
 * not cancel. */
double sph_kernel_moment3(sph_kernel k, double q)
{
    if (k == SPH_KERNEL_WENDLAND) {
        if (q >= 2.0) return 4.0 / 21.0;
        if (q <= 1.0) {
            const double q2 = q * q;
            return q2 * q * (1.0 / 3.0 + q2 * (-0.5 + q * (5.0 / 12.0 + q * (-15.0 / 112.0 + q / 64.0))));
        }
        const double e = 2.0 - q, e5 = e * e * e * e * e;
        return 4.0 / 21.0 - e5 / 16.0 * (4.0 - e * (14.0 / 3.0 - e * (13.0 / 7.0 - 0.25 * e)));
    }
    if (q >= 2.0) return 0.25;
    if (q <= 1.0) return q * q * q * (1.0 / 3.0 - q * q * (0.3 - 0.125 * q));
    const double t = 2.0 - q, t4 = t * t * t * t;
    return 0.25 - t4 * (0.25 - t * (0.2 - t / 24.0));
}

/* Gauss-Legendre rules on [-1, 1], the non-negative half (the rules are
 * symmetric). Made once by Newton's iteration on P_n (three-term recurrence,
 * start cos(pi (i - 1/4) / (n + 1/2))) in 40-digit arithmetic, rounded to
 * double; the weights sum to 2 to all printed digits. */
static const double gl10_x[5] = {
    1.48874338981631216e-01, 4.33395394129247213e-01, 6.79409568299024436e-01,
    8.65063366688984536e-01, 9.73906528517171743e-01};
static const double gl10_w[5] = {
    2.95524224714752870e-01, 2.69266719309996350e-01, 2.19086362515982042e-01,
    1.49451349150580587e-01, 6.66713443086881380e-02};
static const double gl16_x[8] = {
    9.50125098376374405e-02, 2.81603550779258915e-01, 4.58016777657227370e-01,
    6.17876244402643771e-01, 7.55404408355002999e-01, 8.65631202387831755e-01,
    9.44575023073232600e-01, 9.89400934991649939e-01};
static const double gl16_w[8] = {
    1.89450610455068502e-01, 1.82603415044923584e-01, 1.69156519395002536e-01,
    1.49595988816576736e-01, 1.24628971255533877e-01, 9.51585116824927857e-02,
    6.22535239386478936e-02, 2.71524594117540964e-02};

/* int_0^t f(sqrt(q^2 + s^2)) ds while rho(t) <= 1 (the inner branch of f):
 * int (1 - 1.5 rho^2 + 0.75 rho^3) ds with int rho^2 = q^2 t + t^3/3 and
 * int rho^3 = t (2t^2 + 5q^2) rho / 8 + (3q^4/8) asinh(t/q) (differentiate to
 * check). Every term is O(t) and f >= 1/4 here, so there is no cancellation.
 * The asinh term is below q^3 t: dropped for q < 1e-60, where 1/q could
 * overflow. */
static double line_inner(double q, double t)
{
    double q2 = q * q, t2 = t * t;
    double rho = sqrt(q2 + t2);
    double g = t * (1.0 - 1.5 * q2) - 0.5 * t2 * t + (3.0 / 32.0) * t * (2.0 * t2 + 5.0 * q2) * rho;
    /* asinh(t/q) = log((t + rho)/q), written with log1p to stay exact for t << q */
    if (q > 1e-60) g += (9.0 / 32.0) * (q2 * q2) * log1p((t + t2 / (rho + q)) / q);
    return g;
}

/* int_a^b 0.25 (2 - rho)^3 ds over a part of the outer branch (1 <= rho <= 2).
 * Its closed form cancels badly as q -> 2 (the value goes like (2-q)^3.5), so
 * Gauss-Legendre: the integrand is analytic on [a, b], its nearest
 * singularities are the branch points s = +-iq of rho. Measured against
 * 40-digit quadrature for the whole outer piece: 16 nodes <= 3e-17 relative
 * at any q (worst at q = 1, where the branch point is nearest relative to the
 * interval), 10 nodes <= 3e-15 outside 0.7 < q < 1.7 (the whole line then
 * within 1e-15); a part of the piece converges at least as fast.
 * 2 - rho is formed as (d2 - s^2) / (2 + rho), d2 = 4 - q^2 formed by the
 * caller without cancellation, so that it stays exact to rounding when
 * 2 - rho is tiny (q -> 2, or q^2 + u^2 -> 4 on the rectangle's lines). */
static inline double line_outer_gl(const double *x, const double *w, int n, double q2,
                                   double d2, double a, double b)
{
    double m = 0.5 * (a + b), hw = 0.5 * (b - a), sum = 0.0;
    for (int k = 0; k < n; k++) {
        double sp = m + hw * x[k], sm = m - hw * x[k];
        double ep = (d2 - sp * sp) / (2.0 + sqrt(q2 + sp * sp));
        double em = (d2 - sm * sm) / (2.0 + sqrt(q2 + sm * sm));
        sum += w[k] * (ep * ep * ep + em * em * em);
    }
    return 0.25 * hw * sum;
}

static double line_outer(double q, double q2, double d2, double a, double b)
{
    if (q > 0.7 && q < 1.7) return line_outer_gl(gl16_x, gl16_w, 8, q2, d2, a, b);
    return line_outer_gl(gl10_x, gl10_w, 5, q2, d2, a, b);
}

/* The Wendland line integrals (docs/method.md derives them). Along the line,
 * f_w(rho) = 1 - (5/2) rho^2 + (5/2) rho^3 - (15/16) rho^4 + (1/8) rho^5,
 * one polynomial over the whole support. The even powers integrate to
 * polynomials in t, the odd ones by the reduction
 * int rho^n ds = (t rho^n + n q^2 int rho^(n-2) ds) / (n + 1), down to
 * int rho ds = (t rho + q^2 asinh(t/q)) / 2. Collected:
 * int_0^t f_w ds = t (1 - 5q^2/2 - 15q^4/16) - t^3 (5/6 + 5q^2/8) - 3t^5/16
 *   + (5/2 + 5q^2/48) P3 + t rho^5/48 + (15q^4/16 + 5q^6/128) asinh(t/q),
 * P3 = t rho (2t^2 + 5q^2)/8 (the part of int rho^3 without the asinh).
 * Used, as the cubic's inner branch, while rho(t) <= 1 (q < 1): there
 * f_w >= f_w(1) = 3/16 and every term is O(t), so little cancels (measured
 * against quadrature in the tests). Beyond rho = 1 the closed form cancels as
 * the cubic's does (the value goes like (2 - q)^4.5 as q -> 2): Gauss-Legendre
 * there, on the same split. */
static double wendland_line_inner(double q, double t)
{
    double q2 = q * q, t2 = t * t;
    double rho = sqrt(q2 + t2), rho2 = rho * rho;
    double p3 = 0.125 * t * rho * (2.0 * t2 + 5.0 * q2);
    double g = t * (1.0 - 2.5 * q2 - (15.0 / 16.0) * q2 * q2) - t2 * t * ((5.0 / 6.0) + 0.625 * q2) -
               (3.0 / 16.0) * t2 * t2 * t + (2.5 + (5.0 / 48.0) * q2) * p3 + t * rho2 * rho2 * rho / 48.0;
    /* asinh(t/q) as in line_inner; its factor is below q^4 */
    if (q > 1e-60) g += q2 * q2 * ((15.0 / 16.0) + (5.0 / 128.0) * q2) * log1p((t + t2 / (rho + q)) / q);
    return g;
}

/* int_a^b f_w ds on the outer part (1 <= rho <= 2) by Gauss-Legendre: with
 * e = 2 - rho formed as (d2 - s^2)/(2 + rho) as in line_outer_gl,
 * f_w = (e/2)^4 (5 - 2e), exact to rounding as e -> 0. The integrand is
 * analytic on [a, b] (branch points s = +-iq). The cubic's rules and split
 * serve: measured against long double quadrature (the tests), 16 nodes for
 * 0.7 < q < 1.7 and 10 elsewhere give the whole line to 1.5e-15 relative;
 * 10 nodes everywhere would be off by 8.6e-12 at q = 1. */
static double wendland_line_outer_gl(const double *x, const double *wt, int n, double q2, double d2, double a,
                                    double b)
{
    double m = 0.5 * (a + b), hw = 0.5 * (b - a), sum = 0.0;
    for (int k = 0; k < n; k++) {
        double sp = m + hw * x[k], sm = m - hw * x[k];
        double ep = (d2 - sp * sp) / (2.0 + sqrt(q2 + sp * sp));
        double em = (d2 - sm * sm) / (2.0 + sqrt(q2 + sm * sm));
        double ep2 = ep * ep, em2 = em * em;
        sum += wt[k] * (ep2 * ep2 * (5.0 - 2.0 * ep) + em2 * em2 * (5.0 - 2.0 * em));
    }
    return hw * sum / 16.0;
}

static double wendland_line_outer(double q, double q2, double d2, double a, double b)
{
    if (q > 0.7 && q < 1.7) return wendland_line_outer_gl(gl16_x, gl16_w, 8, q2, d2, a, b);
    return wendland_line_outer_gl(gl10_x, gl10_w, 5, q2, d2, a, b);
}

/* int_a^b f(sqrt(q^2 + s^2)) ds for 0 <= a <= b (b may be infinite), 0 <= q < 2,
 * given q2 = q^2 and d2 = 4 - q^2 > 0: clipped to the support |s| < sqrt(d2),
 * split where rho = 1 (a rounding error in that split point costs nothing:
 * the branches of f agree there to third order, and f_w has no branches). */
static double line_piece(sph_kernel kernel, double q, double q2, double d2, double a, double b)
{
    double s2 = sqrt(d2);
    if (b > s2) b = s2;
    if (!(a < b)) return 0.0;
    const int wendland = kernel == SPH_KERNEL_WENDLAND;
    double sum = 0.0;
    if (q < 1.0) {
        double s1 = sqrt(1.0 - q2);
        if (a < s1) {
            double hi = b < s1 ? b : s1;
            if (wendland)
                sum = wendland_line_inner(q, hi) - (a > 0.0 ? wendland_line_inner(q, a) : 0.0);
            else
                sum = line_inner(q, hi) - (a > 0.0 ? line_inner(q, a) : 0.0);
            /* the integrand is >= 0: a difference (or, for a denormal hi, a sum
             * of terms each rounded to a denormal) that rounds below 0 is 0 */
            if (sum < 0.0) sum = 0.0;
            if (b <= s1) return sum;
            a = s1;
        }
    }
    return sum + (wendland ? wendland_line_outer(q, q2, d2, a, b) : line_outer(q, q2, d2, a, b));
}

/* int_{u0}^{u1} f(sqrt(q^2 + s^2)) ds, u0 <= u1. f is even in s: the part
 * [-A, A] is twice [0, A]. Written so that (u0, u1) -> (-u1, -u0) gives the
 * same operations, hence the same bits. */
static double line_integral(sph_kernel kernel, double q, double q2, double d2, double u0, double u1)
{
    if (u0 >= 0.0) return line_piece(kernel, q, q2, d2, u0, u1);
    if (u1 <= 0.0) return line_piece(kernel, q, q2, d2, -u1, -u0);
    double a = -u0 < u1 ? -u0 : u1, b = -u0 < u1 ? u1 : -u0;
    return 2.0 * line_piece(kernel, q, q2, d2, 0.0, a) + line_piece(kernel, q, q2, d2, a, b);
}

/* 2D sigma h: WI * h = (10 / (7 pi)) int f ds over the line (Eq. 11 in 2D). */
#define SIGMA2_H (10.0 / (7.0 * SPH_PI))
/* 2D Wendland alpha h = 7 / (4 pi) */
#define ALPHA2_H (7.0 / (4.0 * SPH_PI))

double sph_wall_integral_of(sph_kernel kernel, int dim, double q)
{
    if ((dim != 2 && dim != 3) || !(q >= 0.0) || !sph_kernel_name((int)kernel)) return NAN;
    if (q >= 2.0) return 0.0;
    const int wendland = kernel == SPH_KERNEL_WENDLAND;
    if (dim == 2)
        return (wendland ? ALPHA2_H : SIGMA2_H) * 2.0 *
               line_piece(kernel, q, q * q, (2.0 - q) * (2.0 + q), 0.0, INFINITY);
    /* The plane in polar coordinates about the foot: WI h = norm h^3 2 pi
     * int_q^2 f(s) s ds = norm h^3 2 pi (moment(2) - moment(q)). */
    if (wendland) {
        /* alpha h^3 2 pi = 21/8; the moment beyond q written in E = 2 - q
         * (sph_kernel_moment) so that it keeps its digits as q -> 2 */
        if (q <= 1.0) return (21.0 / 8.0) * (2.0 / 7.0 - sph_kernel_moment(kernel, q));
        const double e = 2.0 - q, e5 = e * e * e * e * e;
        return (21.0 / 8.0) * e5 / 16.0 * (2.0 - 1.5 * e + 2.0 / 7.0 * e * e);
    }
    /* Eq. 12 (= 2 int_q^2 f(s) s ds, the plane in polar coordinates). The
     * outer branch 0.8 - q^2 (2 - 2q + 0.75 q^2 - 0.1 q^3) is the same
     * polynomial as (2-q)^4 (2q+1) / 20, which keeps full relative accuracy
     * as q -> 2 where the printed form cancels. */
    if (q < 1.0) return 0.7 - q * q * (1.0 - 0.75 * q * q + 0.3 * q * q * q);
    double w = 2.0 - q;
    return w * w * w * w * (2.0 * q + 1.0) / 20.0;
}

double sph_wall_integral(int dim, double q) { return sph_wall_integral_of(SPH_KERNEL_CUBIC, dim, q); }

double sph_wall_integral_segment_of(sph_kernel kernel, double q, double u0, double u1)
{
    if (isnan(q) || isnan(u0) || isnan(u1) || q < 0.0 || u0 > u1 || !sph_kernel_name((int)kernel)) return NAN;
    if (q >= 2.0) return 0.0;
    return (kernel == SPH_KERNEL_WENDLAND ? ALPHA2_H : SIGMA2_H) *
           line_integral(kernel, q, q * q, (2.0 - q) * (2.0 + q), u0, u1);
}

double sph_wall_integral_segment(double q, double u0, double u1)
{
    return sph_wall_integral_segment_of(SPH_KERNEL_CUBIC, q, u0, u1);
}

/* L(u) = int_{v0}^{v1} f(sqrt(q^2 + u^2 + v^2)) dv: the line of the rectangle
 * at constant u, at distance Q = sqrt(q^2 + u^2) from the particle. 4 - Q^2 is
 * formed from d2 = (2-q)(2+q), not from a rounded Q (L ~ (2-Q)^3.5). */
static double rect_line(double q2, double d2, double u, double v0, double v1)
{
    double qq2 = q2 + u * u, dd2 = d2 - u * u;
    return dd2 > 0.0 ? line_integral(SPH_KERNEL_CUBIC, sqrt(qq2), qq2, dd2, v0, v1) : 0.0;
}

/* 16-point Gauss-Legendre of L over [lo, hi] */
static double rect_gl(double q2, double d2, double lo, double hi, double v0, double v1)
{
    double m = 0.5 * (lo + hi), hw = 0.5 * (hi - lo), sum = 0.0;
    for (int k = 0; k < 8; k++)
        sum += gl16_w[k] * (rect_line(q2, d2, m + hw * gl16_x[k], v0, v1) +
                            rect_line(q2, d2, m - hw * gl16_x[k], v0, v1));
    return hw * sum;
}

/* The u-integration of a rectangle: panels of [0, umax] with weights (the
 * fold u -> |u| counts the part |u| < A twice). */
#define RECT_MAX_PANELS 16
typedef struct rect_job {
    double q, q2, d2, v0, v1, tol;
    int budget; /* bisections left */
    int np;
    double lo[RECT_MAX_PANELS], hi[RECT_MAX_PANELS], val[RECT_MAX_PANELS], wt[RECT_MAX_PANELS];
} rect_job;

/* Adds the panels of int_a^b L(u) du, 0 <= a <= b, with weight wt (Fubini:
 * the rectangle as lines of constant u). L >= 0 is analytic in u except
 * where a circle rho = 1 or 2 touches the line v = 0 (q^2 + u^2 = 1 or 4;
 * there L ~ (u_c - u)^3.5) or crosses v = v0 or v1 (q^2 + u^2 + v^2 = 1 or
 * 4): panels end at those points. */
static void rect_add_panels(rect_job *job, double a, double b, double wt)
{
    double umax = sqrt(job->d2);
    if (b > umax) b = umax;
    if (!(a < b)) return;
    double cut[5];
    int nc = 0;
    double vv[2] = {job->v0 * job->v0, job->v1 * job->v1};
    if (job->q < 1.0) cut[nc++] = sqrt(1.0 - job->q2);
    for (int i = 0; i < 2; i++)
        for (int r2 = 1; r2 <= 4; r2 += 3) {
            double x = r2 - job->q2 - vv[i];
            if (x > 0.0) cut[nc++] = sqrt(x);
        }
    for (int i = 1; i < nc; i++) { /* insertion sort */
        double c = cut[i];
        int j = i - 1;
        while (j >= 0 && cut[j] > c) { cut[j + 1] = cut[j]; j--; }
        cut[j + 1] = c;
    }
    double lo = a;
    for (int i = 0; i <= nc; i++) {
        double hi = i < nc && cut[i] < b ? cut[i] : b;
        if (hi > lo) {
            int k = job->np++;
            job->lo[k] = lo;
            job->hi[k] = hi;
            job->wt[k] = wt;
            job->val[k] = rect_gl(job->q2, job->d2, lo, hi, job->v0, job->v1);
            lo = hi;
        }
    }
}

/* Bisects [lo, hi] until 16-point Gauss-Legendre on the halves agrees with
 * the whole to tol (then the halves are far more accurate than tol). This
 * takes care of what is left inside a panel: the (u_c - u)^3.5 ends, the
 * branch points u = +-iq of the q^4 log terms near u = 0 when q is small, a
 * crossing close to a touching point. The depth limit and the budget bound
 * the cost where rounding noise in L (lines ending just inside the support)
 * stays above tol. */
static double rect_refine(rect_job *job, double lo, double hi, double whole, double prev,
                          int depth)
{
    double m = 0.5 * (lo + hi);
    double left = rect_gl(job->q2, job->d2, lo, m, job->v0, job->v1);
    double right = rect_gl(job->q2, job->d2, m, hi, job->v0, job->v1);
    double diff = fabs(left + right - whole);
    if (diff <= job->tol || depth <= 0 || job->budget <= 0) return left + right;
    /* converging panels gain a factor >= 20 a level; one that gains less
     * than 2 is at its rounding noise (a sliver at the edge of the support) */
    if (diff > 0.5 * prev) return left + right;
    job->budget--;
    return rect_refine(job, lo, m, left, diff, depth - 1) +
           rect_refine(job, m, hi, right, diff, depth - 1);
}

/* The cubic spline's rectangle, 0 <= q < 2 and the bounds checked by the caller */
static double cubic_rect(double q, double u0, double u1, double v0, double v1)
{
    rect_job job;
    job.q = q;
    job.q2 = q * q;
    job.d2 = (2.0 - q) * (2.0 + q);
    job.v0 = v0;
    job.v1 = v1;
    job.budget = 200; /* 200k adversarial rectangles used at most 38 */
    job.np = 0;
    /* fold u as in line_integral (f is even in u) */
    if (u0 >= 0.0) rect_add_panels(&job, u0, u1, 1.0);
    else if (u1 <= 0.0) rect_add_panels(&job, -u1, -u0, 1.0);
    else {
        double a = -u0 < u1 ? -u0 : u1, b = -u0 < u1 ? u1 : -u0;
        rect_add_panels(&job, 0.0, a, 2.0);
        rect_add_panels(&job, a, b, 1.0);
    }
    /* the tolerance is relative to the whole rectangle (L >= 0: no cancellation) */
    double total = 0.0, sum = 0.0;
    for (int k = 0; k < job.np; k++) total += job.wt[k] * job.val[k];
    for (int k = 0; k < job.np; k++) {
        job.tol = 1e-14 * total / job.wt[k];
        sum += job.wt[k] * rect_refine(&job, job.lo[k], job.hi[k], job.val[k], INFINITY, 24);
    }
    /* 3D sigma h^3 = 1/pi */
    return sum / SPH_PI;
}

/* ------------------------------------------- 3D rectangles, Wendland kernel
 *
 * The rectangle R = [u0,u1] x [v0,v1] (foot at the origin), clipped to the
 * square [-c, c]^2 around the support disc, c^2 = 4 - q^2 = d2.
 *
 * Near the foot, by the divergence theorem (derived here): with
 * rho^2 = u^2 + v^2, p^2 = q^2 + rho^2, M(p) = sph_kernel_moment and
 * Phi(rho) = (M(min(p, 2)) - M(q)) / rho^2, div(x Phi) = (1/rho) d(rho^2 Phi)/drho
 * = f_w(p), so int_R f_w dA = sum over the edges of d int_edge Phi ds, d the
 * edge's signed distance from the foot (> 0 with the foot inside), s along the
 * edge. Phi has no pole at rho = 0 (M(p) - M(q) = O(rho^2)): along an edge at
 * distance a its only singularities are s = +-i D, D^2 = q^2 + a^2, and the
 * kink (2 - p)^5 where the edge leaves the support. With the foot inside, every
 * term is >= 0; outside, the far edges' terms outweigh the near ones', and the
 * difference loses digits as the rectangle moves away from the foot.
 *
 * Away from the foot (offset from it in u or v by at least a quarter of its
 * extent there, after clipping), the rectangle as lines (Fubini): int dv of the
 * 2D line integral in u, which is >= 0 and accurate for any line; in v its
 * singularities lie on the imaginary axis, at least the offset away. The
 * quarter, measured: the edge sums lose up to 3e-15 just below it, the lines
 * converge to 1.3e-15 from a tenth on.
 *
 * Every rule is fixed (no adaptive loop). Measured against long double
 * quadrature of sph_kernel_w_of (24000 rectangles of every kind, tests and
 * scratch): relative error <= 3.1e-15 where the value exceeds 1e-3 of the
 * plane's, <= 2e-14 down to 1e-8 of it, <= 1.2e-15 of the plane everywhere;
 * below 1e-8 of the plane (slivers at the support's edge) the rounding of
 * 4 - q^2 - u^2 - v^2 in double allows about 2e-12 relative, as for the cubic
 * spline's rectangle (1e-12 on the same sets). Cost: 0.02 (the whole support
 * inside) to 0.8 us a call, against 7-13 us for the cubic's adaptive rule. */

/* T(q) = int_q^2 f_w(p) p dp = M(2) - M(q), in the forms of sph_kernel_moment */
static double wendland_tail(double q)
{
    if (q <= 1.0) return 2.0 / 7.0 - sph_kernel_moment(SPH_KERNEL_WENDLAND, q);
    const double e = 2.0 - q, e5 = e * e * e * e * e;
    return e5 / 16.0 * (2.0 - 1.5 * e + 2.0 / 7.0 * e * e);
}

/* 4-point Gauss-Legendre on [0, 1]: nodes (1 -+ x)/2 with
 * x^2 = 3/7 +- (2/7) sqrt(6/5), weights (18 -+ sqrt 30)/72 (the closed forms,
 * evaluated in 50-digit arithmetic and checked against Newton's iteration on P_4);
 * xi[3 - i] = 1 - xi[i]. */
static const double gl4_xi[4] = {6.94318442029737124e-02, 3.30009478207571868e-01,
                                 6.69990521792428132e-01, 9.30568155797026288e-01};
static const double gl4_w[4] = {1.73927422568726929e-01, 3.26072577431273071e-01,
                                3.26072577431273071e-01, 1.73927422568726929e-01};

/* Phi at rho2 = rho^2 > 0, for p = sqrt(q^2 + rho^2) <= 2 (it is then 0 beyond
 * the support only up to rounding): M(p) - M(q) = (p - q) * mean of
 * F(y) = y f_w(y) over [q, p], and p - q = rho^2 / (p + q), so
 * Phi = mean F / (p + q). F has degree 6: 4-point Gauss-Legendre gives the mean
 * exactly. With y = q + xi delta and 2 - y = (2 - p) + (1 - xi) delta,
 * 2 - p = (d2 - rho^2) / (2 + p), f_w(y) = ((2 - y)/2)^4 (5 - 2 (2 - y)) and
 * every factor is >= 0: nothing cancels as p -> q or p -> 2. */
static inline double wendland_phi(double q, double q2, double d2, double rho2)
{
    double p = sqrt(q2 + rho2);
    if (!(p > 0.0)) return 0.5; /* q and rho underflow: Phi(0) = f_w(0) / 2 */
    double delta = rho2 / (p + q), ep = (d2 - rho2) / (2.0 + p), mean = 0.0;
    for (int i = 0; i < 4; i++) {
        double y = q + gl4_xi[i] * delta, e = ep + gl4_xi[3 - i] * delta, e2 = e * e;
        mean += gl4_w[i] * y * e2 * e2 * (5.0 - 2.0 * e);
    }
    return mean / (16.0 * (p + q));
}

/* a int_lo^hi Phi(sqrt(a^2 + s^2)) ds by 16-point Gauss-Legendre */
static double wendland_edge_gl(double q, double q2, double d2, double a, double lo, double hi)
{
    double m = 0.5 * (lo + hi), hw = 0.5 * (hi - lo), a2 = a * a, sum = 0.0;
    for (int k = 0; k < 8; k++) {
        double sp = m + hw * gl16_x[k], sm = m - hw * gl16_x[k];
        sum += gl16_w[k] * (wendland_phi(q, q2, d2, a2 + sp * sp) + wendland_phi(q, q2, d2, a2 + sm * sm));
    }
    return a * hw * sum;
}

/* a int_0^t Phi ds, t > 0, while p(t) <= 1 (derived here). With
 * p^2 = rho^2 + q^2, the even powers of M give (M_e(p) - M_e(q)) / rho^2 =
 * 1/2 - (5/8)(p^2 + q^2) - (5/32)(p^4 + p^2 q^2 + q^4), a polynomial in s.
 * The odd ones, p^5/2 + p^7/56: p^k / rho^2 = p^(k-2) + q^2 p^(k-2) / rho^2
 * unrolls them to J_k = int_0^t p^k ds (k = 5, 3, 1, -1; J_k = (t p^k + k D^2
 * J_(k-2)) / (k + 1), J_-1 = asinh(t/D)) and int ds / (p rho^2) =
 * atan(q t / (a p)) / (a q) (differentiate to check), and their q^k / rho^2
 * parts give atan(t/a)/a; the two atans meet as
 * atan(t/a) - atan(q t/(a p)) = atan(a t (p - q) / (a^2 p + q t^2)) =: theta:
 *   a int_0^t Phi ds = a [even + (J_3 + q^2 J_1 + q^4 J_-1)/2
 *                     + (J_5 + q^2 J_3 + q^4 J_1 + q^6 J_-1)/56] - q^5 (1/2 + q^2/56) theta.
 * Here f_w >= 3/16, so Phi >= 3/32 while its parts stay below about 1.5.
 * The J_-1 terms carry D^2 or q^4 <= D^4 and are dropped for D < 1e-60. */
static double wendland_edge_inner(double q, double q2, double a, double t)
{
    double a2 = a * a, D2 = q2 + a2, t2 = t * t, p2 = D2 + t2, p = sqrt(p2), q4 = q2 * q2;
    double jm1 = 0.0;
    if (D2 > 1e-120) {
        double D = sqrt(D2);
        jm1 = log1p((t + t2 / (p + D)) / D); /* asinh(t/D), as line_inner */
    }
    double j1 = 0.5 * (t * p + D2 * jm1);
    double j3 = 0.25 * (t * p * p2 + 3.0 * D2 * j1);
    double j5 = (t * p * p2 * p2 + 5.0 * D2 * j3) / 6.0;
    double even = t * (0.5 - 0.625 * (D2 + q2) - (5.0 / 32.0) * (D2 * D2 + q2 * D2 + q4)) -
                  t2 * t * (5.0 / 24.0 + (5.0 / 96.0) * (2.0 * D2 + q2)) - t2 * t2 * t / 32.0;
    double odd = 0.5 * (j3 + q2 * j1 + q4 * jm1) + (j5 + q2 * j3 + q4 * j1 + q4 * q2 * jm1) / 56.0;
    double g = a * (even + odd);
    if (q > 0.0) {
        /* atan2: no 0/0 where a^2 and t^2 underflow (theta is then below 1e-300) */
        double theta = atan2(a * t * ((a2 + t2) / (p + q)), a2 * p + q * t2);
        g -= q4 * q * (0.5 + q2 / 56.0) * theta;
    }
    return g;
}

/* a int_t0^t1 Phi ds along an edge at distance a > 0, 0 <= t0 <= t1: the
 * inner part (p <= 1) in closed form, or by Gauss-Legendre where it starts
 * farther out than half its length (a difference of two closed forms would
 * cancel; the singularities s = +-iD are then at least t0 away); the rest of
 * the support by Gauss-Legendre (there s >= sqrt(1 - D^2), or D >= 1: the
 * rule and split of line_outer, at worst near D = 1); beyond the support
 * Phi = T(q) / rho^2, whose integral is T(q) times the angle the part subtends. */
static double wendland_edge_piece(double q, double q2, double d2, double tail_q, double a, double t0,
                                  double t1)
{
    if (!(t0 < t1)) return 0.0;
    double a2 = a * a, D2 = q2 + a2, sum = 0.0;
    if (D2 < 1.0) {
        double s_in = sqrt(1.0 - D2);
        if (t0 < s_in) {
            double hi = t1 < s_in ? t1 : s_in;
            if (t0 <= 0.5 * (hi - t0)) {
                sum = wendland_edge_inner(q, q2, a, hi) - (t0 > 0.0 ? wendland_edge_inner(q, q2, a, t0) : 0.0);
                if (sum < 0.0) sum = 0.0; /* the integrand is >= 0 */
            } else {
                sum = wendland_edge_gl(q, q2, d2, a, t0, hi);
            }
            if (t1 <= s_in) return sum;
            t0 = s_in;
        }
    }
    double out2 = d2 - a2, s_out = out2 > 0.0 ? sqrt(out2) : 0.0;
    if (t0 < s_out) {
        double hi = t1 < s_out ? t1 : s_out;
        sum += wendland_edge_gl(q, q2, d2, a, t0, hi);
        if (t1 <= s_out) return sum;
        t0 = s_out;
    }
    return sum + tail_q * atan2(a * (t1 - t0), a2 + t1 * t0);
}

/* a int_s0^s1 Phi ds, s0 <= s1, folded as line_integral (Phi is even in s):
 * (s0, s1) -> (-s1, -s0) gives the same operations */
static double wendland_edge(double q, double q2, double d2, double tail_q, double a, double s0, double s1)
{
    if (!(a > 0.0)) return 0.0;
    if (s0 >= 0.0) return wendland_edge_piece(q, q2, d2, tail_q, a, s0, s1);
    if (s1 <= 0.0) return wendland_edge_piece(q, q2, d2, tail_q, a, -s1, -s0);
    double lo = -s0 < s1 ? -s0 : s1, hi = -s0 < s1 ? s1 : -s0;
    return 2.0 * wendland_edge_piece(q, q2, d2, tail_q, a, 0.0, lo) +
           wendland_edge_piece(q, q2, d2, tail_q, a, lo, hi);
}

/* d int_edge Phi ds for an edge at signed distance d */
static double wendland_edge_signed(double q, double q2, double d2, double tail_q, double d, double s0, double s1)
{
    return d >= 0.0 ? wendland_edge(q, q2, d2, tail_q, d, s0, s1) : -wendland_edge(q, q2, d2, tail_q, -d, s0, s1);
}

/* L(v) = int_u0^u1 f_w(sqrt(q^2 + v^2 + u^2)) du, given dd2 = 4 - q^2 - v^2.
 * A segment that lies off the line's foot by at least half its length is
 * taken by 16-point Gauss-Legendre on its part inside the support (the
 * integrand's branch points u = +-i sqrt(q^2 + v^2) are then at least half its
 * length away, and f_w = (e/2)^4 (5 - 2e), e = (dd2 - u^2) / (2 + p), keeps its
 * digits at the chord's end); line_integral's closed forms would cancel there
 * (one short piece far out). Any other segment: line_integral. */
static double wendland_rect_line(double q2, double v, double dd2, double u0, double u1)
{
    if (!(dd2 > 0.0)) return 0.0;
    double qq2 = q2 + v * v;
    double lo = u0 > 0.0 ? u0 : -u1, hi = u0 > 0.0 ? u1 : -u0; /* f_w is even in u */
    if (!(lo >= 0.5 * (hi - lo))) return line_integral(SPH_KERNEL_WENDLAND, sqrt(qq2), qq2, dd2, u0, u1);
    double chord = sqrt(dd2);
    if (hi > chord) hi = chord;
    if (!(lo < hi)) return 0.0;
    double m = 0.5 * (lo + hi), hw = 0.5 * (hi - lo), sum = 0.0;
    for (int k = 0; k < 8; k++) {
        double sp = m + hw * gl16_x[k], sm = m - hw * gl16_x[k];
        double ep = (dd2 - sp * sp) / (2.0 + sqrt(qq2 + sp * sp));
        double em = (dd2 - sm * sm) / (2.0 + sqrt(qq2 + sm * sm));
        double ep2 = ep * ep, em2 = em * em;
        sum += gl16_w[k] * (ep2 * ep2 * (5.0 - 2.0 * ep) + em2 * em2 * (5.0 - 2.0 * em));
    }
    return hw * sum / 16.0;
}

/* int_lo^hi L(v) dv, 16-point Gauss-Legendre in v */
static double wendland_lines_gl(double q2, double d2, double u0, double u1, double lo, double hi)
{
    double m = 0.5 * (lo + hi), hw = 0.5 * (hi - lo), sum = 0.0;
    for (int k = 0; k < 8; k++) {
        double vp = m + hw * gl16_x[k], vm = m - hw * gl16_x[k];
        sum += gl16_w[k] * (wendland_rect_line(q2, vp, d2 - vp * vp, u0, u1) +
                            wendland_rect_line(q2, vm, d2 - vm * vm, u0, u1));
    }
    return hw * sum;
}

/* The same in v = c - w^2: where the line's support chord ends inside [u0, u1],
 * L ~ (c - v)^4.5 at v = c (the chord's half-length is sqrt(d2 - v^2)), which
 * is analytic in w. dd2 = 4 - q^2 - v^2 = (d2 - c^2) + w^2 (2c - w^2) keeps its
 * digits as v -> c (d2 - c^2 exact by fma, c = sqrt(d2) correctly rounded). */
static double wendland_lines_root(double q2, double c, double c_res, double u0, double u1, double lo,
                                  double hi)
{
    double wlo = sqrt(c - hi), whi = sqrt(c - lo);
    double m = 0.5 * (wlo + whi), hw = 0.5 * (whi - wlo), sum = 0.0;
    for (int k = 0; k < 8; k++) {
        double wp = m + hw * gl16_x[k], wm = m - hw * gl16_x[k];
        double wp2 = wp * wp, wm2 = wm * wm;
        sum += gl16_w[k] * (2.0 * wp * wendland_rect_line(q2, c - wp2, c_res + wp2 * (2.0 * c - wp2), u0, u1) +
                            2.0 * wm * wendland_rect_line(q2, c - wm2, c_res + wm2 * (2.0 * c - wm2), u0, u1));
    }
    return hw * sum;
}

/* int_v0^v1 L(v) dv for 0 <= v0 < v1 <= c, u0 < u1 in [-c, c]. Panels end where
 * the support circle crosses the lines u = u0, u1 (v = sqrt(d2 - u^2), a kink
 * (v_c - v)^5 of L). A panel that ends nearer c than its length has the
 * branch point v = c close: its part above c/2 is taken in w = sqrt(c - v)
 * (where L's other singularities, on the imaginary axis of v, stay at least
 * 0.29 sqrt(c) from the w-interval), the part below c/2 in v (c is then at
 * least c/2 away). */
static double wendland_rect_lines(double q2, double d2, double u0, double u1, double v0, double v1)
{
    double c = sqrt(d2), c_res = fma(-c, c, d2), cut[4];
    int nc = 0;
    double uu[2] = {u0 * u0, u1 * u1};
    for (int i = 0; i < 2; i++) {
        double x = d2 - uu[i];
        if (x > 0.0) {
            double vc = sqrt(x);
            if (vc > v0 && vc < v1) cut[nc++] = vc;
        }
    }
    if (nc == 2 && cut[1] < cut[0]) { double t = cut[0]; cut[0] = cut[1]; cut[1] = t; }
    double sum = 0.0, lo = v0;
    for (int i = 0; i <= nc; i++) {
        double hi = i < nc ? cut[i] : v1;
        if (hi > lo) {
            if (c - hi < hi - lo && hi > 0.5 * c) {
                double mid = lo < 0.5 * c ? 0.5 * c : lo;
                if (mid > lo) sum += wendland_lines_gl(q2, d2, u0, u1, lo, mid);
                sum += wendland_lines_root(q2, c, c_res, u0, u1, mid, hi);
            } else {
                sum += wendland_lines_gl(q2, d2, u0, u1, lo, hi);
            }
        }
        lo = hi;
    }
    return sum;
}

/* The Wendland rectangle, 0 <= q < 2 and the bounds checked by the caller */
static double wendland_rect(double q, double u0, double u1, double v0, double v1)
{
    const double q2 = q * q, d2 = (2.0 - q) * (2.0 + q), c = sqrt(d2);
    /* 3D alpha h^3 = 21 / (16 pi) */
    const double norm = 21.0 / (16.0 * SPH_PI);
    if (u0 <= -c && u1 >= c && v0 <= -c && v1 >= c) return sph_wall_integral_of(SPH_KERNEL_WENDLAND, 3, q);
    if (u0 < -c) u0 = -c;
    if (u1 > c) u1 = c;
    if (v0 < -c) v0 = -c;
    if (v1 > c) v1 = c;
    if (!(u0 < u1) || !(v0 < v1)) return 0.0;
    /* the offset of the rectangle from the foot in u and in v (0 if it spans it) */
    const double off_u = u0 > 0.0 ? u0 : (u1 < 0.0 ? -u1 : 0.0);
    const double off_v = v0 > 0.0 ? v0 : (v1 < 0.0 ? -v1 : 0.0);
    const double ratio_u = off_u / (u1 - u0), ratio_v = off_v / (v1 - v0);
    if (ratio_u >= 0.25 || ratio_v >= 0.25) {
        /* lines along the direction in which the rectangle spans less of its offset */
        if (ratio_v >= ratio_u) {
            double lo = v0 > 0.0 ? v0 : -v1, hi = v0 > 0.0 ? v1 : -v0;
            return norm * wendland_rect_lines(q2, d2, u0, u1, lo, hi);
        }
        double lo = u0 > 0.0 ? u0 : -u1, hi = u0 > 0.0 ? u1 : -u0;
        return norm * wendland_rect_lines(q2, d2, v0, v1, lo, hi);
    }
    const double tail_q = wendland_tail(q);
    /* right + left, top + bottom: a mirror or u <-> v gives the same sums */
    double lr = wendland_edge_signed(q, q2, d2, tail_q, u1, v0, v1) +
                wendland_edge_signed(q, q2, d2, tail_q, -u0, v0, v1);
    double tb = wendland_edge_signed(q, q2, d2, tail_q, v1, u0, u1) +
                wendland_edge_signed(q, q2, d2, tail_q, -v0, u0, u1);
    return norm * (lr + tb);
}

double sph_wall_integral_rect_of(sph_kernel kernel, double q, double u0, double u1, double v0, double v1)
{
    if (isnan(q) || isnan(u0) || isnan(u1) || isnan(v0) || isnan(v1) || q < 0.0 || u0 > u1 ||
        v0 > v1 || !sph_kernel_name((int)kernel))
        return NAN;
    if (q >= 2.0) return 0.0;
    if (kernel == SPH_KERNEL_WENDLAND) return wendland_rect(q, u0, u1, v0, v1);
    return cubic_rect(q, u0, u1, v0, v1);
}

double sph_wall_integral_rect(double q, double u0, double u1, double v0, double v1)
{
    return sph_wall_integral_rect_of(SPH_KERNEL_CUBIC, q, u0, u1, v0, v1);
}
