/* The repulsive wall's potential (sph_diagnostics.wall) is the one its force
 * derives from: -dPhi/dpsi = m R(psi) P(chi) eps(z) for a particle at rest. */
#include <math.h>
#include <string.h>

#include "cases.h"
#include "internal.h"
#include "test.h"

void test_repulsive_potential_gives_force(void)
{
    const double d0 = 0.01;
    /* one fluid particle before a vertical wall x = 0 facing +x, no gravity:
     * the wall's force is the only one, and moving along x leaves eps(z) alone */
    sph_wall_segment wall = {{0, -0.5, 0}, {0, 0.5, 0}, {1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}};
    double pos[2] = {0.0, 0.0031};
    sph_world_def def = sph_default_world_def();
    def.d0 = d0;
    def.gravity[1] = 0.0;
    def.sound_speed = 10.0;
    def.wall_method = "repulsive";
    def.walls = &wall;
    def.n_walls = 1;
    def.n_particles = 1;
    def.pos = pos;
    /* each eps(z) form, and Tait with a compressed particle (A from its own sound speed) */
    double rho = 1010.0;
    def.rho = &rho;
    sph_param_value wall_form[1] = {{"eps_z", 0.0}};
    def.wall_params = wall_form;
    def.n_wall_params = 1;
    double worst = 0.0, largest = 0.0;
    for (int form = 0; form < 6; form++)
    for (double x = 0.2 * d0; x < 3.0 * d0; x += 0.137 * d0) {
        wall_form[0].value = form % 3; /* fluid, wall, none */
        def.eos = form >= 3 ? SPH_EOS_TAIT : SPH_EOS_LINEAR;
        pos[0] = x;
        sph_world *w = NULL;
        REQUIRE(sph_world_create(&def, &w) == SPH_OK, "create: %s", sph_world_message(w));
        REQUIRE(sph_compute_rates(w) == SPH_OK, "rates: %s", sph_world_message(w));
        const double force = w->mass[0] * w->rates.acc[0][0];
        const double dx = 1e-6 * d0;
        double e[2];
        for (int k = 0; k < 2; k++) {
            double xk = x + (k ? dx : -dx);
            REQUIRE(sph_world_set_field(w, SPH_FIELD_X, &xk, 1) == SPH_OK, "set x");
            sph_diagnostics dg;
            REQUIRE(sph_world_diagnostics(w, &dg) == SPH_OK, "diagnostics");
            e[k] = dg.wall;
        }
        const double from_energy = -(e[1] - e[0]) / (2.0 * dx);
        worst = fmax(worst, fabs(from_energy - force));
        largest = fmax(largest, fabs(force));
        sph_world_destroy(w);
    }
    MEASURED("largest wall force %.4g N, largest |force + dPhi/dx| %.3g N", largest, worst);
    CHECK(largest > 0.0, "the test needs the wall to push");
    /* central differences at dx = 1e-6 d0: measured 1e-7 of the force; bound 1e-5 */
    CHECK(worst < 1e-5 * largest, "the potential's slope is off the force by %.3g N (of %.3g)", worst, largest);
}

/* eps_z = wall is SPHysics' monaghanBC_2D.f: a fluid particle at rest 10 d0 up
 * a side wall, far from the floor, feels sum_b A (1 - q)/sqrt(q) P(chi)
 * (0.02 + |1 - z_b/h_SWL|) from the side wall's particles b, z_b their height
 * above the lowest wall particle and h_SWL the fluid's (here the particle's). */
void test_repulsive_eps_z_sphysics(void)
{
    const double d0 = 0.01;
    sph_wall_segment walls[2] = {{{0, 0, 0}, {0.3, 0, 0}, {0, 1, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},
                                 {{0, 0.3, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}}};
    double pos[2] = {0.6 * d0, 10.2 * d0};
    sph_world_def def = sph_default_world_def();
    def.d0 = d0;
    def.gravity[1] = 0.0;
    def.sound_speed = 10.0;
    def.wall_method = "repulsive";
    def.walls = walls;
    def.n_walls = 2;
    def.n_particles = 1;
    def.pos = pos;
    sph_param_value form[1] = {{"eps_z", 1.0}};
    def.wall_params = form;
    def.n_wall_params = 1;
    double got[2];
    for (int k = 0; k < 2; k++) {
        form[0].value = 1 - k; /* wall, then fluid */
        sph_world *w = NULL;
        REQUIRE(sph_world_create(&def, &w) == SPH_OK, "create: %s", sph_world_message(w));
        REQUIRE(sph_compute_rates(w) == SPH_OK, "rates: %s", sph_world_message(w));
        got[k] = w->rates.acc[0][0];
        if (k == 0) {
            const double h = w->h, A = 0.01 * 10.0 * 10.0 / h;
            double bottom = INFINITY, want = 0.0;
            for (int j = 1; j < w->n; j++) bottom = fmin(bottom, w->pos[1][j]);
            const double swl = pos[1] - bottom;
            for (int j = 1; j < w->n; j++) {
                const double psi = pos[0] - w->pos[0][j], chi = fabs(pos[1] - w->pos[1][j]);
                if (w->pos[0][j] >= 0.0 || psi >= 2.0 * h || chi >= d0) continue; /* the side wall's, in reach */
                const double q = psi / (2.0 * h), P = 0.5 * (1.0 + cos(3.14159265358979323846 * chi / d0));
                const double e = fabs(1.0 - (w->pos[1][j] - bottom) / swl);
                want += A * (1.0 - q) / sqrt(q) * P * (e > 0.98 ? 1.0 : 0.02 + e);
            }
            MEASURED("eps_z = wall: a = %.6g m/s^2, by hand %.6g", got[0], want);
            CHECK(fabs(got[0] - want) <= 1e-12 * fabs(want) && want > 0.0, "a = %.17g, want %.17g", got[0], want);
        }
        sph_world_destroy(w);
    }
    MEASURED("eps_z = fluid: a = %.6g m/s^2", got[1]);
    CHECK(fabs(got[0] - got[1]) > 0.1 * fabs(got[1]), "the two forms should differ here: %g, %g", got[0], got[1]);
}

/* scale = swl is SPHysics 2D's A (getdata_2D.f beta_coef = coef/10, monaghanBC_2D.f App):
 * A = 0.01 c^2 / (beta^2 h) and the receding term c u_n / (beta h), beta = c0 / (10 sqrt(|g| h_SWL)).
 * With the linear EOS (c_i = c0) the force then does not depend on c0: a particle at rest feels
 * scale = sound's force times 100 |g| h_SWL / c0^2, and a receding one the same force at any c0. */
void test_repulsive_scale_swl(void)
{
    const double d0 = 0.01, g = 9.81;
    sph_wall_segment walls[2] = {{{0, 0, 0}, {0.3, 0, 0}, {0, 1, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},
                                 {{0, 0.3, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}}};
    double pos[2] = {0.6 * d0, 10.2 * d0}, vel[2] = {0.0, 0.0};
    sph_world_def def = sph_default_world_def();
    def.d0 = d0;
    def.gravity[1] = -g;
    def.wall_method = "repulsive";
    def.walls = walls;
    def.n_walls = 2;
    def.n_particles = 1;
    def.pos = pos;
    def.vel = vel;
    sph_param_value form[3] = {{"scale", 0.0}, {"receding", 1.0}, {"eps_z", 1.0}};
    def.wall_params = form;
    def.n_wall_params = 3;
    /* [receding?][c0 = 10, 20][sound, swl]: the acceleration along the side wall's normal */
    double a[2][2][2], swl = 0.0;
    for (int moving = 0; moving < 2; moving++)
    for (int k = 0; k < 2; k++)
    for (int s = 0; s < 2; s++) {
        vel[0] = moving ? 0.2 : 0.0; /* away from the side wall */
        def.sound_speed = k ? 20.0 : 10.0;
        form[0].value = s;
        sph_world *w = NULL;
        REQUIRE(sph_world_create(&def, &w) == SPH_OK, "create: %s", sph_world_message(w));
        REQUIRE(sph_compute_rates(w) == SPH_OK, "rates: %s", sph_world_message(w));
        a[moving][k][s] = w->rates.acc[0][0];
        double bottom = INFINITY;
        for (int j = 1; j < w->n; j++) bottom = fmin(bottom, w->pos[1][j]);
        swl = pos[1] - bottom; /* h_SWL: the fluid's top above the lowest wall particle */
        sph_world_destroy(w);
    }
    for (int k = 0; k < 2; k++) {
        const double c0 = k ? 20.0 : 10.0, ratio = 100.0 * g * swl / (c0 * c0);
        MEASURED("c0 = %g: at rest, swl %.6g, sound %.6g m/s^2 (ratio %.6g, 100 g h_SWL / c0^2 = %.6g)", c0,
                 a[0][k][1], a[0][k][0], a[0][k][1] / a[0][k][0], ratio);
        CHECK(a[0][k][0] > 0.0, "the wall should push a particle at rest");
        CHECK(fabs(a[0][k][1] - ratio * a[0][k][0]) <= 1e-12 * fabs(a[0][k][1]), "swl at rest: %.17g, want %.17g",
              a[0][k][1], ratio * a[0][k][0]);
    }
    MEASURED("receding at 0.2 m/s, swl: %.6g (c0 = 10), %.6g (c0 = 20); sound: %.6g, %.6g m/s^2", a[1][0][1],
             a[1][1][1], a[1][0][0], a[1][1][0]);
    CHECK(fabs(a[1][0][1] - a[1][1][1]) <= 1e-12 * fabs(a[1][0][1]), "swl receding depends on c0: %.17g, %.17g",
          a[1][0][1], a[1][1][1]);
    CHECK(fabs(a[1][0][1] - a[0][0][1]) > 0.1 * fabs(a[0][0][1]), "the receding term should act: %g, %g",
          a[1][0][1], a[0][0][1]);
    /* no gravity: no h_SWL scale, a clear refusal */
    def.gravity[1] = 0.0;
    form[0].value = 1.0;
    sph_world *w = NULL;
    const sph_status st = sph_world_create(&def, &w);
    CHECK(st == SPH_ERR_INVALID && strstr(sph_world_message(w), "scale = swl"), "no gravity: %d, %s", (int)st,
          sph_world_message(w));
    sph_world_destroy(w);
}

/* drag = implicit: a particle leaving the wall at u0 under the receding form obeys
 * du/dt = (A - B u) (1 - q)/sqrt(q) P eps(z) (monaghanBC_2D.f), so u falls monotonically to A/B = 0.01 c
 * (beta = 1) and never below it. With k dt = 0.5 (k the drag's rate) the explicit Verlet leapfrog's
 * parasitic mode grows ~1.6x a step and swings u below A/B; the implicit drag must not. */
void test_repulsive_implicit_drag(void)
{
    const double d0 = 0.01, c = 10.0, u0 = 1.0;
    sph_wall_segment wall = {{0, -0.5, 0}, {0, 0.5, 0}, {1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}};
    double pos[2] = {0.3 * d0, 0.0}, vel[2] = {u0, 0.0};
    sph_world_def def = sph_default_world_def();
    def.d0 = d0;
    def.gravity[1] = 0.0;
    def.sound_speed = c;
    def.wall_method = "repulsive";
    def.walls = &wall;
    def.n_walls = 1;
    def.n_particles = 1;
    def.pos = pos;
    def.vel = vel;
    sph_param_value form[2] = {{"receding", 1.0}, {"drag", 0.0}};
    def.wall_params = form;
    def.n_wall_params = 2;
    double lowest[2], rise[2], kdt = 0.0;
    int crossed[2];
    for (int implicit = 0; implicit < 2; implicit++) {
        form[1].value = implicit;
        sph_world *w = NULL;
        REQUIRE(sph_world_create(&def, &w) == SPH_OK, "create: %s", sph_world_message(w));
        /* k at the start: c/h (1 - q)/sqrt(q) eps(z), the row 0.5 d0 behind the line, P summing to 1
         * along the wall, eps(z) = 0.52 half a spacing below a lone particle's surface */
        const double q = (pos[0] + 0.5 * d0) / (2.0 * w->h), k = c / w->h * (1.0 - q) / sqrt(q) * 0.52;
        w->dt_fixed = 0.5 / k;
        kdt = k * w->dt_fixed;
        double u = u0;
        lowest[implicit] = INFINITY;
        rise[implicit] = -INFINITY;
        crossed[implicit] = -1;
        for (int s = 0; s < 20; s++) {
            if (sph_world_step(w) != SPH_OK) { /* through the wall: the step says so */
                crossed[implicit] = s;
                break;
            }
            const double un = w->vel[0][0];
            lowest[implicit] = fmin(lowest[implicit], un);
            rise[implicit] = fmax(rise[implicit], un - u);
            u = un;
        }
        sph_world_destroy(w);
    }
    const double floor_u = 0.01 * c; /* A / B */
    MEASURED("k dt = %.3g; lowest u_n: explicit %.4g, implicit %.4g m/s (A/B = %.3g); largest rise in a step: "
             "explicit %.3g, implicit %.3g m/s; through the wall at step: explicit %d, implicit %d (-1: never)",
             kdt, lowest[0], lowest[1], floor_u, rise[0], rise[1], crossed[0], crossed[1]);
    /* measured: implicit lowest 0.1006 (A/B 0.1), largest rise -2e-4 (it only falls), never through;
     * explicit lowest -14.5, through the wall at step 17. Bounds: A/B less 0.1 %, a rise of 1e-9 m/s */
    CHECK(lowest[0] < floor_u, "the explicit leapfrog should swing below A/B here (the case shows nothing)");
    CHECK(crossed[1] < 0, "implicit: through the wall at step %d", crossed[1]);
    CHECK(lowest[1] >= floor_u * (1.0 - 1e-3), "implicit: u_n fell to %.6g, below A/B = %g", lowest[1], floor_u);
    CHECK(rise[1] <= 1e-9, "implicit: u_n rose by %.3g m/s in a step", rise[1]);
}

/* 3D: one fluid particle at rest over the floor sheet of a 3D wall, no gravity (heights along +z):
 * the wall particles' weights P(chi1) P(chi2) sum to 1 over the square lattice, so the force is
 * A (1 - q)/sqrt(q) eps(z) straight up wherever the particle is along the floor (no ripple at the
 * spacing), for either eps(z); and the 3D potential's slope is that force (eps_z = wall, whose
 * eps is 1 over the floor whatever the particle's height). */
void test_repulsive_3d_lattice(void)
{
    const double d0 = 0.01;
    sph_wall_segment floor = {{-0.25, -0.25, 0}, {0.25, -0.25, 0}, {0, 0, 1}, {0, 0, 0}, 0.01, {0, 0.5, 0}};
    double pos[3] = {0.0, 0.0, 0.0};
    sph_world_def def = sph_default_world_def();
    def.dim = 3;
    def.d0 = d0;
    def.gravity[0] = def.gravity[1] = def.gravity[2] = 0.0;
    def.sound_speed = 10.0;
    def.wall_method = "repulsive";
    def.walls = &floor;
    def.n_walls = 1;
    def.n_particles = 1;
    def.pos = pos;
    sph_param_value form[1] = {{"eps_z", 0.0}};
    def.wall_params = form;
    def.n_wall_params = 1;
    double worst = 0.0, worst_side = 0.0, worst_slope = 0.0, largest = 0.0, mass = 0.0;
    int cases = 0;
    for (int f = 0; f < 2; f++)
        for (double z = 0.3 * d0; z < 1.8 * d0; z += 0.41 * d0) /* psi = z + d0/2 < 2h = 2.4 d0 */
            for (double x = 0.0; x < d0; x += 0.23 * d0)
                for (double y = 0.0; y < d0; y += 0.31 * d0) {
                    form[0].value = f; /* fluid, wall */
                    pos[0] = x;
                    pos[1] = y;
                    pos[2] = z;
                    sph_world *w = NULL;
                    REQUIRE(sph_world_create(&def, &w) == SPH_OK, "create: %s", sph_world_message(w));
                    REQUIRE(sph_compute_rates(w) == SPH_OK, "rates: %s", sph_world_message(w));
                    /* the sheet 0.5 d0 below the floor (depth). eps(z) of the one particle: fluid, 0.5 d0
                     * below the level over a depth of d0: 0.52; wall: the floor's, 1 */
                    const double psi = z + 0.5 * d0, q = psi / (2.0 * w->h), eps = f ? 1.0 : 0.52;
                    const double expect = 0.01 * w->c * w->c / w->h * (1.0 - q) / sqrt(q) * eps;
                    const double ax = w->rates.acc[0][0], ay = w->rates.acc[1][0], az = w->rates.acc[2][0];
                    worst = fmax(worst, fabs(az - expect));
                    worst_side = fmax(worst_side, fmax(fabs(ax), fabs(ay)));
                    largest = fmax(largest, expect);
                    mass = w->mass[0];
                    if (f) { /* the potential's slope along z */
                        const double dz = 1e-6 * d0;
                        double e[2];
                        for (int k = 0; k < 2; k++) {
                            double zk = z + (k ? dz : -dz);
                            REQUIRE(sph_world_set_field(w, SPH_FIELD_Z, &zk, 1) == SPH_OK, "set z");
                            sph_diagnostics dg;
                            REQUIRE(sph_world_diagnostics(w, &dg) == SPH_OK, "diagnostics");
                            e[k] = dg.wall;
                        }
                        worst_slope = fmax(worst_slope, fabs(-(e[1] - e[0]) / (2.0 * dz) - mass * az));
                    }
                    cases++;
                    sph_world_destroy(w);
                }
    MEASURED("3D repulsive floor, %d positions: largest force %.4g m/s^2, worst |a_z - A (1-q)/sqrt(q) eps| %.3g, "
             "worst |a_x|, |a_y| %.3g, worst |m a_z + dPhi/dz| %.3g N (of m a %.3g N)",
             cases, largest, worst, worst_side, worst_slope, mass * largest);
    /* measured: 3e-15 of the force for a_z (rounding), 0 sideways, the slope 1.4e-10 (central differences at
     * 1e-6 d0); bounds 1e-9, 1e-9 and 1e-5 */
    CHECK(worst < 1e-9 * largest, "a_z is off A (1-q)/sqrt(q) eps by %.3g (of %.3g)", worst, largest);
    CHECK(worst_side < 1e-9 * largest, "a floor pushes sideways: %.3g (of %.3g)", worst_side, largest);
    CHECK(worst_slope < 1e-5 * mass * largest, "the 3D potential's slope is off the force by %.3g N", worst_slope);
}

/* eps(z) scaled with depth (eps_z = fluid, the default) makes the force along a side wall's
 * normal grow downwards: a field with a curl, which feeds a circulation in a still tank, whose
 * kinetic energy then grows; unscaled (none) it has a potential and the energy decays. The
 * still tank of test_still_tank.c (40 x 20, d0 = 5 mm, hydrostatic start), kinetic energy at
 * 1 s and 2 s. */
void test_repulsive_eps_z_none_settles(void)
{
    double ratio[2];
    for (int k = 0; k < 2; k++) {
        test_tank t;
        test_tank_init(&t, 40, 20, 0.005);
        t.def.wall_method = "repulsive";
        sph_param_value form[1] = {{"eps_z", k ? 2.0 : 0.0}}; /* fluid, none */
        t.def.wall_params = form;
        t.def.n_wall_params = 1;
        sph_world *w = test_create(&t.def);
        double ke[2] = {NAN, NAN};
        for (int s = 0; w && s < 2; s++) {
            const sph_status st = sph_world_advance(w, 1.0 + s, 0);
            CHECK(st == SPH_OK, "eps_z = %s: %s", k ? "none" : "fluid", sph_world_message(w));
            sph_diagnostics dg;
            sph_world_diagnostics(w, &dg);
            ke[s] = dg.kinetic;
        }
        ratio[k] = ke[1] / ke[0];
        MEASURED("eps_z = %s: kinetic energy %.4g J/m at 1 s, %.4g at 2 s", k ? "none" : "fluid", ke[0], ke[1]);
        sph_world_destroy(w);
        test_tank_free(&t);
    }
    /* measured: fluid 1.88 (0.0317 -> 0.0598 J/m), none 0.30 (0.0135 -> 0.0040); bounds halfway in
     * log between each and 1 */
    CHECK(ratio[0] > 1.4, "eps_z = fluid: the energy should grow from 1 to 2 s, ratio %.3g", ratio[0]);
    CHECK(ratio[1] < 0.55, "eps_z = none: the energy should decay from 1 to 2 s, ratio %.3g", ratio[1]);
}
