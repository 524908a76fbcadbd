/* Particle-particle rates of the weakly compressible fluid:
 * momentum (Eq. 8) with the eddy viscosity (Eq. 10) or another viscosity,
 * continuity (Eq. 9) and the Molteni & Colagrossi density flux (Eq. 16).
 * Pressures follow Eq. 7. Also the SPS stress and the Shepard filter.
 *
 * No atomics: the reference loops gather each particle's sums over its
 * neighbours; the fast loop takes each pair once and adds to both particles,
 * its rows in colours that never write the same entries at once. Either way
 * every sum runs in an order fixed by the cell list, so the result is bitwise
 * the same for any number of threads. */
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fluid_lanes.h"

/* Each fluid particle's SPS stress / rho (pair.h, sph_sps_tau) from its velocity gradient
 * grad v_i = sum_j (m_j / rho_j) (v_j - v_i) (x) grad_i W_ij; returns the largest nu_t. */
static double sps_stress(sph_world *w)
{
    double nut_max = 0.0;
    const int nf = w->n_fluid;
    const sph_grid *g = &w->grid;
    const sph_pair_consts k = sph_pair_setup(w);
    const double *x = w->pos[0], *y = w->pos[1], *vx = w->vel[0], *vy = w->vel[1], *rho = w->rho, *m = w->mass;
    const double cs2 = (w->sps_cs * w->d0) * (w->sps_cs * w->d0), ci = w->sps_ci * w->d0 * w->d0;
    const int *src = w->source; /* a periodic image stands for its source (periodic.c) */
    double *txx = w->tau[0], *txy = w->tau[1], *tyy = w->tau[2];
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : nut_max)
    for (int i = 0; i < nf; i++) {
        const cell_block b = block_of(g, i);
        double gxx = 0.0, gxy = 0.0, gyx = 0.0, gyy = 0.0; /* g_ab = d v_a / d x_b */
        for (int yy = b.y0; yy <= b.y1; yy++) {
            const int kb = g->cell_start[yy * b.ncx + b.x0], ke = g->cell_start[yy * b.ncx + b.x1 + 1];
            for (int kk = kb; kk < ke; kk++) {
                const int j = g->index[kk];
                if (j == i || src[j] >= nf) continue;
                const double dx = x[i] - x[j], dy = y[i] - y[j], r2 = dx * dx + dy * dy;
                if (r2 >= k.h2x4) continue;
                const double vF = m[j] / rho[j] * sph_pair_F(&k, r2);
                const double ux = vx[j] - vx[i], uy = vy[j] - vy[i];
                gxx += vF * ux * dx;
                gxy += vF * ux * dy;
                gyx += vF * uy * dx;
                gyy += vF * uy * dy;
            }
        }
        const double gs[6] = {gxx, gxy + gyx, gyy, 0.0, 0.0, 0.0};
        double tau[6];
        const double nut = sph_sps_tau(cs2, ci, gs, tau); /* pair.h */
        txx[i] = tau[0];
        txy[i] = tau[1];
        tyy[i] = tau[2];
        if (nut > nut_max) nut_max = nut;
    }
    return nut_max;
}

/* sph_viscosity's names and docs, in its order */
static const char *const viscosity_names[] = {"eddy", "artificial", "laminar", "laminar-sps"};
static const char *const viscosity_docs[] = {
    "the paper's eddy viscosity nu = a h^2 |v_ij| / |r_ij| (Eqs. 8, 10; eddy_a)",
    "Monaghan (1992) artificial viscosity (artificial_alpha)",
    "laminar viscosity of Lo & Shao (2002) (laminar_nu)",
    "laminar + sub-particle-scale turbulence of Dalrymple & Rogers (2006) (laminar_nu, sps_smagorinsky, sps_blin)"};

const char *sph_viscosity_name(int v)
{
    return SPH_NAME_IN(viscosity_names, v);
}

const char *sph_viscosity_doc(int v) { return sph_viscosity_name(v) ? viscosity_docs[v] : NULL; }

/* sph_eos's names and docs, in its order */
static const char *const eos_names[] = {"linear", "tait"};
static const char *const eos_docs[] = {
    "P = c^2 (rho - rho0), the paper's Eq. 7",
    "Tait: P = B ((rho/rho0)^tait_gamma - 1), B = c^2 rho0 / tait_gamma (Monaghan 1994; SPHysics, DualSPHysics)"};

const char *sph_eos_name(int e)
{
    return SPH_NAME_IN(eos_names, e);
}

const char *sph_eos_doc(int e) { return sph_eos_name(e) ? eos_docs[e] : NULL; }

/* sph_momentum_form's and sph_continuity_form's names and docs, in their order */
static const char *const momentum_names[] = {"rho2", "rho-product"};
static const char *const momentum_docs[] = {
    "pressure term P_i/rho_i^2 + P_j/rho_j^2 (the paper's Eq. 8; SPHysics)",
    "pressure term (P_i + P_j)/(rho_i rho_j) (DualSPHysics, JSphCpu::InteractionForcesFluid)"};
static const char *const continuity_names[] = {"mass", "density-ratio"};
static const char *const continuity_docs[] = {
    "drho_i/dt = sum_j m_j v_ij . grad W (the paper's Eq. 9; SPHysics)",
    "drho_i/dt = rho_i sum_j (m_j / rho_j) v_ij . grad W (DualSPHysics, JSphCpu::InteractionForcesFluid)"};

const char *sph_momentum_form_name(int f) { return SPH_NAME_IN(momentum_names, f); }
const char *sph_momentum_form_doc(int f) { return sph_momentum_form_name(f) ? momentum_docs[f] : NULL; }
const char *sph_continuity_form_name(int f) { return SPH_NAME_IN(continuity_names, f); }
const char *sph_continuity_form_doc(int f) { return sph_continuity_form_name(f) ? continuity_docs[f] : NULL; }

/* The reference loop: every viscosity, SPS included, and every momentum and
 * continuity form and the tensile correction, through the shared pair terms
 * of pair.h. The half-block loop below is the fast path for all of them
 * (SPS with periodic images aside), and must agree with this one to rounding
 * (tested). */
static void fluid_rates_reference(sph_world *w)
{
    const int nf = w->n_fluid;
    const sph_grid *g = &w->grid;
    const sph_pair_consts k = sph_pair_setup(w);
    const double vol0 = w->d0 * w->d0;                  /* V0 of Eq. 16 (2D: d0^2, docs/method.md) */
    const double diff = w->diffusion * w->c * w->h * vol0; /* 0.4 c h V0 of Eq. 16 */
    /* optional: diffuse only the departure from the hydrostatic density
     * (Fourtakas et al. 2019), rho^H_i - rho^H_j = rho0 g.r_ij / c^2 */
    const double hg = w->diffusion_hydrostatic ? w->rho0 / (w->c * w->c) : 0.0;
    const double hgx = hg * w->gravity[0], hgy = hg * w->gravity[1];
    const int sps = w->viscosity == SPH_VISCOSITY_LAMINAR_SPS;
    double visc_max = sps ? sps_stress(w) : 0.0; /* the eddy viscosity of SPS bounds dt too */
    const double *x = w->pos[0], *y = w->pos[1], *vx = w->vel[0], *vy = w->vel[1];
    const double *rho = w->rho, *p = w->p, *m = w->mass;
    const double *txx = w->tau[0], *txy = w->tau[1], *tyy = w->tau[2];
    const int *src = w->source; /* a periodic image stands for its source (periodic.c) */
    double *ax = w->rates.acc[0], *ay = w->rates.acc[1], *dr = w->rates.drho, *dd = w->rates.diff_diag;
    long pairs = 0;

#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : visc_max) reduction(+ : pairs)
    for (int i = 0; i < nf; i++) {
        const double xi = x[i], yi = y[i], vxi = vx[i], vyi = vy[i], rhoi = rho[i];
        const double pri = p[i] / (rhoi * rhoi);
        double sax = 0.0, say = 0.0, sdr = 0.0, sdd = 0.0, numax = 0.0;
        const cell_block b = block_of(g, i);
        for (int yy = b.y0; yy <= b.y1; yy++) {
            const int kb = g->cell_start[yy * b.ncx + b.x0], ke = g->cell_start[yy * b.ncx + b.x1 + 1];
            for (int kk = kb; kk < ke; kk++) {
                const int j = g->index[kk];
                if (j == i || src[j] >= nf) continue;
                const double dx = xi - x[j], dy = yi - y[j];
                const double r2 = dx * dx + dy * dy;
                if (r2 >= k.h2x4 || r2 == 0.0) continue;
                pairs++;
                const double F = sph_pair_F(&k, r2);
                const double mj = m[j], rhoj = rho[j];
                const double vdx = vxi - vx[j], vdy = vyi - vy[j];
                const double nu = sph_pair_momentum(&k, F, dx, dy, r2, vdx, vdy, rhoi, rhoj, pri,
                                                    p[j] / (rhoj * rhoj), mj, &sax, &say);
                if (nu > numax) numax = nu;
                if (sps) {
                    /* sum m_j (tau_i / rho_i^2 + tau_j / rho_j^2) . grad W, tau stored as stress / rho */
                    const double ri = 1.0 / rhoi, rj = 1.0 / rhoj, mF = mj * F;
                    const int sj = src[j];
                    const double sxx = txx[i] * ri + txx[sj] * rj, sxy = txy[i] * ri + txy[sj] * rj,
                                 syy = tyy[i] * ri + tyy[sj] * rj;
                    sax += mF * (sxx * dx + sxy * dy);
                    say += mF * (sxy * dx + syy * dy);
                }
                /* Eq. 9 plus the density flux of Eq. 16 */
                sdr += sph_pair_continuity(&k, mj * F * (vdx * dx + vdy * dy), rhoi, rhoj) +
                       diff * (rhoi - rhoj - hgx * dx - hgy * dy) * F;
                sdd += diff * F;
            }
        }
        ax[i] = sax;
        ay[i] = say;
        dr[i] = sdr;
        dd[i] = sdd;
        if (numax > visc_max) visc_max = numax;
    }
    w->rates.visc_max = visc_max;
    w->fluid_pairs = (double)pairs;
}

void sph_shepard_filter(sph_world *w)
{
    if (w->dim == 3) {
        sph_shepard_filter3(w);
        return;
    }
    const int nf = w->n_fluid;
    const sph_grid *g = &w->grid;
    const double h = w->h, h2x4 = 4.0 * h * h;
    const sph_pair_consts k = sph_pair_setup(w);
    const double *x = w->pos[0], *y = w->pos[1], *rho = w->rho, *m = w->mass;
    const int *src = w->source;
    double *out = w->scratch;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        double num = 0.0, den = 0.0;
        const cell_block b = block_of(g, i);
        for (int yy = b.y0; yy <= b.y1; yy++) {
            const int kb = g->cell_start[yy * b.ncx + b.x0], ke = g->cell_start[yy * b.ncx + b.x1 + 1];
            for (int kk = kb; kk < ke; kk++) {
                const int j = g->index[kk];
                if (src[j] >= nf) continue;
                const double dx = x[i] - x[j], dy = y[i] - y[j], r2 = dx * dx + dy * dy;
                if (r2 >= h2x4) continue;
                const double W = sph_pair_W(&k, sqrt(r2) / h);
                num += m[j] * W;
                den += m[j] / rho[j] * W;
            }
        }
        out[i] = num / den; /* den > 0: the particle itself contributes */
    }
    for (int i = 0; i < nf; i++) w->rho[i] = out[i];
}

/* XSPH, Monaghan (1989) Eq. 2.4, as SPHysics 2D (ac_2D.f, celij_2D.f):
 * dx_i/dt = v_i + eps sum_j m_j / rho_ij (v_j - v_i) W_ij, rho_ij the pair's
 * mean density, over the fluid neighbours j. */
void sph_xsph_fluid(sph_world *w)
{
    if (w->dim == 3) {
        sph_xsph_fluid3(w);
        return;
    }
    const int nf = w->n_fluid;
    const sph_grid *g = &w->grid;
    const sph_kernel kern = w->kernel;
    const double h = w->h, h2x4 = 4.0 * h * h, scale = w->xsph * sph_kernel_norm(kern, 2, h);
    const double *x = w->pos[0], *y = w->pos[1], *vx = w->vel[0], *vy = w->vel[1], *rho = w->rho, *m = w->mass;
    const int *src = w->source;
    double *cx = w->rates.xsph[0], *cy = w->rates.xsph[1];
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        double sx = 0.0, sy = 0.0;
        const cell_block b = block_of(g, i);
        for (int yy = b.y0; yy <= b.y1; yy++) {
            const int kb = g->cell_start[yy * b.ncx + b.x0], ke = g->cell_start[yy * b.ncx + b.x1 + 1];
            for (int kk = kb; kk < ke; kk++) {
                const int j = g->index[kk];
                if (src[j] >= nf) continue;
                const double dx = x[i] - x[j], dy = y[i] - y[j], r2 = dx * dx + dy * dy;
                if (r2 >= h2x4) continue;
                const double f = 2.0 * m[j] / (rho[i] + rho[j]) * sph_kernel_f(kern, sqrt(r2) / h);
                sx += f * (vx[j] - vx[i]);
                sy += f * (vy[j] - vy[i]);
            }
        }
        cx[i] = scale * sx;
        cy[i] = scale * sy;
    }
}

void sph_packed_free(sph_packed *pk)
{
    double **a[] = {&pk->x, &pk->y, &pk->vx, &pk->vy, &pk->rho, &pk->pr, &pk->fluid, &pk->ax, &pk->ay, &pk->dr,
                    &pk->dd, &pk->tau_xx, &pk->tau_xy, &pk->tau_yy, &pk->tau_xz, &pk->tau_yz, &pk->tau_zz,
                    &pk->z, &pk->vz, &pk->az, &pk->acc4, &pk->rec8};
    for (size_t k = 0; k < sizeof a / sizeof a[0]; k++) free(*a[k]);
    free(pk->row_fluid);
    memset(pk, 0, sizeof *pk);
}

/* a far-away entry: never inside anyone's support, and no fluid */
static void pack_padding(sph_packed *pk, int k)
{
    pk->x[k] = pk->y[k] = 1e300;
    pk->vx[k] = pk->vy[k] = pk->pr[k] = pk->fluid[k] = 0.0;
    pk->rho[k] = 1.0;
    if (pk->z) {
        pk->z[k] = 1e300;
        pk->vz[k] = 0.0;
    }
    if (pk->rec8) {
        double *r8 = pk->rec8 + 8 * (size_t)k;
        r8[0] = r8[1] = r8[2] = 1e300;
        r8[3] = r8[4] = r8[5] = r8[7] = 0.0;
        r8[6] = 1.0;
    }
}

/* n doubles, 32-byte aligned: an entry of acc4 is one AVX vector, of rec8 two */
static double *packed_column(size_t n)
{
    return aligned_alloc(32, (n * sizeof(double) + 31) / 32 * 32);
}

sph_status sph_pack(sph_world *w)
{
    sph_packed *pk = &w->packed;
    const sph_grid *g = &w->grid;
    const int nf = w->n_fluid, ncx = g->ncell[0], rows = g->total_cells / ncx, pad = SPH_ROW_PAD;
    const double need_d = (double)sph_entry_count(w) + (double)rows * pad;
    if (need_d > INT_MAX) return SPH_ERR_NOMEM;
    const int need = (int)need_d;
    if (rows > pk->row_capacity) {
        int *rf = realloc(pk->row_fluid, (size_t)rows * sizeof(int));
        if (!rf) return SPH_ERR_NOMEM;
        pk->row_fluid = rf;
        pk->row_capacity = rows;
    }
    if (need > pk->capacity) {
        int *rf = pk->row_fluid, rc = pk->row_capacity;
        pk->row_fluid = NULL; /* kept across the reallocation of the columns */
        sph_packed_free(pk);
        pk->row_fluid = rf;
        pk->row_capacity = rc;
        /* doubles per entry of each column, 0 where not held: the SPS columns (3 in 2D, 6 in 3D) and the z
         * columns only where needed; 3D keeps its sums in acc4 (ax, ay, az, dr side by side) and a copy of
         * the state in rec8, where 2D has the columns ax, ay, dr */
        const int sps = w->viscosity == SPH_VISCOSITY_LAMINAR_SPS, d3 = w->dim == 3, d2 = !d3;
        const struct {
            double **col;
            int per_entry;
        } a[] = {{&pk->x, 1},  {&pk->y, 1},  {&pk->vx, 1}, {&pk->vy, 1}, {&pk->rho, 1},    {&pk->pr, 1},
                 {&pk->fluid, 1}, {&pk->ax, d2}, {&pk->ay, d2}, {&pk->dr, d2}, {&pk->dd, 1},
                 {&pk->tau_xx, sps}, {&pk->tau_xy, sps}, {&pk->tau_yy, sps},
                 {&pk->tau_xz, sps && d3}, {&pk->tau_yz, sps && d3}, {&pk->tau_zz, sps && d3},
                 {&pk->z, d3}, {&pk->vz, d3}, {&pk->acc4, 4 * d3}, {&pk->rec8, 8 * d3}};
        for (size_t k = 0; k < sizeof a / sizeof a[0]; k++) {
            if (!a[k].per_entry) continue;
            if (!(*a[k].col = packed_column((size_t)need * (size_t)a[k].per_entry))) {
                sph_packed_free(pk);
                return SPH_ERR_NOMEM;
            }
        }
        pk->capacity = need;
    }
    pk->rows = rows;
    const int *idx = g->index, *src = w->source;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int r = 0; r < rows; r++) {
        const int kb = g->cell_start[r * ncx], ke = g->cell_start[(r + 1) * ncx], off = r * pad;
        int fluid = 0;
        for (int k = kb; k < ke; k++) {
            const int j = idx[k], q = k + off, is_fluid = src[j] < nf; /* a periodic image of a fluid particle too */
            fluid += is_fluid;
            const double rho = w->rho[j];
            pk->x[q] = w->pos[0][j];
            pk->y[q] = w->pos[1][j];
            pk->vx[q] = w->vel[0][j];
            pk->vy[q] = w->vel[1][j];
            if (pk->z) {
                pk->z[q] = w->pos[2][j];
                pk->vz[q] = w->vel[2][j];
            }
            pk->rho[q] = rho;
            pk->pr[q] = w->p[j] / (rho * rho);
            pk->fluid[q] = is_fluid ? 1.0 : 0.0;
            if (pk->rec8) { /* fluid3d.c copies a listed neighbour from here, a vector at a time */
                double *r8 = pk->rec8 + 8 * (size_t)q;
                r8[0] = pk->x[q], r8[1] = pk->y[q], r8[2] = pk->z[q], r8[3] = pk->vx[q];
                r8[4] = pk->vy[q], r8[5] = pk->vz[q], r8[6] = rho, r8[7] = pk->pr[q];
            }
        }
        for (int q = ke + off; q < ke + off + pad; q++) pack_padding(pk, q);
        pk->row_fluid[r] = fluid;
        /* the fluid loops' accumulators, zeroed here rather than in a parallel region of their own */
        for (int q = kb + off; q < ke + off + pad; q++) {
            if (pk->ax) pk->ax[q] = pk->ay[q] = pk->dr[q] = 0.0;
            if (pk->acc4)
                for (int c = 0; c < 4; c++) pk->acc4[4 * (size_t)q + c] = 0.0;
            if (pk->tau_zz) /* 3D's SPS strain sums (2D's go to ax, dr, ay) */
                pk->tau_xx[q] = pk->tau_xy[q] = pk->tau_yy[q] = pk->tau_xz[q] = pk->tau_yz[q] = pk->tau_zz[q] = 0.0;
            pk->dd[q] = 0.0;
        }
    }
    return SPH_OK;
}

/* The fluid particles in the rows of one colour: cy = colour + (SPH_ROW_SPLIT + 1) m. */
static long colour_fluid(const sph_packed *pk, int colour)
{
    long n = 0;
    for (int cy = colour; cy < pk->rows; cy += SPH_ROW_SPLIT + 1) n += pk->row_fluid[cy];
    return n;
}

/* The first m at which the fluid particles in the colour's rows before it
 * reach `target` (one past the colour's last row if they never do). */
static int colour_row_at(const sph_packed *pk, int colour, long target)
{
    long before = 0;
    int m = 0;
    for (int cy = colour; cy < pk->rows; cy += SPH_ROW_SPLIT + 1, m++) {
        if (before >= target) return m;
        before += pk->row_fluid[cy];
    }
    return before >= target ? m : m + 1;
}

/* What ROW_LOOP reads of the grid: its shape, and the rows' edges at ylo + (oy + row) * cell_y
 * (the grid's row 0 is the lattice's row oy, internal.h, sph_grid); the margins (a millionth of
 * a cell) cover the rounding of the grid's coordinates. */
typedef struct row_geometry {
    int ncx, ncy, oy;
    double cell_y, ylo, two_h, margin_x, margin_y;
} row_geometry;

static row_geometry row_geometry_of(const sph_world *w)
{
    const sph_grid *g = &w->grid;
    const double cell_x = 1.0 / g->inv_cell[0], cell_y = 1.0 / g->inv_cell[1];
    const row_geometry geo = {g->ncell[0], w->packed.rows, g->org[1], cell_y, g->lo[1], 2.0 * w->h,
                              1e-6 * cell_x, 1e-6 * cell_y};
    return geo;
}

/* Each fluid particle with the later entries of its own row of cells up to
 * SPH_CELL_SPLIT cells to the right, and with the SPH_ROW_SPLIT rows above,
 * each trimmed to the cells under the chord of the support at the row's
 * lowest edge (half-width sqrt(4h^2 - dy^2), dy from the particle to that
 * edge, less a margin for rounding): each pair of particles once, every run
 * contiguous in the packed arrays. A row's pairs write its own row and the
 * SPH_ROW_SPLIT above, so the rows go in SPH_ROW_SPLIT + 1 colours, each
 * colour in parallel without races; every particle then receives its sums in
 * an order fixed by the grid, whatever the number of threads. Each thread
 * takes one block of consecutive rows of a colour, the blocks holding equal
 * numbers of fluid particles (wall particles cost the loop nothing): a
 * thread's rows, and the packed entries they write, lie together (in its
 * core's cache) rather than every other row. TAIL runs in the same parallel
 * region after a barrier (the pairs' sums complete): each thread its share of
 * rows, by thread_range (a region less per evaluation; a fork and join of 2
 * threads costs about as much as one of these O(n) passes on a small world). */
#define ROW_LOOP(PAIRS, TAIL)                                                                                     \
    _Pragma("omp parallel num_threads(w->n_threads) reduction(max : visc_max) reduction(+ : pairs)")              \
    {                                                                                                             \
        const int t = thread_num(), nt = thread_count();                                                          \
        for (int colour = 0; colour <= SPH_ROW_SPLIT; colour++) {                                                 \
            if (colour) {                                                                                         \
                _Pragma("omp barrier")                                                                            \
            }                                                                                                     \
            const long fluid = colour_fluid(pk, colour);                                                          \
            const int m0 = colour_row_at(pk, colour, fluid * t / nt);                                             \
            const int m1 = colour_row_at(pk, colour, fluid * (t + 1) / nt);                                       \
            for (int m = m0; m < m1; m++) {                                                                       \
                const int cy = colour + (SPH_ROW_SPLIT + 1) * m;                                                  \
                if (cy >= geo.ncy) break;                                                                         \
                const int *start = g->cell_start + cy * geo.ncx, off = cy * SPH_ROW_PAD;                          \
                const int rows = cy + SPH_ROW_SPLIT < geo.ncy ? SPH_ROW_SPLIT : geo.ncy - 1 - cy;                 \
                for (int cx = 0; cx < geo.ncx; cx++) {                                                            \
                    const int cb = start[cx], ce = start[cx + 1];                                                 \
                    if (cb == ce) continue;                                                                       \
                    int rb[SPH_ROW_SPLIT + 1], re[SPH_ROW_SPLIT + 1];                                             \
                    re[0] = start[cx + SPH_CELL_SPLIT < geo.ncx ? cx + SPH_CELL_SPLIT + 1 : geo.ncx] + off;       \
                    /* the fluid entries, each cell's first (sph_grid_count_walls orders a cell by kind) */       \
                    for (int s = cb; s < ce; s++) {                                                               \
                        const int ps = s + off; /* its packed entry */                                            \
                        if (pk->fluid[ps] == 0.0) break;                                                          \
                        const double xs = pk->x[ps], ys = pk->y[ps];                                              \
                        int nrun = 1;                                                                             \
                        rb[0] = ps + 1;                                                                           \
                        for (int r = 1; r <= rows; r++) {                                                         \
                            const double dy = geo.ylo + (cy + geo.oy + r) * geo.cell_y - ys - geo.margin_y;       \
                            if (dy >= geo.two_h) break;                                                           \
                            const double half = (dy > 0.0 ? sqrt(k.h2x4 - dy * dy) : geo.two_h) + geo.margin_x;   \
                            const int *row = start + r * geo.ncx, roff = off + r * SPH_ROW_PAD;                   \
                            rb[nrun] = row[sph_grid_coord(g, 0, xs - half)] + roff;                               \
                            re[nrun] = row[sph_grid_coord(g, 0, xs + half) + 1] + roff;                           \
                            nrun++;                                                                               \
                        }                                                                                         \
                        PAIRS;                                                                                    \
                    }                                                                                             \
                }                                                                                                 \
            }                                                                                                     \
        }                                                                                                         \
        _Pragma("omp barrier")                                                                                    \
        TAIL;                                                                                                     \
    }
/* the momentum and continuity pairs of one viscosity and kernel, then the sums back to particle order */
#define FLUID_LOOP(MODEL, KERN, FORMS, DIFFUSE)                                                                   \
    ROW_LOOP(fluid_pairs_half(&k, pk, ps, rb, re, nrun, MODEL, KERN, FORMS, DIFFUSE, 0, 0, diff, hgx, hgy, 0.0, mass, \
                              &visc_max, &pairs),                                                                 \
             sph_rates_from_packed(w))

/* The packed sums of this thread's share of rows into the fluid particles' rates (particle order):
 * 2D's columns ax, ay, dr, 3D's acc4 (ax, ay, az, dr side by side), and dd. */
void sph_rates_from_packed(sph_world *w)
{
    const sph_grid *g = &w->grid;
    const sph_packed *pk = &w->packed;
    const int nf = w->n_fluid, ncx = g->ncell[0], pad = SPH_ROW_PAD, *idx = g->index;
    double *const *acc = w->rates.acc, *dr = w->rates.drho, *dd = w->rates.diff_diag;
    int r0, r1;
    thread_range(pk->rows, &r0, &r1);
    for (int r = r0; r < r1; r++) {
        const int kb = g->cell_start[r * ncx], ke = g->cell_start[(r + 1) * ncx], off = r * pad;
        for (int kk = kb; kk < ke; kk++) {
            const int j = idx[kk], q = kk + off;
            if (j >= nf) continue;
            if (pk->acc4) {
                const double *a = pk->acc4 + 4 * (size_t)q;
                acc[0][j] = a[0];
                acc[1][j] = a[1];
                acc[2][j] = a[2];
                dr[j] = a[3];
            } else {
                acc[0][j] = pk->ax[q];
                acc[1][j] = pk->ay[q];
                dr[j] = pk->dr[q];
            }
            dd[j] = pk->dd[q];
        }
    }
}

/* SPS: each fluid entry's tau (pair.h, sph_sps_tau, as sps_stress) from the strain pass's sums, for this
 * thread's share of rows, into w->tau (/ rho) and the packed columns (/ rho^2); the strain sums' columns
 * zeroed for the momentum pass (dd, which the strain pass leaves alone, is still sph_pack's zero). Returns the larger of nut_max and the rows' largest nu_t. */
static double sps_rows(sph_world *w, double nut_max)
{
    const sph_grid *g = &w->grid;
    const sph_packed *pk = &w->packed;
    const int nf = w->n_fluid, ncx = g->ncell[0], pad = SPH_ROW_PAD, *idx = g->index;
    const double cs2 = (w->sps_cs * w->d0) * (w->sps_cs * w->d0), ci = w->sps_ci * w->d0 * w->d0;
    int r0, r1;
    thread_range(pk->rows, &r0, &r1);
    for (int r = r0; r < r1; r++) {
        const int kb = g->cell_start[r * ncx] + r * pad, ke = g->cell_start[(r + 1) * ncx] + r * pad;
        for (int q = kb; q < ke + pad; q++) {
            double txx = 0.0, txy = 0.0, tyy = 0.0;
            if (q < ke && idx[q - r * pad] < nf) {
                const int j = idx[q - r * pad];
                /* the strain pass's g_xx, g_yy and g_xy + g_yx */
                const double gs[6] = {pk->ax[q], pk->dr[q], pk->ay[q], 0.0, 0.0, 0.0};
                double tau[6];
                const double nut = sph_sps_tau(cs2, ci, gs, tau);
                txx = tau[0], txy = tau[1], tyy = tau[2];
                if (nut > nut_max) nut_max = nut;
                w->tau[0][j] = txx;
                w->tau[1][j] = txy;
                w->tau[2][j] = tyy;
                const double ri = 1.0 / pk->rho[q]; /* tau is stored / rho; the pair term wants / rho^2 */
                txx *= ri;
                txy *= ri;
                tyy *= ri;
            }
            pk->tau_xx[q] = txx;
            pk->tau_xy[q] = txy;
            pk->tau_yy[q] = tyy;
            pk->ax[q] = pk->ay[q] = pk->dr[q] = 0.0; /* the strain sums' columns, ready for the momentum pass */
        }
    }
    return nut_max;
}

/* SPS on the fast path: the velocity gradients by strain_pairs_half, then
 * each fluid entry's tau (pair.h, sph_sps_tau, as sps_stress) into the packed columns,
 * which the momentum pass reads. Returns the largest eddy viscosity nu_t. */
static double sps_stress_packed(sph_world *w, const sph_pair_consts *kp)
{
    const sph_pair_consts k = *kp;
    const double mass = w->mass[0];
    const sph_grid *g = &w->grid;
    const sph_packed *pk = &w->packed;
    const row_geometry geo = row_geometry_of(w);
    double visc_max = 0.0; /* ROW_LOOP's reductions: the stress pass's largest nu_t, and no pairs */
    long pairs = 0;
    const strain_columns sums = {pk->ax, pk->dr, pk->ay, NULL, NULL, NULL}; /* g_xx, g_xy + g_yx, g_yy */
    if (w->kernel == SPH_KERNEL_WENDLAND) {
        ROW_LOOP(strain_pairs_half(&k, pk, ps, rb, re, nrun, SPH_KERNEL_WENDLAND, 0, 0, mass, sums),
                 visc_max = sps_rows(w, visc_max))
    } else {
        ROW_LOOP(strain_pairs_half(&k, pk, ps, rb, re, nrun, SPH_KERNEL_CUBIC, 0, 0, mass, sums),
                 visc_max = sps_rows(w, visc_max))
    }
    (void)pairs;
    return visc_max;
}

void sph_fluid_rates(sph_world *w)
{
    if (w->dim == 3) {
        sph_fluid_rates3(w);
        return;
    }
    /* SPS with periodic images is not on the fast path (the fast loop's strain sums of an image are partial) */
    const int forms = w->momentum_form != SPH_MOMENTUM_RHO2 || w->continuity_form != SPH_CONTINUITY_MASS || w->tensile;
    const int sps_images = w->viscosity == SPH_VISCOSITY_LAMINAR_SPS && w->n_images > 0;
    if (w->reference_loops || w->n_fluid == 0 || sps_images) {
        fluid_rates_reference(w);
        return;
    }
    const sph_pair_consts k = sph_pair_setup(w);
    const double diff = w->diffusion * w->c * w->h * w->d0 * w->d0; /* 0.4 c h V0 of Eq. 16 */
    const double hg = w->diffusion_hydrostatic ? w->rho0 / (w->c * w->c) : 0.0;
    const double hgx = hg * w->gravity[0], hgy = hg * w->gravity[1];
    const double mass = w->mass[0]; /* every fluid particle has rho0 d0^2 */
    const sph_grid *g = &w->grid;
    const sph_packed *pk = &w->packed;
    const row_geometry geo = row_geometry_of(w);
    /* the accumulators ax, ay, dr, dd start at zero (sph_pack) */
    /* the eddy viscosity of SPS bounds dt too */
    double visc_max = w->viscosity == SPH_VISCOSITY_LAMINAR_SPS ? sps_stress_packed(w, &k) : 0.0;
    long pairs = 0;
    if (forms)
        FLUID_LOOPS(1, diff)
    else
        FLUID_LOOPS(0, diff)
    /* FLUID_LOOP put the sums back in particle order (sph_rates_from_packed) */
    w->rates.visc_max = visc_max;
    w->fluid_pairs = (double)pairs;
}
