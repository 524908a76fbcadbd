/* Runs every C test, or those whose names contain argv[1]. */
#include <stdio.h>
#include <string.h>

#include "test.h"

#ifdef SPH_PROBE
extern long sph_probe_worlds; /* probe/wall_probe.c */
#endif

int test_failures = 0;
const char *test_current = "";

/* The one list of tests: X(name, every_method) for a function void
 * test_name(void); every_method = 1 for the tests that loop over every wall
 * method of the library's list (the probe build checks that they do). */
#define SPH_TESTS(X)                 \
    X(kernel_normalisation, 0)          \
    X(kernel_gradient, 0)               \
    X(wall_integral_infinite_2d, 0)     \
    X(wall_integral_infinite_3d, 0)     \
    X(wall_integral_segment_2d, 0)      \
    X(wall_integral_rect_3d, 0)         \
    X(wendland_kernel, 0)               \
    X(wendland_wall_integrals, 0)       \
    X(wall_integral_rect_of_plane, 0)   \
    X(wall_integral_rect_of_quadrature, 0) \
    X(wall_integral_rect_of_symmetry, 0) \
    X(wall_integral_rect_cubic_unchanged, 0) \
    X(kernel_moment3, 0)                \
    X(neighbours_brute_force, 0)        \
    X(grid_window, 0)                   \
    X(threads_bitwise, 1)               \
    X(checkpoint_bitwise, 1)            \
    X(bad_input_errors, 0)              \
    X(blowup_messages, 0)               \
    X(hardening_kernel_tiny_h, 0)       \
    X(hardening_derived_values, 0)      \
    X(hardening_particle_count_overflow, 0) \
    X(hardening_particle_into_wall, 1)  \
    X(loss_rule, 1)                     \
    X(hardening_checkpoint_damaged, 0)  \
    X(hardening_grid_cells_capped, 0)   \
    X(diagnostics_known, 0)             \
    X(momentum_free_fluid, 0)           \
    X(fast_loop_matches_reference, 0)   \
    X(obstacle_check, 0)                \
    X(convex_corner_wi_2d, 0)          \
    X(profile_counts, 0)                \
    X(viscosity_options_run, 0)         \
    X(laminar_shear_decay, 0)           \
    X(integrator_order, 0)              \
    X(eos_tait, 0)                      \
    X(xsph_displacement, 0)             \
    X(dt_rules, 0)                      \
    X(pair_forms_dualsphysics, 0)       \
    X(gravity_ramp, 0)                  \
    X(kernel_wendland_in_solver, 0)     \
    X(kernel_wendland_wall_term, 0)     \
    X(kernel_wendland_adami_sums, 0)    \
    X(repulsive_potential_gives_force, 0) \
    X(repulsive_eps_z_sphysics, 0)      \
    X(repulsive_eps_z_none_settles, 0)  \
    X(repulsive_scale_swl, 0)           \
    X(repulsive_implicit_drag, 0)       \
    X(repulsive_3d_lattice, 0)          \
    X(still_tank_every_method, 1)      \
    X(adami_wall_pressure_hydrostatic, 0) \
    X(adami_particle_thrown_at_wall, 0)   \
    X(adami_block_thrown_at_floor, 0)     \
    X(adami_moving_floor_noslip, 0)       \
    X(adami_bad_input, 0)               \
    X(mdbc_hydrostatic_extrapolation, 0) \
    X(mdbc_thrown_at_wall, 0)          \
    X(wall_creep_remedies, 0)          \
    X(periodic_matches_unrolled, 0)    \
    X(periodic_matches_unrolled_3d, 0) \
    X(periodic_uniform_flow, 0)        \
    X(periodic_threads_bitwise, 0)     \
    X(periodic_bad_input, 0)          \
    X(walllaw_single_particle, 0)     \
    X(walllaw_spalding, 0)            \
    X(walllaw_threads_bitwise, 0)     \
    X(walllaw_bad_input, 0)           \
    X(wall_integral_rect_fast, 0)     \
    X(gamma_3d_quadrature, 0)         \
    X(convex_edge_wi_3d, 0)           \
    X(bad_input_3d, 0)                \
    X(dt_rules_3d, 0)                 \
    X(threads_bitwise_3d, 0)          \
    X(fast_loop_matches_reference_3d, 0) \
    X(sps_stress_3d, 0)                \
    X(adami_3d_corners_filled, 0)     \
    X(adami_3d_options, 0)            \
    X(nondiscrete_3d_safety, 0)       \
    X(mdbc_3d_extrapolation, 0)       \
    X(mdbc_3d_options, 0)             \
    X(still_tank_3d, 0)

#define DECLARE(name, every_method) void test_##name(void);
SPH_TESTS(DECLARE)

typedef struct { const char *name; void (*fn)(void); int every_method; } test_entry;
#define ENTRY(name, every_method) {#name, test_##name, every_method},
static const test_entry tests[] = {SPH_TESTS(ENTRY)};

int main(int argc, char **argv)
{
    const char *filter = argc > 1 ? argv[1] : NULL;
    int run = 0, failed = 0;
    for (size_t i = 0; i < sizeof tests / sizeof tests[0]; i++) {
        if (filter && !strstr(tests[i].name, filter)) continue;
#ifdef SPH_PROBE
        if (!tests[i].every_method) continue;
        const long probes_before = sph_probe_worlds;
#endif
        int before = test_failures;
        test_current = tests[i].name;
        printf("%s\n", tests[i].name);
        fflush(stdout);
        tests[i].fn();
#ifdef SPH_PROBE
        /* a method added to the list must be in the test without a line of it changed */
        CHECK(sph_probe_worlds > probes_before, "the method 'probe', added to the list, was not run");
        MEASURED("%ld worlds with the method 'probe'", sph_probe_worlds - probes_before);
#endif
        run++;
        if (test_failures != before) failed++;
    }
    printf("%d passed, %d failed\n", run - failed, failed);
    return failed ? 1 : 0;
}
