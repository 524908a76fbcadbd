/* The non-discrete wall's law of the wall (friction = wall-law, issue 18): one
 * particle sliding along a floor feels -2 u_tau^2 WI along its slip, u_tau
 * from the two-layer law of the wall solved here by bisection (an independent
 * root finder from the library's Newton). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cases.h"
#include "internal.h"
#include "test.h"

/* The law as the library's header states it: the sublayer u_tau^2 = nu v / y while its
 * y+ = y u_tau / nu <= yc, else the larger of it and the root of
 * v / u = ln(y u / (nu + cs ks u)) / kappa + B, cs = exp(-kappa (B_r - B)); y at least ks. */
static double law_utau2(double y, double v, double nu, double ks, double kappa, double B, double Br)
{
    if (y < ks) y = ks;
    double yc = 30.0; /* the upper root of y+ = ln(y+)/kappa + B, by bisection on [1/kappa, 1000] */
    {
        double lo = 1.0 / kappa, hi = 1000.0;
        for (int it = 0; it < 200; it++) {
            yc = 0.5 * (lo + hi);
            if (log(yc) / kappa + B - yc > 0.0) lo = yc;
            else hi = yc;
        }
    }
    const double lam2 = nu * v / y;
    if (y * sqrt(lam2) / nu <= yc) return lam2;
    const double cs = exp(-kappa * (Br - B));
    double lo = log(sqrt(lam2)), hi = log(v); /* u_tau < v: the log law's u+ exceeds 1 there */
    for (int it = 0; it < 300; it++) {
        const double x = 0.5 * (lo + hi), u = exp(x);
        if (log(y * u / (nu + cs * ks * u)) / kappa + B - v / u < 0.0) lo = x;
        else hi = x;
    }
    const double u = exp(0.5 * (lo + hi));
    return u * u > lam2 ? u * u : lam2;
}

/* One particle at height l over a 2 m floor, moving at (v, 0); renormalise off,
 * no gravity, the fluid at rho0 (P = 0): its acceleration is the wall's alone. */
static int slide_with(double l, double v, double ks, int profile, double acc[2], double *wi_out, double *h_out)
{
    test_tank t;
    test_tank_init(&t, 1, 1, 0.001);
    const sph_wall_segment floor_ = {{-1, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}, 0.01, {0, 0, 0}};
    t.walls[0] = floor_;
    t.def.n_walls = 1;
    t.pos[0] = 0.0;
    t.pos[1] = l;
    t.rho[0] = 1000.0;
    t.def.gravity[1] = 0.0;
    t.def.sound_speed = 20.0;
    double vel[2] = {v, 0.0};
    t.def.vel = vel;
    const sph_param_value pv[4] = {{"renormalise", 0.0}, {"friction", 1.0}, {"ks", ks}, {"profile", profile}};
    t.def.wall_params = pv;
    t.def.n_wall_params = 4;
    sph_world *w = test_create(&t.def);
    int ok = 0;
    if (w && sph_compute_rates(w) == SPH_OK) {
        acc[0] = w->rates.acc[0][0];
        acc[1] = w->rates.acc[1][0];
        *h_out = w->h;
        *wi_out = sph_wall_integral_segment_of(w->kernel, l / w->h, -1.0 / w->h, 1.0 / w->h) / w->h;
        ok = 1;
    }
    sph_world_destroy(w);
    test_tank_free(&t);
    return ok;
}

static int slide(double l, double v, double ks, double acc[2], double *wi_out, double *h_out)
{
    return slide_with(l, v, ks, 0, acc, wi_out, h_out);
}

/* Spalding's y+ = u+ + E^-1 (e^(k u+) - 1 - k u+ - (k u+)^2/2 - (k u+)^3/6), E^-1 = e^(-kappa B) (1 + cs ks+),
 * solved for u_tau by bisection in ln u_tau over [1e-8, v] */
static double spalding_by_hand(double y, double v, double nu, double ks, double kappa, double B, double Br)
{
    if (y < ks) y = ks;
    const double cs = exp(-kappa * (Br - B));
    double lo = log(1e-8), hi = log(10.0 * fmax(v, sqrt(nu * v / y)));
    for (int it = 0; it < 300; it++) {
        const double x = 0.5 * (lo + hi), u = exp(x), up = v / u, k = kappa * up;
        const double s = up + exp(-kappa * B) * (1.0 + cs * ks * u / nu) * (exp(k) - 1 - k - k * k / 2 - k * k * k / 6);
        if (y * u / nu - s < 0.0) lo = x;
        else hi = x;
    }
    const double u = exp(0.5 * (lo + hi));
    return u * u;
}

void test_walllaw_spalding(void)
{
    const double nu = 1e-6, kappa = 0.41, B = 5.2, Br = 8.5;
    /* the cases of test_walllaw_single_particle, and the buffer layer (y+ ~ 10) */
    const double cases[][3] = {{0.6e-3, 1.0, 1.5e-6}, {0.6e-3, 1e-4, 1.5e-6}, {0.3e-3, 2.0, 1e-4},
                               {0.5e-3, 1.0, 2e-3}, {0.2e-3, 0.4, 0.0}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const double l = cases[k][0], v = cases[k][1], ks = cases[k][2];
        double a[2], a2[2], wi, h;
        REQUIRE(slide_with(l, v, ks, 1, a, &wi, &h) && slide_with(l, v, ks, 0, a2, &wi, &h), "case %zu", k);
        const double le = sqrt(l * l + 0.01 * h * h);
        const double ut2 = spalding_by_hand(le, v, nu, ks, kappa, B, Br), want = -2.0 * ut2 * wi;
        MEASURED("Spalding: l = %.2g m, v = %.2g m/s, ks = %.2g m: u_tau = %.4g m/s (y+ = %.3g), a_x = %.6g, by hand "
                 "%.6g; two-layer %.6g m/s^2",
                 l, v, ks, sqrt(ut2), le * sqrt(ut2) / nu, a[0], want, a2[0]);
        /* measured: agree to 1e-13 relative */
        CHECK_REL(a[0], want, 1e-10, 0.0);
    }
}

void test_walllaw_single_particle(void)
{
    const double nu = 1e-6, kappa = 0.41, B = 5.2, Br = 8.5;
    /* (l [m], v [m/s], ks [m]): the log layer over glass (y+ ~ 50), the sublayer (slow), a transitional
     * roughness (ks+ ~ 10), a fully rough wall with the particle inside the roughness (y -> ks) */
    const double cases[][3] = {{0.6e-3, 1.0, 1.5e-6}, {0.6e-3, 1e-4, 1.5e-6}, {0.3e-3, 2.0, 1e-4}, {0.5e-3, 1.0, 2e-3}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const double l = cases[k][0], v = cases[k][1], ks = cases[k][2];
        double a[2], wi, h;
        REQUIRE(slide(l, v, ks, a, &wi, &h), "case %zu", k);
        const double le = sqrt(l * l + 0.01 * h * h); /* the softened distance, eps = 0.1 */
        const double ut2 = law_utau2(le, v, nu, ks, kappa, B, Br);
        const double want = -2.0 * ut2 * wi;
        MEASURED("wall law: l = %.2g m, v = %.2g m/s, ks = %.2g m: u_tau = %.4g m/s (y+ = %.3g), a_x = %.6g, "
                 "by hand %.6g m/s^2",
                 l, v, ks, sqrt(ut2), le * sqrt(ut2) / nu, a[0], want);
        /* measured: agree to 1e-15 relative (the two root finders meet at rounding) */
        CHECK_REL(a[0], want, 1e-10, 0.0);
        CHECK(fabs(a[1]) < 1e-12 * fabs(want), "case %zu: a normal force %.3g from a tangential slip", k, a[1]);
    }
    /* the stress is continuous where the sublayer meets the log layer (the smooth wall), and the Eq. 14
     * default with this floor's b = 0.01 is not the wall law */
    double a[2], wi, h;
    REQUIRE(slide(0.6e-3, 0.2, 0.0, a, &wi, &h), "smooth");
    const double le = sqrt(0.36e-6 + 0.01 * h * h);
    double lo = 1e-4, hi = 1.0; /* v where the sublayer's y+ = le sqrt(nu v / le) / nu crosses yc */
    for (int it = 0; it < 200; it++) {
        const double m = sqrt(lo * hi);
        const double yp = sqrt(le * m / nu);
        if (log(yp) / kappa + B - yp > 0.0) lo = m;
        else hi = m;
    }
    double below[2], above[2];
    REQUIRE(slide(0.6e-3, lo * (1 - 1e-6), 0.0, below, &wi, &h) && slide(0.6e-3, hi * (1 + 1e-6), 0.0, above, &wi, &h),
            "at the crossing");
    MEASURED("wall law: at the sublayer's edge (v = %.4g m/s) a_x = %.8g below, %.8g above", lo, below[0], above[0]);
    CHECK_REL(below[0], above[0], 1e-5, 0.0);
}

/* Bad input is named: the wall law and the laminar shear together, no viscosity and no roughness, a log
 * law that never meets the sublayer, a roughness out of range. */
void test_walllaw_bad_input(void)
{
    const struct {
        sph_param_value pv[3];
        int n;
        double nu;
        const char *field;
    } bad[] = {
        {{{"friction", 1.0}, {"laminar_shear", 1.0}}, 2, 1e-6, "nondiscrete.laminar_shear"},
        {{{"friction", 1.0}, {"ks", 0.0}}, 2, 0.0, "nondiscrete.ks"},
        {{{"friction", 1.0}, {"kappa", 1.0}, {"log_b", 0.0}}, 3, 1e-6, "nondiscrete.log_b"},
        {{{"friction", 1.0}, {"ks", -1e-6}}, 2, 1e-6, "nondiscrete.ks"},
        {{{"friction", 1.0}, {"profile", 1.0}, {"ks", 1e-6}}, 3, 0.0, "nondiscrete.profile"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        test_tank t;
        test_tank_init(&t, 4, 4, 0.01);
        t.def.wall_params = bad[k].pv;
        t.def.n_wall_params = bad[k].n;
        t.def.laminar_nu = bad[k].nu;
        sph_world *w = NULL;
        const sph_status st = sph_world_create(&t.def, &w);
        const char *msg = sph_world_message(w);
        CHECK(st != SPH_OK && msg && strstr(msg, bad[k].field), "case %zu: status %d, message \"%s\"", k, (int)st,
              msg ? msg : "");
        sph_world_destroy(w);
        test_tank_free(&t);
    }
}

/* The wall law's results do not depend on the thread count: a block sliding along the floor at 0.5 m/s (the
 * wall law acting on its first rows), both profiles, 150 Verlet steps on 1, 2 and 4 threads. */
void test_walllaw_threads_bitwise(void)
{
    for (int profile = 0; profile <= 1; profile++) {
        unsigned long long hash[3] = {0, 0, 0};
        double slowed = 0.0;
        for (int k = 0; k < 3; k++) {
            test_tank t;
            test_tank_init(&t, 20, 10, 0.005);
            double *vel = calloc(2 * (size_t)t.def.n_particles, sizeof(double));
            for (int i = 0; i < t.def.n_particles; i++) vel[2 * i] = 0.5;
            t.def.vel = vel;
            t.def.n_threads = 1 << k;
            const sph_param_value pv[2] = {{"friction", 1.0}, {"profile", profile}};
            t.def.wall_params = pv;
            t.def.n_wall_params = 2;
            sph_world *w = test_create(&t.def);
            if (w) {
                CHECK(sph_world_advance(w, 1e9, 150) == SPH_OK, "profile %d: %s", profile, sph_world_message(w));
                hash[k] = test_state_hash(w);
                const double *vx, *y;
                sph_world_field(w, SPH_FIELD_VX, &vx);
                sph_world_field(w, SPH_FIELD_Y, &y);
                double lo = 0.0, hi = 0.0; /* the floor row against the rows above, in the middle of the tank */
                int nlo = 0, nhi = 0;
                for (int i = 0; i < t.def.n_particles; i++) {
                    if (y[i] < 0.005) lo += vx[i], nlo++;
                    else if (y[i] > 0.02 && y[i] < 0.03) hi += vx[i], nhi++;
                }
                if (nlo && nhi) slowed = hi / nhi - lo / nlo;
            }
            sph_world_destroy(w);
            free(vel);
            test_tank_free(&t);
        }
        MEASURED("wall law, profile %d: the floor row slower than the rows 4-6 d0 up by %.4g m/s after 150 steps",
                 profile, slowed);
        CHECK(hash[0] == hash[1] && hash[0] == hash[2], "profile %d: hashes %llx (1 thread) %llx (2) %llx (4)",
              profile, hash[0], hash[1], hash[2]);
        /* the law acts at all (measured 0.076 m/s, both profiles) */
        CHECK(slowed > 0.0, "profile %d: the floor row is not held back (%.3g m/s)", profile, slowed);
    }
}
