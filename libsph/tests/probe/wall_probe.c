/* A wall method that exists only in the probe build of the tests
 * (make test-probe): the non-discrete wall under the name "probe", counting
 * the worlds made with it. The build adds it to the one list with
 * -D'SPH_EXTRA_WALL_METHODS(X)=X(probe)', exactly as a new method is added,
 * and probe_main.c checks that every cross-method test ran it: the proof that
 * a method on the list is in those tests without a line of them changed. */
#define sph_wall_nondiscrete sph_wall_nondiscrete_inside_probe
#include "../../src/wall_nondiscrete.c"
#undef sph_wall_nondiscrete

long sph_probe_worlds = 0;

static sph_status probe_init(sph_world *w)
{
#pragma omp atomic
    sph_probe_worlds++;
    return init(w);
}

const sph_wall_method sph_wall_probe = {
    .name = "probe",
    .doc = "Test build only: the non-discrete wall under another name",
    .params = params,
    .n_params = (int)(sizeof params / sizeof params[0]),
    .params_size = sizeof(nondiscrete_params),
    .init = probe_init,
    .destroy = destroy,
    .add_rates = add_rates,
    .after_rates = after_rates,
    .update = update,
};
