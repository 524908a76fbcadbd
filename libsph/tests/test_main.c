/* Runs every C test, or those whose names contain argv[1]. */
#include <stdio.h>
#include <string.h>

#include "test.h"

int test_failures = 0;
const char *test_current = "";

/* The one list of tests: X(name) for a function void test_name(void). */
#define SPH_TESTS(X)                 \
    X(kernel_normalisation)          \
    X(kernel_gradient)               \
    X(wall_integral_infinite_2d)     \
    X(wall_integral_infinite_3d)     \
    X(wall_integral_segment_2d)      \
    X(wall_integral_rect_3d)         \
    X(neighbours_brute_force)        \
    X(threads_bitwise)               \
    X(checkpoint_bitwise)            \
    X(bad_input_errors)              \
    X(blowup_messages)               \
    X(hardening_kernel_tiny_h)       \
    X(hardening_derived_values)      \
    X(hardening_particle_count_overflow) \
    X(hardening_particle_into_wall)  \
    X(hardening_checkpoint_damaged)  \
    X(hardening_grid_cells_capped)   \
    X(diagnostics_known)             \
    X(momentum_free_fluid)           \
    X(fast_loop_matches_reference)   \
    X(obstacle_check)                \
    X(profile_counts)                \
    X(viscosity_options_run)         \
    X(laminar_shear_decay)           \
    X(still_tank_every_method)

#define DECLARE(name) void test_##name(void);
SPH_TESTS(DECLARE)

typedef struct { const char *name; void (*fn)(void); } test_entry;
#define ENTRY(name) {#name, test_##name},
static const test_entry tests[] = {SPH_TESTS(ENTRY)};

int main(int argc, char **argv)
{
    const char *filter = argc > 1 ? argv[1] : NULL;
    int run = 0, failed = 0;
    for (size_t i = 0; i < sizeof tests / sizeof tests[0]; i++) {
        if (filter && !strstr(tests[i].name, filter)) continue;
        int before = test_failures;
        test_current = tests[i].name;
        printf("%s\n", tests[i].name);
        fflush(stdout);
        tests[i].fn();
        run++;
        if (test_failures != before) failed++;
    }
    printf("%d passed, %d failed\n", run - failed, failed);
    return failed ? 1 : 0;
}
