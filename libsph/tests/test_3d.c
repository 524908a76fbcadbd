/* 3D worlds: the rectangle integral of the 3D non-discrete wall against the reference one, gamma
 * against independent quadrature, the still tank for every wall method that steps in 3D, the
 * same bits on any number of threads and across a checkpoint, and the refusals. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cases.h"
#include "internal.h"
#include "test.h"

void test_wall_integral_rect_fast(void)
{
    /* the fast rectangle integral (wall_integral3.c) against sph_wall_integral_rect_of (kernel.c: the
     * cubic's panels, the Wendland's edge sums), both kernels, over 200,000 draws (WI h <= 0.75):
     * measured worst 1.8e-12 (cubic, the 3D wall's) and 2.3e-10 (Wendland, whose 3D wall takes
     * kernel.c's), bounds 1e-11 and 1e-9 */
    const double bound[2] = {1e-11, 1e-9};
    const sph_kernel kernels[2] = {SPH_KERNEL_CUBIC, SPH_KERNEL_WENDLAND};
    for (int kk = 0; kk < 2; kk++) {
    unsigned s = 12345u;
    double worst = 0.0;
    for (int k = 0; k < 200000; k++) {
        double r[5];
        for (int j = 0; j < 5; j++) {
            s = s * 1664525u + 1013904223u;
            r[j] = (s >> 8) / 16777216.0;
        }
        const double q = 2.0 * r[0], u0 = k % 7 == 0 ? -INFINITY : -3.0 + 6.0 * r[1], u1 = u0 + 4.0 * r[2];
        const double v0 = -3.0 + 6.0 * r[3], v1 = v0 + 4.0 * r[4];
        const double uu1 = isfinite(u0) ? u1 : 4.0 * r[2] - 2.0;
        const double e = fabs(sph_rect_integral(kernels[kk], q, u0, uu1, v0, v1) -
                              sph_wall_integral_rect_of(kernels[kk], q, u0, uu1, v0, v1));
        worst = fmax(worst, e);
    }
    MEASURED("fast rectangle integral, %s: worst |error| %.3g", sph_kernel_name(kernels[kk]), worst);
    CHECK(worst < bound[kk], "%s: worst %.3g", sph_kernel_name(kernels[kk]), worst);
    }
    /* both kernels: the whole plane is sph_wall_integral_of (measured 1e-16), and a rectangle is
     * the sum of its halves (measured 2e-16) */
    for (int kk = 0; kk < 2; kk++)
        for (double q = 0.0; q < 2.0; q += 0.0625) {
            const double whole = sph_rect_integral(kernels[kk], q, -INFINITY, INFINITY, -INFINITY, INFINITY);
            CHECK(fabs(whole - sph_wall_integral_of(kernels[kk], 3, q)) < 1e-13, "kernel %d q %g: %.17g", kk, q,
                  whole);
            const double a = sph_rect_integral(kernels[kk], q, -0.3, 1.1, -1.7, 0.4);
            const double b = sph_rect_integral(kernels[kk], q, -0.3, 0.25, -1.7, 0.4) +
                             sph_rect_integral(kernels[kk], q, 0.25, 1.1, -1.7, 0.4);
            CHECK(fabs(a - b) < 1e-13, "kernel %d q %g: %.17g against halves %.17g", kk, q, a, b);
        }
    /* a foot a hair from an edge's line (a lattice particle level with an obstacle's face, to
     * rounding): the form in alpha (before 7a94571) took tan near pi/2 there, worst 1.2e-4 off over
     * these distances (2e-3 at 1.2e-14 in a random draw); measured now 1.6e-15, bound 1e-11 */
    double hair = 0.0;
    for (double d = 1e-15; d < 1e-6; d *= 10.0)
        for (int side = -1; side <= 1; side += 2) {
            const double q = 0.0865, u1 = side * d;
            const double fast = sph_rect_integral(SPH_KERNEL_CUBIC, q, -1.4189, u1, -0.963, 0.0788);
            const double ref = sph_wall_integral_rect_of(SPH_KERNEL_CUBIC, q, -1.4189, u1, -0.963, 0.0788);
            hair = fmax(hair, fabs(fast - ref));
        }
    MEASURED("fast rectangle integral, a foot 1e-15 .. 1e-7 from an edge's line: worst |error| %.3g", hair);
    CHECK(hair < 1e-11, "a foot near an edge's line: worst %.3g", hair);
    CHECK(sph_rect_integral(SPH_KERNEL_CUBIC, 2.0, -1, 1, -1, 1) == 0.0, "beyond the support");
    CHECK(isnan(sph_rect_integral(SPH_KERNEL_CUBIC, -0.1, -1, 1, -1, 1)), "q < 0 is NaN");
}

/* The kernel mass (cubic, h = 1) inside the fluid's region x > xa, y > ya, z > za within the support
 * of the origin, by the midpoint rule on a cube of m^3 cells: independent of the walls' code. */
static double mass_in_octant(double xa, double ya, double za, int m)
{
    const double cell = 4.0 / m;
    double sum = 0.0;
    for (int i = 0; i < m; i++) {
        const double x = -2.0 + (i + 0.5) * cell;
        if (x <= xa) continue;
        for (int j = 0; j < m; j++) {
            const double y = -2.0 + (j + 0.5) * cell;
            if (y <= ya) continue;
            for (int k = 0; k < m; k++) {
                const double z = -2.0 + (k + 0.5) * cell;
                if (z <= za) continue;
                sum += sph_kernel_w(3, sqrt(x * x + y * y + z * z), 1.0);
            }
        }
    }
    return sum * cell * cell * cell;
}

void test_gamma_3d_quadrature(void)
{
    /* gamma at creation (the rays of wall_nondiscrete.c, initial_gamma3) in the corner of the 3D
     * tank, against the kernel mass on the fluid side by a 240^3 midpoint rule of W itself:
     * particles at a face, along an edge and in the corner, at 0.5 and 1.5 d0 from the walls */
    test_tank3 t;
    test_tank3_init(&t, 6, 6, 6, 0.01);
    sph_world *w = test_create(&t.def);
    if (!w) {
        test_tank3_free(&t);
        return;
    }
    const double *gamma, *x, *y, *z;
    sph_world_field(w, SPH_FIELD_GAMMA, &gamma);
    sph_world_field(w, SPH_FIELD_X, &x);
    sph_world_field(w, SPH_FIELD_Y, &y);
    sph_world_field(w, SPH_FIELD_Z, &z);
    const double h = sph_world_h(w);
    const int pick[][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {3, 3, 0}, {3, 0, 1}, {0, 3, 3}};
    double worst = 0.0;
    for (size_t p = 0; p < sizeof pick / sizeof pick[0]; p++) {
        const int q = (pick[p][2] * 6 + pick[p][1]) * 6 + pick[p][0];
        /* the fluid side of the walls x = 0, y = 0, z = 0, from the particle, in units of h
         * (the far walls are beyond 2h for these particles) */
        const double exact = mass_in_octant(-x[q] / h, -y[q] / h, -z[q] / h, 240);
        worst = fmax(worst, fabs(gamma[q] - exact));
        CHECK(fabs(gamma[q] - exact) < 2e-4, "particle (%d, %d, %d): gamma %.6f, quadrature %.6f", pick[p][0],
              pick[p][1], pick[p][2], gamma[q], exact);
    }
    /* measured 6e-5: the cube's midpoint rule (its cells cut the support's sphere and the walls) */
    MEASURED("3D gamma against the 240^3 quadrature: worst |difference| %.3g", worst);
    sph_world_destroy(w);
    test_tank3_free(&t);
}

void test_convex_edge_wi_3d(void)
{
    /* The non-discrete wall beside a convex edge and corner: a box [0.1, 0.2]^2 x [0, 0.1] on the
     * floor z = 0 (the floor in four rectangles around it), lone particles at rest at a uniform
     * pressure P, no gravity, renormalise off: the wall term is then 2 P / rho sum_k WI_k n_k, which
     * must be 2 P / rho grad(gamma) = -2 P / rho int_solid grad W, here by Gauss-Legendre over the
     * solid (the box and the floor's half-space) -- a volume quadrature, independent of the faces'
     * surface integrals. Particles beside the edges, behind one face's plane, need the faces that
     * they are behind (beyond_edge_terms); in front of every face they did not. */
    const double d0 = 0.01, X0 = 0.1, X1 = 0.2;
    const sph_wall_segment walls[9] = {
        {{0, 0, 0}, {X0, 0, 0}, {0, 0, 1}, {0, 0, 0}, 0.0, {0, 0.3, 0}},      /* floor, x < box */
        {{X1, 0, 0}, {0.3, 0, 0}, {0, 0, 1}, {0, 0, 0}, 0.0, {0, 0.3, 0}},    /* floor, x > box */
        {{X0, 0, 0}, {X1, 0, 0}, {0, 0, 1}, {0, 0, 0}, 0.0, {0, X0, 0}},      /* floor, y < box */
        {{X0, X1, 0}, {X1, X1, 0}, {0, 0, 1}, {0, 0, 0}, 0.0, {0, 0.1, 0}},   /* floor, y > box */
        {{X0, X0, 0.1}, {X1, X0, 0.1}, {0, 0, 1}, {0, 0, 0}, 0.0, {0, 0.1, 0}}, /* box top */
        {{X0, X0, 0}, {X0, X1, 0}, {-1, 0, 0}, {0, 0, 0}, 0.0, {0, 0, 0.1}},  /* box x = X0 */
        {{X1, X0, 0}, {X1, X1, 0}, {1, 0, 0}, {0, 0, 0}, 0.0, {0, 0, 0.1}},   /* box x = X1 */
        {{X0, X0, 0}, {X1, X0, 0}, {0, -1, 0}, {0, 0, 0}, 0.0, {0, 0, 0.1}},  /* box y = X0 */
        {{X0, X1, 0}, {X1, X1, 0}, {0, 1, 0}, {0, 0, 0}, 0.0, {0, 0, 0.1}},   /* box y = X1 */
    };
    /* offsets from the edge x = X1, y = X0 (mid-height) and from the corner (X1, X0, 0.1), in d0:
     * beside the edge (behind the y face's plane), off both faces, beside the top edge, the corner */
    const double at[][3] = {
        {X1 + 0.4 * d0, X0 + 0.5 * d0, 0.05}, {X1 + 1.2 * d0, X0 + 0.3 * d0, 0.05}, {X1 + 0.5 * d0, X0 - 0.5 * d0, 0.05},
        {X1 - 0.6 * d0, X0 - 0.4 * d0, 0.05}, {0.15, X0 + 0.5 * d0, 0.1 + 0.3 * d0}, {X1 + 0.3 * d0, 0.15, 0.1 + 0.6 * d0},
        {X1 + 0.5 * d0, X0 - 0.5 * d0, 0.1 + 0.5 * d0}, {X1 - 0.5 * d0, X0 + 0.5 * d0, 0.1 + 0.4 * d0},
    };
    const int n = (int)(sizeof at / sizeof at[0]);
    double pos[3], rho[1];
    /* one particle a world: no fluid neighbours, so the acceleration is the wall term alone */
    double worst = 0.0, worst_front = 0.0, scale = 0.0;
    for (int q = 0; q < n; q++) {
        sph_world_def def = sph_default_world_def();
        def.dim = 3;
        def.d0 = d0;
        def.gravity[0] = def.gravity[1] = def.gravity[2] = 0.0;
        def.sound_speed = 10.0;
        def.walls = walls;
        def.n_walls = 9;
        const sph_param_value off = {"renormalise", 0.0};
        def.wall_params = &off;
        def.n_wall_params = 1;
        memcpy(pos, at[q], sizeof at[q]);
        rho[0] = 1001.0;
        def.pos = pos;
        def.rho = rho;
        def.n_particles = 1;
        sph_world *w = test_create(&def);
        if (!w) return;
        REQUIRE(sph_compute_rates(w) == SPH_OK, "rates");
        const double h = w->h, P = w->p[0], rh = w->rho[0];
        const double box_lo[3] = {X0, X0, 0.0}, box_hi[3] = {X1, X1, 0.1};
        const double floor_lo[3] = {-1.0, -1.0, -1.0}, floor_hi[3] = {2.0, 2.0, 0.0};
        double g[3] = {0.0, 0.0, 0.0};
        test_grad_mass_in_box(w->kernel, 3, at[q], box_lo, box_hi, h, 24, g);
        test_grad_mass_in_box(w->kernel, 3, at[q], floor_lo, floor_hi, h, 24, g);
        double err = 0.0, size = 0.0;
        for (int d = 0; d < 3; d++) {
            const double want = -2.0 * P / rh * g[d];
            err = fmax(err, fabs(w->rates.acc[d][0] - want));
            size = fmax(size, fabs(want));
        }
        scale = fmax(scale, size);
        worst = fmax(worst, err);
        if (q == 2) worst_front = err; /* in front of both faces' planes: exact before beyond_edge_terms too */
        /* measured 1.4e-8 (the quadrature's own error: the kink of W' at q = 1 inside its panels); without the
         * faces behind the particle's plane 0.23-0.37 */
        CHECK(err < 1e-6 * size, "particle %d at (%g, %g, %g): wall term off the quadrature by %.3g of it", q,
              at[q][0], at[q][1], at[q][2], err / size);
        sph_world_destroy(w);
    }
    MEASURED("convex edge and corner: wall term vs 2 P/rho grad(gamma) by volume quadrature, worst %.2g of the "
             "largest (off both faces %.2g)", worst / scale, worst_front / scale);
}

typedef struct tank3_figures {
    double p_rms;      /* RMS of (p - rho g (H - z)) / (rho g H) over the fluid, at the end */
    double max_speed;  /* largest fluid speed at the end [m/s] */
    double v_rms;      /* RMS fluid speed at the end [m/s] */
    /* the wall particles' pressure against rho0 g (H - z_w), / rho0 g H, RMS over those below the
     * floor's plane with fluid neighbours (p != 0): under the fluid (floor) and beyond its edges (the
     * tank's bottom edges and corners), each the mean of the RMS of samples every 0.05 s from
     * until/2 on (adami's extrapolated pressure; the other methods' wall particles mean other things) */
    double floor_rms, edge_rms;
    int floor_count, edge_count;
    int behind;        /* fluid particles behind a wall plane at the end */
    int ok;
} tank3_figures;

/* The RMS figures of the wall particles' pressure now (tank3_figures). */
static void wall_pressure3(const sph_world *w, const test_tank3 *t, double *floor_rms, double *edge_rms,
                           int *floor_count, int *edge_count)
{
    const double *x, *y, *z, *p;
    sph_world_field(w, SPH_FIELD_X, &x);
    sph_world_field(w, SPH_FIELD_Y, &y);
    sph_world_field(w, SPH_FIELD_Z, &z);
    sph_world_field(w, SPH_FIELD_P, &p);
    const double rho_g = 1000.0 * 9.81, H = t->size[2];
    double s[2] = {0.0, 0.0};
    int c[2] = {0, 0};
    for (int i = sph_world_fluid_count(w); i < sph_world_particle_count(w); i++) {
        if (z[i] > 0.0 || p[i] == 0.0) continue; /* adami: p = 0 is a wall particle without fluid neighbours */
        const int edge = x[i] < 0.0 || x[i] > t->size[0] || y[i] < 0.0 || y[i] > t->size[1];
        const double e = (p[i] - rho_g * (H - z[i])) / (rho_g * H);
        s[edge] += e * e;
        c[edge]++;
    }
    *floor_rms = c[0] ? sqrt(s[0] / c[0]) : 0.0;
    *edge_rms = c[1] ? sqrt(s[1] / c[1]) : 0.0;
    *floor_count = c[0];
    *edge_count = c[1];
}

static tank3_figures run_tank3(const char *method, int n, double until, int threads, const sph_param_value *params,
                               int n_params)
{
    tank3_figures r = {0};
    test_tank3 t;
    test_tank3_init(&t, 2 * n, n, n, 0.1 / n);
    t.def.wall_method = method;
    t.def.n_threads = threads;
    t.def.wall_params = params;
    t.def.n_wall_params = n_params;
    sph_world *w = test_create(&t.def);
    if (!w) {
        test_tank3_free(&t);
        return r;
    }
    /* sph_world_advance stops at the first step past t_end: in pieces, the same steps */
    sph_status st = sph_world_advance(w, 0.5 * until, 0);
    int samples = 0;
    for (double tt = 0.5 * until; st == SPH_OK && tt < until + 1e-9; tt += 0.05) {
        st = sph_world_advance(w, tt < until ? tt : until, 0);
        double fr, er;
        wall_pressure3(w, &t, &fr, &er, &r.floor_count, &r.edge_count);
        r.floor_rms += fr;
        r.edge_rms += er;
        samples++;
    }
    if (samples) {
        r.floor_rms /= samples;
        r.edge_rms /= samples;
    }
    if (st == SPH_OK) st = sph_world_advance(w, until, 0);
    CHECK(st == SPH_OK, "%s: %s", method, sph_world_message(w));
    if (st == SPH_OK) {
        const double *z, *p;
        sph_world_field(w, SPH_FIELD_Z, &z);
        sph_world_field(w, SPH_FIELD_P, &p);
        const int nf = sph_world_fluid_count(w);
        const double rho_g = 1000.0 * 9.81, H = t.size[2];
        const double *v[3];
        sph_world_field(w, SPH_FIELD_VX, &v[0]);
        sph_world_field(w, SPH_FIELD_VY, &v[1]);
        sph_world_field(w, SPH_FIELD_VZ, &v[2]);
        double s2 = 0.0, v2 = 0.0;
        for (int i = 0; i < nf; i++) {
            const double e = (p[i] - rho_g * (H - z[i])) / (rho_g * H);
            s2 += e * e;
            v2 += v[0][i] * v[0][i] + v[1][i] * v[1][i] + v[2][i] * v[2][i];
        }
        r.v_rms = sqrt(v2 / nf);
        sph_diagnostics dg;
        sph_world_diagnostics(w, &dg);
        r.p_rms = sqrt(s2 / nf);
        r.max_speed = dg.max_speed;
        r.behind = dg.behind_walls;
        r.ok = 1;
    }
    sph_world_destroy(w);
    test_tank3_free(&t);
    return r;
}

/* The dynamic wall's bound in the still tank below (12 deep, 0.4 s, 2 threads) on its 3D default,
 * GenCase's lattice: measured 0.0228 of rho g H (largest speed 0.079 m/s); on SPHysics' staggered
 * sheets 0.0424 (0.195 m/s), which fails it. The measured value + 0.0072. */
#define DYNAMIC_LATTICE_3D 0.030

void test_still_tank_3d(void)
{
    /* every wall method that steps in 3D, from the library's list: a tank 12 particles deep keeps
     * every particle for 0.4 s, and its pressure is hydrostatic. Measured at 0.4 s: nondiscrete
     * RMS 0.032 of rho g H and 0.093 m/s, dynamic 0.042 and 0.20 m/s (at 14 deep: 0.019, 0.098 m/s
     * and 0.049, 0.20 m/s), adami 0.028 and 0.096 m/s; bounds 0.07 and 0.3 m/s. (At 10 deep the
     * non-discrete wall's bottom row creeps into the floor: a particle is lost at 0.22 s;
     * docs/method.md, 3D worlds.)
     * repulsive has bounds of its own, as in 2D (test_still_tank.c: 0.168 and 0.32 m/s there):
     * measured 0.222 of rho g H, largest speed 0.397 m/s, RMS speed 0.114 m/s (dynamic's RMS
     * 0.057 m/s), the fluid held 0.61 d0 off the floor at its lowest; bounds 0.28, 0.5 m/s and
     * 0.14 m/s (measured + 25 %: the weight along one edge only, P(chi1), which pushes up to
     * twice as hard, gives 0.306, 0.550 and 0.157 m/s and fails all three). */
    int tested = 0, adami = 0, mdbc = 0, dynamic = 0;
    for (int m = 0; m < sph_wall_method_count(); m++) {
        if (!(sph_wall_method_dims(m) & 8)) continue;
        const char *name = sph_wall_method_name(m);
        const tank3_figures f = run_tank3(name, 12, 0.4, 2, NULL, 0);
        if (!f.ok) continue;
        tested++;
        MEASURED("3D still tank, %s: pressure RMS %.4f of rho g H, largest speed %.3f m/s, RMS speed %.4f m/s, %d "
                 "behind a wall", name, f.p_rms, f.max_speed, f.v_rms, f.behind);
        const int rep = !strcmp(name, "repulsive");
        const double p_bound = rep ? 0.28 : 0.07, v_bound = rep ? 0.5 : 0.3;
        CHECK(f.p_rms < p_bound, "%s: pressure RMS %.4f of rho g H", name, f.p_rms);
        CHECK(f.max_speed < v_bound, "%s: largest speed %.3f m/s", name, f.max_speed);
        if (rep) CHECK(f.v_rms < 0.14, "%s: RMS speed %.4f m/s", name, f.v_rms);
        if (!strcmp(name, "mdbc")) {
            mdbc = 1;
            MEASURED("3D still tank, mdbc: boundary particles' pressure against rho0 g (H - z_b), RMS %.4f of rho g H "
                     "under the fluid (%d), %.4f at the bottom edges and corners (%d)", f.floor_rms, f.floor_count,
                     f.edge_rms, f.edge_count);
            /* mdbc (vel0, the defaults), measured (2 threads, 0.4 s): pressure RMS 0.0187 of rho g H, largest
             * speed 0.106 m/s, RMS speed 0.0365 m/s, none behind a wall; the boundary particles' pressure
             * 0.0306 RMS under the fluid (576: two sheets) and 0.0385 at the bottom edges and corners (320).
             * Bounds: the measured value + 0.0113, + 0.054 m/s, + 0.0185 m/s (adami's margins), 0, + 0.0185
             * and + 0.0185. */
            CHECK(f.p_rms < 0.030, "mdbc: pressure RMS %.4f of rho g H", f.p_rms);
            CHECK(f.max_speed < 0.16, "mdbc: largest speed %.3f m/s", f.max_speed);
            CHECK(f.v_rms < 0.055, "mdbc: RMS speed %.4f m/s", f.v_rms);
            CHECK(f.behind == 0, "mdbc: %d fluid particles behind a wall", f.behind);
            CHECK(f.floor_count == 2 * 24 * 12 && f.edge_count > 0, "mdbc: %d and %d boundary particles measured",
                  f.floor_count, f.edge_count);
            CHECK(f.floor_rms < 0.049, "mdbc: the floor's boundary pressure off rho0 g (H - z) by %.4f RMS", f.floor_rms);
            CHECK(f.edge_rms < 0.057, "mdbc: the bottom edges' and corners' boundary pressure off rho0 g (H - z) by "
                  "%.4f RMS", f.edge_rms);
        }
        if (!strcmp(name, "dynamic")) {
            dynamic = 1;
            /* its layout in 3D (auto: GenCase's lattice, as DualSPHysics) against SPHysics' staggered
             * sheets d0/2 apart, the 2D default: see DYNAMIC_LATTICE_3D below */
            const sph_param_value staggered[1] = {{"layout", 1.0}};
            const tank3_figures g = run_tank3(name, 12, 0.4, 2, staggered, 1);
            MEASURED("3D still tank, dynamic: pressure RMS %.4f of rho g H on the lattice (the default), %.4f on "
                     "staggered sheets; largest speed %.3f and %.3f m/s", f.p_rms, g.p_rms, f.max_speed, g.max_speed);
            CHECK(f.p_rms < DYNAMIC_LATTICE_3D, "dynamic (lattice): pressure RMS %.4f of rho g H", f.p_rms);
            CHECK(g.ok && g.p_rms > f.p_rms, "dynamic: the staggered sheets' pressure RMS %.4f, the lattice's %.4f",
                  g.p_rms, f.p_rms);
        }
        if (strcmp(name, "adami")) continue;
        adami = 1;
        MEASURED("3D still tank, adami: wall particles' pressure against rho0 g (H - z_w), RMS %.4f of rho g H under "
                 "the fluid (%d), %.4f at the bottom edges and corners (%d)", f.floor_rms, f.floor_count, f.edge_rms,
                 f.edge_count);
        /* adami, measured (2 threads, 0.4 s): pressure RMS 0.0282, largest speed 0.096 m/s, RMS speed
         * 0.0321 m/s, none behind a wall; the wall particles' pressure 0.0465 RMS under the fluid
         * (576: two sheets) and 0.0465 at the bottom edges and corners (220 with fluid neighbours).
         * Bounds: the measured value + 0.017, + 0.054 m/s, + 0.018 m/s, 0, + 0.0185 and + 0.0185.
         * Without Eq. 27's hydrostatic term (g - a_w) the wall's pressure is 0.085 under the fluid
         * and 0.089 at the edges (the fluid's 0.036, 0.082 m/s, 0.033 m/s): the wall bounds fail. */
        CHECK(f.p_rms < 0.045, "adami: pressure RMS %.4f of rho g H", f.p_rms);
        CHECK(f.max_speed < 0.15, "adami: largest speed %.3f m/s", f.max_speed);
        CHECK(f.v_rms < 0.05, "adami: RMS speed %.4f m/s", f.v_rms);
        CHECK(f.behind == 0, "adami: %d fluid particles behind a wall", f.behind);
        CHECK(f.floor_count == 2 * 24 * 12 && f.edge_count > 0, "adami: %d and %d wall particles measured",
              f.floor_count, f.edge_count);
        CHECK(f.floor_rms < 0.065, "adami: the floor's wall pressure off rho0 g (H - z) by %.4f RMS", f.floor_rms);
        CHECK(f.edge_rms < 0.065, "adami: the bottom edges' and corners' wall pressure off rho0 g (H - z) by %.4f RMS",
              f.edge_rms);
    }
    CHECK(tested >= 5 && adami && mdbc && dynamic, "only %d wall methods step in 3D (adami %s, mdbc %s, dynamic %s)",
          tested, adami ? "among them" : "not", mdbc ? "among them" : "not", dynamic ? "among them" : "not");
}

/* 1 and 2 threads, every 3D wall method and integrator: the same bits after 40 steps; and a
 * checkpoint taken at step 20 continues to the same bits. The repulsive wall also with its
 * receding form and the implicit drag (its 3 x 3 solve), and with eps_z = wall; mdbc also with
 * slip = noslip. */
void test_threads_bitwise_3d(void)
{
    for (int m = 0; m < sph_wall_method_count(); m++) {
        if (!(sph_wall_method_dims(m) & 8)) continue;
        const int mdbc = !strcmp(sph_wall_method_name(m), "mdbc");
        const int variants = strcmp(sph_wall_method_name(m), "repulsive") && !mdbc ? 1 : 2;
        for (int variant = 0; variant < variants; variant++)
        for (int integ = 0; integ < 3; integ++) {
            const sph_param_value implicit[3] = {{"receding", 1.0}, {"drag", 1.0}, {"eps_z", 1.0}};
            const sph_param_value noslip[1] = {{"slip", 1.0}}; /* mdbc's mDBC2: every evaluation, its off switch */
            unsigned long long hash[2] = {0, 0};
            for (int threads = 1; threads <= 2; threads++) {
                test_tank3 t;
                test_tank3_init(&t, 6, 4, 4, 0.01);
                t.def.wall_method = sph_wall_method_name(m);
                t.def.integrator = (sph_integrator)integ;
                t.def.n_threads = threads;
                t.def.xsph = integ == 0 ? 0.5 : 0.0;
                t.def.shepard_every = integ == 1 ? 7 : 0;
                if (variant) {
                    t.def.wall_params = mdbc ? noslip : implicit;
                    t.def.n_wall_params = mdbc ? 1 : 3;
                }
                sph_world *w = test_create(&t.def);
                if (!w) {
                    test_tank3_free(&t);
                    return;
                }
                sph_status st = SPH_OK;
                for (int s = 0; s < 20 && !st; s++) st = sph_world_step(w);
                /* the checkpoint of step 20, loaded into a fresh world */
                const size_t size = sph_world_state_size(w);
                void *buf = malloc(size);
                CHECK(sph_world_save_state(w, buf, size) == SPH_OK, "save");
                for (int s = 0; s < 20 && !st; s++) st = sph_world_step(w);
                CHECK(st == SPH_OK, "%s: %s", sph_wall_method_name(m), sph_world_message(w));
                hash[threads - 1] = test_state_hash(w);
                sph_world *v = test_create(&t.def);
                if (v) {
                    CHECK(sph_world_load_state(v, buf, size) == SPH_OK, "load: %s", sph_world_message(v));
                    for (int s = 0; s < 20; s++) sph_world_step(v);
                    CHECK(test_state_hash(v) == hash[threads - 1], "%s, integrator %d: the checkpoint's run differs",
                          sph_wall_method_name(m), integ);
                    sph_world_destroy(v);
                }
                free(buf);
                sph_world_destroy(w);
                test_tank3_free(&t);
            }
            CHECK(hash[0] == hash[1], "%s (variant %d), integrator %d: 1 and 2 threads differ", sph_wall_method_name(m),
                  variant, integ);
        }
    }
}

/* The 3D fast fluid loop (fluid3d.c: each pair once, packed, vectorised) agrees
 * with the 3D reference loop to rounding and finds the same pairs, for each
 * viscosity, kernel and pair form, on a lattice shaken by up to 0.45 d0 each
 * way with disturbed velocities and densities, alone (no walls) and beside
 * dynamic wall particles (masked entries, trimmed rows); and gives the same
 * bits on 1, 2 and 3 threads (its colours of rows). */
void test_fast_loop_matches_reference_3d(void)
{
    unsigned long long rng = 88172645463325252ull;
    for (int forms = 0; forms < 3; forms++)
    for (int kern = 0; kern <= SPH_KERNEL_WENDLAND; kern++)
    for (int layout = 0; layout < 3; layout++)
        for (int visc = 0; visc <= SPH_VISCOSITY_LAMINAR_SPS; visc++) {
            test_tank3 t;
            const double d0 = 0.01;
            test_tank3_init(&t, 14, 9, 8, d0);
            /* 2: h = 2 d0, about 130 neighbours in a half support, more than the fast loop lists at
             * once (fluid3d.c, GATHER3 = 64): its lists run in parts */
            if (layout == 2) t.def.h_over_d0 = 2.0;
            t.def.viscosity = (sph_viscosity)visc;
            t.def.kernel = (sph_kernel)kern;
            /* 1: DualSPHysics' three forms together; 2: the tensile correction alone */
            if (forms == 1) {
                t.def.momentum_form = SPH_MOMENTUM_RHO_PRODUCT;
                t.def.continuity_form = SPH_CONTINUITY_DENSITY_RATIO;
            }
            if (forms) t.def.tensile = 1;
            if (layout == 1) t.def.wall_method = "dynamic";
            if (layout != 1) t.def.n_walls = 0; /* the lattice alone (the non-discrete wall's set-up would cost the test most of its time) */
            const int n = t.def.n_particles;
            double *vel = calloc(3 * (size_t)n, sizeof(double));
            for (int i = 0; i < n; i++) {
                for (int d = 0; d < 3; d++) {
                    rng ^= rng << 13;
                    rng ^= rng >> 7;
                    rng ^= rng << 17;
                    const double u = (double)(rng >> 11) / 9007199254740992.0;
                    t.pos[3 * i + d] += 0.45 * d0 * (2.0 * u - 1.0);
                    vel[3 * i + d] = 0.3 * sin(1.3 * i + d);
                }
                t.rho[i] *= 1.0 + 0.01 * sin(2.3 * i);
            }
            t.def.vel = vel;
            sph_world *w[4] = {NULL, NULL, NULL, NULL}; /* fast on 1, 2, 3 threads; the reference */
            int ok = 1;
            for (int k = 0; k < 4 && ok; k++) {
                t.def.n_threads = k < 3 ? k + 1 : 2;
                ok = (w[k] = test_create(&t.def)) != NULL;
                if (ok) {
                    w[k]->reference_loops = k == 3;
                    REQUIRE(sph_compute_rates(w[k]) == SPH_OK, "rates: %s", sph_world_message(w[k]));
                }
            }
            if (ok) {
                const sph_world *fast = w[0], *ref = w[3];
                double amax = 0.0, da = 0.0, dmax = 0.0, dd = 0.0, tmax = 0.0, dt = 0.0;
                int same = 1;
                for (int i = 0; i < ref->n_fluid; i++) {
                    for (int d = 0; d < 3; d++) {
                        amax = fmax(amax, fabs(ref->rates.acc[d][i]));
                        da = fmax(da, fabs(fast->rates.acc[d][i] - ref->rates.acc[d][i]));
                        for (int k = 1; k < 3; k++) same &= w[k]->rates.acc[d][i] == fast->rates.acc[d][i];
                    }
                    dmax = fmax(dmax, fabs(ref->rates.drho[i]));
                    dd = fmax(dd, fabs(fast->rates.drho[i] - ref->rates.drho[i]));
                    if (visc == SPH_VISCOSITY_LAMINAR_SPS) /* SPS's stress: six components, fast vs reference */
                        for (int c = 0; c < 6; c++) {
                            tmax = fmax(tmax, fabs(ref->tau[c][i]));
                            dt = fmax(dt, fabs(fast->tau[c][i] - ref->tau[c][i]));
                            for (int k = 1; k < 3; k++) same &= w[k]->tau[c][i] == fast->tau[c][i];
                        }
                    for (int k = 1; k < 3; k++)
                        same &= w[k]->rates.drho[i] == fast->rates.drho[i] &&
                                w[k]->rates.diff_diag[i] == fast->rates.diff_diag[i];
                }
                MEASURED("forms %d, kernel %s, layout %d, viscosity %d: 3D fast vs reference loop: acceleration "
                         "%.2g, density rate %.2g (relative to the largest), %.0f pairs",
                         forms, sph_kernel_name(kern), layout, visc, da / amax, dd / dmax, ref->fluid_pairs);
                CHECK(da <= 1e-12 * amax && dd <= 1e-12 * dmax,
                      "forms %d, kernel %d, layout %d, viscosity %d: the 3D fast loop differs by %.3g / %.3g", forms,
                      kern, layout, visc, da / amax, dd / dmax);
                if (visc == SPH_VISCOSITY_LAMINAR_SPS) {
                    MEASURED("forms %d, kernel %s, layout %d: 3D SPS stress, fast vs reference: %.2g of the largest",
                             forms, sph_kernel_name(kern), layout, dt / tmax);
                    CHECK(tmax > 0.0 && dt <= 1e-12 * tmax, "layout %d: the 3D SPS stress differs by %.3g", layout,
                          dt / tmax);
                }
                CHECK(fast->fluid_pairs == ref->fluid_pairs && fast->fluid_pairs > 0, "layout %d: pairs %g vs %g",
                      layout, fast->fluid_pairs, ref->fluid_pairs);
                CHECK(fabs(fast->rates.visc_max - ref->rates.visc_max) <= 1e-12 * ref->rates.visc_max,
                      "viscosity %d: nu_max %.17g vs %.17g", visc, fast->rates.visc_max, ref->rates.visc_max);
                CHECK(same, "forms %d, kernel %d, layout %d, viscosity %d: 1, 2 and 3 threads differ", forms, kern,
                      layout, visc);
            }
            for (int k = 0; k < 4; k++) sph_world_destroy(w[k]);
            free(vel);
            test_tank3_free(&t);
        }
}

/* SPS's stress in 3D against Dalrymple & Rogers' closure evaluated by hand for a linear velocity
 * field v = A x (a full matrix, its trace not zero, so that every one of the six components and
 * the isotropic part are exercised). Inside the lattice, farther than the support from its sides,
 * the SPH velocity gradient is lambda A, lambda = -sum_j d0^3 F_j x_j^2 over the lattice's offsets
 * (the cube's symmetry makes that sum lambda I): 0.982 for the cubic spline, 0.985 for Wendland.
 * So S = lambda (A + A^T) / 2 and tau / rho must be
 *   nu_t (2 S - 2/3 tr(S) I) - 2/3 C_I d0^2 |S|^2 I, nu_t = (C_s d0)^2 |S|, |S| = sqrt(2 S:S),
 * to rounding, with both kernels. */
void test_sps_stress_3d(void)
{
    const double A[3][3] = {{0.7, -1.3, 0.4}, {2.1, -0.2, -0.9}, {0.5, 1.7, 0.3}}; /* [1/s] */
    for (int kern = 0; kern <= SPH_KERNEL_WENDLAND; kern++) {
        test_tank3 t;
        const double d0 = 0.01;
        test_tank3_init(&t, 11, 11, 11, d0);
        t.def.n_walls = 0;
        t.def.gravity[2] = 0.0;
        t.def.sound_speed = 10.0;
        t.def.viscosity = SPH_VISCOSITY_LAMINAR_SPS;
        t.def.kernel = (sph_kernel)kern;
        const int n = t.def.n_particles;
        double *vel = calloc(3 * (size_t)n, sizeof(double));
        for (int i = 0; i < n; i++) {
            t.rho[i] = 1000.0; /* every particle's volume d0^3 */
            for (int a = 0; a < 3; a++)
                for (int c = 0; c < 3; c++) vel[3 * i + a] += A[a][c] * t.pos[3 * i + c];
        }
        t.def.vel = vel;
        sph_world *w = test_create(&t.def);
        if (w) {
            REQUIRE(sph_compute_rates(w) == SPH_OK, "rates: %s", sph_world_message(w));
            /* the lattice's quadrature of the gradient, over the offsets inside the support */
            double lambda = 0.0;
            for (int i = -3; i <= 3; i++)
                for (int j = -3; j <= 3; j++)
                    for (int k = -3; k <= 3; k++) {
                        const double r = d0 * sqrt((double)(i * i + j * j + k * k));
                        if (r > 0.0 && r < 2.0 * w->h)
                            lambda -= d0 * d0 * d0 * sph_kernel_dwdr_of((sph_kernel)kern, 3, r, w->h) / r * (i * d0) *
                                      (i * d0);
                    }
            /* the closure by hand */
            double S[3][3], ss = 0.0;
            for (int a = 0; a < 3; a++)
                for (int c = 0; c < 3; c++) {
                    S[a][c] = 0.5 * lambda * (A[a][c] + A[c][a]);
                    ss += S[a][c] * S[a][c];
                }
            const double mag = sqrt(2.0 * ss), cs = 0.12 * d0, nut = cs * cs * mag;
            const double tr = S[0][0] + S[1][1] + S[2][2], iso = -(2.0 / 3.0) * 0.0066 * d0 * d0 * mag * mag;
            const int comp[6][2] = {{0, 0}, {0, 1}, {1, 1}, {0, 2}, {1, 2}, {2, 2}}; /* w->tau's order */
            double want[6], scale = 0.0;
            for (int c = 0; c < 6; c++) {
                const int a = comp[c][0], b = comp[c][1];
                want[c] = nut * (2.0 * S[a][b] - (a == b ? 2.0 / 3.0 * tr : 0.0)) + (a == b ? iso : 0.0);
                scale = fmax(scale, fabs(want[c]));
            }
            const double reach = 2.0 * w->h + 1e-9;
            double err = 0.0;
            int inside = 0;
            for (int i = 0; i < w->n_fluid; i++) {
                int in = 1;
                for (int d = 0; d < 3; d++) in &= w->pos[d][i] > reach && w->pos[d][i] < t.size[d] - reach;
                if (!in) continue;
                inside++;
                for (int c = 0; c < 6; c++) err = fmax(err, fabs(w->tau[c][i] - want[c]));
            }
            MEASURED("kernel %s: 3D SPS stress of v = A x, lambda %.6f, %d particles inside: %.3g of the largest "
                     "component (%.4g m^2/s^2)", sph_kernel_name(kern), lambda, inside, err / scale, scale);
            /* bound 1e-12: rounding (xz and yz swapped put it 6.7 % off; lambda itself is 3-4 % of the stress) */
            CHECK(inside >= 125 && err <= 1e-12 * scale, "kernel %s: the 3D SPS stress is %.3g off (of %.4g)",
                  sph_kernel_name(kern), err / scale, scale);
            sph_world_destroy(w);
        }
        free(vel);
        test_tank3_free(&t);
    }
}

/* SPHysics' and DualSPHysics' time-step rules in 3D against a brute-force evaluation over every
 * pair (test_dt_rules one dimension up): a Tait tank over dynamic wall particles, the fluid moving
 * up at 1.5 m/s and across at 0.2 m/s, so that the largest v.r/(r^2 + eta^2) comes from the floor's
 * wall particles and 10 |v|max is above c; the same dt on 1 and 2 threads. */
void test_dt_rules_3d(void)
{
    const double up = 1.5, across = 0.2;
    for (int rule = SPH_DT_SPHYSICS; rule <= SPH_DT_DUALSPHYSICS; rule++) {
        double dt_threads[2] = {0.0, 0.0};
        for (int threads = 1; threads <= 2; threads++) {
            test_tank3 t;
            test_tank3_init(&t, 6, 4, 4, 0.01);
            t.def.eos = SPH_EOS_TAIT;
            t.def.wall_method = "dynamic";
            t.def.dt_rule = (sph_dt_rule)rule;
            t.def.n_threads = threads;
            const int nf = t.def.n_particles;
            double *vel = calloc(3 * (size_t)nf, sizeof(double));
            for (int i = 0; i < nf; i++) {
                vel[3 * i] = across;
                vel[3 * i + 2] = up;
            }
            t.def.vel = vel;
            sph_world *w = test_create(&t.def);
            REQUIRE(w, "world");
            const int n = sph_world_particle_count(w);
            double *keep[7];
            const sph_field fields[7] = {SPH_FIELD_X, SPH_FIELD_Y, SPH_FIELD_Z, SPH_FIELD_VX, SPH_FIELD_VY, SPH_FIELD_VZ,
                                         SPH_FIELD_RHO};
            for (int k = 0; k < 7; k++) {
                const double *f;
                keep[k] = malloc((size_t)n * sizeof(double));
                REQUIRE(sph_world_field(w, fields[k], &f) == SPH_OK, "field");
                memcpy(keep[k], f, (size_t)n * sizeof(double));
            }
            REQUIRE(sph_world_step(w) == SPH_OK, "%s", sph_world_message(w));
            dt_threads[threads - 1] = sph_world_last_dt(w);
            if (threads == 1) {
                const double h = sph_world_h(w), c = sph_world_sound_speed(w), eta2 = 0.01 * h * h;
                const double *a[3];
                REQUIRE(sph_world_field(w, SPH_FIELD_AX, &a[0]) == SPH_OK && sph_world_field(w, SPH_FIELD_AY, &a[1]) == SPH_OK &&
                            sph_world_field(w, SPH_FIELD_AZ, &a[2]) == SPH_OK,
                        "acc");
                double rate = 0.0, rho_max = 0.0, f_max = -1.0;
                int k = -1, from_wall = 0;
                for (int i = 0; i < nf; i++) {
                    rho_max = fmax(rho_max, keep[6][i]);
                    for (int j = 0; j < n; j++) {
                        double r2 = 0.0, vr = 0.0;
                        for (int d = 0; d < 3; d++) {
                            const double dd = keep[d][i] - keep[d][j];
                            r2 += dd * dd;
                            vr += dd * (keep[3 + d][i] - keep[3 + d][j]);
                        }
                        if (!(r2 < 4.0 * h * h && r2 > 1e-18)) continue;
                        if (vr / (r2 + eta2) > rate) {
                            rate = vr / (r2 + eta2);
                            from_wall = j >= nf;
                        }
                    }
                    const double fa = sqrt(a[0][i] * a[0][i] + a[1][i] * a[1][i] + (a[2][i] + 9.81) * (a[2][i] + 9.81));
                    if (fa >= f_max) {
                        f_max = fa;
                        k = i;
                    }
                }
                const double vmax = sqrt(up * up + across * across);
                const double dt_1 = rule == SPH_DT_SPHYSICS
                                        ? sqrt(h / sqrt(a[0][k] * a[0][k] + a[1][k] * a[1][k] + a[2][k] * a[2][k]))
                                        : sqrt(h / f_max);
                const double speed = rule == SPH_DT_SPHYSICS ? c * pow(rho_max / 1000.0, 3.0) : fmax(c, 10.0 * vmax);
                const double want = 0.2 * fmin(dt_1, h / (speed + h * rate));
                MEASURED("%s rule, 3D: dt = %.6g s (brute force %.6g s; largest v.r/(r^2+eta^2) %.4g 1/s, from a "
                         "wall particle: %d; speed %.4g m/s)",
                         sph_dt_rule_name(rule), dt_threads[0], want, rate, from_wall, speed);
                CHECK(from_wall && rate > 0.0, "the wall particles should set the pair rate here");
                CHECK(rule != SPH_DT_DUALSPHYSICS || 10.0 * vmax > c, "the test needs 10 |v| above c: %g", c);
                CHECK(fabs(dt_threads[0] - want) <= 1e-12 * want, "dt %.17g, want %.17g", dt_threads[0], want);
            }
            for (int q = 0; q < 7; q++) free(keep[q]);
            free(vel);
            sph_world_destroy(w);
            test_tank3_free(&t);
        }
        CHECK(dt_threads[0] == dt_threads[1], "%s: dt %.17g on 1 thread, %.17g on 2", sph_dt_rule_name(rule),
              dt_threads[0], dt_threads[1]);
    }
}

/* What 3D refuses, each naming its field */
void test_bad_input_3d(void)
{
    struct {
        const char *what;
        sph_status status;
        const char *field;
    } cases[] = {
        {"2d_only", SPH_ERR_UNSUPPORTED, "def.wall_method"}, /* skipped while every method steps in 3D */
        {"periodic_y", SPH_ERR_UNSUPPORTED, "def.periodic_lo[1]"},
        {"periodic_walls", SPH_ERR_INVALID, "meets the periodic sides of x"}, /* the tank's x walls */
        {"span_zero", SPH_ERR_INVALID, "def.walls[1]"},
        {"span_skew", SPH_ERR_INVALID, "def.walls[1]"},
        {"normal_skew", SPH_ERR_INVALID, "def.walls[1].normal"},
        {"span_nan", SPH_ERR_INVALID, "def.walls[1].span"},
        {"outside", SPH_ERR_INVALID, "def.pos"},
        /* the repulsive wall steps in 3D with every parameter; scale = swl needs gravity there as in 2D */
        {"swl_no_gravity", SPH_ERR_INVALID, "repulsive scale = swl"},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        test_tank3 t;
        test_tank3_init(&t, 4, 4, 4, 0.01);
        const char *what = cases[c].what;
        if (!strcmp(what, "2d_only")) { /* the first method of the list that steps in 2D only, if any is left */
            t.def.wall_method = NULL;
            for (int m = 0; m < sph_wall_method_count() && !t.def.wall_method; m++)
                if (!(sph_wall_method_dims(m) & 8)) t.def.wall_method = sph_wall_method_name(m);
            if (!t.def.wall_method) { /* every method steps in 3D: no method to refuse, the other cases still run */
                MEASURED("bad_input_3d: every wall method steps in 3D, no method refusal to check");
                test_tank3_free(&t);
                continue;
            }
        }
        if (!strcmp(what, "periodic_y")) t.def.periodic_hi[1] = 0.04;
        if (!strcmp(what, "periodic_walls")) t.def.periodic_hi[0] = 0.08; /* at least 4h, holding the fluid */
        if (!strcmp(what, "span_zero")) t.walls[1].span[2] = 0.0;
        if (!strcmp(what, "span_skew")) t.walls[1].span[1] = 0.01;
        if (!strcmp(what, "normal_skew")) t.walls[1].normal[2] = 0.1;
        if (!strcmp(what, "span_nan")) t.walls[1].span[0] = NAN;
        if (!strcmp(what, "outside")) t.pos[2] = -0.001;
        const sph_param_value swl[1] = {{"scale", 1.0}};
        if (!strcmp(what, "swl_no_gravity")) {
            t.def.wall_method = "repulsive";
            t.def.gravity[2] = 0.0;
            t.def.sound_speed = 10.0;
            t.def.wall_params = swl;
            t.def.n_wall_params = 1;
        }
        sph_world *w = NULL;
        const sph_status st = sph_world_create(&t.def, &w);
        CHECK(st == cases[c].status, "%s: status %d (%s)", what, (int)st, sph_world_message(w));
        CHECK(strstr(sph_world_message(w), cases[c].field) != NULL, "%s: '%s' does not name %s", what,
              sph_world_message(w), cases[c].field);
        sph_world_destroy(w);
        test_tank3_free(&t);
    }
}

/* adami in 3D: the wall particles fill the kernel support behind every face, edge and corner of the
 * tank with the cubic lattice. Every site (i + 1/2, j + 1/2, k + 1/2) d0 of the solid within `rows`
 * d0 of the tank's walls, below the fluid's top, holds one wall particle (the edges' and corners'
 * whole blocks too), for the default rows (2 at h = 1.2 d0) and for 3; no two wall particles share
 * a site. A missing edge or corner leaks the fluid there (Adami needs it). */
void test_adami_3d_corners_filled(void)
{
    for (int layers = 0; layers <= 3; layers += 3) {
        test_tank3 t;
        test_tank3_init(&t, 6, 4, 4, 0.01);
        t.def.wall_method = "adami";
        t.def.n_threads = 1;
        const sph_param_value pv[1] = {{"layers", (double)layers}};
        t.def.wall_params = pv;
        t.def.n_wall_params = 1;
        sph_world *w = test_create(&t.def);
        if (!w) {
            test_tank3_free(&t);
            return;
        }
        const double d0 = 0.01, two_h = 2.0 * sph_world_h(w), X = t.size[0], Y = t.size[1], H = t.size[2];
        const int rows = layers ? layers : 2; /* ceil((2.4 - 0.5) d0 / d0) */
        const double *x, *y, *z;
        sph_world_field(w, SPH_FIELD_X, &x);
        sph_world_field(w, SPH_FIELD_Y, &y);
        sph_world_field(w, SPH_FIELD_Z, &z);
        const int nf = sph_world_fluid_count(w), n = sph_world_particle_count(w);
        int missing = 0, sites = 0, doubled = 0, corner_sites = 0, near = 0;
        for (int k = -rows; k < 4; k++)
            for (int j = -rows; j < 4 + rows; j++)
                for (int i = -rows; i < 6 + rows; i++) {
                    const double s[3] = {(i + 0.5) * d0, (j + 0.5) * d0, (k + 0.5) * d0};
                    const int in_fluid = s[0] > 0.0 && s[0] < X && s[1] > 0.0 && s[1] < Y && s[2] > 0.0;
                    if (in_fluid) continue;
                    /* outside the fluid's box [0, X] x [0, Y] x [0, H] along each axis */
                    const double ex = fmax(0.0, fmax(-s[0], s[0] - X)), ey = fmax(0.0, fmax(-s[1], s[1] - Y));
                    const double ez = fmax(0.0, fmax(-s[2], s[2] - H));
                    sites++;
                    near += ex * ex + ey * ey + ez * ez < two_h * two_h;
                    corner_sites += (ex > 0.0) + (ey > 0.0) + (ez > 0.0) >= 2;
                    int found = 0;
                    for (int q = nf; q < n; q++)
                        found += fabs(x[q] - s[0]) < 1e-9 && fabs(y[q] - s[1]) < 1e-9 && fabs(z[q] - s[2]) < 1e-9;
                    missing += found == 0;
                    doubled += found > 1;
                }
        MEASURED("adami 3D, %d rows: %d lattice sites of the rows below the fluid's top (%d within 2h of its box, %d on "
                 "edges and corners), %d missing, %d doubled; %d wall particles", rows, sites, near, corner_sites,
                 missing, doubled, n - nf);
        CHECK(sites > 0 && corner_sites > 0 && missing == 0 && doubled == 0,
              "%d rows: %d of %d sites missing, %d doubled", rows, missing, sites, doubled);
        sph_world_destroy(w);
        test_tank3_free(&t);
    }
}

/* A wall method's `safety` = 0.01 on two lone particles at rest, d0/4 above the floor: one mid-floor,
 * one d0/4 from the wall x = 0 too. Verlet's first evaluation is at the positions given, with and
 * without the push, which must differ by Monaghan's (1994) form from each plane the particle is within
 * d0/2 of (the floor's; near the edge, x = 0's too), and by nothing along x mid-floor. */
static void check_safety_push(const char *method)
{
    double az[2][2], ax[2][2];
    for (int on = 0; on < 2; on++) {
        test_tank3 t;
        test_tank3_init(&t, 6, 4, 4, 0.01);
        t.def.wall_method = method;
        t.def.n_threads = 1;
        t.def.sound_speed = 10.0;
        t.def.n_particles = 2;
        const double at[6] = {0.03, 0.02, 0.0025, 0.0025, 0.02, 0.0025};
        memcpy(t.pos, at, sizeof at);
        t.rho[0] = t.rho[1] = 1000.0;
        const sph_param_value pv[1] = {{"safety", 0.01}};
        t.def.wall_params = on ? pv : NULL;
        t.def.n_wall_params = on;
        sph_world *w = test_create(&t.def);
        if (!w) {
            test_tank3_free(&t);
            return;
        }
        CHECK(sph_world_step(w) == SPH_OK, "%s: %s", method, sph_world_message(w));
        const double *a[3];
        sph_world_field(w, SPH_FIELD_AX, &a[0]);
        sph_world_field(w, SPH_FIELD_AZ, &a[2]);
        for (int i = 0; i < 2; i++) {
            az[on][i] = a[2][i];
            ax[on][i] = a[0][i];
        }
        sph_world_destroy(w);
        test_tank3_free(&t);
    }
    /* D (q^4 - q^2) / l at l = r0/2, r0 = d0/2: q = 2, D = 0.01 c^2 */
    const double push = 0.01 * 100.0 * 12.0 / 0.0025;
    for (int i = 0; i < 2; i++) CHECK_REL(az[1][i] - az[0][i], push, 1e-9, 0.0);
    CHECK_REL(ax[1][1] - ax[0][1], push, 1e-9, 0.0);
    CHECK(ax[1][0] == ax[0][0], "%s mid-floor: no push along x (%.17g, %.17g)", method, ax[1][0], ax[0][0]);
}

/* adami in 3D: every option of the method steps (each changes the run: it is wired) on the small
 * tank; and `safety` pushes a particle d0/4 above the floor by Monaghan's (1994) form from the floor's
 * plane (on a particle near an edge, from both planes). */
void test_adami_3d_options(void)
{
    static const sph_param_value options[][1] = {
        {{"slip", 1}}, {{"continuity", 1}}, {{"wall_pressure", 1}}, {{"safety", 0.01}}, {{"layers", 3}},
        {{"depth", 0.25}},
    };
    const int n_opt = (int)(sizeof options / sizeof options[0]);
    unsigned long long base = 0;
    for (int o = -1; o < n_opt; o++) {
        test_tank3 t;
        test_tank3_init(&t, 6, 4, 4, 0.01);
        t.def.wall_method = "adami";
        t.def.n_threads = 1;
        if (o >= 0) {
            t.def.wall_params = options[o];
            t.def.n_wall_params = 1;
        }
        sph_world *w = test_create(&t.def);
        if (!w) {
            test_tank3_free(&t);
            return;
        }
        sph_status st = SPH_OK;
        for (int s = 0; s < 60 && !st; s++) st = sph_world_step(w);
        const char *name = o >= 0 ? options[o][0].name : "defaults";
        CHECK(st == SPH_OK, "%s: %s", name, sph_world_message(w));
        const unsigned long long hsh = test_state_hash(w);
        if (o < 0) base = hsh;
        else CHECK(hsh != base, "adami.%s changes nothing in 3D", name);
        sph_world_destroy(w);
        test_tank3_free(&t);
    }
    check_safety_push("adami");
}

/* The non-discrete wall's `safety` in 3D: the same push as Adami's, after the division by gamma (its
 * value is the form's whatever gamma is). */
void test_nondiscrete_3d_safety(void) { check_safety_push("nondiscrete"); }

/* The boundary particles' densities after one evaluation of the small 3D tank at rest, its fluid
 * on the hydrostatic lattice rho0 (1 + g (H - z)/c^2) (test_tank3_init): against that profile at
 * the particles themselves, / its excess rho0 g H / c^2, over those under the floor's plane (the
 * floor, and past its edges the tank's bottom edges and corners) and over the side walls' below
 * H - 2h (the ghost nodes' supports inside the fluid): worst and RMS; the number of each. */
typedef struct mdbc3_profile {
    double worst_floor, rms_floor, worst_side, rms_side, worst_p;
    int n_floor, n_edge, n_side;
} mdbc3_profile;

static mdbc3_profile mdbc3_extrapolated(const sph_param_value *pv, int npv)
{
    mdbc3_profile r = {0};
    test_tank3 t;
    test_tank3_init(&t, 8, 6, 8, 0.01);
    t.def.wall_method = "mdbc";
    t.def.n_threads = 1;
    t.def.wall_params = pv;
    t.def.n_wall_params = npv;
    sph_world *w = test_create(&t.def);
    if (!w) {
        test_tank3_free(&t);
        r.worst_floor = INFINITY;
        return r;
    }
    const sph_status st = sph_compute_rates(w);
    CHECK(st == SPH_OK, "rates: %s", sph_world_message(w));
    if (st != SPH_OK) r.worst_floor = INFINITY;
    const double rho0 = 1000.0, g = 9.81, H = t.size[2], c = sph_world_sound_speed(w), two_h = 2.0 * w->h;
    const double excess = rho0 * g * H / (c * c);
    double s_floor = 0.0, s_side = 0.0;
    for (int i = w->n_fluid; i < w->n; i++) {
        const double x = w->pos[0][i], y = w->pos[1][i], z = w->pos[2][i];
        const double want = rho0 * (1.0 + g * (H - z) / (c * c)), e = fabs(w->rho[i] - want) / excess;
        if (z < 0.0) {
            r.n_floor++;
            r.n_edge += x < 0.0 || x > t.size[0] || y < 0.0 || y > t.size[1];
            r.worst_floor = fmax(r.worst_floor, e);
            s_floor += e * e;
            r.worst_p = fmax(r.worst_p, fabs(w->p[i] - rho0 * g * (H - z)) / (rho0 * g * H));
        } else if (z < H - two_h) {
            r.n_side++;
            r.worst_side = fmax(r.worst_side, e);
            s_side += e * e;
        }
    }
    r.rms_floor = r.n_floor ? sqrt(s_floor / r.n_floor) : INFINITY;
    r.rms_side = r.n_side ? sqrt(s_side / r.n_side) : INFINITY;
    sph_world_destroy(w);
    test_tank3_free(&t);
    return r;
}

void test_mdbc_3d_extrapolation(void)
{
    /* vel0 (English et al. 2022): the first-order corrected interpolation at the ghost node (the
     * 4 x 4 system) reproduces a linear field exactly, whatever part of the support the fluid
     * fills, and rho_g + (x_b - x_g) . grad rho_g carries it to the particle: the hydrostatic
     * profile at every boundary particle under the floor (face, bottom edges, corners) and on the
     * side walls below H - 2h, to rounding. Measured: worst 8.4e-13 of the excess rho0 g H/c^2 under
     * the floor (240 particles, 144 of them past its edges), 8.9e-13 on the side walls (432), the
     * pressure 8.6e-13 of rho0 g H; bounds 1e-9 (rounding + a factor 1000). Without the gradient
     * term (rho_b = rho_g, the break check) worst 0.375, RMS 0.28 under the floor (the floor and
     * pressure checks fail; the side walls' ghost nodes are level with their particles). */
    const mdbc3_profile v = mdbc3_extrapolated(NULL, 0);
    MEASURED("mdbc 3D, vel0, hydrostatic lattice: boundary density off rho0 (1 + g (H - z_b)/c^2) by worst %.3g, RMS "
             "%.3g of rho0 g H/c^2 under the floor (%d, %d past its edges), worst %.3g on the side walls (%d); "
             "pressure worst %.3g of rho0 g H",
             v.worst_floor, v.rms_floor, v.n_floor, v.n_edge, v.worst_side, v.n_side, v.worst_p);
    CHECK(v.n_floor == 2 * (8 + 4) * (6 + 4) && v.n_edge > 0 && v.n_side > 0, "mdbc 3D: %d, %d, %d particles",
          v.n_floor, v.n_edge, v.n_side);
    CHECK(v.worst_floor < 1e-9, "mdbc 3D vel0: floor's boundary density off the profile by %.3g", v.worst_floor);
    CHECK(v.worst_side < 1e-9, "mdbc 3D vel0: side walls' boundary density off the profile by %.3g", v.worst_side);
    CHECK(v.worst_p < 1e-9, "mdbc 3D vel0: floor's boundary pressure off rho0 g (H - z) by %.3g", v.worst_p);

    /* the Shepard fallback forced (det_limit above any det, as 2D's test): zeroth order at the ghost
     * node, not extrapolated; measured RMS 0.288 (worst 0.376) of the excess under the floor: far
     * off, bound 0.05 from below */
    const sph_param_value fb[1] = {{"det_limit", 1e30}};
    const mdbc3_profile s = mdbc3_extrapolated(fb, 1);
    MEASURED("mdbc 3D, Shepard fallback everywhere: worst %.3g, RMS %.3g under the floor", s.worst_floor, s.rms_floor);
    CHECK(s.rms_floor > 0.05, "mdbc 3D fallback: RMS %.3g, should be far off the profile", s.rms_floor);

    /* noslip (DualSPHysics' mDBC2): rho_g of the 4 x 4 system, the pressure cloned along the normal with
     * rho0 g: also exact on this lattice (the conditioning passes everywhere it is measured). Measured
     * worst 3.6e-13 under the floor, 4.3e-13 on the side walls; bound 1e-9. */
    const sph_param_value ns[1] = {{"slip", 1.0}};
    const mdbc3_profile m2 = mdbc3_extrapolated(ns, 1);
    MEASURED("mdbc 3D, noslip: worst %.3g, RMS %.3g under the floor; worst %.3g on the side walls", m2.worst_floor,
             m2.rms_floor, m2.worst_side);
    CHECK(m2.worst_floor < 1e-9 && m2.worst_side < 1e-9, "mdbc 3D noslip: off the profile by %.3g under the floor, "
          "%.3g on the side walls", m2.worst_floor, m2.worst_side);
}

/* mdbc in 3D: every option steps and changes the run (it is wired), on the small tank, its fluid
 * thrown up at 0.2 m/s (the floor's ghost nodes then extrapolate below rho0, where rho_min acts) */
void test_mdbc_3d_options(void)
{
    static const sph_param_value options[][1] = {
        {{"slip", 1}}, {{"slip", 2}}, {{"threshold", 0.9}}, {{"det_limit", 1e30}}, {{"rho_min", 1}}, {{"layers", 3}},
    };
    const int n_opt = (int)(sizeof options / sizeof options[0]);
    unsigned long long base = 0;
    for (int o = -1; o < n_opt; o++) {
        test_tank3 t;
        test_tank3_init(&t, 6, 4, 4, 0.01);
        t.def.wall_method = "mdbc";
        t.def.n_threads = 1;
        double *vel = calloc(3 * (size_t)t.def.n_particles, sizeof(double));
        for (int i = 0; i < t.def.n_particles; i++) vel[3 * i + 2] = 0.2;
        t.def.vel = vel;
        if (o >= 0) {
            t.def.wall_params = options[o];
            t.def.n_wall_params = 1;
        }
        sph_world *w = test_create(&t.def);
        free(vel);
        if (!w) {
            test_tank3_free(&t);
            return;
        }
        sph_status st = SPH_OK;
        for (int s = 0; s < 60 && !st; s++) st = sph_world_step(w);
        const char *name = o >= 0 ? options[o][0].name : "defaults";
        CHECK(st == SPH_OK, "%s: %s", name, sph_world_message(w));
        const unsigned long long hsh = test_state_hash(w);
        if (o < 0) base = hsh;
        else CHECK(hsh != base, "mdbc.%s = %g changes nothing in 3D", name, options[o][0].value);
        sph_world_destroy(w);
        test_tank3_free(&t);
    }
}
