/* The fluid's particle-particle rates in 3D: the same equations as fluid.c's
 * (momentum Eq. 8 with the chosen viscosity, continuity Eq. 9, the density
 * flux of Eq. 16, and the Shepard filter and XSPH), with z.
 *
 * Each fluid particle gathers over its block of cells (pair.h, cell_block3),
 * each (y, z) row of it trimmed to the cells under the chord of the support
 * at the row's nearest edge: a trimmed cell holds only entries beyond 2h,
 * which the loop would skip anyway, so the sums are those of the whole block,
 * in the cell list's order, bitwise the same for any number of threads.
 * No periodic images in 3D (world.c refuses periodic sides there). */
#include <math.h>

#include "pair.h"

void sph_fluid_rates3(sph_world *w)
{
    const int nf = w->n_fluid;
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
    double visc_max = 0.0;
    long pairs = 0;
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : visc_max) reduction(+ : pairs)
    for (int i = 0; i < nf; i++) {
        const double pi3[3] = {pos[0][i], pos[1][i], pos[2][i]}, vi[3] = {vel[0][i], vel[1][i], vel[2][i]};
        const double rhoi = rho[i], pri = p[i] / (rhoi * rhoi);
        double sa[3] = {0.0, 0.0, 0.0}, sdr = 0.0, sdd = 0.0, numax = 0.0;
        const cell_block3 b = block_of3(g, i);
        SPH_FOR_SUPPORT3(g, b, pi3, two_h, kk) {
            const int j = g->index[kk];
            if (j == i || j >= nf) continue;
            const double dx[3] = {pi3[0] - pos[0][j], pi3[1] - pos[1][j], pi3[2] - pos[2][j]};
            const double r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
            if (r2 >= k.h2x4 || r2 == 0.0) continue;
            pairs++;
            const double F = sph_pair_F(&k, r2);
            const double mj = m[j], rhoj = rho[j];
            const double dv[3] = {vi[0] - vel[0][j], vi[1] - vel[1][j], vi[2] - vel[2][j]};
            const double nu = sph_pair_momentum3(&k, F, dx, r2, dv, rhoi, rhoj, pri, p[j] / (rhoj * rhoj), mj, sa);
            if (nu > numax) numax = nu;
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
