/* A still tank with every wall method, enumerated from the library's list:
 * after settling the pressure at the bottom is rho g H, the water hardly
 * moves, it keeps its distance from the walls, and nothing leaks. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cases.h"
#include "test.h"

typedef struct tank_figures {
    double p_bottom_error;  /* |mean bottom pressure / rho g H - 1| over the measuring window */
    double max_speed;       /* largest fluid speed in the window [m/s] */
    double gap_min, gap_mean; /* fluid-wall gap over the window, in d0: smallest and mean nearest distance */
    int ok;
} tank_figures;

/* Distance of the nearest fluid particle to each wall, in d0: smallest over
 * walls and the mean over walls. */
static void wall_gaps(const sph_world *w, const test_tank *t, double *gmin, double *gmean)
{
    const double *x, *y;
    sph_world_field(w, SPH_FIELD_X, &x);
    sph_world_field(w, SPH_FIELD_Y, &y);
    const int n = sph_world_fluid_count(w);
    double near[3] = {INFINITY, INFINITY, INFINITY};
    for (int i = 0; i < n; i++) {
        near[0] = fmin(near[0], y[i]);
        near[1] = fmin(near[1], x[i]);
        near[2] = fmin(near[2], t->width - x[i]);
    }
    const double d0 = t->def.d0;
    *gmin = fmin(near[0], fmin(near[1], near[2])) / d0;
    *gmean = (near[0] + near[1] + near[2]) / (3.0 * d0);
}

/* Bottom pressure: particles of the lowest layer (y < 1.5 d0), their
 * pressure carried hydrostatically to y = 0. Side columns (2 d0) excluded. */
static double bottom_pressure(const sph_world *w, const test_tank *t)
{
    const double *x, *y, *p;
    sph_world_field(w, SPH_FIELD_X, &x);
    sph_world_field(w, SPH_FIELD_Y, &y);
    sph_world_field(w, SPH_FIELD_P, &p);
    const double d0 = t->def.d0;
    double s = 0.0;
    int cnt = 0;
    for (int i = 0; i < sph_world_fluid_count(w); i++)
        if (y[i] < 1.5 * d0 && x[i] > 2 * d0 && x[i] < t->width - 2 * d0) {
            s += p[i] + 1000.0 * 9.81 * y[i];
            cnt++;
        }
    return cnt ? s / cnt : NAN;
}

static tank_figures run_tank(const char *method, sph_kernel kernel, double settle, double until)
{
    tank_figures r = {0};
    test_tank t;
    test_tank_init(&t, 40, 20, 0.005);
    t.def.wall_method = method;
    t.def.kernel = kernel;
    sph_world *w = test_create(&t.def);
    if (!w) {
        test_tank_free(&t);
        return r;
    }
    sph_status st = sph_world_advance(w, settle, 0);
    CHECK(st == SPH_OK, "%s: settling: %s", method, sph_world_message(w));
    double psum = 0.0, gsum = 0.0;
    int samples = 0;
    r.gap_min = INFINITY;
    const double rho_g_h = 1000.0 * 9.81 * t.depth;
    for (double tt = settle + 0.025; st == SPH_OK && tt <= until + 1e-9; tt += 0.025) {
        st = sph_world_advance(w, tt, 0);
        CHECK(st == SPH_OK, "%s: %s", method, sph_world_message(w));
        sph_diagnostics dg;
        sph_world_diagnostics(w, &dg);
        r.max_speed = fmax(r.max_speed, dg.max_speed);
        psum += bottom_pressure(w, &t);
        double gmin, gmean;
        wall_gaps(w, &t, &gmin, &gmean);
        r.gap_min = fmin(r.gap_min, gmin);
        gsum += gmean;
        samples++;
    }
    r.p_bottom_error = fabs(psum / samples / rho_g_h - 1.0);
    r.gap_mean = gsum / samples;
    r.ok = st == SPH_OK;
    sph_world_destroy(w);
    test_tank_free(&t);
    return r;
}

/* Bounds: the measured figure (in the comment) with a margin. A method not
 * listed here is held to the first row; if it cannot meet it, measure it
 * and add its row. */
typedef struct tank_bounds {
    const char *method;
    double p_error, max_speed, gap_min, gap_max;
} tank_bounds;
static const tank_bounds bounds[] = {
    /* measured: 0.0175, 0.053 m/s, gap 0.28 .. 0.30 d0 */
    {"nondiscrete", 0.035, 0.10, 0.15, 0.45},
    /* measured: 0.0155, 0.096 m/s, gap 0.39 .. 0.42 d0 (depth 0.5, rho_min rho0; before: 0.023,
     * 0.075 m/s, 0.23 .. 0.27 d0) */
    {"dynamic", 0.045, 0.15, 0.12, 0.45},
    /* measured: 0.168, 0.32 m/s, gap 0.71 .. 0.77 d0 (depth 0.5, spacing 1, eps_u 40; before:
     * 0.297, 0.55 m/s, 0.88 .. 1.15 d0): the repulsion holds the fluid off the wall and
     * nothing supports it along a side wall */
    {"repulsive", 0.40, 0.80, 0.5, 1.5},
    /* measured: 0.0150, 0.0135 m/s, gap 0.433 .. 0.475 d0: the wall particles continue the fluid's
     * lattice, so the fluid keeps its d0/2 from the wall line */
    {"adami", 0.03, 0.04, 0.3, 0.6},
    /* measured: 0.0077, 0.027 m/s, gap 0.38 .. 0.43 d0 (Verlet, slip vel0; symplectic 0.0083, 0.027 m/s,
     * 0.39 .. 0.44 d0; noslip 0.0079, 0.026 m/s): the extrapolated wall pressure holds the
     * fluid near the ideal 0.5 d0 */
    {"mdbc", 0.016, 0.055, 0.3, 0.48},
};

/* The same tank with the Wendland kernel (kernel = wendland). At h = 1.2 d0
 * its lattice gradient gain, sum_j V_j (x_j - x_i) dW/dx, is 0.964 on the
 * square lattice (the cubic spline's 0.991), so the pressure that holds the
 * water up is some 3 % off for every wall method. */
static const tank_bounds wendland_bounds[] = {
    /* measured: 0.0263, 0.060 m/s, gap 0.315 .. 0.359 d0 */
    {"nondiscrete", 0.05, 0.12, 0.15, 0.45},
    /* measured: 0.0297, 0.061 m/s, gap 0.382 .. 0.414 d0 */
    {"dynamic", 0.06, 0.12, 0.12, 0.45},
    /* measured: 0.168, 0.28 m/s, gap 0.651 .. 0.718 d0 */
    {"repulsive", 0.40, 0.80, 0.5, 1.5},
    /* measured: 0.0309, 0.042 m/s, gap 0.353 .. 0.367 d0 */
    {"adami", 0.06, 0.085, 0.2, 0.6},
    /* measured: 0.0344, 0.061 m/s, gap 0.344 .. 0.390 d0 */
    {"mdbc", 0.07, 0.12, 0.2, 0.48},
};

void test_still_tank_every_method(void)
{
    for (int kern = 0; kern <= SPH_KERNEL_WENDLAND; kern++)
    for (int m = 0; m < sph_wall_method_count(); m++) {
        const char *name = sph_wall_method_name(m);
        const tank_bounds *table = kern == SPH_KERNEL_WENDLAND ? wendland_bounds : bounds;
        const size_t rows = kern == SPH_KERNEL_WENDLAND ? sizeof wendland_bounds / sizeof wendland_bounds[0]
                                                        : sizeof bounds / sizeof bounds[0];
        const tank_bounds *bd = &table[0];
        for (size_t k = 0; k < rows; k++)
            if (strcmp(table[k].method, name) == 0) bd = &table[k];
        /* settle 1 s (about 10 sloshing periods of the 0.2 m tank), measure to 1.5 s */
        tank_figures r = run_tank(name, (sph_kernel)kern, 1.0, 1.5);
        MEASURED("%s, kernel %s: bottom pressure error %.4f, max speed %.4f m/s, wall gap min %.3f d0 mean %.3f d0",
                 name, sph_kernel_name(kern), r.p_bottom_error, r.max_speed, r.gap_min, r.gap_mean);
        CHECK(r.ok, "%s: the run stopped (a particle crossed a wall or the run blew up)", name);
        CHECK(r.p_bottom_error < bd->p_error, "%s: bottom pressure off by %.4f of rho g H", name, r.p_bottom_error);
        /* spurious speed, against sqrt(g H) = 1 m/s */
        CHECK(r.max_speed < bd->max_speed, "%s: spurious speed %.4f m/s", name, r.max_speed);
        /* nothing on or behind a wall, nothing held far off it; the ideal gap is 0.5 d0 */
        CHECK(r.gap_min > bd->gap_min, "%s: a particle came within %.3f d0 of a wall", name, r.gap_min);
        CHECK(r.gap_mean < bd->gap_max, "%s: the fluid stands %.3f d0 off the walls", name, r.gap_mean);
    }
}
