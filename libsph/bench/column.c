/* Speed of whole steps on the Martin & Moyce column (n^2 = 2 by default):
 *   build/bench_column [np_across=50] [n2=2] [steps=400] [threads=0] [method=nondiscrete] [fluid=eddy]
 * prints particle-steps per second and each stage's ns per fluid particle-step.
 * fluid = table2: Table 2's fluid for the particle walls, laminar + SPS,
 * Shepard every 30 steps, no density diffusion (experiments/martin_moyce.py SPHYSICS).
 * fluid = dualsphysics: the peers' as-dualsphysics variant (experiments/peers/libsph_side.py), Tait, symplectic,
 * artificial viscosity, DualSPHysics' pair forms and time-step rule, no Shepard filter, no density diffusion.
 * The pytest-benchmark suite is the reference (make bench); this is the C-only figure. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sph/sph.h"

int main(int argc, char **argv)
{
    const int nx = argc > 1 ? atoi(argv[1]) : 50, n2 = argc > 2 ? atoi(argv[2]) : 2;
    const long steps = argc > 3 ? atol(argv[3]) : 400;
    const int threads = argc > 4 ? atoi(argv[4]) : 0;
    const char *method = argc > 5 ? argv[5] : "nondiscrete";
    const char *fluid = argc > 6 ? argv[6] : "eddy";
    const int table2 = strcmp(fluid, "table2") == 0, dsph = strcmp(fluid, "dualsphysics") == 0;
    if (!table2 && !dsph && strcmp(fluid, "eddy") != 0) {
        fprintf(stderr, "fluid: eddy, table2 or dualsphysics, not %s\n", fluid);
        return 1;
    }
    const double W0 = 0.05715, H0 = n2 * W0, d0 = W0 / nx, L = 8.0 * W0, g = 9.81;
    const int ny = (int)lround(H0 / d0), n = nx * ny;
    const double c = 10.0 * sqrt(2.0 * g * H0);
    double *pos = malloc(2 * (size_t)n * sizeof(double)), *rho = malloc((size_t)n * sizeof(double));
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            const int k = j * nx + i;
            pos[2 * k] = (i + 0.5) * d0;
            pos[2 * k + 1] = (j + 0.5) * d0;
            rho[k] = 1000.0 * (1.0 + g * (H0 - pos[2 * k + 1]) / (c * c));
        }
    sph_wall_segment walls[3] = {
        {{0, 0, 0}, {L, 0, 0}, {0, 1, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},
        {{0, 0, 0}, {0, 2 * H0, 0}, {1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},
        {{L, 0, 0}, {L, 2 * H0, 0}, {-1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},
    };
    sph_world_def def = sph_default_world_def();
    def.d0 = d0;
    def.sound_speed = c;
    def.walls = walls;
    def.n_walls = 3;
    def.pos = pos;
    def.rho = rho;
    def.n_particles = n;
    def.n_threads = threads;
    def.wall_method = method;
    if (table2) {
        def.viscosity = SPH_VISCOSITY_LAMINAR_SPS;
        def.shepard_every = 30;
        def.diffusion = 0.0;
    }
    if (dsph) {
        def.eos = SPH_EOS_TAIT;
        def.integrator = SPH_INTEGRATOR_SYMPLECTIC;
        def.viscosity = SPH_VISCOSITY_ARTIFICIAL;
        def.artificial_alpha = 0.1;
        def.momentum_form = SPH_MOMENTUM_RHO_PRODUCT;
        def.continuity_form = SPH_CONTINUITY_DENSITY_RATIO;
        def.tensile = 1;
        def.dt_rule = SPH_DT_DUALSPHYSICS;
        def.diffusion = 0.0;
    }
    sph_world *w;
    if (sph_world_create(&def, &w) != SPH_OK) {
        fprintf(stderr, "create: %s\n", sph_world_message(w));
        return 1;
    }
    /* warm up: the collapse has started, the arrays are hot */
    if (sph_world_advance(w, 1e9, steps / 4) != SPH_OK) {
        fprintf(stderr, "%s\n", sph_world_message(w));
        return 1;
    }
    sph_world_reset_profile(w);
    const double t0 = omp_get_wtime();
    if (sph_world_advance(w, 1e9, steps) != SPH_OK) {
        fprintf(stderr, "%s\n", sph_world_message(w));
        return 1;
    }
    const double sec = omp_get_wtime() - t0;
    sph_profile pr;
    sph_world_profile(w, &pr);
    printf("method %s fluid %s np %d threads %d: %ld steps in %.3f s, %.3g particle-steps/s, %.3g pairs/s\n", method, fluid, n,
           sph_world_thread_count(w), steps, sec, (double)steps * n / sec, pr.fluid_pairs / sec);
    printf("  profile:");
    for (int s = 0; s <= SPH_STAGE_CHECK; s++)
        printf(" %s %.1f%%", sph_stage_name((sph_stage)s), 100.0 * pr.seconds[s] / sec);
    printf("\n  ns per fluid particle-step:");
    for (int s = 0; s <= SPH_STAGE_CHECK; s++)
        printf(" %s %.1f", sph_stage_name((sph_stage)s), 1e9 * pr.seconds[s] / ((double)steps * n));
    printf("\n");
    sph_world_destroy(w);
    free(pos);
    free(rho);
    return 0;
}
