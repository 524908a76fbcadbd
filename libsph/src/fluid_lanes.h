/* The fluid loop's pair kernel on the packed copy (internal.h, sph_packed),
 * SPH_VEC lanes at a time: fluid.c's 2D loop and fluid3d.c's 3D loop. */
#ifndef SPH_FLUID_LANES_H
#define SPH_FLUID_LANES_H

#include "pair.h"

/* f'(q)/q of the kernel, F = fr_scale times it (pair.h, sph_pair_F), in the
 * lanes' form: 1/q given, Wendland's needs none; `kern` is a constant at
 * each call site, so no select is left in the loops. */
static inline double lane_fq(int kern, double q, double inv_q)
{
    const double c = 1.0 - 0.5 * q, t = 2.0 - q;
    return kern == SPH_KERNEL_WENDLAND ? -5.0 * c * c * c : q < 1.0 ? -3.0 + 2.25 * q : -0.75 * t * t * inv_q;
}

/* Each call site must get its own copy of the pair loop, its model and
 * kernel folded in: left to itself GCC 12 kept two of the six out of line
 * (constprop clones), the kernel select inside the simd loop, 11 % slower. */
#if defined(__GNUC__)
#define SPH_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define SPH_ALWAYS_INLINE inline
#endif

/* W/norm of the kernel, f(q) (internal.h, sph_kernel_f), in the lanes' form: q < 2 given,
 * both cubic pieces computed, then selected */
static inline double lane_f(int kern, double q)
{
    const double c = 1.0 - 0.5 * q, c2 = c * c, t = 2.0 - q;
    const double inner = 1.0 - 1.5 * q * q + 0.75 * q * q * q, outer = 0.25 * t * t * t;
    return kern == SPH_KERNEL_WENDLAND ? c2 * c2 * (2.0 * q + 1.0) : q < 1.0 ? inner : outer;
}

/* The pairs of packed entry s (a fluid particle) with the runs of entries
 * rb[r]..re[r]-1, r < nrun, each pair once (Newton's third law: every fluid
 * particle has the mass rho0 d0^dim), summed into the packed accumulators. A
 * run is taken SPH_VEC lanes at a time, rounded up to whole vectors (the
 * lanes past its end are in the same row or its padding, outside the support,
 * and add zeros); the lanes keep their own sums across all runs, added up
 * once at the end, in an order fixed by the data, never by the number of
 * threads. Wall entries are masked to F = 0. `model`, `kern`, `forms` and
 * `d3` are constants at each call site, so each viscosity, kernel and
 * dimension gets its own specialised loop: d3 = 0 reads x and y only (the
 * 2D loop, its operations exactly those it had before 3D), d3 = 1 adds z
 * (and SPS's three stress columns of z). `gathered` (a constant, 1 for
 * fluid3d.c's listed neighbours only) writes each entry's share alone to its
 * accumulators, for the caller to add where the entry came from. */
/* `forms` (a constant at each call site) = 1: DualSPHysics' pair forms as the
 * reference loop has them (pair.h: sph_pair_pressure, sph_pair_continuity),
 * each chosen by k as a select, so one copy serves every combination of them. */
static SPH_ALWAYS_INLINE void fluid_pairs_half(const sph_pair_consts *k, const sph_packed *pk, int s, const int *rb,
                                               const int *re, int nrun, int model, int kern, int forms, int diffuse,
                                               int d3, int gathered, double diff, double hgx, double hgy, double hgz,
                                               double mass, double *nu_out, long *pairs_out)
{
    const double *restrict px = pk->x, *restrict py = pk->y, *restrict pvx = pk->vx, *restrict pvy = pk->vy,
                           *restrict prh = pk->rho, *restrict ppr = pk->pr, *restrict pfl = pk->fluid;
    double *restrict bax = pk->ax, *restrict bay = pk->ay, *restrict bdr = pk->dr, *restrict bdd = pk->dd;
    const double xi = px[s], yi = py[s], vxi = pvx[s], vyi = pvy[s], rhoi = prh[s], pri = ppr[s];
    const double *restrict pz = pk->z, *restrict pvz = pk->vz;
    double *restrict baz = pk->az;
    const double zi = d3 ? pz[s] : 0.0, vzi = d3 ? pvz[s] : 0.0;
    const double inv_h = 1.0 / k->h, h2x4 = k->h2x4, eps2 = k->eps2, fr = k->fr_scale;
    const double eddy = k->eddy, alpha_ch = k->alpha_ch, lam4 = k->lam4;
    const double *restrict ptxx = pk->tau_xx, *restrict ptxy = pk->tau_xy, *restrict ptyy = pk->tau_yy;
    const double *restrict ptxz = pk->tau_xz, *restrict ptyz = pk->tau_yz, *restrict ptzz = pk->tau_zz;
    const int sps = model == SPH_VISCOSITY_LAMINAR_SPS, sps3 = sps && d3;
    const double txxi = sps ? ptxx[s] : 0.0, txyi = sps ? ptxy[s] : 0.0, tyyi = sps ? ptyy[s] : 0.0;
    const double txzi = sps3 ? ptxz[s] : 0.0, tyzi = sps3 ? ptyz[s] : 0.0, tzzi = sps3 ? ptzz[s] : 0.0;
    /* the forms' constants: P_i, 1/rho_i, Monaghan's R_i (pair.h, sph_pair_pressure) */
    const int rho_product = forms && k->momentum == SPH_MOMENTUM_RHO_PRODUCT;
    const int ratio = forms && k->continuity == SPH_CONTINUITY_DENSITY_RATIO, tensile = forms && k->tensile;
    const double pi_full = pri * rhoi * rhoi, inv_rhoi = 1.0 / rhoi, ri_t = (pri > 0.0 ? 0.01 : -0.2) * pri;
    const double w_dp = k->w_scale * k->inv_w_dp;
    double sax[SPH_VEC] = {0}, say[SPH_VEC] = {0}, saz[SPH_VEC] = {0}, sdr[SPH_VEC] = {0}, sdd[SPH_VEC] = {0},
           numax[SPH_VEC] = {0};
    long pairs[SPH_VEC] = {0};
    for (int run = 0; run < nrun; run++) {
        for (int kv = rb[run]; kv < re[run]; kv += SPH_VEC) {
#pragma omp simd
            for (int l = 0; l < SPH_VEC; l++) {
                const int kk = kv + l;
                const double dx = xi - px[kk], dy = yi - py[kk], dz = d3 ? zi - pz[kk] : 0.0;
                double r2 = dx * dx + dy * dy;
                if (d3) r2 += dz * dz;
                const int in = (r2 < h2x4) & (r2 > 0.0) & (pfl[kk] != 0.0);
                pairs[l] += in;
                const double r2s = in ? r2 : 1.0; /* keeps the masked lanes finite */
                const double q = sqrt(r2s) * inv_h;
                const double vdx = vxi - pvx[kk], vdy = vyi - pvy[kk], vdz = d3 ? vzi - pvz[kk] : 0.0;
                double vr = vdx * dx + vdy * dy;
                if (d3) vr += vdz * dz;
                const double rhoj = prh[kk];
                /* one division serves 1/q, 1/(r^2 + eps^2) and 1/(rho_i + rho_j), and 1/rho_j for the forms */
                const double r2e = r2s + eps2, rs = rhoi + rhoj, r2e_rs = r2e * rs, den = q * r2e_rs;
                double inv, inv_rhoj = 0.0;
                if (forms) {
                    const double inv_j = 1.0 / (den * rhoj);
                    inv = inv_j * rhoj;
                    inv_rhoj = inv_j * den;
                } else {
                    inv = 1.0 / den;
                }
                const double inv_q = inv * r2e_rs, iq = inv * q;
                const double inv_r2e = iq * rs, inv_rs = iq * r2e;
                const double F = in ? fr * lane_fq(kern, q, inv_q) : 0.0; /* F = W'/r */
                const double mF = mass * F, prj = ppr[kk];
                double pt = pri + prj;
                if (forms) {
                    /* (P_i + P_j) / (rho_i rho_j), and f^4 (R_i + R_j), f = W / W(dp) */
                    const double prod = (pi_full + prj * rhoj * rhoj) * inv_rhoi * inv_rhoj;
                    const double f = w_dp * lane_f(kern, q), f2 = f * f;
                    const double tens = f2 * f2 * (ri_t + (prj > 0.0 ? 0.01 : -0.2) * prj);
                    pt = rho_product ? prod : pt;
                    pt += tensile & in ? tens : 0.0; /* a masked lane's q = 1/h: its f^4 may overflow */
                }
                double radial = -pt * mF, along = 0.0, nu = 0.0;
                if (model == SPH_VISCOSITY_EDDY) {
                    /* Eq. 10 and Eq. 8 (pair.h, sph_pair_momentum) */
                    double v2 = vdx * vdx + vdy * vdy;
                    if (d3) v2 += vdz * vdz;
                    const double nu_in = eddy * sqrt(v2 * inv_r2e);
                    nu = in ? nu_in : 0.0;
                    /* upsilon' = nu / mean density = 2 nu / (rho_i + rho_j); multiplications, not divisions */
                    const double b = nu * inv_rs * mF;
                    radial += (2.0 / 3.0) * b * vr * inv_r2e;
                    along = 2.0 * b;
                } else if (model == SPH_VISCOSITY_ARTIFICIAL) {
                    const double av = 2.0 * alpha_ch * vr * inv_r2e * inv_rs * mF;
                    radial += vr < 0.0 ? av : 0.0;
                    nu = d3 ? alpha_ch / 10.0 : alpha_ch / 8.0; /* pair.h, sph_pair_momentum3 */
                } else {
                    along = lam4 * r2s * inv_r2e * inv_rs * mF;
                    nu = 0.25 * lam4;
                }
                double fx = radial * dx + along * vdx, fy = radial * dy + along * vdy;
                double fz = d3 ? radial * dz + along * vdz : 0.0;
                if (sps) {
                    /* m_j (tau_i / rho_i^2 + tau_j / rho_j^2) . grad W (as the reference loop): symmetric in
                     * i and j, grad W antisymmetric, so j receives minus i's share as every term here */
                    const double sxx = txxi + ptxx[kk], sxy = txyi + ptxy[kk], syy = tyyi + ptyy[kk];
                    if (d3) {
                        const double sxz = txzi + ptxz[kk], syz = tyzi + ptyz[kk], szz = tzzi + ptzz[kk];
                        fx += mF * (sxx * dx + sxy * dy + sxz * dz);
                        fy += mF * (sxy * dx + syy * dy + syz * dz);
                        fz += mF * (sxz * dx + syz * dy + szz * dz);
                    } else {
                        fx += mF * (sxx * dx + sxy * dy);
                        fy += mF * (sxy * dx + syy * dy);
                    }
                }
                /* Eq. 9 is symmetric in i and j; the density flux of Eq. 16 is antisymmetric */
                const double dg = diffuse ? diff * F : 0.0, cont = mF * vr;
                double hyd = rhoi - rhoj - hgx * dx - hgy * dy;
                if (d3) hyd -= hgz * dz;
                const double flux = diffuse ? hyd * dg : 0.0;
                double cont_i = cont, cont_j = cont;
                if (forms) {
                    /* rho_i / rho_j times i's term, rho_j / rho_i times j's */
                    cont_i = ratio ? cont * rhoi * inv_rhoj : cont;
                    cont_j = ratio ? cont * rhoj * inv_rhoi : cont;
                }
                sax[l] += fx;
                say[l] += fy;
                if (d3) saz[l] += fz;
                sdr[l] += diffuse ? cont_i + flux : cont_i;
                if (diffuse) sdd[l] += dg;
                if (gathered) { /* j's share alone (fluid3d.c adds it to j's packed entry) */
                    bax[kk] = -fx;
                    bay[kk] = -fy;
                    baz[kk] = -fz;
                    bdr[kk] = diffuse ? cont_j - flux : cont_j;
                    bdd[kk] = dg;
                } else {
                    bax[kk] -= fx;
                    bay[kk] -= fy;
                    if (d3) baz[kk] -= fz;
                    bdr[kk] += diffuse ? cont_j - flux : cont_j;
                    if (diffuse) bdd[kk] += dg;
                }
                numax[l] = nu > numax[l] ? nu : numax[l];
            }
        }
    }
    double tax = 0.0, tay = 0.0, taz = 0.0, tdr = 0.0, tdd = 0.0, tnu = *nu_out;
    long tpairs = 0;
    for (int l = 0; l < SPH_VEC; l++) {
        tax += sax[l];
        tay += say[l];
        taz += saz[l];
        tdr += sdr[l];
        tdd += sdd[l];
        tnu = numax[l] > tnu ? numax[l] : tnu;
        tpairs += pairs[l];
    }
    bax[s] += tax;
    bay[s] += tay;
    if (d3) baz[s] += taz;
    bdr[s] += tdr;
    if (diffuse) bdd[s] += tdd;
    *nu_out = tnu;
    *pairs_out += 2 * tpairs; /* ordered pairs, as the reference loop counts them */
}

/* The SPS strain-rate pass (Dalrymple & Rogers 2006; pair.h, sph_sps_tau) on
 * the same runs as fluid_pairs_half: each fluid pair once, the velocity
 * gradient grad v_i = sum_j (m_j / rho_j) (v_j - v_i) (x) grad_i W_ij. Both
 * particles see the same tensor P = F (v_j - v_i) (x) (x_i - x_j), since
 * (v_i - v_j) (x) (x_j - x_i) = P: i adds (m / rho_j) P, j adds (m / rho_i) P.
 * The strain rate needs P's diagonal and the sums P_ab + P_ba only: they go to
 * the columns of `b`, in sph_sps_tau's order (pair.h): g_xx, g_xy + g_yx, g_yy,
 * and with d3 (a constant) g_xz + g_zx, g_yz + g_zy, g_zz; d3 = 0 does the 2D
 * pass's operations exactly. `gathered` (a constant) as fluid_pairs_half's:
 * each entry's share alone. */
typedef struct strain_columns {
    double *xx, *xy, *yy, *xz, *yz, *zz;
} strain_columns;

static SPH_ALWAYS_INLINE void strain_pairs_half(const sph_pair_consts *k, const sph_packed *pk, int s, const int *rb,
                                                const int *re, int nrun, int kern, int d3, int gathered, double mass,
                                                strain_columns b)
{
    const double *restrict px = pk->x, *restrict py = pk->y, *restrict pvx = pk->vx, *restrict pvy = pk->vy,
                           *restrict prh = pk->rho, *restrict pfl = pk->fluid;
    const double *restrict pz = pk->z, *restrict pvz = pk->vz;
    double *restrict bxx = b.xx, *restrict byy = b.yy, *restrict bsh = b.xy;
    double *restrict bzz = b.zz, *restrict bxz = b.xz, *restrict byz = b.yz;
    const double xi = px[s], yi = py[s], vxi = pvx[s], vyi = pvy[s], vi = mass / prh[s];
    const double zi = d3 ? pz[s] : 0.0, vzi = d3 ? pvz[s] : 0.0;
    const double inv_h = 1.0 / k->h, h2x4 = k->h2x4, fr = k->fr_scale;
    double sxx[SPH_VEC] = {0}, syy[SPH_VEC] = {0}, ssh[SPH_VEC] = {0}, szz[SPH_VEC] = {0}, sxz[SPH_VEC] = {0},
           syz[SPH_VEC] = {0};
    for (int run = 0; run < nrun; run++) {
        for (int kv = rb[run]; kv < re[run]; kv += SPH_VEC) {
#pragma omp simd
            for (int l = 0; l < SPH_VEC; l++) {
                const int kk = kv + l;
                const double dx = xi - px[kk], dy = yi - py[kk], dz = d3 ? zi - pz[kk] : 0.0;
                double r2 = dx * dx + dy * dy;
                if (d3) r2 += dz * dz;
                const int in = (r2 < h2x4) & (r2 > 0.0) & (pfl[kk] != 0.0);
                const double r2s = in ? r2 : 1.0;
                const double q = sqrt(r2s) * inv_h, rhoj = prh[kk];
                /* one division for 1/q and 1/rho_j */
                const double inv = 1.0 / (q * rhoj), inv_q = inv * rhoj, inv_rho = inv * q;
                const double F = in ? fr * lane_fq(kern, q, inv_q) : 0.0; /* F = W'/r */
                const double ux = pvx[kk] - vxi, uy = pvy[kk] - vyi, uz = d3 ? pvz[kk] - vzi : 0.0;
                const double pxx = F * ux * dx, pyy = F * uy * dy, psh = F * (ux * dy + uy * dx);
                const double pzz = F * uz * dz, pxz = F * (ux * dz + uz * dx), pyz = F * (uy * dz + uz * dy);
                const double vj = mass * inv_rho;
                sxx[l] += vj * pxx;
                syy[l] += vj * pyy;
                ssh[l] += vj * psh;
                if (d3) {
                    szz[l] += vj * pzz;
                    sxz[l] += vj * pxz;
                    syz[l] += vj * pyz;
                }
                if (gathered) {
                    bxx[kk] = vi * pxx;
                    byy[kk] = vi * pyy;
                    bsh[kk] = vi * psh;
                    bzz[kk] = vi * pzz;
                    bxz[kk] = vi * pxz;
                    byz[kk] = vi * pyz;
                } else {
                    bxx[kk] += vi * pxx;
                    byy[kk] += vi * pyy;
                    bsh[kk] += vi * psh;
                    if (d3) {
                        bzz[kk] += vi * pzz;
                        bxz[kk] += vi * pxz;
                        byz[kk] += vi * pyz;
                    }
                }
            }
        }
    }
    double txx = 0.0, tyy = 0.0, tsh = 0.0, tzz = 0.0, txz = 0.0, tyz = 0.0;
    for (int l = 0; l < SPH_VEC; l++) {
        txx += sxx[l];
        tyy += syy[l];
        tsh += ssh[l];
        if (d3) {
            tzz += szz[l];
            txz += sxz[l];
            tyz += syz[l];
        }
    }
    bxx[s] += txx;
    byy[s] += tyy;
    bsh[s] += tsh;
    if (d3) {
        bzz[s] += tzz;
        bxz[s] += txz;
        byz[s] += tyz;
    }
}

/* one copy of the pair loop for each viscosity and kernel, the forms' or not, the density flux
 * or not; FLUID_LOOP(MODEL, KERN, FORMS, DIFFUSE), each file's own loop over its rows, is defined
 * where these are used */
#define FLUID_SWITCH(KERN, FORMS, DIFFUSE)                                                                        \
    switch (w->viscosity) {                                                                                       \
    case SPH_VISCOSITY_EDDY: FLUID_LOOP(SPH_VISCOSITY_EDDY, KERN, FORMS, DIFFUSE) break;                          \
    case SPH_VISCOSITY_ARTIFICIAL: FLUID_LOOP(SPH_VISCOSITY_ARTIFICIAL, KERN, FORMS, DIFFUSE) break;              \
    case SPH_VISCOSITY_LAMINAR_SPS: FLUID_LOOP(SPH_VISCOSITY_LAMINAR_SPS, KERN, FORMS, DIFFUSE) break;            \
    default: FLUID_LOOP(SPH_VISCOSITY_LAMINAR, KERN, FORMS, DIFFUSE) break;                                       \
    }
#define FLUID_KERNELS(FORMS, DIFFUSE)                                                                             \
    if (w->kernel == SPH_KERNEL_WENDLAND) {                                                                       \
        FLUID_SWITCH(SPH_KERNEL_WENDLAND, FORMS, DIFFUSE)                                                         \
    } else {                                                                                                      \
        FLUID_SWITCH(SPH_KERNEL_CUBIC, FORMS, DIFFUSE)                                                            \
    }
/* `diff` = 0 (no density flux: SPHysics' and DualSPHysics' settings, Table 2's) takes the copies
 * without Eq. 16's terms, about a tenth faster there; their sums are bitwise those of the
 * general copy with diff = 0 (each of its flux terms is a zero, and adding a zero to a sum that
 * starts at +0 changes no bit) */
#define FLUID_LOOPS(FORMS, DIFF)                                                                                  \
    if ((DIFF) != 0.0) {                                                                                          \
        FLUID_KERNELS(FORMS, 1)                                                                                   \
    } else {                                                                                                      \
        FLUID_KERNELS(FORMS, 0)                                                                                   \
    }
#endif
