/* Repulsive boundary particles:
 *   J. J. Monaghan, A. Kos (1999), "Solitary waves on a Cretan beach",
 *   J. Waterway, Port, Coastal and Ocean Eng. 125, 145-154;
 *   in the form of the SPHysics user guide (Gomez-Gesteira et al. 2007).
 *
 * One row of wall particles on each wall, `depth` behind the wall line
 * (0.5 d0: the fluid starts d0 from it, as in SPHysics), spacing Db = spacing d0.
 * They take no part in the fluid's sums; each exerts on a fluid particle
 * the force per unit mass
 *   f = n R(psi) P(chi) eps(z, u_n),
 * psi and chi the normal and tangential distances from the wall particle,
 *   R = A (1 - q) / sqrt(q), q = psi / 2h, A = coef c^2 / h,
 *   P = (1 + cos(pi chi / Db)) / 2 for |chi| < Db,
 * so that the P of neighbouring wall particles add up to exactly 1 along
 * the wall and the force does not ripple at the spacing (Monaghan & Kos's
 * interpolation; the guide's 2 pi over the same support would not sum to 1).
 * eps = eps(z) + eps(u_n) scales the force with depth and approach speed;
 * eps(u_n) = min(eps_u |u_n| / c, 1) when approaching, else 0 (eps_u = 40 in
 * SPHysics 2D's monaghanBC_2D.f, 20 in its guide). eps(z), `eps_z`:
 *  - fluid (default): from the fluid particle's depth below the initial
 *    still-water level, 0.02 above it, |z|/h0 + 0.02 down to depth h0, 1 below
 *    (the SPHysics guide's Eq. 2.16 read with z the fluid's);
 *  - wall (SPHysics 2D monaghanBC_2D.f): from the wall particle's height z_b
 *    above the lowest wall particle, e = |1 - z_b/h_SWL|, h_SWL the initial
 *    height of the highest fluid particle above it: 1 if e > 0.98 (the floor),
 *    else 0.02 + u_b^2/(2 |g| h_SWL) when the fluid particle is above h_SWL,
 *    else 0.02 + e + u_b^2/(2 |g| h_SWL), u_b the wall's velocity;
 *  - none: 1 at every height (Monaghan & Kos's force without its depth factor). Either scaled form makes the force
 *    along a side wall's normal grow with depth, a field with a curl: a circulation down the wall
 *    and up the middle gains energy each turn (docs/method.md, the still tanks). Unscaled, the
 *    force over a flat sheet (its weights summing to 1) is minus the gradient of the potential
 *    below, and the approach term eps(u_n) only takes energy out.
 * A takes the fluid particle's own sound speed (SPHysics' cs(i)), which is c
 * for Eq. 7 and c (rho/rho0)^((gamma - 1)/2) for Tait.
 * `scale` = swl divides A by beta^2 (and the receding term by beta) with
 * beta = c0 / (10 sqrt(|g| h_SWL)), as SPHysics 2D does (getdata_2D.f:
 * beta_coef = coef/10 of c0 = coef sqrt(g h_SWL); monaghanBC_2D.f App), so that
 * A stays 0.01 (10 sqrt(g h_SWL))^2 / h whatever c0 the run picks; the guide's
 * Eq. 2.14 (A = 0.01 c^2 / h) is `sound`, the same where c0 = 10 sqrt(g h_SWL).
 * `receding` adds SPHysics' weaker A for a particle moving away from the wall.
 * Its -c u_n / (beta h) part is a drag of rate k = c/(beta h) (1 - q)/sqrt(q) P eps(z) on u_n,
 * up to ~1e4 1/s by the wall; the Verlet leapfrog v^{n+1} = v^{n-1} + 2 dt a^n is unstable
 * for any drag (its parasitic mode grows ~ 1 + k dt a step) and an Euler step overshoots past
 * k dt = 2, which throws particles through the wall (docs/fidelity-notes.md, reports/fidelity).
 * `drag` = implicit takes that part DuFort-Frankel style in the leapfrog, u_n^n -> (u_n^{n+1} +
 * u_n^{n-1}) / 2, and backward Euler in the Euler steps: the same force law, stable at any dt.
 *
 * 3D (def.dim = 3; the 2D code is untouched, the 3D hooks are their own functions, *3):
 *  - one sheet of wall particles `depth` behind each rectangle, a square lattice of spacing Db along
 *    both of its edges (sph_wall_particles_place: the sheets the dynamic wall uses), run on one
 *    spacing past the edges as the 2D row runs past its ends;
 *  - f = n R(psi) P(chi1) P(chi2) eps(z, u_n): psi the normal distance, chi1 and chi2 the tangential
 *    distances along the rectangle's edges e1 = (b - a)/|b - a| and e2 = span/|span|, R and eps as in
 *    2D. Decided here (Monaghan & Kos 1999 and the SPHysics guide give the 2D form only): the
 *    tangential weight is the product of the 2D weight along the two edges; each factor sums to 1
 *    over its row of a square lattice (P(chi) + P(Db - chi) = 1), so the product sums to exactly 1
 *    over the sheet and a particle moving along a face feels the same force wherever it is
 *    (test_repulsive_3d_lattice: to 3e-15). A radial weight P(|chi|), the 2D form with chi the
 *    in-plane distance, would not sum to a constant: 1 over a site or between two, 0.79 amid four,
 *    a 21 % ripple at the spacing. SPHysics 3D's own routine (monaghanBC_3D.f) could not be read
 *    for this work: its source is not in the reference corpus searched (only SPHysics 2D's,
 *    slitvinov/sphysics2d source/SPHYSICS2D/monaghanBC_2D.f, the 2D form above), so whether it
 *    weighs chi1 and chi2 as a product, radially or otherwise is not stated here;
 *  - heights (eps(z) of either form, h_SWL, the lowest wall particle) are taken along up = -g/|g|,
 *    the vertical against gravity (in 2D: y, SPHysics' z, whatever the gravity); +z without gravity;
 *  - a wall particle is in reach within 2h along its normal and Db along each edge: at most
 *    sqrt(4h^2 + 2 Db^2) away, gathered from the cell block (2h either way along each axis, as in 2D);
 *    a fluid particle outside (-depth, 2h - depth) of every wall's plane has none and is skipped;
 *  - scale = swl and eps_z = wall's dynamic head take |g| and |u_b| over the three components;
 *    drag = implicit takes the 3 x 3 K = sum b n n^T, (I + dt K) v^{n+1} = rhs solved by its adjugate;
 *    the potential (energy) is the 2D one with P the product. Every parameter works in 3D.
 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "pair.h"

/* defaults: SPHysics 2D's (depth 0.5, eps_u 40), but not its receding form, which loses a particle
 * at the corner within 0.01 s of the column (docs/fidelity-notes.md); the earlier form: 0, 20, 0 */
#define REP_DEPTH 0.5
#define REP_EPS_U 40.0
#define REP_RECEDING 0

typedef struct repulsive_params {
    double spacing; /* Db / d0 */
    double coef;    /* A h / c^2 */
    double depth;   /* the row behind the wall line, / d0 */
    double eps_u;   /* eps(u_n) = min(eps_u |u_n| / c, 1) */
    int receding;   /* SPHysics' weaker A for receding particles */
    int eps_z;      /* EPS_Z_* */
    int scale;      /* SCALE_*: what A's c^2 is taken relative to */
    int drag;       /* DRAG_*: how the Verlet step takes the receding drag */
} repulsive_params;

enum { EPS_Z_FLUID, EPS_Z_WALL, EPS_Z_NONE };
enum { SCALE_SOUND, SCALE_SWL };
enum { DRAG_EXPLICIT, DRAG_IMPLICIT };

/* Spacings far below h cost O(n^2) a step and can run to billions of particles (docs/hardening.md, L4). */
static const sph_wall_param params[] = {
    /* SPHysics 2D: dx (SPHYSICSgen_2D.f boundaries_left/_bottom, iBC = 1); P sums to 1 at any spacing */
    {{"spacing", SPH_PARAM_REAL, 1.0, 0.05, INFINITY, 0, "d0", "", "wall particle spacing Db along the wall"},
     offsetof(repulsive_params, spacing)},
    {{"coef", SPH_PARAM_REAL, 0.01, 0.0, INFINITY, 0, "", "", "A = coef c^2 / h, the strength of R (Monaghan & Kos 1999)"},
     offsetof(repulsive_params, coef)},
    /* SPHysics 2D places the row on its box lines and the fluid one dx from it
     * (SPHYSICSgen_2D.f: boundaries_left/_bottom with iBC = 1, fill_part);
     * our fluid starts d0/2 in front of the wall line, so 0.5 is SPHysics' layout */
    {{"depth", SPH_PARAM_REAL, REP_DEPTH, 0.0, 16.0, 0, "d0", "",
      "the row behind the wall line (0.5: the fluid starts d0 from it, as SPHysics)"},
     offsetof(repulsive_params, depth)},
    /* SPHysics 2D monaghanBC_2D.f: epsilon_dyn = 40 |u_normal| / cs0; the guide prints 20 */
    {{"eps_u", SPH_PARAM_REAL, REP_EPS_U, 0.0, INFINITY, 0, "", "",
      "eps(u_n) = min(eps_u |u_n| / c, 1) for approaching particles (SPHysics' code: 40, its guide: 20)"},
     offsetof(repulsive_params, eps_u)},
    /* SPHysics 2D monaghanBC_2D.f: for u_normal > 0, App = (0.01 c^2/beta^2 - c u_normal/beta)/h */
    {{"receding", SPH_PARAM_FLAG, REP_RECEDING, 0, 1, 0, "", "",
      "a receding particle feels A - c u_n sqrt(coef/0.01) / h (SPHysics monaghanBC), attractive past 0.01 c / beta"},
     offsetof(repulsive_params, receding)},
    /* none: Monaghan & Kos's force without its depth factor, the one form with a potential (docs/method.md) */
    {{"eps_z", SPH_PARAM_CHOICE, EPS_Z_FLUID, 0, 2, 0, "", "fluid|wall|none",
      "eps(z) from the fluid particle's depth below the still-water level (fluid), from the wall particle's height "
      "as SPHysics 2D's monaghanBC (wall), or 1 at every height (none: a conservative force)"},
     offsetof(repulsive_params, eps_z)},
    /* SPHysics 2D getdata_2D.f (beta_coef = coef/10), monaghanBC_2D.f (App ... one_over_beta_coef2) */
    {{"scale", SPH_PARAM_CHOICE, SCALE_SOUND, 0, 1, 0, "", "sound|swl",
      "A = coef c^2 / h (sound, the SPHysics guide's Eq. 2.14) or coef c^2 / (beta^2 h), beta = c0 / (10 sqrt(|g| "
      "h_SWL)), as SPHysics 2D's code (swl): the wall's strength set by the still-water depth, not by c0"},
     offsetof(repulsive_params, scale)},
    /* SPHysics 2D step_verlet_2D.f takes every force explicitly (explicit) */
    {{"drag", SPH_PARAM_CHOICE, DRAG_EXPLICIT, 0, 1, 0, "", "explicit|implicit",
      "the receding term's drag -c u_n / (beta h) in the Verlet step: explicit (SPHysics' step_verlet), or implicit "
      "(DuFort-Frankel in the leapfrog, backward Euler in its Euler steps: stable at any dt); other integrators take "
      "it explicitly"},
     offsetof(repulsive_params, drag)},
};

typedef struct repulsive_state {
    sph_wall_particles wp;
    double surface, depth; /* initial still-water level and depth along gravity [m] */
    double bottom, swl;    /* eps_z = wall: the lowest wall particle's height, and h_SWL above it [m] */
    double *eps_wall;      /* eps_z = wall: e of each wall particle, or -1 where it is 1 (near the bottom) */
    double inv_beta;       /* 1 / beta of SPHysics' A (scale = swl), 1 for scale = sound */
    /* drag = implicit: per fluid particle, the receding drag's tensor K = sum b n n^T of the last rates
     * (a_drag = -K (v - v_wall)), and v^{n-1} as those rates saw it (the leapfrog's other level) */
    double *kxx, *kxy, *kyy, *v_prev[2];
    /* 3D only (else unset): K's other components and v^{n-1}'s z, the unit vertical `up` that heights
     * are taken along (against gravity), and each wall's frame (its edges: the tangential axes) */
    double *kxz, *kyz, *kzz, *v_prev_z;
    double up[3];
    sph_rect *rects;
} repulsive_state;

static sph_status init3(sph_world *w, repulsive_state *rs);

static sph_status init(sph_world *w)
{
    repulsive_state *rs = calloc(1, sizeof *rs);
    if (!rs) return sph_fail(w, SPH_ERR_NOMEM, "out of memory");
    w->wall_state = rs;
    if (w->dim == 3) return init3(w, rs);
    double ytop = -INFINITY, ybot = INFINITY;
    for (int i = 0; i < w->n_fluid; i++) {
        ytop = fmax(ytop, w->pos[1][i]);
        ybot = fmin(ybot, w->pos[1][i]);
    }
    rs->surface = ytop + 0.5 * w->d0;
    rs->depth = ytop - ybot + w->d0;
    const double db = ((const repulsive_params *)w->wall_params)->spacing * w->d0;
    /* one row `depth` behind the wall line; it runs one spacing past the ends so that P sums to 1 up to a corner */
    const double depth = ((const repulsive_params *)w->wall_params)->depth * w->d0;
    const int first = w->n;
    sph_status st = sph_wall_particles_place(w, &rs->wp, db, 1, depth, 0.0, 0.0, depth + db, w->rho0 * db * w->d0);
    if (st) return st;
    /* heights as y: the walls here are 2D with gravity along -y (SPHysics' z) */
    const int nb = rs->wp.count;
    rs->bottom = INFINITY;
    for (int q = 0; q < nb; q++) rs->bottom = fmin(rs->bottom, w->pos[1][first + q]);
    if (!(rs->eps_wall = malloc((size_t)(nb ? nb : 1) * sizeof(double))))
        return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the wall particles' eps(z)");
    /* h_SWL: SPHysics' still-water depth, the top fluid particle's height above its floor row */
    rs->swl = ytop - rs->bottom;
    for (int q = 0; q < nb; q++) {
        const double e = fabs(1.0 - (w->pos[1][first + q] - rs->bottom) / rs->swl);
        rs->eps_wall[q] = !(e <= 1.0 - 0.02) ? -1.0 : e; /* also no fluid above the bottom row: e is not a number */
    }
    if (((const repulsive_params *)w->wall_params)->drag == DRAG_IMPLICIT) {
        const size_t nf = (size_t)(w->n_fluid ? w->n_fluid : 1);
        double **arr[5] = {&rs->kxx, &rs->kxy, &rs->kyy, &rs->v_prev[0], &rs->v_prev[1]};
        for (int a = 0; a < 5; a++)
            if (!(*arr[a] = calloc(nf, sizeof(double))))
                return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the repulsive wall's implicit drag");
    }
    rs->inv_beta = 1.0;
    if (((const repulsive_params *)w->wall_params)->scale == SCALE_SWL) {
        const double g = hypot(w->gravity_def[0], w->gravity_def[1]);
        if (!(g > 0.0) || !(rs->swl > 0.0))
            return sph_fail(w, SPH_ERR_INVALID,
                            "wall repulsive scale = swl: needs gravity and fluid above the floor row (beta = c0 / "
                            "(10 sqrt(|g| h_SWL))); gravity is %g m/s^2, h_SWL %g m",
                            g, rs->swl);
        rs->inv_beta = 10.0 * sqrt(g * rs->swl) / w->c;
    }
    return SPH_OK;
}

static void destroy(sph_world *w)
{
    repulsive_state *rs = w->wall_state;
    if (!rs) return;
    sph_wall_particles_free(&rs->wp);
    free(rs->eps_wall);
    free(rs->kxx);
    free(rs->kxy);
    free(rs->kyy);
    free(rs->v_prev[0]);
    free(rs->v_prev[1]);
    free(rs->kxz);
    free(rs->kyz);
    free(rs->kzz);
    free(rs->v_prev_z);
    free(rs->rects);
    free(rs);
    w->wall_state = NULL;
}

/* eps(z), eps_z = fluid: from the fluid particle's depth below the initial still-water level;
 * eps_z = none: 1 */
static inline double eps_z(const repulsive_state *rs, const repulsive_params *pm, double y)
{
    if (pm->eps_z == EPS_Z_NONE) return 1.0;
    const double z = y - rs->surface;
    return z >= 0.0 ? 0.02 : (-z <= rs->depth ? -z / rs->depth + 0.02 : 1.0);
}

/* eps(z), eps_z = wall: SPHysics' (monaghanBC_2D.f), of wall particle q for a fluid particle at height y;
 * head = u_b^2 / (2 |g| h_SWL) of the wall's velocity */
static inline double eps_z_wall(const repulsive_state *rs, int q, double y, double head)
{
    const double e = rs->eps_wall[q];
    if (e < 0.0) return 1.0;
    return y - rs->bottom > rs->swl ? 0.02 + head : 0.02 + e + head;
}

/* 1 / (2 |g| h_SWL) of SPHysics' dynamic head u_b^2 / (2 |g| h_SWL); 0 without gravity (still walls need none) */
static double dynamic_head_scale(const sph_world *w, const repulsive_state *rs)
{
    const double g = hypot(w->gravity_def[0], w->gravity_def[1]);
    return g > 0.0 && rs->swl > 0.0 ? 1.0 / (2.0 * g * rs->swl) : 0.0;
}

/* Is the fluid particle at (dx, dy) from a wall particle of normal n within its
 * reach (0 < psi < 2h, |chi| < Db)? Then q = psi / 2h (floored: R is singular
 * at the wall line) and P(chi). */
static inline int in_reach(double dx, double dy, double nx, double ny, double h, double db, double *q, double *P)
{
    const double psi = dx * nx + dy * ny;
    if (psi <= 0.0 || psi >= 2.0 * h) return 0;
    const double chi = fabs(dy * nx - dx * ny);
    if (chi >= db) return 0;
    *q = fmax(psi / (2.0 * h), 1e-3);
    *P = 0.5 * (1.0 + cos(SPH_PI * chi / db));
    return 1;
}

static void add_rates(sph_world *w)
{
    const repulsive_state *rs = w->wall_state;
    const int nf = w->n_fluid;
    const sph_grid *g = &w->grid;
    const repulsive_params *pm = w->wall_params;
    const double h = w->h, db = pm->spacing * w->d0;
    /* SPHysics' App = (0.01 c^2 / beta^2 - c u_n / beta) / h: coef = 0.01 / beta_c^2 carries a beta_c of its own */
    const double inv_beta = sqrt(pm->coef / 0.01) * rs->inv_beta;
    const double ib2 = rs->inv_beta * rs->inv_beta;
    const double head_scale = dynamic_head_scale(w, rs);
    const double *x = w->pos[0], *y = w->pos[1], *vx = w->vel[0], *vy = w->vel[1];
    const double *nx = rs->wp.normal[0], *ny = rs->wp.normal[1];
    double *ax = w->rates.acc[0], *ay = w->rates.acc[1];
    const int *src = w->source; /* a periodic image stands for its source (periodic.c) */
    double *kxx = rs->kxx, *kxy = rs->kxy, *kyy = rs->kyy; /* NULL unless drag = implicit */
    const int implicit = kxx && pm->receding;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        const cell_block b = block_of(g, i);
        double sxx = 0.0, sxy = 0.0, syy = 0.0;
        const double ez = eps_z(rs, pm, y[i]);
        const double ci = sph_eos_sound_speed(w, w->rho[i]); /* SPHysics' cs(i) */
        const double A = pm->coef * ci * ci * ib2 / h, B = pm->receding ? ci * inv_beta / h : 0.0;
        double sax = 0.0, say = 0.0;
        SPH_FOR_KIND(g, b, 1, kk) { /* the wall particles */
            const int j = g->index[kk], q = src[j] - nf;
            double qq, P;
            if (!in_reach(x[i] - x[j], y[i] - y[j], nx[q], ny[q], h, db, &qq, &P)) continue;
            const double un = (vx[i] - vx[j]) * nx[q] + (vy[i] - vy[j]) * ny[q];
            const double R = (un > 0.0 ? A - B * un : A) * (1.0 - qq) / sqrt(qq);
            const double eu = un < 0.0 ? fmin(pm->eps_u * -un / w->c, 1.0) : 0.0;
            const double e = pm->eps_z == EPS_Z_WALL
                                 ? eps_z_wall(rs, q, y[i], (vx[j] * vx[j] + vy[j] * vy[j]) * head_scale)
                                 : ez;
            const double f = R * P * (e + eu);
            sax += f * nx[q];
            say += f * ny[q];
            if (implicit && un > 0.0) { /* the drag's rate b: -B u_n (1 - q)/sqrt(q) P e = -b u_n */
                const double bk = B * (1.0 - qq) / sqrt(qq) * P * e;
                sxx += bk * nx[q] * nx[q];
                sxy += bk * nx[q] * ny[q];
                syy += bk * ny[q] * ny[q];
            }
        }
        ax[i] += sax;
        ay[i] += say;
        if (implicit) {
            kxx[i] = sxx;
            kxy[i] = sxy;
            kyy[i] = syy;
            rs->v_prev[0][i] = w->vel_old[0][i];
            rs->v_prev[1][i] = w->vel_old[1][i];
        }
    }
}

/* drag = implicit, after step.c's explicit Verlet update (v = v*, vel_old = v^n): with the drag
 * -K (v - v_wall) of the rates at n, DuFort-Frankel (I + dt K) v^{n+1} = v* + dt K (2 v^n - v^{n-1})
 * and backward Euler (I + dt K) v^{n+1} = v* + dt K v^n (a constant v_wall cancels in both); the
 * position's dt^2/2 a^n takes the drag at v^{n+1} in place of v^n. K is symmetric, positive
 * semi-definite, so det(I + dt K) >= 1. */
static void verlet_implicit(sph_world *w, double dt, int euler)
{
    const repulsive_state *rs = w->wall_state;
    const repulsive_params *pm = w->wall_params;
    if (!rs->kxx || !pm->receding) return;
    const int nf = w->n_fluid;
    const double hdt2 = 0.5 * dt * dt;
    double *x = w->pos[0], *y = w->pos[1], *vx = w->vel[0], *vy = w->vel[1];
    const double *vnx = w->vel_old[0], *vny = w->vel_old[1];
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        const double kx = rs->kxx[i], kxy = rs->kxy[i], ky = rs->kyy[i];
        if (kx == 0.0 && ky == 0.0) continue;
        const double ux = euler ? vnx[i] : 2.0 * vnx[i] - rs->v_prev[0][i];
        const double uy = euler ? vny[i] : 2.0 * vny[i] - rs->v_prev[1][i];
        const double bx = vx[i] + dt * (kx * ux + kxy * uy), by = vy[i] + dt * (kxy * ux + ky * uy);
        const double mxx = 1.0 + dt * kx, mxy = dt * kxy, myy = 1.0 + dt * ky;
        const double det = mxx * myy - mxy * mxy;
        const double nvx = (myy * bx - mxy * by) / det, nvy = (mxx * by - mxy * bx) / det;
        const double dvx = vnx[i] - nvx, dvy = vny[i] - nvy;
        x[i] += hdt2 * (kx * dvx + kxy * dvy);
        y[i] += hdt2 * (kxy * dvx + ky * dvy);
        vx[i] = nvx;
        vy[i] = nvy;
    }
}

/* The potential of R: Phi_i = sum_j A 2h eps(z) P(chi) G(q), G(q) = int_q^1 (1 - s)/sqrt(s) ds
 * = 4/3 - 2 sqrt(q) + 2/3 q^(3/2), so that -dPhi/dpsi = A eps(z) P (1 - q)/sqrt(q) is the force
 * along the normal. eps(u_n) (and the receding form) depend on the velocity and hold no energy;
 * the small variations of eps(z), P and (Tait) the particle's A across its path are left out,
 * as the force leaves them out. Summed serially over a cell list of the current positions. */
static double energy(const sph_world *w)
{
    const repulsive_state *rs = w->wall_state;
    const repulsive_params *pm = w->wall_params;
    const int nf = w->n_fluid;
    const double h = w->h, db = pm->spacing * w->d0;
    const double head_scale = dynamic_head_scale(w, rs);
    double lo[SPH_MAX_DIM] = {0}, hi[SPH_MAX_DIM] = {0}, cell[SPH_MAX_DIM];
    sph_particle_box(w, lo, hi); /* the step's own box, so a blown-up world gives the domain */
    sph_cell_size(h, cell);
    sph_grid g;
    memset(&g, 0, sizeof g);
    /* with the periodic images of the last rate evaluation */
    if (sph_grid_build(&g, 2, (const double *const *)w->pos, sph_entry_count(w), lo, hi, cell, 1)) return NAN;
    const int *src = w->source;
    const double *x = w->pos[0], *y = w->pos[1], *vx = w->vel[0], *vy = w->vel[1];
    const double *nx = rs->wp.normal[0], *ny = rs->wp.normal[1];
    double total = 0.0;
    for (int i = 0; i < nf; i++) {
        const cell_block b = block_of(&g, i);
        const double ez = eps_z(rs, pm, y[i]), ci = sph_eos_sound_speed(w, w->rho[i]);
        const double A2h = pm->coef * ci * ci * rs->inv_beta * rs->inv_beta / h * 2.0 * h;
        double phi = 0.0;
        for (int yy = b.y0; yy <= b.y1; yy++) {
            const int kb = g.cell_start[yy * b.ncx + b.x0], ke = g.cell_start[yy * b.ncx + b.x1 + 1];
            for (int kk = kb; kk < ke; kk++) {
                const int j = g.index[kk], q = src[j] - nf;
                if (q < 0) continue;
                double qq, P;
                if (!in_reach(x[i] - x[j], y[i] - y[j], nx[q], ny[q], h, db, &qq, &P)) continue;
                const double sq = sqrt(qq);
                const double e = pm->eps_z == EPS_Z_WALL
                                     ? eps_z_wall(rs, q, y[i], (vx[j] * vx[j] + vy[j] * vy[j]) * head_scale)
                                     : ez;
                phi += e * P * (4.0 / 3.0 - 2.0 * sq + 2.0 / 3.0 * qq * sq);
            }
        }
        total += w->mass[i] * A2h * phi;
    }
    sph_grid_free(&g);
    return total;
}

/* ---- 3D (w->dim == 3): the same force law on sheets of wall particles; the 2D code above is untouched ---- */

/* a point's height along the vertical `up` */
static inline double height3(const double up[3], const double p[3])
{
    return p[0] * up[0] + p[1] * up[1] + p[2] * up[2];
}

static inline double gravity_norm3(const sph_world *w)
{
    const double *g = w->gravity_def;
    return sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
}

/* 3D: one sheet of wall particles `depth` behind each rectangle, a square lattice of Db along both
 * edges (sph_wall_particles_place, as the dynamic wall's sheets), running one spacing past the edges
 * so that the weights sum to 1 up to an edge; heights (eps(z), h_SWL) along up = -g/|g|, +z without
 * gravity. */
static sph_status init3(sph_world *w, repulsive_state *rs)
{
    const repulsive_params *pm = w->wall_params;
    const double g = gravity_norm3(w);
    for (int d = 0; d < 3; d++) rs->up[d] = g > 0.0 ? -w->gravity_def[d] / g : (d == 2 ? 1.0 : 0.0);
    double top = -INFINITY, bot = INFINITY;
    for (int i = 0; i < w->n_fluid; i++) {
        double p[3];
        sph_pos3(w, i, p);
        const double z = height3(rs->up, p);
        top = fmax(top, z);
        bot = fmin(bot, z);
    }
    rs->surface = top + 0.5 * w->d0;
    rs->depth = top - bot + w->d0;
    const double db = pm->spacing * w->d0, depth = pm->depth * w->d0;
    const int first = w->n;
    /* each wall particle stands for Db x Db x d0 of wall (it takes part in no sum) */
    sph_status st = sph_wall_particles_place(w, &rs->wp, db, 1, depth, 0.0, 0.0, depth + db, w->rho0 * db * db * w->d0);
    if (st) return st;
    if (!(rs->rects = malloc((size_t)(w->n_walls ? w->n_walls : 1) * sizeof(sph_rect))))
        return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the repulsive wall's frames");
    for (int k = 0; k < w->n_walls; k++) rs->rects[k] = sph_rect_of(&w->walls[k]);
    const int nb = rs->wp.count;
    rs->bottom = INFINITY;
    for (int q = 0; q < nb; q++) {
        double p[3];
        sph_pos3(w, first + q, p);
        rs->bottom = fmin(rs->bottom, height3(rs->up, p));
    }
    if (!(rs->eps_wall = malloc((size_t)(nb ? nb : 1) * sizeof(double))))
        return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the wall particles' eps(z)");
    rs->swl = top - rs->bottom;
    for (int q = 0; q < nb; q++) {
        double p[3];
        sph_pos3(w, first + q, p);
        const double e = fabs(1.0 - (height3(rs->up, p) - rs->bottom) / rs->swl);
        rs->eps_wall[q] = !(e <= 1.0 - 0.02) ? -1.0 : e;
    }
    if (pm->drag == DRAG_IMPLICIT) {
        const size_t nf = (size_t)(w->n_fluid ? w->n_fluid : 1);
        double **arr[9] = {&rs->kxx, &rs->kxy, &rs->kyy, &rs->kxz, &rs->kyz, &rs->kzz,
                           &rs->v_prev[0], &rs->v_prev[1], &rs->v_prev_z};
        for (int a = 0; a < 9; a++)
            if (!(*arr[a] = calloc(nf, sizeof(double))))
                return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the repulsive wall's implicit drag");
    }
    rs->inv_beta = 1.0;
    if (pm->scale == SCALE_SWL) {
        if (!(g > 0.0) || !(rs->swl > 0.0))
            return sph_fail(w, SPH_ERR_INVALID,
                            "wall repulsive scale = swl: needs gravity and fluid above the floor sheet (beta = c0 / "
                            "(10 sqrt(|g| h_SWL))); gravity is %g m/s^2, h_SWL %g m",
                            g, rs->swl);
        rs->inv_beta = 10.0 * sqrt(g * rs->swl) / w->c;
    }
    return SPH_OK;
}

static double dynamic_head_scale3(const sph_world *w, const repulsive_state *rs)
{
    const double g = gravity_norm3(w);
    return g > 0.0 && rs->swl > 0.0 ? 1.0 / (2.0 * g * rs->swl) : 0.0;
}

/* 3D: is the fluid particle at d from a wall particle of normal n on the rectangle r within its reach
 * (0 < psi < 2h, |chi1| < Db and |chi2| < Db, chi1 and chi2 the tangential distances along the
 * rectangle's two edges)? Then q = psi / 2h (floored) and P = P(chi1) P(chi2). */
static inline int in_reach3(const double d[3], const double n[3], const sph_rect *r, double h, double db, double *q,
                            double *P)
{
    const double psi = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    if (psi <= 0.0 || psi >= 2.0 * h) return 0;
    const double chi1 = fabs(d[0] * r->e1[0] + d[1] * r->e1[1] + d[2] * r->e1[2]);
    const double chi2 = fabs(d[0] * r->e2[0] + d[1] * r->e2[1] + d[2] * r->e2[2]);
    if (chi1 >= db || chi2 >= db) return 0;
    *q = fmax(psi / (2.0 * h), 1e-3);
    *P = 0.25 * (1.0 + cos(SPH_PI * chi1 / db)) * (1.0 + cos(SPH_PI * chi2 / db));
    return 1;
}

/* the farthest a wall particle in reach can be: psi < 2h, |chi1|, |chi2| < Db (within the cell block,
 * which spans 2h either way along each axis, as in 2D) */
static inline double reach3(double h, double db) { return sqrt(4.0 * h * h + 2.0 * db * db); }

/* Can any wall particle reach p: is p within (-depth, 2h - depth) of some wall's plane (psi = l + depth
 * in (0, 2h) from its sheet; a millionth of h either way for the rounding)? A particle in the bulk is
 * not, and is skipped (3D has no count of the wall entries near a cell, sph_grid_walls_near). */
static inline int near_a_sheet(const repulsive_state *rs, int n_walls, const double p[3], double h, double depth)
{
    const double tol = 1e-6 * h;
    for (int k = 0; k < n_walls; k++) {
        const sph_rect *r = &rs->rects[k];
        const double l = (p[0] - r->a[0]) * r->n[0] + (p[1] - r->a[1]) * r->n[1] + (p[2] - r->a[2]) * r->n[2];
        if (l > -depth - tol && l < 2.0 * h - depth + tol) return 1;
    }
    return 0;
}

static void add_rates3(sph_world *w)
{
    repulsive_state *rs = w->wall_state;
    const int nf = w->n_fluid;
    const sph_grid *g = &w->grid;
    const repulsive_params *pm = w->wall_params;
    const double h = w->h, db = pm->spacing * w->d0, reach = reach3(h, db), depth = pm->depth * w->d0;
    const double inv_beta = sqrt(pm->coef / 0.01) * rs->inv_beta;
    const double ib2 = rs->inv_beta * rs->inv_beta;
    const double head_scale = dynamic_head_scale3(w, rs);
    const double *const *pos = (const double *const *)w->pos, *const *vel = (const double *const *)w->vel;
    const double *const nrm[3] = {rs->wp.normal[0], rs->wp.normal[1], rs->wp.normal[2]};
    const int *src = w->source, *wall = rs->wp.wall;
    const int implicit = rs->kxx && pm->receding;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        const double pi3[3] = {pos[0][i], pos[1][i], pos[2][i]}, vi[3] = {vel[0][i], vel[1][i], vel[2][i]};
        if (!near_a_sheet(rs, w->n_walls, pi3, h, depth)) { /* its sums would be zeros */
            if (implicit) rs->kxx[i] = rs->kxy[i] = rs->kyy[i] = rs->kxz[i] = rs->kyz[i] = rs->kzz[i] = 0.0;
            continue;
        }
        const double zi = height3(rs->up, pi3);
        const double ez = eps_z(rs, pm, zi);
        const double ci = sph_eos_sound_speed(w, w->rho[i]); /* SPHysics' cs(i) */
        const double A = pm->coef * ci * ci * ib2 / h, B = pm->receding ? ci * inv_beta / h : 0.0;
        double sa[3] = {0.0, 0.0, 0.0}, k6[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}; /* K: xx xy yy xz yz zz */
        const cell_block3 b = block_of3(g, i);
        SPH_FOR_SUPPORT3_KIND(g, b, pi3, reach, 1, kk) { /* the wall particles only */
            const int j = g->index[kk];
            const int q = src[j] - nf;
            const double d[3] = {pi3[0] - pos[0][j], pi3[1] - pos[1][j], pi3[2] - pos[2][j]};
            const double n[3] = {nrm[0][q], nrm[1][q], nrm[2][q]};
            double qq, P;
            if (!in_reach3(d, n, &rs->rects[wall[q]], h, db, &qq, &P)) continue;
            const double vj[3] = {vel[0][j], vel[1][j], vel[2][j]};
            const double un = (vi[0] - vj[0]) * n[0] + (vi[1] - vj[1]) * n[1] + (vi[2] - vj[2]) * n[2];
            const double R = (un > 0.0 ? A - B * un : A) * (1.0 - qq) / sqrt(qq);
            const double eu = un < 0.0 ? fmin(pm->eps_u * -un / w->c, 1.0) : 0.0;
            const double e = pm->eps_z == EPS_Z_WALL
                                 ? eps_z_wall(rs, q, zi, (vj[0] * vj[0] + vj[1] * vj[1] + vj[2] * vj[2]) * head_scale)
                                 : ez;
            const double f = R * P * (e + eu);
            for (int dd = 0; dd < 3; dd++) sa[dd] += f * n[dd];
            if (implicit && un > 0.0) { /* the drag's rate b: -B u_n (1 - q)/sqrt(q) P e = -b u_n */
                const double bk = B * (1.0 - qq) / sqrt(qq) * P * e;
                k6[0] += bk * n[0] * n[0];
                k6[1] += bk * n[0] * n[1];
                k6[2] += bk * n[1] * n[1];
                k6[3] += bk * n[0] * n[2];
                k6[4] += bk * n[1] * n[2];
                k6[5] += bk * n[2] * n[2];
            }
        }
        for (int dd = 0; dd < 3; dd++) w->rates.acc[dd][i] += sa[dd];
        if (implicit) {
            rs->kxx[i] = k6[0];
            rs->kxy[i] = k6[1];
            rs->kyy[i] = k6[2];
            rs->kxz[i] = k6[3];
            rs->kyz[i] = k6[4];
            rs->kzz[i] = k6[5];
            rs->v_prev[0][i] = w->vel_old[0][i];
            rs->v_prev[1][i] = w->vel_old[1][i];
            rs->v_prev_z[i] = w->vel_old[2][i];
        }
    }
}

/* 3D drag = implicit: verlet_implicit's update with the 3 x 3 K, (I + dt K) v^{n+1} = rhs solved by
 * its adjugate (symmetric positive definite: det >= 1) */
static void verlet_implicit3(sph_world *w, double dt, int euler)
{
    const repulsive_state *rs = w->wall_state;
    const repulsive_params *pm = w->wall_params;
    if (!rs->kxx || !pm->receding) return;
    const int nf = w->n_fluid;
    const double hdt2 = 0.5 * dt * dt;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        const double K[3][3] = {{rs->kxx[i], rs->kxy[i], rs->kxz[i]},
                                {rs->kxy[i], rs->kyy[i], rs->kyz[i]},
                                {rs->kxz[i], rs->kyz[i], rs->kzz[i]}};
        if (K[0][0] == 0.0 && K[1][1] == 0.0 && K[2][2] == 0.0) continue; /* K >= 0: then K = 0 */
        const double vn[3] = {w->vel_old[0][i], w->vel_old[1][i], w->vel_old[2][i]};
        const double vp[3] = {rs->v_prev[0][i], rs->v_prev[1][i], rs->v_prev_z[i]};
        double u[3], rhs[3], m[3][3];
        for (int a = 0; a < 3; a++) u[a] = euler ? vn[a] : 2.0 * vn[a] - vp[a];
        for (int a = 0; a < 3; a++) {
            rhs[a] = w->vel[a][i] + dt * (K[a][0] * u[0] + K[a][1] * u[1] + K[a][2] * u[2]);
            for (int c = 0; c < 3; c++) m[a][c] = (a == c ? 1.0 : 0.0) + dt * K[a][c];
        }
        const double c00 = m[1][1] * m[2][2] - m[1][2] * m[1][2], c01 = m[0][2] * m[1][2] - m[0][1] * m[2][2];
        const double c02 = m[0][1] * m[1][2] - m[0][2] * m[1][1], c11 = m[0][0] * m[2][2] - m[0][2] * m[0][2];
        const double c12 = m[0][1] * m[0][2] - m[0][0] * m[1][2], c22 = m[0][0] * m[1][1] - m[0][1] * m[0][1];
        const double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
        const double nv[3] = {(c00 * rhs[0] + c01 * rhs[1] + c02 * rhs[2]) / det,
                              (c01 * rhs[0] + c11 * rhs[1] + c12 * rhs[2]) / det,
                              (c02 * rhs[0] + c12 * rhs[1] + c22 * rhs[2]) / det};
        const double dv[3] = {vn[0] - nv[0], vn[1] - nv[1], vn[2] - nv[2]};
        for (int a = 0; a < 3; a++) {
            w->pos[a][i] += hdt2 * (K[a][0] * dv[0] + K[a][1] * dv[1] + K[a][2] * dv[2]);
            w->vel[a][i] = nv[a];
        }
    }
}

/* 3D: energy's potential, the same sum over a 3D cell list of the current positions */
static double energy3(const sph_world *w)
{
    const repulsive_state *rs = w->wall_state;
    const repulsive_params *pm = w->wall_params;
    const int nf = w->n_fluid;
    const double h = w->h, db = pm->spacing * w->d0, reach = reach3(h, db);
    const double head_scale = dynamic_head_scale3(w, rs);
    double lo[SPH_MAX_DIM] = {0}, hi[SPH_MAX_DIM] = {0}, cell[SPH_MAX_DIM];
    sph_particle_box(w, lo, hi);
    sph_cell_size(h, cell);
    sph_grid g;
    memset(&g, 0, sizeof g);
    if (sph_grid_build(&g, 3, (const double *const *)w->pos, sph_entry_count(w), lo, hi, cell, 1)) return NAN;
    const int *src = w->source, *wall = rs->wp.wall;
    const double *const *pos = (const double *const *)w->pos, *const *vel = (const double *const *)w->vel;
    double total = 0.0;
    for (int i = 0; i < nf; i++) {
        const double pi3[3] = {pos[0][i], pos[1][i], pos[2][i]};
        const double zi = height3(rs->up, pi3);
        const double ez = eps_z(rs, pm, zi), ci = sph_eos_sound_speed(w, w->rho[i]);
        const double A2h = pm->coef * ci * ci * rs->inv_beta * rs->inv_beta / h * 2.0 * h;
        double phi = 0.0;
        const cell_block3 b = block_of3(&g, i);
        SPH_FOR_SUPPORT3(&g, b, pi3, reach, kk) {
            const int j = g.index[kk], q = src[j] - nf;
            if (q < 0) continue;
            const double d[3] = {pi3[0] - pos[0][j], pi3[1] - pos[1][j], pi3[2] - pos[2][j]};
            const double n[3] = {rs->wp.normal[0][q], rs->wp.normal[1][q], rs->wp.normal[2][q]};
            double qq, P;
            if (!in_reach3(d, n, &rs->rects[wall[q]], h, db, &qq, &P)) continue;
            const double sq = sqrt(qq);
            const double v2 = vel[0][j] * vel[0][j] + vel[1][j] * vel[1][j] + vel[2][j] * vel[2][j];
            const double e = pm->eps_z == EPS_Z_WALL ? eps_z_wall(rs, q, zi, v2 * head_scale) : ez;
            phi += e * P * (4.0 / 3.0 - 2.0 * sq + 2.0 / 3.0 * qq * sq);
        }
        total += w->mass[i] * A2h * phi;
    }
    sph_grid_free(&g);
    return total;
}

static void add_rates_any(sph_world *w)
{
    if (w->dim == 3) add_rates3(w);
    else add_rates(w);
}

static void verlet_implicit_any(sph_world *w, double dt, int euler)
{
    if (w->dim == 3) verlet_implicit3(w, dt, euler);
    else verlet_implicit(w, dt, euler);
}

static double energy_any(const sph_world *w) { return w->dim == 3 ? energy3(w) : energy(w); }

const sph_wall_method sph_wall_repulsive = {
    .name = "repulsive",
    .doc = "Repulsive boundary particles (Monaghan & Kos 1999, SPHysics form): one row of wall particles "
           "(3D: one sheet) exerting a normal force, interpolated along the wall",
    .params = params,
    .n_params = (int)(sizeof params / sizeof params[0]),
    .params_size = sizeof(repulsive_params),
    .init = init,
    .destroy = destroy,
    .dims = SPH_DIMS_2D | SPH_DIMS_3D,
    .add_rates = add_rates_any,
    .energy = energy_any,
    .verlet_implicit = verlet_implicit_any,
};
