/* Cell list for the neighbour search: a counting sort of the particles by
 * cell, O(N + cells) per build. Within a cell the particles keep ascending index
 * order, so every loop over neighbours visits them in the same order
 * whatever the number of threads. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

void sph_grid_free(sph_grid *g)
{
    free(g->cell_start);
    free(g->index);
    free(g->cell_of);
    free(g->walls_before);
    free(g->walls_near);
    free(g->coord_y);
    memset(g, 0, sizeof *g);
}

/* Each cell's entries with the fluid's first, then the wall particles', each
 * kind in ascending index order. Without periodic images the index order has
 * that already (fluid indices below the wall particles'); images (indices
 * past every particle, source[] their particle) are moved to their kind's
 * part, so that SPH_FOR_KIND's kinds stay contiguous. */
static sph_status partition_by_kind(sph_grid *g, int n_fluid, const int *source)
{
    const int total = g->total_cells, n = g->particles;
    int *tmp = malloc((size_t)(n ? n : 1) * sizeof(int));
    if (!tmp) return SPH_ERR_NOMEM;
    for (int c = 0; c < total; c++) {
        const int b = g->cell_start[c], e = g->cell_start[c + 1];
        int k = 0;
        for (int kk = b; kk < e; kk++)
            if (source[g->index[kk]] < n_fluid) tmp[k++] = g->index[kk];
        for (int kk = b; kk < e; kk++)
            if (source[g->index[kk]] >= n_fluid) tmp[k++] = g->index[kk];
        memcpy(g->index + b, tmp, (size_t)(e - b) * sizeof(int));
    }
    free(tmp);
    return SPH_OK;
}

sph_status sph_grid_count_walls(sph_grid *g, int n_fluid, const int *source)
{
    const int total = g->total_cells, n = g->particles;
    if (total != g->walls_cells) {
        free(g->walls_before);
        free(g->walls_near);
        g->walls_before = malloc(((size_t)total + 1) * sizeof(int));
        g->walls_near = malloc((size_t)(total ? total : 1));
        g->walls_cells = g->walls_before && g->walls_near ? total : 0;
        if (!g->walls_before || !g->walls_near) return SPH_ERR_NOMEM;
    }
    /* images come after every particle (periodic.c), so the last entry tells */
    const int images = n > 0 && source[n - 1] != n - 1;
    if (images && partition_by_kind(g, n_fluid, source)) return SPH_ERR_NOMEM;
    int *wb = g->walls_before;
    /* each cell's count from the wall entries alone, then the prefix sum: a
     * pass over every cell's entries would cost more than the wall hooks save
     * (the grid spans the tank, several cells a particle) */
    memset(wb, 0, ((size_t)total + 1) * sizeof(int));
    for (int i = 0; i < n; i++)
        if (source[i] >= n_fluid && g->cell_of[i] >= 0) wb[g->cell_of[i] + 1]++;
    for (int c = 1; c <= total; c++) wb[c] += wb[c - 1];
    /* each cell's block (pair.h, block_around and block_around3: SPH_CELL_SPLIT cells either side,
     * SPH_ROW_SPLIT rows either side along y and, in 3D, z, clipped to the grid): any wall entry in
     * it? (2D: one plane of rows) */
    const int ncx = g->ncell[0], ncy = g->ncell[1], ncz = total / (ncx * ncy), S = SPH_CELL_SPLIT, R = SPH_ROW_SPLIT;
    if (wb[total] == 0) { /* no wall entries at all (the non-discrete wall) */
        memset(g->walls_near, 0, (size_t)total);
        return SPH_OK;
    }
    for (int cz = 0; cz < ncz; cz++) {
        const int z0 = cz > R ? cz - R : 0, z1 = cz < ncz - 1 - R ? cz + R : ncz - 1;
        for (int cy = 0; cy < ncy; cy++) {
            const int y0 = cy > R ? cy - R : 0, y1 = cy < ncy - 1 - R ? cy + R : ncy - 1;
            for (int cx = 0; cx < ncx; cx++) {
                const int x0 = cx > S ? cx - S : 0, x1 = cx < ncx - 1 - S ? cx + S : ncx - 1;
                int any = 0;
                for (int zz = z0; zz <= z1; zz++)
                    for (int yy = y0; yy <= y1; yy++) {
                        const int row = (zz * ncy + yy) * ncx;
                        any |= wb[row + x1 + 1] != wb[row + x0];
                    }
                g->walls_near[(cz * ncy + cy) * ncx + cx] = (unsigned char)any;
            }
        }
    }
    return SPH_OK;
}

/* The full lattice's cells per axis (from lo, hi and the cell size, capped: see below) into
 * g->ncell, g->lo and g->inv_cell; returns their product. */
static double lattice(sph_grid *g, int dim, const double lo[SPH_MAX_DIM], const double hi[SPH_MAX_DIM],
                      const double cell[SPH_MAX_DIM], int n)
{
    double cells = 1.0;
    for (int d = 0; d < dim; d++) {
        g->lo[d] = lo[d];
        g->inv_cell[d] = 1.0 / cell[d];
        g->org[d] = 0;
        double extent = (hi[d] - lo[d]) / cell[d];
        /* a huge domain would make a huge grid: cap the cells per axis, the
         * clamped coordinates stay exact (see sph_grid_coord) */
        int nc = extent > 16384.0 ? 16384 : (int)ceil(extent);
        if (nc < 1) nc = 1;
        g->ncell[d] = nc;
        cells *= nc;
    }
    for (int d = dim; d < SPH_MAX_DIM; d++) {
        g->ncell[d] = 1;
        g->org[d] = 0;
    }
    /* and the cells in all: a few particles far apart would otherwise get a
     * huge, empty grid. Fewer cells along an axis than its extent needs only
     * clamp the far particles into the last ones, which stays exact. */
    const double cap = fmax(SPH_GRID_MIN_CAP, 8.0 * n);
    while (cells > cap) {
        int big = 0;
        for (int d = 1; d < dim; d++)
            if (g->ncell[d] > g->ncell[big]) big = d;
        const int shrunk = (int)fmax(1.0, floor(g->ncell[big] * cap / cells));
        cells = cells / g->ncell[big] * shrunk;
        g->ncell[big] = shrunk;
    }
    return cells;
}

/* Room for `total` cells and n entries. */
static sph_status reserve(sph_grid *g, int total, int n)
{
    if (total != g->total_cells) {
        free(g->cell_start);
        g->cell_start = malloc(((size_t)total + 1) * sizeof(int));
        if (!g->cell_start) {
            g->total_cells = 0;
            return SPH_ERR_NOMEM;
        }
        g->total_cells = total;
    }
    if (n > g->capacity) {
        int *a = realloc(g->index, (size_t)n * sizeof(int));
        if (!a) return SPH_ERR_NOMEM;
        g->index = a;
        int *b = realloc(g->cell_of, (size_t)n * sizeof(int));
        if (!b) return SPH_ERR_NOMEM;
        g->cell_of = b;
        int *c = realloc(g->coord_y, (size_t)n * sizeof(int));
        if (!c) return SPH_ERR_NOMEM;
        g->coord_y = c;
        g->capacity = n;
    }
    return SPH_OK;
}

/* The counting sort of the entries by g->cell_of (-1: not held), ascending
 * index within a cell. */
static void sort_by_cell(sph_grid *g, int n)
{
    const int total = g->total_cells;
    int *start = g->cell_start, *cell_of = g->cell_of;
    memset(start, 0, ((size_t)total + 1) * sizeof(int));
    for (int i = 0; i < n; i++)
        if (cell_of[i] >= 0) start[cell_of[i]]++;
    for (int c = 1; c < total; c++) start[c] += start[c - 1]; /* now the end of each cell */
    const int held = total > 0 ? start[total - 1] : 0;
    /* scatter from the last particle down, each cell's cursor at its end:
     * ascending particle order within a cell, and the cursors stop at the starts */
    for (int i = n - 1; i >= 0; i--)
        if (cell_of[i] >= 0) g->index[--start[cell_of[i]]] = i;
    start[total] = held;
    g->particles = n;
}

sph_status sph_grid_build(sph_grid *g, int dim, const double *const pos[SPH_MAX_DIM], int n,
                          const double lo[SPH_MAX_DIM], const double hi[SPH_MAX_DIM],
                          const double cell[SPH_MAX_DIM], int threads)
{
    const int total = (int)lattice(g, dim, lo, hi, cell, n);
    if (reserve(g, total, n)) return SPH_ERR_NOMEM;
    /* c = (z nc_y + y) nc_x + x, one axis a pass (each pass vectorises), in one parallel region:
     * each thread makes every pass over its own share, so no pass waits for the last */
    int *cell_of = g->cell_of;
#pragma omp parallel num_threads(threads)
    {
        int i0, i1;
        thread_range(n, &i0, &i1);
        for (int d = dim - 1; d >= 0; d--) {
            const double *x = pos[d];
            const int first = d == dim - 1, nc = g->ncell[d];
#pragma omp simd
            for (int i = i0; i < i1; i++) cell_of[i] = (first ? 0 : cell_of[i] * nc) + sph_grid_coord(g, d, x[i]);
        }
    }
    sort_by_cell(g, n);
    return SPH_OK;
}

/* The margins of the window around the fluid's cells: SPH_CELL_SPLIT + 2
 * columns and SPH_ROW_SPLIT + 1 rows. Every fluid entry's block (SPH_CELL_SPLIT
 * columns, SPH_ROW_SPLIT rows), the fluid loop's chords (at most one column
 * past the block, fluid.c) and the cells of any point within 2h of the fluid
 * lie inside; an entry outside is further than 2h from every fluid entry, by
 * a whole cell. */
#define WINDOW_COLUMNS (SPH_CELL_SPLIT + 2)
#define WINDOW_ROWS (SPH_ROW_SPLIT + 1)

sph_status sph_grid_build_near_fluid(sph_grid *g, const double *const pos[SPH_MAX_DIM], int n,
                                     const double lo[SPH_MAX_DIM], const double hi[SPH_MAX_DIM],
                                     const double cell[SPH_MAX_DIM], int threads, int n_fluid, const int *source)
{
    /* only fluid entries (the non-discrete wall): the window would be the whole lattice, whose
     * box is theirs grown by 2h (step.c, sph_particle_box), within its margins */
    int walls = 0;
    for (int i = n_fluid; i < n && !walls; i++) walls = source[i] >= n_fluid;
    if (!walls) return sph_grid_build(g, 2, pos, n, lo, hi, cell, threads);
    lattice(g, 2, lo, hi, cell, n);
    const int ncx = g->ncell[0], ncy = g->ncell[1];
    if (reserve(g, g->total_cells, n)) return SPH_ERR_NOMEM; /* the arrays; the cells are set below */
    /* each entry's column and row on the full lattice, the fluid's range of them */
    int *cx = g->cell_of, *cy = g->coord_y;
    const double *x = pos[0], *y = pos[1];
    int x0 = ncx, x1 = -1, y0 = ncy, y1 = -1;
#pragma omp parallel for simd schedule(static) num_threads(threads)
    for (int i = 0; i < n; i++) {
        cx[i] = sph_grid_coord(g, 0, x[i]);
        cy[i] = sph_grid_coord(g, 1, y[i]);
    }
    /* the fluid particles come first; a periodic image of one is fluid too (periodic.c) */
    const int images = n > 0 && source[n - 1] != n - 1;
#pragma omp parallel for simd schedule(static) num_threads(threads) reduction(min : x0, y0) reduction(max : x1, y1)
    for (int i = 0; i < n_fluid; i++) {
        x0 = cx[i] < x0 ? cx[i] : x0;
        x1 = cx[i] > x1 ? cx[i] : x1;
        y0 = cy[i] < y0 ? cy[i] : y0;
        y1 = cy[i] > y1 ? cy[i] : y1;
    }
    if (images)
        for (int i = n_fluid; i < n; i++)
            if (source[i] < n_fluid) {
                x0 = cx[i] < x0 ? cx[i] : x0;
                x1 = cx[i] > x1 ? cx[i] : x1;
                y0 = cy[i] < y0 ? cy[i] : y0;
                y1 = cy[i] > y1 ? cy[i] : y1;
            }
    if (x1 < 0) { /* no fluid: the whole lattice */
        x0 = 0;
        x1 = ncx - 1;
        y0 = 0;
        y1 = ncy - 1;
    } else {
        x0 = x0 > WINDOW_COLUMNS ? x0 - WINDOW_COLUMNS : 0;
        x1 = x1 < ncx - 1 - WINDOW_COLUMNS ? x1 + WINDOW_COLUMNS : ncx - 1;
        y0 = y0 > WINDOW_ROWS ? y0 - WINDOW_ROWS : 0;
        /* fluid.c's ROW_LOOP takes the rows in SPH_ROW_SPLIT + 1 colours by their parity in the
         * window: an origin on a colour boundary keeps each row's colour, hence the order in which
         * a particle's sums are added, the whole lattice's (an odd origin, once the fluid leaves
         * the floor, changed the last bits) */
        y0 -= y0 % (SPH_ROW_SPLIT + 1);
        y1 = y1 < ncy - 1 - WINDOW_ROWS ? y1 + WINDOW_ROWS : ncy - 1;
    }
    g->org[0] = x0;
    g->org[1] = y0;
    g->ncell[0] = x1 - x0 + 1;
    g->ncell[1] = y1 - y0 + 1;
    const int wx = g->ncell[0], wy = g->ncell[1];
    if (reserve(g, wx * wy, n)) return SPH_ERR_NOMEM;
#pragma omp parallel for simd schedule(static) num_threads(threads)
    for (int i = 0; i < n; i++) {
        const int a = cx[i] - x0, b = cy[i] - y0;
        const int in = (a >= 0) & (a < wx) & (b >= 0) & (b < wy);
        cx[i] = in ? b * wx + a : -1;
    }
    sort_by_cell(g, n);
    return SPH_OK;
}
