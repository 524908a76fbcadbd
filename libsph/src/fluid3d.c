/* The fluid's particle-particle rates in 3D: the same equations as fluid.c's
 * (momentum Eq. 8 with the chosen viscosity, SPS's stress of six components,
 * continuity Eq. 9, the density flux of Eq. 16, and the Shepard filter and
 * XSPH), with z.
 *
 * The fast loop is fluid.c's, one dimension up: each pair once on the packed
 * copy (fluid_lanes.h), a particle with the later entries of its own (y, z)
 * row and with the rows of the half of its block beyond it, (y + 1, z) and
 * (y - 1 .. y + 1, z + 1), each trimmed to the chord of the support at the
 * row's nearest edge; the entries of those runs inside the support are listed
 * and copied before the kernel's lanes run on them (gathered3, below). The
 * reference loop gathers each particle over its whole block (pair.h,
 * cell_block3), its rows trimmed the same way. Both sum in
 * orders fixed by the cell list, bitwise the same for any number of threads,
 * and agree to rounding (tested). */
#include <math.h>

#include "fluid_lanes.h"
#if defined(__AVX__)
#include <immintrin.h>
#endif

/* Each fluid particle's SPS stress / rho (pair.h, sph_sps_tau, six components) from its velocity
 * gradient grad v_i = sum_j (m_j / rho_j) (v_j - v_i) (x) grad_i W_ij, as fluid.c's sps_stress;
 * returns the largest nu_t. */
static double sps_stress3(sph_world *w)
{
    const int nf = w->n_fluid, *src = w->source; /* a periodic image stands for its source (periodic.c) */
    const sph_grid *g = &w->grid;
    const sph_pair_consts k = sph_pair_setup(w);
    const double *const *pos = (const double *const *)w->pos, *const *vel = (const double *const *)w->vel;
    const double *rho = w->rho, *m = w->mass;
    const double cs2 = (w->sps_cs * w->d0) * (w->sps_cs * w->d0), ci = w->sps_ci * w->d0 * w->d0;
    const double two_h = 2.0 * w->h;
    double nut_max = 0.0;
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : nut_max)
    for (int i = 0; i < nf; i++) {
        const double pi3[3] = {pos[0][i], pos[1][i], pos[2][i]}, vi[3] = {vel[0][i], vel[1][i], vel[2][i]};
        double gr[3][3] = {{0.0}}; /* g_ab = d v_a / d x_b */
        const cell_block3 b = block_of3(g, i);
        SPH_FOR_SUPPORT3(g, b, pi3, two_h, kk) {
            const int j = g->index[kk];
            if (j == i || src[j] >= nf) continue;
            const double dx[3] = {pi3[0] - pos[0][j], pi3[1] - pos[1][j], pi3[2] - pos[2][j]};
            const double r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
            if (r2 >= k.h2x4 || r2 == 0.0) continue;
            const double vF = m[j] / rho[j] * sph_pair_F(&k, r2);
            for (int a = 0; a < 3; a++)
                for (int c = 0; c < 3; c++) gr[a][c] += vF * (vel[a][j] - vi[a]) * dx[c];
        }
        const double gs[6] = {gr[0][0], gr[0][1] + gr[1][0], gr[1][1], gr[0][2] + gr[2][0], gr[1][2] + gr[2][1],
                              gr[2][2]};
        double tau[6];
        const double nut = sph_sps_tau(cs2, ci, gs, tau);
        for (int c = 0; c < 6; c++) w->tau[c][i] = tau[c];
        if (nut > nut_max) nut_max = nut;
    }
    return nut_max;
}

static void fluid_rates_reference3(sph_world *w)
{
    const int nf = w->n_fluid, *src = w->source;
    const sph_grid *g = &w->grid;
    const sph_pair_consts k = sph_pair_setup(w);
    const double vol0 = w->d0 * w->d0 * w->d0;             /* V0 of Eq. 16 (3D: d0^3) */
    const double diff = w->diffusion * w->c * w->h * vol0; /* 0.4 c h V0 of Eq. 16 */
    /* Eq. 16 on rho - rho_hydrostatic (Fourtakas et al. 2019): rho^H_i - rho^H_j = rho0 g.r_ij / c^2 */
    const double hg = w->diffusion_hydrostatic ? w->rho0 / (w->c * w->c) : 0.0;
    const double hgv[3] = {hg * w->gravity[0], hg * w->gravity[1], hg * w->gravity[2]};
    const double *const *pos = (const double *const *)w->pos, *const *vel = (const double *const *)w->vel;
    const double *rho = w->rho, *p = w->p, *m = w->mass;
    double *acc[3] = {w->rates.acc[0], w->rates.acc[1], w->rates.acc[2]};
    double *dr = w->rates.drho, *dd = w->rates.diff_diag;
    const double two_h = 2.0 * w->h;
    const int sps = w->viscosity == SPH_VISCOSITY_LAMINAR_SPS;
    double visc_max = sps ? sps_stress3(w) : 0.0; /* the eddy viscosity of SPS bounds dt too */
    const double *const *tau = (const double *const *)w->tau;
    long pairs = 0;
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : visc_max) reduction(+ : pairs)
    for (int i = 0; i < nf; i++) {
        const double pi3[3] = {pos[0][i], pos[1][i], pos[2][i]}, vi[3] = {vel[0][i], vel[1][i], vel[2][i]};
        const double rhoi = rho[i], pri = p[i] / (rhoi * rhoi);
        double sa[3] = {0.0, 0.0, 0.0}, sdr = 0.0, sdd = 0.0, numax = 0.0;
        const cell_block3 b = block_of3(g, i);
        SPH_FOR_SUPPORT3(g, b, pi3, two_h, kk) {
            const int j = g->index[kk];
            if (j == i || src[j] >= nf) continue; /* a fluid particle, or a periodic image of one */
            const double dx[3] = {pi3[0] - pos[0][j], pi3[1] - pos[1][j], pi3[2] - pos[2][j]};
            const double r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
            if (r2 >= k.h2x4 || r2 == 0.0) continue;
            pairs++;
            const double F = sph_pair_F(&k, r2);
            const double mj = m[j], rhoj = rho[j];
            const double dv[3] = {vi[0] - vel[0][j], vi[1] - vel[1][j], vi[2] - vel[2][j]};
            const double nu = sph_pair_momentum3(&k, F, dx, r2, dv, rhoi, rhoj, pri, p[j] / (rhoj * rhoj), mj, sa);
            if (nu > numax) numax = nu;
            if (sps) {
                /* sum m_j (tau_i / rho_i^2 + tau_j / rho_j^2) . grad W, tau stored as stress / rho
                 * (xx, xy, yy, xz, yz, zz) */
                const double ri = 1.0 / rhoi, rj = 1.0 / rhoj, mF = mj * F;
                const int sj = src[j];
                double t[6];
                for (int c = 0; c < 6; c++) t[c] = tau[c][i] * ri + tau[c][sj] * rj;
                sa[0] += mF * (t[0] * dx[0] + t[1] * dx[1] + t[3] * dx[2]);
                sa[1] += mF * (t[1] * dx[0] + t[2] * dx[1] + t[4] * dx[2]);
                sa[2] += mF * (t[3] * dx[0] + t[4] * dx[1] + t[5] * dx[2]);
            }
            const double vr = dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2];
            /* Eq. 9 plus the density flux of Eq. 16 */
            sdr += sph_pair_continuity(&k, mj * F * vr, rhoi, rhoj) +
                   diff * (rhoi - rhoj - hgv[0] * dx[0] - hgv[1] * dx[1] - hgv[2] * dx[2]) * F;
            sdd += diff * F;
        }
        for (int d = 0; d < 3; d++) acc[d][i] = sa[d];
        dr[i] = sdr;
        dd[i] = sdd;
        if (numax > visc_max) visc_max = numax;
    }
    w->rates.visc_max = visc_max;
    w->fluid_pairs = (double)pairs;
}

/* The rows of cells in colours: row (y, z) of colour (y mod CY) + CY (z mod CZ).
 * A row's pairs write its own row and the rows of its half block, y - R .. y + R
 * and z .. z + R, so two rows of one colour never write the same entries: the
 * threads share out each colour's rows, and every entry receives its sums in
 * the same order, colour by colour, whatever the number of threads. */
enum { CY = 2 * SPH_ROW_SPLIT + 1, CZ = SPH_ROW_SPLIT + 1, COLOURS3 = CY * CZ };

typedef struct colour_rows {
    int y0, z0, ny, count; /* row m of the colour: y = y0 + CY (m % ny), z = z0 + CZ (m / ny) */
} colour_rows;

static colour_rows colour_rows_of(const sph_grid *g, int colour)
{
    colour_rows c = {colour % CY, colour / CY, 0, 0};
    const int ny = g->ncell[1] > c.y0 ? (g->ncell[1] - c.y0 + CY - 1) / CY : 0;
    const int nz = g->ncell[2] > c.z0 ? (g->ncell[2] - c.z0 + CZ - 1) / CZ : 0;
    c.ny = ny;
    c.count = ny * nz;
    return c;
}

static int colour_row(const sph_grid *g, const colour_rows *c, int m)
{
    return (c->z0 + CZ * (m / c->ny)) * g->ncell[1] + c->y0 + CY * (m % c->ny);
}

/* the first m at which the fluid particles in the colour's rows before it reach `target` (count if never) */
static int colour_row_at3(const sph_grid *g, const sph_packed *pk, const colour_rows *c, long target)
{
    long before = 0;
    for (int m = 0; m < c->count; m++) {
        if (before >= target) return m;
        before += pk->row_fluid[colour_row(g, c, m)];
    }
    return c->count;
}

static long colour_fluid3(const sph_grid *g, const sph_packed *pk, const colour_rows *c)
{
    long n = 0;
    for (int m = 0; m < c->count; m++) n += pk->row_fluid[colour_row(g, c, m)];
    return n;
}

/* The grid's row geometry, for half_runs3: row y spans y_lo + y [cy_w, cy_w + 1), z likewise;
 * a millionth of a cell's margin covers the rounding of the grid's coordinates. */
typedef struct half3_geometry {
    double y_lo, z_lo, cy_w, cz_w, margin, h2x4;
} half3_geometry;

static half3_geometry half3_geometry_of(const sph_grid *g, double two_h)
{
    half3_geometry c;
    c.cy_w = 1.0 / g->inv_cell[1];
    c.cz_w = 1.0 / g->inv_cell[2];
    c.y_lo = g->lo[1] + g->org[1] * c.cy_w;
    c.z_lo = g->lo[2] + g->org[2] * c.cz_w;
    c.margin = 1e-6 * fmax(1.0 / g->inv_cell[0], fmax(c.cy_w, c.cz_w));
    c.h2x4 = two_h * two_h;
    return c;
}

/* The half block's runs of source entry ps at p in cell (cx, cy, cz), entries
 * [rb[r], re[r]): its own row's later entries up to SPH_CELL_SPLIT cells on,
 * then the rows (y + 1 .. y + R, z) and (y - R .. y + R, z + 1 .. z + R), each
 * trimmed to the chord of the support at the row's nearest edge. Returns the
 * count of runs. */
enum { SPH_HALF_RUNS3 = 1 + SPH_ROW_SPLIT + SPH_ROW_SPLIT * (2 * SPH_ROW_SPLIT + 1) };
#if SPH_ROW_SPLIT != 1
#error "half_runs3 lists the half block of SPH_ROW_SPLIT = 1"
#endif
/* the half block's rows besides the particle's own (R = 1): (y + 1, z), then (y - 1 .. y + 1, z + 1) */
static const int half_dy3[4] = {1, -1, 0, 1}, half_dz3[4] = {0, 1, 1, 1};
static inline int half_runs3(const sph_grid *g, const half3_geometry *c, int ps, int cx, int cy, int cz,
                             const double p[3], int *rb, int *re)
{
    const int ncx = g->ncell[0], ncy = g->ncell[1], ncz = g->ncell[2], S = SPH_CELL_SPLIT;
    const int pad = SPH_ROW_PAD;
    const int row0 = cz * ncy + cy;
    rb[0] = ps + 1;
    re[0] = g->cell_start[row0 * ncx + (cx + S < ncx ? cx + S + 1 : ncx)] + row0 * pad;
    /* the four chords and their cells side by side (one vector), then the rows in order */
    double x_lo[4], x_hi[4];
    int c_lo[4], c_hi[4];
    long long in[4];
#pragma omp simd
    for (int r = 0; r < 4; r++) {
        const int y = cy + half_dy3[r], z = cz + half_dz3[r];
        const double y0 = c->y_lo + y * c->cy_w, y1 = y0 + c->cy_w, z0 = c->z_lo + z * c->cz_w, z1 = z0 + c->cz_w;
        const double half = sph_row_half_chord(y0, y1, z0, z1, p, c->margin, c->h2x4);
        in[r] = (half >= 0.0) & (y >= 0) & (y < ncy) & (z < ncz);
        x_lo[r] = p[0] - half;
        x_hi[r] = p[0] + half;
    }
#pragma omp simd
    for (int r = 0; r < 4; r++) {
        c_lo[r] = sph_grid_coord(g, 0, x_lo[r]);
        c_hi[r] = sph_grid_coord(g, 0, x_hi[r]);
    }
    int n = 1;
    for (int r = 0; r < 4; r++) {
        if (!in[r]) continue;
        const int row = (cz + half_dz3[r]) * ncy + cy + half_dy3[r], *start = g->cell_start + row * ncx;
        rb[n] = start[c_lo[r]] + row * pad;
        re[n] = start[c_hi[r] + 1] + row * pad;
        if (re[n] > rb[n]) n++;
    }
    return n;
}

/* Each fluid entry with its half block (half_runs3), the rows colour by
 * colour, each thread a block of consecutive rows of a colour holding an equal
 * share of its fluid particles (wall particles cost the loop nothing). TAIL runs
 * in the same region after a barrier, as fluid.c's ROW_LOOP's. */
#define ROW_LOOP3(PAIRS, TAIL)                                                                                    \
    _Pragma("omp parallel num_threads(w->n_threads) reduction(max : visc_max) reduction(+ : pairs)")        \
    {                                                                                                       \
        const int t = thread_num(), nt = thread_count();                                                    \
        gathered3 gb;                                                                                       \
        gathered3_init(&gb);                                                                                \
        for (int colour = 0; colour < COLOURS3; colour++) {                                                 \
            if (colour) {                                                                                   \
                _Pragma("omp barrier")                                                                      \
            }                                                                                               \
            const colour_rows cr = colour_rows_of(g, colour);                                               \
            const long fluid = colour_fluid3(g, pk, &cr);                                                   \
            const int m0 = colour_row_at3(g, pk, &cr, fluid * t / nt);                                      \
            const int m1 = colour_row_at3(g, pk, &cr, fluid * (t + 1) / nt);                                \
            for (int m = m0; m < m1; m++) {                                                                 \
                const int row = colour_row(g, &cr, m), cy = row % ncy, cz = row / ncy;                      \
                const int *start = g->cell_start + row * ncx, off = row * pad;                              \
                for (int cx = 0; cx < ncx; cx++) {                                                          \
                    for (int s = start[cx]; s < start[cx + 1]; s++) {                                       \
                        const int ps = s + off; /* its packed entry; a cell's fluid entries come first */   \
                        if (pk->fluid[ps] == 0.0) break;                                                    \
                        const double p3[3] = {pk->x[ps], pk->y[ps], pk->z[ps]};                             \
                        int rb[SPH_HALF_RUNS3], re[SPH_HALF_RUNS3];                                         \
                        const int nrun = half_runs3(g, &geo, ps, cx, cy, cz, p3, rb, re);                    \
                        PAIRS;                                                                              \
                    }                                                                                       \
                }                                                                                           \
            }                                                                                               \
        }                                                                                                   \
        _Pragma("omp barrier")                                                                              \
        TAIL;                                                                                               \
    }

/* In 3D a particle's half-block runs hold three entries for each pair (rows of
 * 2h x 2h cells around a sphere: 73 lanes a particle for 24 pairs in the
 * still tank), so the lanes would spend two thirds of their work outside the
 * support. The entries inside it are listed first, in run order, GATHER3 at a
 * time, and copied onto a small packed copy (slot 0 the particle, then its
 * neighbours, then padding to a whole vector) on which the pair kernel runs:
 * every lane but the last vector's tail is a pair. The kernel writes each
 * neighbour's share alone (fluid_lanes.h, `gathered`), added to its packed
 * entry in the order the 2D loop adds it; the particle's own lane sums are
 * grouped by the list. Either order is fixed by the data, never by the
 * threads. */
enum { GATHER3 = 64, GATHER3_SLOTS = 1 + GATHER3 + SPH_VEC - 1 };

typedef struct gathered3 {
    sph_packed view; /* onto the columns below */
    double x[GATHER3_SLOTS], y[GATHER3_SLOTS], z[GATHER3_SLOTS], vx[GATHER3_SLOTS], vy[GATHER3_SLOTS],
        vz[GATHER3_SLOTS], rho[GATHER3_SLOTS], pr[GATHER3_SLOTS], fluid[GATHER3_SLOTS];
    double ax[GATHER3_SLOTS], ay[GATHER3_SLOTS], az[GATHER3_SLOTS], dr[GATHER3_SLOTS], dd[GATHER3_SLOTS];
    /* SPS only: the stress / rho^2 columns the rates read, and the strain pass's six sums (its columns) */
    double tau[6][GATHER3_SLOTS], strain[6][GATHER3_SLOTS];
    int at[GATHER3]; /* the packed entry of slot 1 + m; the vector-wide listing writes 3 past n, below GATHER3 */
} gathered3;

static void gathered3_init(gathered3 *gb)
{
    sph_packed *v = &gb->view;
    *v = (sph_packed){0};
    v->x = gb->x, v->y = gb->y, v->z = gb->z, v->vx = gb->vx, v->vy = gb->vy, v->vz = gb->vz;
    v->rho = gb->rho, v->pr = gb->pr, v->fluid = gb->fluid;
    /* every gathered entry is fluid; the padding's r2 is out of reach whatever its flag */
    for (int q = 0; q < GATHER3_SLOTS; q++) gb->fluid[q] = 1.0;
    v->ax = gb->ax, v->ay = gb->ay, v->az = gb->az, v->dr = gb->dr, v->dd = gb->dd;
    v->tau_xx = gb->tau[0], v->tau_xy = gb->tau[1], v->tau_yy = gb->tau[2];
    v->tau_xz = gb->tau[3], v->tau_yz = gb->tau[4], v->tau_zz = gb->tau[5];
    for (int c = 0; c < 6; c++)
        for (int q = 0; q < GATHER3_SLOTS; q++) gb->tau[c][q] = 0.0; /* the padding's, finite */
}

/* The packed copy's six SPS columns, in sph_sps_tau's order (xx, xy, yy, xz, yz, zz); the strain
 * pass sums into them (strain_pairs_half's g_xx, g_xy + g_yx, g_yy, ..., the same order) before
 * they hold the stress. */
static inline void packed_tau_columns(const sph_packed *pk, double *col[6])
{
    col[0] = pk->tau_xx, col[1] = pk->tau_xy, col[2] = pk->tau_yy;
    col[3] = pk->tau_xz, col[4] = pk->tau_yz, col[5] = pk->tau_zz;
}

/* slot q <- packed entry e; with_tau (a constant): SPS's stress too */
static inline void gathered3_take(gathered3 *gb, int q, const sph_packed *pk, int e, int with_tau)
{
    gb->x[q] = pk->x[e], gb->y[q] = pk->y[e], gb->z[q] = pk->z[e];
    gb->vx[q] = pk->vx[e], gb->vy[q] = pk->vy[e], gb->vz[q] = pk->vz[e];
    gb->rho[q] = pk->rho[e], gb->pr[q] = pk->pr[e];
    if (with_tau) {
        gb->tau[0][q] = pk->tau_xx[e], gb->tau[1][q] = pk->tau_xy[e], gb->tau[2][q] = pk->tau_yy[e];
        gb->tau[3][q] = pk->tau_xz[e], gb->tau[4][q] = pk->tau_yz[e], gb->tau[5][q] = pk->tau_zz[e];
    }
}

/* The listed neighbours' copy and the adding back of their shares, a vector (4 entries) at a time
 * where AVX is there: each entry's state lies side by side in rec8 and its sums in acc4 (internal.h),
 * so a 4 x 4 transpose turns 4 entries into 4 slots of the copy's columns and 4 slots' shares into 4
 * entries' sums. The same values land in the same places as the scalar forms below: the same bits. */
#if defined(__AVX__)
/* rows a[0..3] of 4 doubles to their columns: c[k] = (a[0][k], a[1][k], a[2][k], a[3][k]) */
static inline void transpose4(const __m256d a[4], __m256d c[4])
{
    const __m256d t0 = _mm256_unpacklo_pd(a[0], a[1]), t1 = _mm256_unpackhi_pd(a[0], a[1]);
    const __m256d t2 = _mm256_unpacklo_pd(a[2], a[3]), t3 = _mm256_unpackhi_pd(a[2], a[3]);
    c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
    c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
    c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
    c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/* slots 1 + m .. 4 + m <- the listed entries at[m .. m + 3] (gathered3_take without SPS's stress) */
static inline void gathered3_take4(gathered3 *gb, int m, const sph_packed *pk)
{
    double *const cols[2][4] = {{gb->x, gb->y, gb->z, gb->vx}, {gb->vy, gb->vz, gb->rho, gb->pr}};
    for (int half = 0; half < 2; half++) {
        __m256d a[4], c[4];
        for (int l = 0; l < 4; l++) a[l] = _mm256_load_pd(pk->rec8 + 8 * (size_t)gb->at[m + l] + 4 * half);
        transpose4(a, c);
        for (int k = 0; k < 4; k++) _mm256_storeu_pd(cols[half][k] + 1 + m, c[k]);
    }
}

/* acc4_add of slots 1 + m .. 4 + m to the entries at[m .. m + 3] (distinct: each is listed once) */
static inline void acc4_add4(const sph_packed *pk, const gathered3 *gb, int m)
{
    const int q = 1 + m;
    const __m256d a[4] = {_mm256_loadu_pd(gb->ax + q), _mm256_loadu_pd(gb->ay + q), _mm256_loadu_pd(gb->az + q),
                          _mm256_loadu_pd(gb->dr + q)};
    __m256d c[4];
    transpose4(a, c);
    for (int l = 0; l < 4; l++) {
        const int e = gb->at[m + l];
        double *s = pk->acc4 + 4 * (size_t)e;
        _mm256_store_pd(s, _mm256_add_pd(_mm256_load_pd(s), c[l]));
        pk->dd[e] += gb->dd[q + l];
    }
}
#endif

/* entry e's sums += slot q's share */
static inline void acc4_add(const sph_packed *pk, const gathered3 *gb, int e, int q)
{
    double *s = pk->acc4 + 4 * (size_t)e;
    s[0] += gb->ax[q], s[1] += gb->ay[q], s[2] += gb->az[q], s[3] += gb->dr[q];
    pk->dd[e] += gb->dd[q];
}

/* the lanes a 4-bit mask keeps, in order */
static const signed char kept4[16][SPH_VEC] = {
    {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {2, 0, 0, 0}, {0, 2, 0, 0}, {1, 2, 0, 0}, {0, 1, 2, 0},
    {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0}, {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};

/* an entry the kernel takes (fluid_lanes.h's `in`): inside the support, not the particle itself, fluid */
static inline long long listed3(double xi, double yi, double zi, const sph_packed *pk, int kk, double h2x4)
{
    const double dx = xi - pk->x[kk], dy = yi - pk->y[kk], dz = zi - pk->z[kk];
    const double r2 = dx * dx + dy * dy + dz * dz;
    return (r2 < h2x4) & (r2 > 0.0) & (pk->fluid[kk] != 0.0);
}

/* The passes the listed pairs serve: the rates (fluid_pairs_half) and SPS's strain (strain_pairs_half). */
enum { PASS_RATES, PASS_STRAIN };

/* The pass of entry ps, on the entries of its runs inside its support, listed and copied; each
 * neighbour's share added to its packed entry: the rates' to ax .. dd, the strain's to the SPS
 * columns (packed_tau_columns). `pass` and the rest but the data are constants at each call site. */
static SPH_ALWAYS_INLINE void pairs_gathered3(gathered3 *gb, const sph_pair_consts *k, const sph_packed *pk, int ps,
                                              const int *rb, const int *re, int nrun, int pass, int model, int kern,
                                              int forms, int diffuse, double diff, const double hgv[3], double mass,
                                              double *nu_out, long *pairs_out)
{
    const double xi = pk->x[ps], yi = pk->y[ps], zi = pk->z[ps], h2x4 = k->h2x4;
    const int with_tau = pass == PASS_RATES && model == SPH_VISCOSITY_LAMINAR_SPS;
    double *sums[6] = {NULL}, *out[6] = {NULL}; /* the strain pass's: slots' sums, packed columns */
    if (pass == PASS_STRAIN) {
        packed_tau_columns(pk, out);
        for (int c = 0; c < 6; c++) sums[c] = gb->strain[c];
    }
    const strain_columns cols = {sums[0], sums[1], sums[2], sums[3], sums[4], sums[5]}; /* sph_sps_tau's order */
    gathered3_take(gb, 0, pk, ps, with_tau);
    /* slot 0 sums the particle's own share over its lists (the kernel adds each list's to it) */
    if (pass == PASS_RATES)
        gb->ax[0] = gb->ay[0] = gb->az[0] = gb->dr[0] = gb->dd[0] = 0.0;
    else
        for (int c = 0; c < 6; c++) sums[c][0] = 0.0;
    int run = 0, kk = nrun ? rb[0] : 0;
    while (run < nrun) {
        int n = 0;
        while (run < nrun && n < GATHER3) {
            /* n grows by one an entry at most: GATHER3 - n more entries cannot overflow */
            const int lim = re[run] - kk < GATHER3 - n ? re[run] : kk + (GATHER3 - n);
            /* a vector at a time: the mask's row of kept4 lists the entries kept, every lane written,
             * n moved by their count */
            for (; kk + SPH_VEC <= lim; kk += SPH_VEC) {
                long long in[SPH_VEC]; /* as wide as a double: one vector of compares */
#pragma omp simd
                for (int l = 0; l < SPH_VEC; l++) in[l] = listed3(xi, yi, zi, pk, kk + l, h2x4);
                const int bits = (int)(in[0] | in[1] << 1 | in[2] << 2 | in[3] << 3);
                for (int l = 0; l < SPH_VEC; l++) gb->at[n + l] = kk + kept4[bits][l];
                n += (int)(in[0] + in[1] + in[2] + in[3]); /* not from the table: n's chain stays one add */
            }
            for (; kk < lim; kk++) {
                gb->at[n] = kk;
                n += (int)listed3(xi, yi, zi, pk, kk, h2x4);
            }
            if (kk >= re[run] && ++run < nrun) kk = rb[run];
        }
        if (n == 0) continue;
        int m = 0;
#if defined(__AVX__)
        if (!with_tau)
            for (; m + 4 <= n; m += 4) gathered3_take4(gb, m, pk);
#endif
        for (; m < n; m++) gathered3_take(gb, 1 + m, pk, gb->at[m], with_tau);
        for (int q = 1 + n; q < 1 + (n + SPH_VEC - 1) / SPH_VEC * SPH_VEC; q++) { /* far away, as sph_pack's padding */
            gb->x[q] = gb->y[q] = gb->z[q] = 1e300;
            gb->vx[q] = gb->vy[q] = gb->vz[q] = gb->pr[q] = 0.0;
            gb->rho[q] = 1.0;
        }
        const int b0 = 1, e0 = 1 + n;
        if (pass == PASS_RATES) {
            fluid_pairs_half(k, &gb->view, 0, &b0, &e0, 1, model, kern, forms, diffuse, 1, 1, diff, hgv[0], hgv[1],
                             hgv[2], mass, nu_out, pairs_out);
            m = 0;
#if defined(__AVX__)
            for (; m + 4 <= n; m += 4) acc4_add4(pk, gb, m);
#endif
            for (; m < n; m++) acc4_add(pk, gb, gb->at[m], 1 + m);
        } else {
            strain_pairs_half(k, &gb->view, 0, &b0, &e0, 1, kern, 1, 1, mass, cols);
            for (m = 0; m < n; m++)
                for (int c = 0; c < 6; c++) out[c][gb->at[m]] += sums[c][1 + m];
        }
    }
    if (pass == PASS_RATES) {
        acc4_add(pk, gb, ps, 0);
    } else {
        for (int c = 0; c < 6; c++) out[c][ps] += sums[c][0];
    }
}

#define FLUID_LOOP(MODEL, KERN, FORMS, DIFFUSE)                                                                   \
    ROW_LOOP3(pairs_gathered3(&gb, &k, pk, ps, rb, re, nrun, PASS_RATES, MODEL, KERN, FORMS, DIFFUSE, diff, hgv,   \
                              mass, &visc_max, &pairs),                                                          \
              sph_rates_from_packed(w))

/* SPS: each fluid entry's stress (pair.h, sph_sps_tau) from the strain pass's sums in the packed SPS
 * columns, for this thread's share of rows: / rho into w->tau, / rho^2 into the columns for the rates
 * to read. Returns the larger of nut_max and the rows' largest nu_t. */
static double sps_rows3(sph_world *w, double nut_max)
{
    const sph_grid *g = &w->grid;
    const sph_packed *pk = &w->packed;
    const int nf = w->n_fluid, ncx = g->ncell[0], pad = SPH_ROW_PAD, *idx = g->index;
    const double cs2 = (w->sps_cs * w->d0) * (w->sps_cs * w->d0), ci = w->sps_ci * w->d0 * w->d0;
    double *col[6];
    packed_tau_columns(pk, col);
    int r0, r1;
    thread_range(pk->rows, &r0, &r1);
    for (int r = r0; r < r1; r++) {
        const int kb = g->cell_start[r * ncx], ke = g->cell_start[(r + 1) * ncx], off = r * pad;
        for (int kk = kb; kk < ke; kk++) {
            const int j = idx[kk], q = kk + off;
            if (j >= nf) continue; /* a wall entry keeps its zeros */
            double gs[6], tau[6]; /* the strain pass's sums, in sph_sps_tau's order */
            for (int c = 0; c < 6; c++) gs[c] = col[c][q];
            const double nut = sph_sps_tau(cs2, ci, gs, tau);
            if (nut > nut_max) nut_max = nut;
            const double ri = 1.0 / pk->rho[q]; /* tau is stored / rho; the pair term wants / rho^2 */
            for (int c = 0; c < 6; c++) {
                w->tau[c][j] = tau[c];
                col[c][q] = tau[c] * ri;
            }
        }
    }
    return nut_max;
}

/* SPS on the fast path (fluid.c's sps_stress_packed, in 3D): the velocity gradients by the strain
 * pass into the packed SPS columns, then each fluid entry's stress (pair.h, sph_sps_tau) into
 * them, / rho^2, for the rates to read, and / rho into w->tau. Returns the largest nu_t. */
static double sps_stress_packed3(sph_world *w, const sph_pair_consts *kp)
{
    const sph_pair_consts k = *kp;
    const sph_grid *g = &w->grid;
    const sph_packed *pk = &w->packed;
    const int ncx = g->ncell[0], ncy = g->ncell[1], pad = SPH_ROW_PAD;
    const half3_geometry geo = half3_geometry_of(g, 2.0 * w->h);
    const double mass = w->mass[0], diff = 0.0, hgv[3] = {0.0, 0.0, 0.0};
    /* the SPS columns start at zero (sph_pack); ROW_LOOP3's max reduction carries the largest nu_t out of
     * the stress pass, and no pairs */
    double visc_max = 0.0;
    long pairs = 0;
    if (w->kernel == SPH_KERNEL_WENDLAND) {
        ROW_LOOP3(pairs_gathered3(&gb, &k, pk, ps, rb, re, nrun, PASS_STRAIN, SPH_VISCOSITY_LAMINAR_SPS,
                                  SPH_KERNEL_WENDLAND, 0, 0, diff, hgv, mass, &visc_max, &pairs),
                  visc_max = sps_rows3(w, visc_max))
    } else {
        ROW_LOOP3(pairs_gathered3(&gb, &k, pk, ps, rb, re, nrun, PASS_STRAIN, SPH_VISCOSITY_LAMINAR_SPS,
                                  SPH_KERNEL_CUBIC, 0, 0, diff, hgv, mass, &visc_max, &pairs),
                  visc_max = sps_rows3(w, visc_max))
    }
    (void)pairs;
    return visc_max;
}

/* The fast path: each pair once, on the packed copy (sph_pack). */
static void fluid_rates_packed3(sph_world *w)
{
    const sph_grid *g = &w->grid;
    const sph_packed *pk = &w->packed;
    const sph_pair_consts k = sph_pair_setup(w);
    const double vol0 = w->d0 * w->d0 * w->d0;
    const double diff = w->diffusion * w->c * w->h * vol0; /* 0.4 c h V0 of Eq. 16 */
    const double hg = w->diffusion_hydrostatic ? w->rho0 / (w->c * w->c) : 0.0;
    const double hgv[3] = {hg * w->gravity[0], hg * w->gravity[1], hg * w->gravity[2]};
    const double mass = w->mass[0]; /* every fluid particle has rho0 d0^3 */
    const int ncx = g->ncell[0], ncy = g->ncell[1], pad = SPH_ROW_PAD;
    const half3_geometry geo = half3_geometry_of(g, 2.0 * w->h);
    const int forms = w->momentum_form != SPH_MOMENTUM_RHO2 || w->continuity_form != SPH_CONTINUITY_MASS || w->tensile;
    /* the accumulators acc4 and dd start at zero (sph_pack) */
    /* the eddy viscosity of SPS bounds dt too */
    double visc_max = w->viscosity == SPH_VISCOSITY_LAMINAR_SPS ? sps_stress_packed3(w, &k) : 0.0;
    long pairs = 0;
    if (forms)
        FLUID_LOOPS(1, diff)
    else
        FLUID_LOOPS(0, diff)
    /* FLUID_LOOP put the sums back in particle order (sph_rates_from_packed) */
    w->rates.visc_max = visc_max;
    w->fluid_pairs = (double)pairs;
}

void sph_fluid_rates3(sph_world *w)
{
    /* SPS with periodic images is not on the fast path (an image's strain sums there are partial), as in 2D */
    const int sps_images = w->viscosity == SPH_VISCOSITY_LAMINAR_SPS && w->n_images > 0;
    if (w->reference_loops || w->n_fluid == 0 || sps_images)
        fluid_rates_reference3(w);
    else
        fluid_rates_packed3(w);
}

/* The Shepard filter of fluid.c, in 3D. */
void sph_shepard_filter3(sph_world *w)
{
    const int nf = w->n_fluid;
    const sph_grid *g = &w->grid;
    const double h = w->h, two_h = 2.0 * h;
    const sph_pair_consts k = sph_pair_setup(w);
    const double *const *pos = (const double *const *)w->pos, *rho = w->rho, *m = w->mass;
    double *out = w->scratch;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        const double pi3[3] = {pos[0][i], pos[1][i], pos[2][i]};
        double num = 0.0, den = 0.0;
        const cell_block3 b = block_of3(g, i);
        SPH_FOR_SUPPORT3(g, b, pi3, two_h, kk) {
            const int j = g->index[kk];
            if (j >= nf) continue;
            const double dx = pi3[0] - pos[0][j], dy = pi3[1] - pos[1][j], dz = pi3[2] - pos[2][j];
            const double r2 = dx * dx + dy * dy + dz * dz;
            if (r2 >= k.h2x4) continue;
            const double W = sph_pair_W(&k, sqrt(r2) / h);
            num += m[j] * W;
            den += m[j] / rho[j] * W;
        }
        out[i] = num / den; /* den > 0: the particle itself contributes */
    }
    for (int i = 0; i < nf; i++) w->rho[i] = out[i];
}

/* XSPH of fluid.c (Monaghan 1989, Eq. 2.4), in 3D. */
void sph_xsph_fluid3(sph_world *w)
{
    const int nf = w->n_fluid;
    const sph_grid *g = &w->grid;
    const sph_kernel kern = w->kernel;
    const double h = w->h, two_h = 2.0 * h, h2x4 = 4.0 * h * h, scale = w->xsph * sph_kernel_norm(kern, 3, h);
    const double *const *pos = (const double *const *)w->pos, *const *vel = (const double *const *)w->vel;
    const double *rho = w->rho, *m = w->mass;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        const double pi3[3] = {pos[0][i], pos[1][i], pos[2][i]};
        double s[3] = {0.0, 0.0, 0.0};
        const cell_block3 b = block_of3(g, i);
        SPH_FOR_SUPPORT3(g, b, pi3, two_h, kk) {
            const int j = g->index[kk];
            if (j >= nf) continue;
            const double dx = pi3[0] - pos[0][j], dy = pi3[1] - pos[1][j], dz = pi3[2] - pos[2][j];
            const double r2 = dx * dx + dy * dy + dz * dz;
            if (r2 >= h2x4) continue;
            const double f = 2.0 * m[j] / (rho[i] + rho[j]) * sph_kernel_f(kern, sqrt(r2) / h);
            for (int d = 0; d < 3; d++) s[d] += f * (vel[d][j] - vel[d][i]);
        }
        for (int d = 0; d < 3; d++) w->rates.xsph[d][i] = scale * s[d];
    }
}
