/* The fluid options a reference code's settings need: Tait's equation of
 * state and XSPH. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cases.h"
#include "internal.h"
#include "test.h"

/* Tait: the pressure, its compressive energy (against a quadrature of
 * P/rho^2), and the hydrostatic start it gives a still tank. */
void test_eos_tait(void)
{
    test_tank t;
    test_tank_init(&t, 10, 4, 0.01);
    t.def.eos = SPH_EOS_TAIT;
    t.def.rho = NULL;
    sph_world *w = test_create(&t.def);
    REQUIRE(w, "world");
    const int n = t.def.n_particles;
    double *rho = malloc((size_t)n * sizeof *rho);
    for (int i = 0; i < n; i++) rho[i] = 1000.0 * (1.0 + 0.002 * (i % 7) - 0.004);
    REQUIRE(sph_world_set_field(w, SPH_FIELD_RHO, rho, n) == SPH_OK, "%s", sph_world_message(w));
    const double c = sph_world_sound_speed(w), B = c * c * 1000.0 / 7.0;
    const double *p;
    REQUIRE(sph_world_field(w, SPH_FIELD_P, &p) == SPH_OK, "field p");
    double worst = 0.0, energy = 0.0;
    for (int i = 0; i < n; i++) {
        const double want = B * (pow(rho[i] / 1000.0, 7.0) - 1.0);
        worst = fmax(worst, fabs(p[i] - want) / (B * 1e-3));
        /* e = int_rho0^rho P/s^2 ds, Simpson's rule on 200 panels */
        const double a = 1000.0, b = rho[i], hq = (b - a) / 200.0;
        double s = 0.0;
        for (int k = 0; k <= 200; k++) {
            const double r = a + k * hq, f = B * (pow(r / 1000.0, 7.0) - 1.0) / (r * r);
            s += f * (k == 0 || k == 200 ? 1.0 : k % 2 ? 4.0 : 2.0);
        }
        energy += 1000.0 * 0.01 * 0.01 * s * hq / 3.0;
    }
    CHECK(worst < 1e-9, "Tait pressure off by %.3g of B 1e-3", worst);
    sph_diagnostics dg;
    REQUIRE(sph_world_diagnostics(w, &dg) == SPH_OK, "diagnostics");
    CHECK_REL(dg.internal, energy, 1e-8, 1e-300);
    /* the inverse: a pressure goes to the density that gives it back */
    CHECK_REL(sph_eos_pressure(w, sph_eos_density(w, 12345.0)), 12345.0, 1e-12, 1e-300);
    sph_world_destroy(w);
    free(rho);
    test_tank_free(&t);
}

/* XSPH: one Euler step with eps moves each particle by dt eps sum_j
 * m_j / rho_ij (v_j - v_i) W_ij more than without; every other rate is the
 * same, since XSPH acts on the positions only. */
void test_xsph_displacement(void)
{
    const double eps = 0.5;
    test_tank t;
    test_tank_init(&t, 12, 6, 0.01);
    t.def.gravity[1] = 0.0;
    t.def.sound_speed = 10.0;
    const int n = t.def.n_particles;
    double *vel = calloc(2 * (size_t)n, sizeof *vel);
    for (int i = 0; i < n; i++) {
        vel[2 * i] = 0.05 * sin(1.3 * i);
        vel[2 * i + 1] = 0.05 * cos(0.7 * i);
    }
    t.def.vel = vel;
    t.def.dt_fixed = 1e-4;
    sph_world *plain = test_create(&t.def);
    t.def.xsph = eps;
    sph_world *smooth = test_create(&t.def);
    REQUIRE(plain && smooth, "worlds");
    REQUIRE(sph_world_step(plain) == SPH_OK && sph_world_step(smooth) == SPH_OK, "steps");
    const double *xp, *yp, *xs, *ys;
    sph_world_field(plain, SPH_FIELD_X, &xp);
    sph_world_field(plain, SPH_FIELD_Y, &yp);
    sph_world_field(smooth, SPH_FIELD_X, &xs);
    sph_world_field(smooth, SPH_FIELD_Y, &ys);
    const double h = 1.2 * 0.01, m = 1000.0 * 0.01 * 0.01;
    double worst = 0.0, largest = 0.0;
    for (int i = 0; i < n; i++) {
        double cx = 0.0, cy = 0.0;
        for (int j = 0; j < n; j++) {
            const double r = hypot(t.pos[2 * i] - t.pos[2 * j], t.pos[2 * i + 1] - t.pos[2 * j + 1]);
            const double f = m / (0.5 * (t.rho[i] + t.rho[j])) * sph_kernel_w(2, r, h);
            cx += f * (vel[2 * j] - vel[2 * i]);
            cy += f * (vel[2 * j + 1] - vel[2 * i + 1]);
        }
        const double dx = xs[i] - xp[i] - 1e-4 * eps * cx, dy = ys[i] - yp[i] - 1e-4 * eps * cy;
        worst = fmax(worst, hypot(dx, dy));
        largest = fmax(largest, 1e-4 * eps * hypot(cx, cy));
    }
    MEASURED("largest XSPH displacement %.3g m, largest disagreement %.3g m", largest, worst);
    CHECK(largest > 1e-7, "the test needs XSPH to move the particles, largest %.3g m", largest);
    CHECK(worst < 1e-9 * largest + 1e-15, "XSPH displacement off by %.3g m (of %.3g)", worst, largest);
    sph_world_destroy(plain);
    sph_world_destroy(smooth);
    free(vel);
    test_tank_free(&t);
}

/* SPHysics' time-step rule (variable_time_step_2D.f) against a brute-force
 * evaluation over every pair, on a Tait tank over dynamic wall particles
 * moving up at 0.5 m/s: the fluid's own pairs then have v_ij.r_ij = 0, so the
 * largest v.r/(r^2 + eta^2) comes from the floor's wall particles, which the
 * rule must take in. Verlet evaluates the rates once, at the step's start,
 * so the accelerations read after the step are the ones the rule saw. */
void test_dt_rule_sphysics(void)
{
    test_tank t;
    test_tank_init(&t, 10, 6, 0.01);
    t.def.eos = SPH_EOS_TAIT;
    t.def.wall_method = "dynamic";
    t.def.n_threads = 1;
    const int nf = t.def.n_particles;
    double *vel = calloc(2 * (size_t)nf, sizeof(double));
    for (int i = 0; i < nf; i++) vel[2 * i + 1] = 0.5;
    t.def.vel = vel;
    double dts[2];
    for (int rule = 0; rule < 2; rule++) {
        t.def.dt_rule = rule ? SPH_DT_SPHYSICS : SPH_DT_LIBSPH;
        sph_world *w = test_create(&t.def);
        REQUIRE(w, "world");
        const int n = sph_world_particle_count(w);
        const double *f;
        double *x = malloc((size_t)n * sizeof(double)), *y = malloc((size_t)n * sizeof(double));
        double *vy = malloc((size_t)n * sizeof(double)), *rho = malloc((size_t)n * sizeof(double));
        double *store[] = {x, y, vy, rho};
        const sph_field fields[] = {SPH_FIELD_X, SPH_FIELD_Y, SPH_FIELD_VY, SPH_FIELD_RHO};
        for (int k = 0; k < 4; k++) {
            REQUIRE(sph_world_field(w, fields[k], &f) == SPH_OK, "field");
            memcpy(store[k], f, (size_t)n * sizeof(double));
        }
        REQUIRE(sph_world_step(w) == SPH_OK, "%s", sph_world_message(w));
        dts[rule] = sph_world_last_dt(w);
        if (rule) {
            const double h = sph_world_h(w), c = sph_world_sound_speed(w), eta2 = 0.01 * h * h;
            double rate = 0.0, rho_max = 0.0, f_max = -1.0;
            int k = -1, from_wall = 0;
            const double *ax, *ay;
            REQUIRE(sph_world_field(w, SPH_FIELD_AX, &ax) == SPH_OK && sph_world_field(w, SPH_FIELD_AY, &ay) == SPH_OK,
                    "acc");
            for (int i = 0; i < nf; i++) {
                rho_max = fmax(rho_max, rho[i]);
                for (int j = 0; j < n; j++) {
                    const double dx = x[i] - x[j], dy = y[i] - y[j], r2 = dx * dx + dy * dy;
                    if (!(r2 < 4.0 * h * h && r2 > 1e-18)) continue;
                    const double q = dy * (vy[i] - vy[j]) / (r2 + eta2); /* vx = 0 */
                    if (q > rate) {
                        rate = q;
                        from_wall = j >= nf;
                    }
                }
                const double fa = hypot(ax[i], ay[i] + 9.81);
                if (fa >= f_max) {
                    f_max = fa;
                    k = i;
                }
            }
            const double dt_1 = sqrt(h / hypot(ax[k], ay[k]));
            const double dt_2 = h / (c * pow(rho_max / 1000.0, 3.0) + h * rate);
            const double want = 0.2 * fmin(dt_1, dt_2);
            MEASURED("SPHysics rule: dt = %.6g s (brute force %.6g s; dt_1 %.3g, dt_2 %.3g; largest v.r/(r^2+eta^2) "
                     "%.4g 1/s, from a wall particle: %d); the libsph rule gives %.6g s",
                     dts[1], want, dt_1, dt_2, rate, from_wall, dts[0]);
            CHECK(from_wall && rate > 0.0, "the wall particles should set the pair rate here");
            CHECK(fabs(dts[1] - want) <= 1e-12 * want, "dt %.17g, want %.17g", dts[1], want);
        }
        free(x);
        free(y);
        free(vy);
        free(rho);
        sph_world_destroy(w);
    }
    CHECK(fabs(dts[0] - dts[1]) > 1e-3 * dts[0], "the two rules should differ here: %g and %g", dts[0], dts[1]);
    free(vel);
    test_tank_free(&t);
}
