/* The interaction of two SPH particles, shared by the fluid loop and the
 * dynamic boundary particles (which obey the same equations). */
#ifndef SPH_PAIR_H
#define SPH_PAIR_H

#include <math.h>

#include "internal.h"

/* SPS stress of Dalrymple & Rogers (2006), the Smagorinsky closure: with S the strain rate,
 * tau / rho = nu_t (2 S - 2/3 tr(S) I) - 2/3 C_I D^2 |S|^2 I,
 * nu_t = (C_s D)^2 |S|, |S| = sqrt(2 S:S), D = d0; cs2 = (C_s D)^2, ci = C_I D^2.
 * g holds the velocity gradient's g_xx, g_xy + g_yx, g_yy, g_xz + g_zx, g_yz + g_zy
 * and g_zz (g_ab = d v_a / d x_b; 2D passes zeros for z, which leave its sums
 * bitwise as they are); tau receives tau / rho in the same order: xx, xy, yy,
 * xz, yz, zz (2D reads the first three). Returns nu_t. */
static inline double sph_sps_tau(double cs2, double ci, const double g[6], double tau[6])
{
    const double sxx = g[0], syy = g[2], szz = g[5], sxy = 0.5 * g[1], sxz = 0.5 * g[3], syz = 0.5 * g[4];
    const double s2 =
        2.0 * (sxx * sxx + syy * syy + 2.0 * sxy * sxy + szz * szz + 2.0 * sxz * sxz + 2.0 * syz * syz); /* |S|^2 */
    const double nut = cs2 * sqrt(s2), tr = sxx + syy + szz;
    const double iso = -(2.0 / 3.0) * ci * s2;
    tau[0] = nut * (2.0 * sxx - (2.0 / 3.0) * tr) + iso;
    tau[1] = nut * 2.0 * sxy;
    tau[2] = nut * (2.0 * syy - (2.0 / 3.0) * tr) + iso;
    tau[3] = nut * 2.0 * sxz;
    tau[4] = nut * 2.0 * syz;
    tau[5] = nut * (2.0 * szz - (2.0 / 3.0) * tr) + iso;
    return nut;
}

/* The cells around particle i: rows y0..y1, and in each row the contiguous
 * run of the sorted index from cell x0 to x1 (SPH_CELL_SPLIT cells each side,
 * SPH_ROW_SPLIT rows above and below). */
typedef struct cell_block {
    int x0, x1, y0, y1, ncx;
} cell_block;

static inline cell_block block_around(const sph_grid *g, int cx, int cy)
{
    const int ncx = g->ncell[0], ncy = g->ncell[1];
    const int s = SPH_CELL_SPLIT, r = SPH_ROW_SPLIT;
    cell_block b = {cx > s ? cx - s : 0, cx < ncx - 1 - s ? cx + s : ncx - 1, cy > r ? cy - r : 0,
                    cy < ncy - 1 - r ? cy + r : ncy - 1, ncx};
    return b;
}

static inline cell_block block_of(const sph_grid *g, int i)
{
    return block_around(g, g->cell_of[i] % g->ncell[0], g->cell_of[i] / g->ncell[0]);
}

/* The same block around any point (a ghost node, say): its cell, clamped into the grid. */
static inline cell_block block_at(const sph_grid *g, double x, double y)
{
    return block_around(g, sph_grid_coord(g, 0, x), sph_grid_coord(g, 1, y));
}

/* 3D: the cells around particle i, SPH_CELL_SPLIT cells either side along x and SPH_ROW_SPLIT
 * rows either side along y and z. Cell c = (z ncy + y) ncx + x (grid.c, sph_grid_build), so each
 * (y, z) row of the block is the contiguous run of the sorted index from cell x0 to x1:
 * for (z = z0..z1) for (y = y0..y1) the entries cell_start[row + x0] .. cell_start[row + x1 + 1] - 1,
 * row = (z ncy + y) ncx (block3_run). */
typedef struct cell_block3 {
    int x0, x1, y0, y1, z0, z1, ncx, ncy;
} cell_block3;

static inline cell_block3 block_around3(const sph_grid *g, int cx, int cy, int cz)
{
    const int ncx = g->ncell[0], ncy = g->ncell[1], ncz = g->ncell[2];
    const int s = SPH_CELL_SPLIT, r = SPH_ROW_SPLIT;
    cell_block3 b = {cx > s ? cx - s : 0,        cx < ncx - 1 - s ? cx + s : ncx - 1,
                     cy > r ? cy - r : 0,        cy < ncy - 1 - r ? cy + r : ncy - 1,
                     cz > r ? cz - r : 0,        cz < ncz - 1 - r ? cz + r : ncz - 1,
                     ncx,                        ncy};
    return b;
}

static inline cell_block3 block_of3(const sph_grid *g, int i)
{
    const int c = g->cell_of[i], ncx = g->ncell[0], ncy = g->ncell[1];
    return block_around3(g, c % ncx, (c / ncx) % ncy, c / (ncx * ncy));
}

/* the block around any point p (a ghost node, say), its cell clamped into the grid */
static inline cell_block3 block_at3(const sph_grid *g, const double p[3])
{
    return block_around3(g, sph_grid_coord(g, 0, p[0]), sph_grid_coord(g, 1, p[1]), sph_grid_coord(g, 2, p[2]));
}

/* the entries [*kb, *ke) of row (y, z) of block b */
static inline void block3_run(const sph_grid *g, const cell_block3 *b, int y, int z, int *kb, int *ke)
{
    const int row = (z * b->ncy + y) * b->ncx;
    *kb = g->cell_start[row + b->x0];
    *ke = g->cell_start[row + b->x1 + 1];
}

/* 3D: the half chord of the support (radius sqrt(h2x4)) at the nearest edge of the row of cells
 * spanning [y0, y1] x [z0, z1], padded by margin either way; < 0 where the row lies outside it.
 * Each caller computes the row's edges its own way (their rounding decides the runs' bounds). */
static inline double sph_row_half_chord(double y0, double y1, double z0, double z1, const double p[3],
                                        double margin, double h2x4)
{
    /* a > b ? a : b, not fmax: the same for numbers, cheaper in the fluid loop, and a NaN p leaves the row out */
    const double ez = z0 - p[2] > p[2] - z1 ? z0 - p[2] : p[2] - z1, ey = y0 - p[1] > p[1] - y1 ? y0 - p[1] : p[1] - y1;
    const double dz = ez - margin < 0.0 ? 0.0 : ez - margin, dy = ey - margin < 0.0 ? 0.0 : ey - margin;
    const double d2 = dy * dy + dz * dz;
    return d2 < h2x4 ? sqrt(h2x4 - d2) + margin : -1.0;
}

/* 3D: the rows of block b whose cells can hold an entry within 2h of p, each
 * trimmed to the cells under the chord of the support at the row's nearest
 * edge: row r spans the cells [c0[r], c1[r]] (grid cell indices), the rows
 * without an entry left out. Returns their count. */
enum { SPH_MAX_RUNS3 = (2 * SPH_ROW_SPLIT + 1) * (2 * SPH_ROW_SPLIT + 1) };
static inline int sph_support_cells3(const sph_grid *g, const cell_block3 *b, const double p[3], double two_h, int *c0,
                                     int *c1)
{
    const double cy = 1.0 / g->inv_cell[1], cz = 1.0 / g->inv_cell[2], h2x4 = two_h * two_h;
    /* a millionth of a cell covers the rounding of the grid's coordinates */
    const double margin = 1e-6 * fmax(1.0 / g->inv_cell[0], fmax(cy, cz));
    int n = 0;
    for (int z = b->z0; z <= b->z1; z++) {
        const double z_lo = g->lo[2] + (g->org[2] + z) * cz, z_hi = z_lo + cz;
        for (int y = b->y0; y <= b->y1; y++) {
            const double y_lo = g->lo[1] + (g->org[1] + y) * cy, y_hi = y_lo + cy;
            const double half = sph_row_half_chord(y_lo, y_hi, z_lo, z_hi, p, margin, h2x4);
            if (half < 0.0) continue;
            const int row = (z * b->ncy + y) * b->ncx;
            int x0 = sph_grid_coord(g, 0, p[0] - half), x1 = sph_grid_coord(g, 0, p[0] + half);
            x0 = x0 > b->x0 ? x0 : b->x0;
            x1 = x1 < b->x1 ? x1 : b->x1;
            c0[n] = row + x0;
            c1[n] = row + x1;
            if (g->cell_start[c1[n] + 1] > g->cell_start[c0[n]]) n++;
        }
    }
    return n;
}

/* for (kk ...) over the entries of block b's rows within 2h of p (sph_support_cells3), in the
 * cell list's order; declares its own locals, so once in a scope */
#define SPH_FOR_SUPPORT3(g, b, p, two_h, kk)                                                                  \
    int c0_[SPH_MAX_RUNS3], c1_[SPH_MAX_RUNS3];                                                                \
    const int nrun_ = sph_support_cells3((g), &(b), (p), (two_h), c0_, c1_);                                   \
    for (int r_ = 0; r_ < nrun_; r_++)                                                                         \
        for (int kk = (g)->cell_start[c0_[r_]], ke_ = (g)->cell_start[c1_[r_] + 1]; kk < ke_; kk++)

/* The same over the entries of one kind only (`walls` = 1 the wall entries, 0 the fluid's;
 * sph_grid_count_walls): a scan of every entry that skips the other kind, bitwise, cell by cell
 * over its part of each, the rows with none of them left out */
#define SPH_FOR_SUPPORT3_KIND(g, b, p, two_h, walls, kk)                                                      \
    int c0_[SPH_MAX_RUNS3], c1_[SPH_MAX_RUNS3];                                                                \
    const int nrun_ = sph_support_cells3((g), &(b), (p), (two_h), c0_, c1_);                                   \
    for (int r_ = 0; r_ < nrun_; r_++)                                                                         \
        if (sph_grid_run_count((g), c0_[r_], c1_[r_], (walls)))                                                \
            for (int c_ = c0_[r_]; c_ <= c1_[r_]; c_++)                                                        \
                for (int kk = sph_grid_part_begin((g), c_, (walls)), ke_ = sph_grid_part_end((g), c_, (walls)); \
                     kk < ke_; kk++)

/* Constants of the pair terms, resolved once per rate evaluation. */
typedef struct sph_pair_consts {
    double h, h2x4, fr_scale, eps2;
    sph_kernel kernel;
    double w_scale;  /* the kernel's normalisation: W = w_scale f(q) */
    sph_viscosity viscosity;
    double eddy;     /* a h^2 (Eq. 10) */
    double alpha_ch; /* alpha c h (Monaghan artificial viscosity) */
    double lam4;     /* 4 nu0 (laminar, Lo & Shao 2002) */
    sph_momentum_form momentum;
    sph_continuity_form continuity;
    int tensile;
    double inv_w_dp; /* tensile: 1 / W(dp), dp = h / 1.5 */
    int dim;
} sph_pair_consts;

static inline sph_pair_consts sph_pair_setup(const sph_world *w)
{
    sph_pair_consts k;
    k.h = w->h;
    k.h2x4 = 4.0 * w->h * w->h;
    k.kernel = w->kernel;
    k.dim = w->dim;
    k.w_scale = sph_kernel_norm(w->kernel, w->dim, w->h);
    k.fr_scale = k.w_scale / (w->h * w->h); /* (dW/dr)/r = norm/h^2 f'(q)/q */
    k.eps2 = w->visc_eps * w->visc_eps * w->h * w->h;
    k.viscosity = w->viscosity;
    k.eddy = w->eddy_a * w->h * w->h;
    k.alpha_ch = w->artificial_alpha * w->c * w->h;
    k.lam4 = 4.0 * w->laminar_nu;
    k.momentum = w->momentum_form;
    k.continuity = w->continuity_form;
    k.tensile = w->tensile;
    /* DualSPHysics takes dp = h / 1.5 whatever d0 is (FunSphKernel.h, GetKernelCubic_Ctes: deltap = 1/1.5) */
    k.inv_w_dp = 1.0 / (k.w_scale * sph_kernel_f(w->kernel, 1.0 / 1.5));
    return k;
}

/* F = W'(r) / r, finite at r = 0; r2 < 4h^2. Cubic: f'(q)/q -> -3 at 0.
 * Wendland: f_w'(q)/q = -5 (1 - q/2)^3, no division (DualSPHysics
 * FunSphKernel.h, GetKernelWendland_Fac: bwen q (1 - q/2)^3 / r, bwen = -5 awen / h). */
static inline double sph_pair_F(const sph_pair_consts *k, double r2)
{
    const double q = sqrt(r2) / k->h;
    if (k->kernel == SPH_KERNEL_WENDLAND) {
        const double c = 1.0 - 0.5 * q;
        return k->fr_scale * (-5.0 * c * c * c);
    }
    if (q < 1.0) return k->fr_scale * (-3.0 + 2.25 * q);
    const double t = 2.0 - q;
    return k->fr_scale * (-0.75 * t * t / q);
}

/* W at q = r/h < 2, the caller forming q as it always has (the cubic's
 * results stay bitwise those of before the kernel option). */
static inline double sph_pair_W(const sph_pair_consts *k, double q)
{
    return k->w_scale * sph_kernel_f(k->kernel, q);
}

/* The pair's pressure term, pri = P_i / rho_i^2 and prj = P_j / rho_j^2:
 * P_i/rho_i^2 + P_j/rho_j^2 (the paper's Eq. 8; Monaghan 1992), or
 * (P_i + P_j)/(rho_i rho_j) as DualSPHysics' code has it (JSphCpu.cpp,
 * JSphCpu::InteractionForcesFluid). With `tensile`, Monaghan's (2000, J.
 * Comput. Phys. 159, 290-311) artificial pressure f^4 (R_i + R_j),
 * f = W(r)/W(dp), R = 0.01 P/rho^2 for P > 0 (Gray, Monaghan & Swift 2001)
 * and -0.2 P/rho^2 for P < 0, DualSPHysics' constants (FunSphKernel.h,
 * GetKernelCubic_Tensil). */
static inline double sph_pair_pressure(const sph_pair_consts *k, double r2, double rhoi, double rhoj, double pri,
                                       double prj)
{
    double t = k->momentum == SPH_MOMENTUM_RHO_PRODUCT ? (pri * rhoi * rhoi + prj * rhoj * rhoj) / (rhoi * rhoj)
                                                       : pri + prj;
    if (k->tensile) {
        double f = sph_pair_W(k, sqrt(r2) / k->h) * k->inv_w_dp;
        f *= f;
        t += f * f * ((pri > 0.0 ? 0.01 : -0.2) * pri + (prj > 0.0 ? 0.01 : -0.2) * prj);
    }
    return t;
}

/* The continuity pair term from mF_vr = m_j F v_ij . r_ij = m_j v_ij . grad W:
 * as it is (Eq. 9), or times rho_i / rho_j as DualSPHysics' code has it
 * (JSphCpu::InteractionForcesFluid and InteractionForcesBound). */
static inline double sph_pair_continuity(const sph_pair_consts *k, double mF_vr, double rhoi, double rhoj)
{
    return k->continuity == SPH_CONTINUITY_DENSITY_RATIO ? mF_vr * (rhoi / rhoj) : mF_vr;
}

/* The acceleration of i due to j (pressure and viscosity, Eq. 8 or the
 * chosen viscosity), added to (*ax, *ay); returns the kinematic viscosity
 * of the pair for the time step. pr = P/rho^2 of each particle. */
static inline double sph_pair_momentum(const sph_pair_consts *k, double F, double dx, double dy, double r2,
                                       double vdx, double vdy, double rhoi, double rhoj, double pri, double prj,
                                       double mj, double *ax, double *ay)
{
    const double vr = vdx * dx + vdy * dy; /* v_ij . r_ij */
    const double r2e = r2 + k->eps2;
    double radial = -sph_pair_pressure(k, r2, rhoi, rhoj, pri, prj) * mj * F; /* Eq. 8: W'_ij e_ij = F r_ij */
    double along_v = 0.0, nu = 0.0;
    switch (k->viscosity) {
    case SPH_VISCOSITY_EDDY: {
        /* Eq. 10, nu = a h^2 |v_ij| / |r_ij|; Eq. 8 with upsilon' = nu / mean density */
        nu = k->eddy * sqrt(vdx * vdx + vdy * vdy) / sqrt(r2e);
        const double nup = nu / (0.5 * (rhoi + rhoj));
        radial += nup / 3.0 * vr / r2e * mj * F;
        along_v = nup * mj * F;
        break;
    }
    case SPH_VISCOSITY_ARTIFICIAL:
        /* Monaghan (1992): Pi_ij = -alpha c h (v.r / (r^2 + eps^2)) / mean rho, approaching pairs only */
        if (vr < 0.0) radial += k->alpha_ch * vr / r2e / (0.5 * (rhoi + rhoj)) * mj * F;
        nu = k->alpha_ch / 8.0; /* its effective viscosity in 2D */
        break;
    case SPH_VISCOSITY_LAMINAR:
    case SPH_VISCOSITY_LAMINAR_SPS:
        /* Lo & Shao (2002), as SPHysics: 4 nu0 r.grad W / ((rho_i + rho_j)(r^2 + eps^2)) v_ij */
        along_v = k->lam4 * r2 * F / ((rhoi + rhoj) * r2e) * mj;
        nu = 0.25 * k->lam4;
        break;
    }
    *ax += radial * dx + along_v * vdx;
    *ay += radial * dy + along_v * vdy;
    return nu;
}

/* The 3D form of sph_pair_momentum: the same terms, with z (every one of them is written in
 * vectors, so only the artificial viscosity's effective viscosity for the time step depends on
 * the dimension: alpha c h / 10 in 3D against / 8 in 2D, Monaghan 2005, Rep. Prog. Phys. 68, Sec. 4.1). */
static inline double sph_pair_momentum3(const sph_pair_consts *k, double F, const double dr[3], double r2,
                                        const double dv[3], double rhoi, double rhoj, double pri, double prj,
                                        double mj, double acc[3])
{
    const double vr = dv[0] * dr[0] + dv[1] * dr[1] + dv[2] * dr[2];
    const double r2e = r2 + k->eps2;
    double radial = -sph_pair_pressure(k, r2, rhoi, rhoj, pri, prj) * mj * F;
    double along_v = 0.0, nu = 0.0;
    switch (k->viscosity) {
    case SPH_VISCOSITY_EDDY: {
        nu = k->eddy * sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]) / sqrt(r2e); /* Eq. 10 */
        const double nup = nu / (0.5 * (rhoi + rhoj));
        radial += nup / 3.0 * vr / r2e * mj * F; /* Eq. 8 */
        along_v = nup * mj * F;
        break;
    }
    case SPH_VISCOSITY_ARTIFICIAL:
        if (vr < 0.0) radial += k->alpha_ch * vr / r2e / (0.5 * (rhoi + rhoj)) * mj * F;
        nu = k->alpha_ch / 10.0;
        break;
    case SPH_VISCOSITY_LAMINAR:
    case SPH_VISCOSITY_LAMINAR_SPS:
        along_v = k->lam4 * r2 * F / ((rhoi + rhoj) * r2e) * mj; /* Lo & Shao (2002) */
        nu = 0.25 * k->lam4;
        break;
    }
    for (int d = 0; d < 3; d++) acc[d] += radial * dr[d] + along_v * dv[d];
    return nu;
}

#endif
