/* Issue 14: fluid particles creeping through the adami and mdbc walls in
 * the Martin & Moyce collapse with Table 2's fluid (laminar + SPS, Shepard
 * every 30 steps, no density flux, Verlet), here coarse: a 20 x 20 column,
 * d0 = W0/20, in a tank 10 W0 long, to T = t sqrt(g/W0) = 5 (before the
 * front reaches the far wall, Z = 10 at T = 6.5).
 *
 * adami: a particle of the column's foot at the upstream wall is pushed by
 * the fluid behind it slowly (0.01 m/s) between two wall particles, the
 * wall's pressure term and the fluid's cancelling but for 0.1-1 %
 * (experiments/fidelity/wall_cross_probe.py, at d0 = W0/50); `safety`
 * (sph_wall_safety_force) holds it. mdbc: at the front and at the column's
 * top corner the boundary particles' extrapolated density falls below rho0
 * and the suction pulls a particle through; `rho_min` = rho0 floors it.
 * Each case is run with the method's defaults (which must still cross: the
 * configuration reproduces the issue) and with the remedy (which must run
 * through, its particles no deeper behind a wall line than measured). */
#include <math.h>

#include "cases.h"
#include "test.h"

typedef struct creep_run {
    sph_status status;
    double T;       /* T reached */
    double deepest; /* deepest any fluid particle got behind a wall line, every 10 steps [d0] */
    int behind;     /* most fluid particles behind a wall line at once */
} creep_run;

static creep_run collapse(const char *method, const sph_param_value *pv, int npv)
{
    enum { NX = 20, NY = 20 };
    const double W0 = 0.05715, d0 = W0 / NX, g = 9.81, L = 10.0 * W0;
    const double T_end = 5.0, t_end = T_end / sqrt(g / W0);
    const sph_wall_segment walls[3] = {
        {{0, 0, 0}, {L, 0, 0}, {0, 1, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},           /* floor */
        {{0, 2 * W0, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},      /* upstream wall */
        {{L, 0, 0}, {L, 2 * W0, 0}, {-1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},     /* downstream wall */
    };
    double pos[2 * NX * NY], rho[NX * NY];
    const double c = 10.0 * sqrt(2.0 * g * W0); /* the library's default for this column */
    for (int j = 0; j < NY; j++)
        for (int i = 0; i < NX; i++) {
            const int k = j * NX + i;
            pos[2 * k] = (i + 0.5) * d0;
            pos[2 * k + 1] = (j + 0.5) * d0;
            rho[k] = 1000.0 * (1.0 + g * (W0 - pos[2 * k + 1]) / (c * c)); /* hydrostatic */
        }
    sph_world_def def = sph_default_world_def();
    def.d0 = d0;
    def.walls = walls;
    def.n_walls = 3;
    def.pos = pos;
    def.rho = rho;
    def.n_particles = NX * NY;
    def.n_threads = 1;
    def.wall_method = method;
    def.wall_params = pv;
    def.n_wall_params = npv;
    /* Table 2's fluid, as experiments/martin_moyce.py's SPHYSICS */
    def.viscosity = SPH_VISCOSITY_LAMINAR_SPS;
    def.shepard_every = 30;
    def.diffusion = 0.0;
    def.integrator = SPH_INTEGRATOR_VERLET;
    creep_run r = {SPH_OK, 0.0, 0.0, 0};
    sph_world *w = test_create(&def);
    if (!w) {
        r.status = SPH_ERR_INVALID;
        return r;
    }
    while (r.status == SPH_OK && sph_world_time(w) < t_end) {
        r.status = sph_world_advance(w, t_end, 10);
        sph_diagnostics dg;
        sph_world_diagnostics(w, &dg);
        r.deepest = fmax(r.deepest, dg.deepest / d0);
        r.behind = dg.behind_walls > r.behind ? dg.behind_walls : r.behind;
    }
    r.T = sph_world_time(w) * sqrt(g / W0);
    if (r.status != SPH_OK) MEASURED("%s: %s", method, sph_world_message(w));
    sph_world_destroy(w);
    return r;
}

void test_wall_creep_remedies(void)
{
    const sph_param_value safety = {"safety", 0.01}, rho_min = {"rho_min", 1.0}; /* rho_min: rho0 */
    const struct {
        const char *method, *remedy;
        const sph_param_value *pv;
        double deepest_max; /* measured + margin, d0 */
    } cases[] = {
        /* measured: adami defaults stop at T = 3.03 (particle 140 through the upstream wall), with
         * safety none behind a wall line (0.000 d0); mdbc defaults stop at T = 2.72 (particle 33 through
         * the floor at the front), with rho_min = rho0 one at most, 0.263 d0 deep. Bounds: + 0.05 d0
         * and + 0.09 d0 (the loss rule's first row is at 0.5 d0) */
        {"adami", "safety = 0.01", &safety, 0.05},
        {"mdbc", "rho_min = rho0", &rho_min, 0.35},
    };
    for (int k = 0; k < 2; k++) {
        const creep_run base = collapse(cases[k].method, NULL, 0);
        const creep_run fix = collapse(cases[k].method, cases[k].pv, 1);
        MEASURED("%s defaults: stopped at T = %.2f (deepest behind a wall line %.3f d0); %s: T = %.2f, deepest "
                 "%.3f d0, at most %d particles behind a line",
                 cases[k].method, base.T, base.deepest, cases[k].remedy, fix.T, fix.deepest, fix.behind);
        CHECK(base.status != SPH_OK, "%s: the defaults no longer cross by T = 5: the test reproduces nothing",
              cases[k].method);
        CHECK(fix.status == SPH_OK, "%s with %s: stopped at T = %.2f", cases[k].method, cases[k].remedy, fix.T);
        CHECK(fix.deepest <= cases[k].deepest_max, "%s with %s: a particle %.3f d0 behind a wall line",
              cases[k].method, cases[k].remedy, fix.deepest);
    }
}
