/* WI over a rectangle, fast: the 3D non-discrete wall's integral (Eq. 12 over a finite face) for
 * every fluid particle near a wall, each step, for the cubic spline (the Wendland's edge sums of
 * kernel.c are as fast and exact; this form takes either kernel, the Wendland within 2.3e-10).
 *
 * Derived here. In polar coordinates (rho, alpha) about the foot of the perpendicular, at
 * distance q (units of h) from the plane, s^2 = q^2 + rho^2 gives s ds = rho drho, so
 *   int_0^P f(sqrt(q^2 + rho^2)) rho drho = M(min(sqrt(q^2 + P^2), 2)) - M(q),
 * M(s) = int_0^s f(p) p dp (sph_kernel_moment, closed form). A polygon is the signed sum of
 * the triangles (foot, A, B) over its edges taken counter-clockwise (a foot outside counts the
 * parts beyond it with both signs, which cancel), and in a triangle rho runs to the edge's line,
 * rho(alpha) = d / cos(alpha), alpha measured from the perpendicular (length d) onto it:
 *   WI h = sum over edges of int_{alpha_A}^{alpha_B} [M(min(sqrt(q^2 + d^2/cos^2 alpha), 2)) - M(q)] dalpha.
 * The integrand is the constant M(2) - M(q) where the edge's line is outside the support, so an
 * edge's line outside it adds that constant times its angle, and the angles of all four edges add
 * up to 2 pi for a foot inside the rectangle and 0 outside: only the edges whose lines cross the
 * support's disc need an integral, and only over the part inside, less the constant times the
 * angle there. With cos alpha = 1 / cosh tau (alpha = atan(sinh tau), dalpha = dtau / cosh tau,
 * rho = d cosh tau, tau = asinh(t / d) at the point t along the edge from the perpendicular's
 * foot on it) that part is
 *   int [M(sqrt(q^2 + d^2 cosh^2 tau)) - M(q)] / cosh tau dtau, |tau| < tau_out = acosh(sqrt(4 - q^2) / d),
 * even in tau and smooth save at the cubic's knot s = 1, where it is split: 8-point
 * Gauss-Legendre on panels of tau <= 1.5. Near an edge (d small) rho runs from d to the
 * support's edge over a few tau, where alpha would fill its last sliver. Within 2e-12 of
 * sph_wall_integral_rect (test wall_integral_rect_fast). The angles come from atan of ratios,
 * the bounds in tau from logs, and an edge whose line misses the support (or touches it, clipped
 * to the disc's square) costs nothing: 2x faster than the form in alpha (its atan2, tan, acos and
 * asinh at every edge) in the 3D still tank's wall stage. */
#include <math.h>

#include "internal.h"

static const double gl8_x[4] = {0.18343464249564980494, 0.52553240991632898582, 0.79666647741362673959,
                                0.96028985649753623168};
static const double gl8_w[4] = {0.36268378337836198297, 0.31370664587788728734, 0.22238103445337447054,
                                0.10122853629037625915};

/* int_ta^tb [M(sqrt(q^2 + d^2 cosh^2 tau)) - M(q)] / cosh tau dtau, 0 <= ta < tb <= tau_out, one
 * smooth piece: 8-point Gauss-Legendre on panels of tau <= 1.5. M(q), not M(2): at cosh tau = 0
 * (tau = i pi / 2) s = q, so the integrand has no pole there, and the rule converges as it did in
 * alpha (with M(2) the pole cost three digits). */
static double smooth_piece(sph_kernel kern, double q2, double mq, double d, double ta, double tb)
{
    const int panels = (int)ceil((tb - ta) / 1.5);
    const double width = (tb - ta) / panels, hw = 0.5 * width;
    /* cosh(m +- hw x_k) = (e^m e^(+-hw x_k) + 1 / (e^m e^(+-hw x_k))) / 2: one exp a panel and four a
     * piece instead of eight cosh a panel, every term positive (no cancellation at large tau). The
     * 8 nodes in the order k, then - and +: one vector loop a panel, summed after it in that order. */
    double f8[8], w8[8];
    for (int k = 0; k < 4; k++) {
        const double ep = exp(hw * gl8_x[k]);
        f8[2 * k] = 1.0 / ep;
        f8[2 * k + 1] = ep;
        w8[2 * k] = w8[2 * k + 1] = gl8_w[k];
    }
    double sum = 0.0;
    for (int p = 0; p < panels; p++) {
        const double em = exp(ta + (p + 0.5) * width);
        double term[8];
#pragma omp simd
        for (int n = 0; n < 8; n++) {
            const double e = em * f8[n], ch = 0.5 * (e + 1.0 / e), rho = d * ch;
            const double s = sqrt(q2 + rho * rho);
            term[n] = w8[n] * (sph_kernel_moment_lanes(kern, s < 2.0 ? s : 2.0) - mq) / ch;
        }
        double part = 0.0;
        for (int n = 0; n < 8; n++) part += term[n];
        sum += hw * part;
    }
    return sum;
}

/* smooth_piece on [a, b], 0 <= a <= b <= tau_out, split at the cubic's knot tau_knot (0: none) */
static double piece(sph_kernel kern, double q2, double mq, double d, double knot, double a, double b)
{
    if (b <= a) return 0.0;
    if (knot > a && knot < b)
        return smooth_piece(kern, q2, mq, d, a, knot) + smooth_piece(kern, q2, mq, d, knot, b);
    return smooth_piece(kern, q2, mq, d, a, b);
}

/* An edge's line at distance d from the foot, from t = a to t = b > a along it (t from the
 * perpendicular's foot on the line): int [M(s) - M(2)] dalpha, zero where the line is outside the
 * support's disc (radius rad = R, rad2 = 4 - q^2). Inside it, as smooth_piece's integral of
 * M(s) - M(q) less [M(2) - M(q)] times the angle there. */
static double edge_part(sph_kernel kern, double q2, double mq, double m2, double rad, double rad2, double d,
                        double a, double b)
{
    const double d2 = d * d;
    /* d >= R as well as d^2 >= R^2: an edge clipped to the disc's square has d = R exactly, its line
     * tangent, while R^2 rounded may fall short of 4 - q^2 and leave it a sliver of chord */
    if (d >= rad || d2 >= rad2) return 0.0;
    const double chord = sqrt(rad2 - d2); /* the line's half chord in the disc */
    if (b <= -chord || a >= chord) return 0.0;
    const double out = log((sqrt(rad2) + chord) / d); /* tau_out = acosh(R / d) */
    const double k2 = 1.0 - q2 - d2;                 /* the cubic's knot s = 1 on the line, if inside */
    const double knot = kern == SPH_KERNEL_CUBIC && k2 > 0.0 ? log((sqrt(1.0 - q2) + sqrt(k2)) / d) : 0.0;
    const double ac = a > -chord ? a : -chord, bc = b < chord ? b : chord;
    const double ta = a > -chord ? asinh(a / d) : -out, tb = b < chord ? asinh(b / d) : out;
    /* the integrand is even in tau: each side of 0 on [0, |tau|] */
    double in;
    if (ta >= 0.0) in = piece(kern, q2, mq, d, knot, ta, tb);
    else if (tb <= 0.0) in = piece(kern, q2, mq, d, knot, -tb, -ta);
    else if (ta == -out && tb == out) in = 2.0 * piece(kern, q2, mq, d, knot, 0.0, out);
    else in = piece(kern, q2, mq, d, knot, 0.0, -ta) + piece(kern, q2, mq, d, knot, 0.0, tb);
    return in - (m2 - mq) * (atan(bc / d) - atan(ac / d));
}

double sph_rect_integral(sph_kernel kern, double q, double u0, double u1, double v0, double v1)
{
    if (!(q >= 0.0)) return NAN;
    if (q >= 2.0) return 0.0;
    /* the support's disc on the plane is clipped to it first: infinite bounds become finite */
    const double rad2 = 4.0 - q * q, rad = sqrt(rad2);
    u0 = fmax(u0, -rad);
    u1 = fmin(u1, rad);
    v0 = fmax(v0, -rad);
    v1 = fmin(v1, rad);
    if (!(u1 > u0 && v1 > v0)) return 0.0;
    /* WI h = h int W dA = norm(1) times the integral in units of h (W = norm(1) h^-3 f) */
    const double scale = sph_kernel_norm(kern, 3, 1.0);
    const double q2 = q * q, mq = sph_kernel_moment(kern, q), m2 = sph_kernel_moment(kern, 2.0);
    /* the edges counter-clockwise: bottom (v = v0, t = u), right (u = u1, t = v), top (v = v1,
     * t = -u), left (u = u0, t = -v); each signed +1 where the foot is on its inner side, so that
     * alpha grows with t. An edge whose line passes through the foot (to rounding) is a triangle
     * of no area, left out. */
    const double dist[4] = {fabs(v0), fabs(u1), fabs(v1), fabs(u0)};
    const double sign[4] = {v0 < 0.0 ? 1.0 : -1.0, u1 > 0.0 ? 1.0 : -1.0, v1 > 0.0 ? 1.0 : -1.0,
                            u0 < 0.0 ? 1.0 : -1.0};
    const double ta[4] = {u0, v0, -u1, -v1}, tb[4] = {u1, v1, -u0, -v0};
    const double len2[4] = {(u1 - u0) * (u1 - u0), (v1 - v0) * (v1 - v0), (u1 - u0) * (u1 - u0),
                            (v1 - v0) * (v1 - v0)};
    int real[4], all_real = 1;
    for (int k = 0; k < 4; k++) all_real &= real[k] = dist[k] * dist[k] > 1e-28 * len2[k];
    /* the angle the edges turn through about the foot: 2 pi inside, 0 outside, else their sum */
    double turn;
    if (all_real && u0 < 0.0 && u1 > 0.0 && v0 < 0.0 && v1 > 0.0) turn = 2.0 * SPH_PI;
    else if (all_real && (u0 > 0.0 || u1 < 0.0 || v0 > 0.0 || v1 < 0.0)) turn = 0.0;
    else {
        turn = 0.0;
        for (int k = 0; k < 4; k++)
            if (real[k]) turn += sign[k] * (atan(tb[k] / dist[k]) - atan(ta[k] / dist[k]));
    }
    double sum = (m2 - mq) * turn;
    for (int k = 0; k < 4; k++)
        if (real[k]) sum += sign[k] * edge_part(kern, q2, mq, m2, rad, rad2, dist[k], ta[k], tb[k]);
    return scale * sum;
}
