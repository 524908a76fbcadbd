/* Hardening: inputs at the edges of what a double holds, particles driven
 * into walls, damaged checkpoints (docs/hardening.md lists what was found). */
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cases.h"
#include "internal.h"
#include "test.h"

/* W and dW/dr are 0 outside the support and at r = 0 (the slope), also for an
 * h so small that the normalisation overflows: inf * 0 gave NaN. */
void test_hardening_kernel_tiny_h(void)
{
    const double tiny = 1e-300; /* sigma = 10 / (7 pi h^2) = inf */
    for (int dim = 2; dim <= 3; dim++) {
        CHECK(sph_kernel_w(dim, 1.0, tiny) == 0.0, "dim %d: W(r = 1, h = 1e-300) = %g", dim, sph_kernel_w(dim, 1.0, tiny));
        CHECK(sph_kernel_dwdr(dim, 1.0, tiny) == 0.0, "dim %d: dW/dr = %g", dim, sph_kernel_dwdr(dim, 1.0, tiny));
        CHECK(sph_kernel_dwdr(dim, 0.0, tiny) == 0.0, "dim %d: dW/dr(0) = %g", dim, sph_kernel_dwdr(dim, 0.0, tiny));
        CHECK(sph_kernel_w(dim, 0.0, tiny) == INFINITY, "dim %d: W(0) = %g, the kernel's peak overflows", dim,
              sph_kernel_w(dim, 0.0, tiny));
        CHECK(sph_kernel_w(dim, 1e300, DBL_TRUE_MIN) == 0.0, "dim %d: r / h = inf", dim);
        /* ordinary values are untouched */
        CHECK(sph_kernel_w(dim, 0.5, 1.0) == sph_kernel_sigma(dim, 1.0) * sph_spline_f(0.5), "dim %d", dim);
    }
}

static void expect_refused(const sph_world_def *def, const char *needle, const char *what)
{
    sph_world *w = NULL;
    const sph_status st = sph_world_create(def, &w);
    CHECK(st == SPH_ERR_INVALID, "%s: status %d (%s)", what, (int)st, sph_world_message(w));
    CHECK(strstr(sph_world_message(w), needle) != NULL, "%s: message '%s' does not name '%s'", what,
          sph_world_message(w), needle);
    sph_world_destroy(w);
}

/* Each field is fine on its own, what the library derives from them is not a
 * number it can step with: refused at creation, naming what overflowed. Before,
 * these were a world with h = inf (UB converting NaN to an int in the cell
 * list), a mass of 0, c = inf (NaN pressures), or dt_min = 0, which let dt = 0
 * through so that sph_world_advance never reached t_end. */
void test_hardening_derived_values(void)
{
    test_tank t;
    test_tank_init(&t, 6, 4, 0.01);
    sph_world_def d = t.def;
    d.d0 = 1e10; /* h = 1e310 = inf (a d0 this large keeps the walls long enough in d0) */
    d.h_over_d0 = 1e300;
    expect_refused(&d, "h must be positive and finite", "h overflows");
    d = t.def;
    d.d0 = 1e-200; /* h = 1.2e-200 is fine, d0^2 = 0 */
    expect_refused(&d, "particle mass", "mass underflows");
    d = t.def;
    d.sound_speed = 1e200; /* rho0 c^2 = inf */
    expect_refused(&d, "rho0 c^2 overflows", "pressure scale overflows");
    d.rho0 = 1e-300;
    d.rho = NULL; /* rho0 c^2 = 1e100 is fine, c^2 = inf is not */
    expect_refused(&d, "c^2 or the pressure scale", "c^2 overflows");
    d = t.def;
    double huge_rho[24];
    for (int i = 0; i < 24; i++) huge_rho[i] = 1000.0;
    huge_rho[5] = 1e306; /* finite, but c^2 (rho - rho0) = inf (found by fuzz_world) */
    d.sound_speed = 100.0;
    d.rho = huge_rho;
    expect_refused(&d, "gives p = c^2 (rho - rho0) = inf", "density overflows the pressure");
    d = t.def;
    d.wall_method = "dynamic";
    const sph_param_value huge_spacing = {"spacing", DBL_MAX}; /* rho0 sp gap = inf: the wall particles' mass (found by fuzz_world) */
    d.wall_params = &huge_spacing;
    d.n_wall_params = 1;
    expect_refused(&d, "would have a mass of inf", "wall particle mass overflows");
    d = t.def;
    d.gravity[0] = d.gravity[1] = -1e308; /* |g| = inf, so the default c is too */
    expect_refused(&d, "c = 10 sqrt(2 |g| H)", "derived sound speed overflows");
    d = t.def;
    d.rho0 = 1e-300;
    d.rho = NULL;
    d.sound_speed = 1e150; /* rho0 c^2 = 1 */
    d.cfl = 1e-200;        /* 1e-3 cfl h / c = 1e-355: 0 */
    expect_refused(&d, "dt_min", "dt_min underflows");
    d.dt_min = 1e-300; /* given, it is used as it is */
    sph_world *w = test_create(&d);
    sph_world_destroy(w);

    /* a wall whose length overflows passed every other test (inf * 0 = NaN compares false) */
    d = t.def;
    sph_wall_segment far[3];
    memcpy(far, t.walls, sizeof far);
    far[0].a[0] = -DBL_MAX;
    far[0].b[0] = DBL_MAX;
    d.walls = far;
    expect_refused(&d, "walls[0] is too long", "wall length overflows");

    /* h far larger than the closed box the fluid is in: gamma, the kernel's
     * fraction inside, is about 0.01 (and came out negative by rounding for
     * h = 1e300 d0, found by fuzz_world); the sums are divided by it */
    d = t.def;
    sph_wall_segment lidded[4];
    memcpy(lidded, t.walls, sizeof t.walls);
    lidded[3] = (sph_wall_segment){{0.06, 0.04, 0}, {0, 0.04, 0}, {0, -1, 0}, {0, 0, 0}, 0.01, {0, 0, 0}};
    d.walls = lidded;
    d.n_walls = 4;
    d.h_over_d0 = 50.0;
    expect_refused(&d, "of its kernel on the fluid side", "kernel almost all behind the walls");
    d.h_over_d0 = 1.2; /* the same box with the usual h is fine */
    w = test_create(&d);
    sph_world_destroy(w);

    /* more threads than any machine has: libgomp exits the process when it cannot create them */
    d = t.def;
    d.n_threads = 1025;
    expect_refused(&d, "n_threads must be 0 to 1024", "absurd thread count");
    d.n_threads = 1024; /* the limit itself is accepted (no threads start before a step) */
    w = test_create(&d);
    CHECK(w && sph_world_thread_count(w) == 1024, "1024 threads");
    sph_world_destroy(w);
    test_tank_free(&t);
}

/* The particle count is an int: a request past INT_MAX is refused before any allocation. */
void test_hardening_particle_count_overflow(void)
{
    test_tank t;
    test_tank_init(&t, 6, 4, 0.01);
    sph_world *w = test_create(&t.def);
    REQUIRE(w, "world");
    const int n = w->n;
    CHECK(sph_world_add_particles(w, INT_MAX) == SPH_ERR_NOMEM, "INT_MAX more particles");
    CHECK(w->n == n && strstr(sph_world_message(w), "more than one world holds"), "n %d: %s", w->n,
          sph_world_message(w));
    sph_world_destroy(w);
    test_tank_free(&t);
}

/* A particle placed inside a wall is bad input at creation; one driven into
 * a wall during the run is a blow-up whose message names the wall, the step,
 * the time and the particle. Both for every wall method. */
void test_hardening_particle_into_wall(void)
{
    for (int m = 0; m < sph_wall_method_count(); m++) {
        const char *name = sph_wall_method_name(m);
        test_tank t;
        test_tank_init(&t, 12, 8, 0.01);
        t.def.wall_method = name;
        t.def.n_threads = 1;
        /* at creation: particle 5 half a spacing below the floor */
        const double y5 = t.pos[2 * 5 + 1];
        t.pos[2 * 5 + 1] = -0.005;
        sph_world *w = NULL;
        sph_status st = sph_world_create(&t.def, &w);
        CHECK(st == SPH_ERR_INVALID && strstr(sph_world_message(w), "particle 5") &&
                  strstr(sph_world_message(w), "outside the walls"),
              "%s: placed in the floor: status %d, '%s'", name, (int)st, sph_world_message(w));
        sph_world_destroy(w);
        t.pos[2 * 5 + 1] = y5;

        /* during the run: the block thrown at the floor at 3 c (c = 12.5 m/s
         * here); measured: every method lets the bottom row through in
         * fewer than 30 steps */
        double *vel = calloc(2 * (size_t)t.def.n_particles, sizeof(double));
        for (int i = 0; i < t.def.n_particles; i++) vel[2 * i + 1] = -40.0;
        t.def.vel = vel;
        w = test_create(&t.def);
        if (w) {
            st = sph_world_advance(w, 1.0, 2000);
            const char *msg = sph_world_message(w);
            MEASURED("%s, thrown at the floor: %s", name, msg);
            CHECK(st == SPH_ERR_BLOWUP, "%s: status %d after %ld steps: %s", name, (int)st, sph_world_step_count(w), msg);
            CHECK(strstr(msg, "crossed wall 0") && strstr(msg, "at step") && strstr(msg, "t = ") &&
                      strstr(msg, "particle"),
                  "%s: '%s' should name the floor, the step, the time and the particle", name, msg);
            /* the message's particle is behind the floor in the kept state, caught
             * at the step it crossed: a step moves it less than 0.2 h (CFL) */
            int i = -1;
            const double *y, h = sph_world_h(w), lost = sph_world_loss_depth(w);
            if (sscanf(msg, "particle %d", &i) == 1 && sph_world_field(w, SPH_FIELD_Y, &y) == SPH_OK)
                CHECK(i >= 0 && i < t.def.n_particles && y[i] <= -lost && y[i] > -lost - 0.5 * h,
                      "%s: particle %d at y = %g", name, i, i >= 0 && i < t.def.n_particles ? y[i] : NAN);
            CHECK(sph_world_step(w) == SPH_ERR_STATE, "%s: a blown-up world refuses to step", name);
            sph_world_destroy(w);
        }
        free(vel);
        test_tank_free(&t);
    }
}

/* def.loss: a particle behind the floor's line but in front of the wall
 * particles' first row is in play under SPH_LOSS_WALL_PARTICLES (and counted
 * by the diagnostics), lost under SPH_LOSS_WALL_LINE; for a wall without
 * particles both rules are the line. Every wall method. */
void test_loss_rule(void)
{
    for (int m = 0; m < sph_wall_method_count(); m++) {
        const char *name = sph_wall_method_name(m);
        for (int rule = 0; rule < 2; rule++) {
            test_tank t;
            test_tank_init(&t, 12, 8, 0.01);
            t.def.wall_method = name;
            t.def.n_threads = 1;
            t.def.loss = rule ? SPH_LOSS_WALL_LINE : SPH_LOSS_WALL_PARTICLES;
            sph_world *w = test_create(&t.def);
            if (!w) {
                test_tank_free(&t);
                continue;
            }
            const double lost = sph_world_loss_depth(w);
            const double *y;
            REQUIRE(sph_world_field(w, SPH_FIELD_Y, &y) == SPH_OK, "y");
            const int nf = sph_world_fluid_count(w);
            double *yy = malloc((size_t)nf * sizeof(double));
            memcpy(yy, y, (size_t)nf * sizeof(double));
            /* particle 5 (bottom row) a third of the way from the line to the first row, or d0/100 behind
             * the line where there is no row */
            const double below = lost > 0.0 ? lost / 3.0 : 1e-4;
            yy[5] = -below;
            REQUIRE(sph_world_set_field(w, SPH_FIELD_Y, yy, nf) == SPH_OK, "%s",
                    sph_world_message(w));
            free(yy);
            /* a checkpoint of that state loads under the rule that keeps the particle in play */
            const size_t size = sph_world_state_size(w);
            unsigned char *buf = malloc(size);
            REQUIRE(buf && sph_world_save_state(w, buf, size) == SPH_OK, "save");
            const sph_status loaded = sph_world_load_state(w, buf, size);
            free(buf);
            CHECK((loaded == SPH_OK) == (rule == 0 && lost > 0.0), "%s, rule %d: checkpoint load: status %d: %s", name,
                  rule, (int)loaded, sph_world_message(w));
            sph_diagnostics d;
            REQUIRE(sph_world_diagnostics(w, &d) == SPH_OK, "diagnostics");
            CHECK(d.behind_walls == 1 && fabs(d.deepest - below) < 1e-12, "%s: %d behind, deepest %g (want 1, %g)",
                  name, d.behind_walls, d.deepest, below);
            const sph_status st = sph_world_step(w);
            const char *msg = sph_world_message(w);
            const int kept = rule == 0 && lost > 0.0; /* the particle walls under wall-particles */
            if (rule == 0) MEASURED("%s: first row %.3g d0 behind the line; one step: %s", name, lost / 0.01,
                                    st == SPH_OK ? "in play" : msg);
            /* a row to go through only where the method placed wall particles */
            CHECK(rule == 1 ? lost == 0.0 : (sph_world_particle_count(w) > nf) == (lost > 0.0),
                  "%s: loss depth %g under rule %d", name, lost, rule);
            if (kept)
                CHECK(st == SPH_OK, "%s: a particle in front of the wall particles was lost: %s", name, msg);
            else
                CHECK(st == SPH_ERR_BLOWUP && strstr(msg, "particle 5 crossed wall 0"), "%s, rule %d: status %d: %s",
                      name, rule, (int)st, msg);
            sph_world_destroy(w);
            test_tank_free(&t);
        }
    }
}

/* A damaged checkpoint is refused with a message, before anything is copied:
 * the world is left as it was and goes on stepping. Before, NaN or a particle
 * behind a wall loaded silently and blew up (or not) at the next step. */
void test_hardening_checkpoint_damaged(void)
{
    test_tank t;
    test_tank_init(&t, 8, 5, 0.01);
    t.def.n_threads = 1;
    sph_world *w = test_create(&t.def);
    REQUIRE(w, "world");
    REQUIRE(sph_world_advance(w, 1.0, 30) == SPH_OK, "%s", sph_world_message(w));
    const size_t size = sph_world_state_size(w);
    unsigned char *good = malloc(size), *bad = malloc(size);
    REQUIRE(good && bad && sph_world_save_state(w, good, size) == SPH_OK, "save");
    REQUIRE(sph_world_advance(w, 1.0, 7) == SPH_OK, "%s", sph_world_message(w));
    const unsigned long long before = test_state_hash(w);
    const long step_before = sph_world_step_count(w);

    const int n = sph_world_particle_count(w), header = 64;
    /* body layout (world.c particle_arrays, 2D): x vx x_old vx_old ax y vy y_old vy_old ay rho rho_old p mass drho gamma ... */
    enum { X = 0, Y = 5, RHO = 10, MASS = 13, GAMMA = 15 };
    struct damage {
        size_t at;
        double value;
        const char *needle;
    } cases[] = {
        {header + 8 * ((size_t)X * n + 3), NAN, "x of particle 3 is nan"},
        {header + 8 * ((size_t)Y * n + 4), INFINITY, "y of particle 4 is inf"},
        {header + 8 * ((size_t)RHO * n + 2), -1.0, "fluid particle 2"},
        {header + 8 * ((size_t)MASS * n + 1), 0.0, "particle 1 has mass 0"},
        {header + 8 * ((size_t)GAMMA * n + 6), 1.5, "gamma 1.5"},
        {header + 8 * ((size_t)Y * n + 7), -0.02, "fluid particle 7"}, /* behind the floor */
        {header + 8 * ((size_t)X * n + 0), 1e6, "outside the domain"},
        {48, NAN, "damaged: header"},  /* time */
        {56, -1.0, "damaged: header"}, /* last dt */
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        memcpy(bad, good, size);
        memcpy(bad + cases[c].at, &cases[c].value, sizeof(double));
        const sph_status st = sph_world_load_state(w, bad, size);
        CHECK(st == SPH_ERR_INVALID && strstr(sph_world_message(w), cases[c].needle), "damage %zu: status %d, '%s'",
              c, (int)st, sph_world_message(w));
        CHECK(sph_world_status(w) == SPH_OK && test_state_hash(w) == before && sph_world_step_count(w) == step_before,
              "damage %zu: the refused load changed the world", c);
    }
    memcpy(bad, good, size);
    const uint64_t history = 2;
    memcpy(bad + 24, &history, sizeof history);
    CHECK(sph_world_load_state(w, bad, size) == SPH_ERR_INVALID, "have_history = 2 refused");
    /* the good state still loads, and the world steps on from it */
    CHECK(sph_world_load_state(w, good, size) == SPH_OK, "%s", sph_world_message(w));
    CHECK(sph_world_step_count(w) == 30 && sph_world_step(w) == SPH_OK, "%s", sph_world_message(w));
    free(good);
    free(bad);
    sph_world_destroy(w);
    test_tank_free(&t);
}

/* L3: the cell list was up to 4096 x 4096 cells whatever the particle count
 * (2 particles 1,000 m apart: 64 MB and 143 ms a step). Now at most
 * max(SPH_GRID_MIN_CAP, 8 n) cells, and still exact: the near pair is found. */
void test_hardening_grid_cells_capped(void)
{
    double x[3] = {0.0, 0.01, 1000.0}, y[3] = {0.0, 0.0, 1000.0};
    const double *pos[SPH_MAX_DIM] = {x, y, NULL};
    const double h = 0.012, lo[SPH_MAX_DIM] = {-2 * h, -2 * h, 0}, hi[SPH_MAX_DIM] = {1000 + 2 * h, 1000 + 2 * h, 0};
    double cell[SPH_MAX_DIM];
    sph_cell_size(h, cell);
    sph_grid g;
    memset(&g, 0, sizeof g);
    REQUIRE(sph_grid_build(&g, 2, pos, 3, lo, hi, cell, 1) == SPH_OK, "grid build");
    CHECK(g.total_cells <= SPH_GRID_MIN_CAP, "%d cells for 3 particles", g.total_cells);
    CHECK(g.ncell[0] * g.ncell[1] == g.total_cells, "%d x %d != %d", g.ncell[0], g.ncell[1], g.total_cells);
    /* particles 0 and 1 (0.83 h apart) share a row and are at most SPH_CELL_SPLIT cells apart */
    const int c0 = g.cell_of[0], c1 = g.cell_of[1];
    CHECK(c0 / g.ncell[0] == c1 / g.ncell[0] && abs(c0 % g.ncell[0] - c1 % g.ncell[0]) <= SPH_CELL_SPLIT,
          "the near pair is in cells %d and %d", c0, c1);
    MEASURED("3 particles over 1 km: %d x %d = %d cells (uncapped: 16384 x 16384)", g.ncell[0], g.ncell[1],
              g.total_cells);
    sph_grid_free(&g);
}
