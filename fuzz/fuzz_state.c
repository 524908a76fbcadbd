/* Fuzz target: sph_world_load_state with arbitrary bytes.
 *
 * A small tank (6 x 4 fluid particles, any wall method, either integrator)
 * is created and stepped a little; then it is given
 *   mode 0: the fuzz bytes as they are (any length, any header);
 *   mode 1: its own checkpoint with values of the body overwritten
 *           (positions, velocities, densities, gamma, history: NaN,
 *           infinities, huge, negative, denormal), header intact;
 *   mode 2: its own checkpoint with the header's counters, time and
 *           last dt overwritten.
 * A load must be refused with a message (the world stays usable and
 * unchanged) or succeed; a loaded world then steps or stops with a message. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_input.h"
#include "sph/sph.h"

#define NX 6
#define NY 4
#define HEADER 64 /* magic, n, dim, have_history, step, params: 6 x 8 bytes; time, last_dt */

static sph_world *make_world(int method, int integrator)
{
    const double d0 = 0.01, W = 10 * d0, H = 10 * d0;
    static double pos[2 * NX * NY];
    for (int j = 0; j < NY; j++)
        for (int i = 0; i < NX; i++) {
            pos[2 * (j * NX + i)] = (i + 0.5) * d0;
            pos[2 * (j * NX + i) + 1] = (j + 0.5) * d0;
        }
    const sph_wall_segment walls[3] = {
        {{0, 0, 0}, {W, 0, 0}, {0, 1, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},
        {{0, H, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},
        {{W, 0, 0}, {W, H, 0}, {-1, 0, 0}, {0, 0, 0}, 0.01, {0, 0, 0}},
    };
    sph_world_def d = sph_default_world_def();
    d.d0 = d0;
    d.n_threads = 1;
    d.wall_method = sph_wall_method_name(method);
    d.integrator = (sph_integrator)integrator;
    d.walls = walls;
    d.n_walls = 3;
    d.pos = pos;
    d.n_particles = NX * NY;
    sph_world *w = NULL;
    if (sph_world_create(&d, &w) != SPH_OK) abort(); /* a good def */
    return w;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_input in = {data, size};
    const uint8_t sel = fuzz_u8(&in);
    const int mode = sel % 3, method = (sel / 3) % sph_wall_method_count(), integrator = (sel / 16) & 1;
    sph_world *w = make_world(method, integrator);
    if (sph_world_advance(w, 1.0, 3 + fuzz_below(&in, 4)) != SPH_OK) abort();

    const size_t need = sph_world_state_size(w);
    unsigned char *own = malloc(need), *before = malloc(need);
    if (!own || !before || sph_world_save_state(w, own, need) != SPH_OK) abort();
    memcpy(before, own, need);

    const void *buf;
    size_t len;
    if (mode == 0) {
        buf = in.p;
        len = in.n;
    } else {
        const int edits = 1 + fuzz_below(&in, 16);
        for (int e = 0; e < edits; e++) {
            const double v = fuzz_double(&in);
            size_t at;
            if (mode == 1) {
                at = HEADER + 8 * (size_t)fuzz_below(&in, (int)((need - HEADER) / 8));
            } else {
                const size_t header_slots[] = {24, 32, 48, 56}; /* have_history, step, time, last_dt */
                at = header_slots[fuzz_below(&in, 4)];
            }
            if (mode == 2 && at < 48 && (fuzz_u8(&in) & 1)) {
                const uint64_t u = (uint64_t)fuzz_u16(&in) | (uint64_t)fuzz_u16(&in) << 48; /* counters */
                memcpy(own + at, &u, 8);
            } else {
                memcpy(own + at, &v, 8);
            }
        }
        buf = own;
        len = need;
    }

    const sph_status st = sph_world_load_state(w, buf, len);
    if (st != SPH_OK) {
        /* refused: a message, and the world is left as it was */
        unsigned char *after = malloc(need);
        if (st != SPH_ERR_INVALID || sph_world_message(w)[0] == '\0' || sph_world_status(w) != SPH_OK || !after ||
            sph_world_save_state(w, after, need) != SPH_OK || memcmp(after, before, need) != 0)
            abort();
        free(after);
    } else {
        sph_status s = SPH_OK;
        for (int k = 0; k < 5 && s == SPH_OK; k++) s = sph_world_step(w);
        if (s != SPH_OK && sph_world_message(w)[0] == '\0') abort();
        sph_diagnostics dg;
        sph_world_diagnostics(w, &dg);
    }
    free(own);
    free(before);
    sph_world_destroy(w);
    return 0;
}
