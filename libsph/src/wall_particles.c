/* Placing the wall particles of the particle methods (repulsive, dynamic)
 * from the same wall segments the non-discrete wall integrates over. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

void sph_wall_particles_free(sph_wall_particles *wp)
{
    free(wp->normal[0]);
    free(wp->normal[1]);
    free(wp->normal[2]);
    free(wp->wall);
    memset(wp, 0, sizeof *wp);
}

/* The sites placed so far (z: 3D only, 0 in 2D) and the wall of each. */
typedef struct candidates {
    int n, cap;
    double *x, *y, *z;
    int *wall;
} candidates;

static int push(candidates *c, double x, double y, double z, int wall)
{
    if (c->n == c->cap) {
        int cap = c->cap ? 2 * c->cap : 256;
        double **cols[3] = {&c->x, &c->y, &c->z};
        for (int d = 0; d < 3; d++) {
            double *nc = realloc(*cols[d], (size_t)cap * sizeof(double));
            if (!nc) return 0;
            *cols[d] = nc;
        }
        int *nw = realloc(c->wall, (size_t)cap * sizeof(int));
        if (!nw) return 0;
        c->wall = nw;
        c->cap = cap;
    }
    c->x[c->n] = x;
    c->y[c->n] = y;
    c->z[c->n] = z;
    c->wall[c->n] = wall;
    c->n++;
    return 1;
}

/* The sites, appended to the world as wall particles at rest on their walls (moving with them),
 * density rho0, mass `mass`; the candidates are freed. */
static sph_status store(sph_world *w, sph_wall_particles *wp, candidates *c, double mass, double depth, sph_status st)
{
    const int keep = c->n, dim = w->dim;
    if (!st) {
        const int first = w->n;
        const double *cols[3] = {c->x, c->y, c->z};
        wp->count = keep;
        for (int d = 0; d < dim; d++) wp->normal[d] = malloc((size_t)(keep ? keep : 1) * sizeof(double));
        wp->wall = malloc((size_t)(keep ? keep : 1) * sizeof(int));
        int ok = wp->wall != NULL;
        for (int d = 0; d < dim; d++) ok = ok && wp->normal[d];
        if (!ok)
            st = sph_fail(w, SPH_ERR_NOMEM, "out of memory for wall particles");
        else if (!(st = sph_world_add_particles(w, keep))) {
            for (int q = 0; q < keep; q++) {
                const sph_wall_segment *s = &w->walls[c->wall[q]];
                const int i = first + q;
                for (int d = 0; d < dim; d++) {
                    w->pos[d][i] = cols[d][q];
                    w->vel[d][i] = s->velocity[d];
                    wp->normal[d][q] = s->normal[d];
                }
                w->rho[i] = w->rho0;
                w->mass[i] = mass;
                w->gamma[i] = 1.0;
                wp->wall[q] = c->wall[q];
            }
            w->wall_row_depth = depth; /* a fluid particle behind this row has gone through the wall (sph_loss) */
        }
    }
    free(c->x);
    free(c->y);
    free(c->z);
    free(c->wall);
    return st;
}

/* Periodic x: site (x, y, z) moved into the period, or 0 where it lies more than spacing/2 outside
 * it or a site placed before lies within spacing/2 of it across a side (the first of two sites a
 * period apart is kept). 2D passes z = 0 for every site. */
static int into_period(const sph_world *w, const candidates *c, double *x, double y, double z, double spacing)
{
    const double plo = w->period_lo, phi = w->period_hi, period = phi - plo;
    if (*x < plo - 0.5 * spacing || *x >= phi + 0.5 * spacing) return 0;
    *x = *x < plo ? *x + period : *x >= phi ? *x - period : *x;
    for (int q = 0; q < c->n; q++) {
        double dx = c->x[q] - *x;
        dx -= period * round(dx / period); /* the nearer of the two across a side */
        const double dz = w->dim == 3 ? c->z[q] - z : 0.0;
        if (w->dim == 3 ? dx * dx + (c->y[q] - y) * (c->y[q] - y) + dz * dz < 0.25 * spacing * spacing
                        : hypot(dx, c->y[q] - y) < 0.5 * spacing)
            return 0;
    }
    return 1;
}

/* The wall particles of the 3D walls: on each rectangle `layers` sheets, sheet k at depth + k gap behind
 * it, a square lattice of `spacing` along both edges, centred on the face and shifted by k stagger
 * along both; pass 0 places the sites over the face, pass 1 those past its edges (up to `overrun`),
 * kept only inside the solid and clear of the sites placed (spacing/2), which fills the edges and
 * corners where faces meet. */
static sph_status place3(sph_world *w, sph_wall_particles *wp, double spacing, int layers, double depth, double gap,
                         double stagger, double overrun, double mass)
{
    double total = 0.0;
    for (int k = 0; k < w->n_walls; k++) {
        const sph_rect r = sph_rect_of(&w->walls[k]);
        total += ((r.len1 + 2.0 * overrun) / spacing + 4.0) * ((r.len2 + 2.0 * overrun) / spacing + 4.0);
    }
    total *= layers;
    if (!(total < 16777216.0))
        return sph_fail(w, SPH_ERR_INVALID, "the walls would need %.3g wall particles at a spacing of %g m (at most 2^24)",
                        total, spacing);
    candidates c = {0};
    sph_status st = SPH_OK;
    const int extra = (int)ceil(overrun / spacing - 1e-9) + 1;
    for (int pass = 0; pass < 2 && !st; pass++)
        for (int k = 0; k < w->n_walls && !st; k++) {
            const sph_rect r = sph_rect_of(&w->walls[k]);
            const int n1 = (int)floor(r.len1 / spacing + 1e-9), n2 = (int)floor(r.len2 / spacing + 1e-9);
            const double first1 = 0.5 * (r.len1 - n1 * spacing) + 0.5 * spacing;
            const double first2 = 0.5 * (r.len2 - n2 * spacing) + 0.5 * spacing;
            for (int row = 0; row < layers && !st; row++) {
                const double shift = fmod(row * stagger, spacing), behind = depth + row * gap;
                for (int m1 = -extra; m1 < n1 + extra && !st; m1++)
                    for (int m2 = -extra; m2 < n2 + extra && !st; m2++) {
                        const double u = first1 + m1 * spacing + shift, v = first2 + m2 * spacing + shift;
                        const int beyond = u < 0.0 || u > r.len1 || v < 0.0 || v > r.len2;
                        const double tol = 1e-9 * spacing;
                        if (beyond != pass || u < -overrun - tol || u > r.len1 + overrun + tol || v < -overrun - tol ||
                            v > r.len2 + overrun + tol)
                            continue;
                        double p[3];
                        for (int d = 0; d < 3; d++) p[d] = r.a[d] + u * r.e1[d] + v * r.e2[d] - behind * r.n[d];
                        int kk;
                        double l;
                        if (!sph_point_behind_walls3(w, p, &kk, &l)) continue;
                        if (w->periodic_x && !into_period(w, &c, &p[0], p[1], p[2], spacing)) continue;
                        if (beyond) {
                            int clash = 0;
                            for (int q = 0; q < c.n && !clash; q++) {
                                const double dx = c.x[q] - p[0], dy = c.y[q] - p[1], dz = c.z[q] - p[2];
                                clash = dx * dx + dy * dy + dz * dz < 0.25 * spacing * spacing;
                            }
                            if (clash) continue;
                        }
                        if (!push(&c, p[0], p[1], p[2], k))
                            st = sph_fail(w, SPH_ERR_NOMEM, "out of memory for wall particles");
                    }
            }
        }
    return store(w, wp, &c, mass, depth, st);
}

sph_status sph_wall_particles_place(sph_world *w, sph_wall_particles *wp, double spacing, int layers, double depth,
                                    double gap, double stagger, double overrun, double mass)
{
    /* refuse before placing anything: a spacing and a mass that are numbers
     * (a huge spacing overflows sp x gap), and a count that fits an int, with room */
    if (!(isfinite(spacing) && spacing > 0.0 && isfinite(mass) && mass > 0.0))
        return sph_fail(w, SPH_ERR_INVALID, "wall particles at a spacing of %g m would have a mass of %g kg: not positive "
                        "and finite", spacing, mass);
    /* periodic x: a plate's rows are kept inside the period (their images do the rest, periodic.c),
     * which stays a lattice across the sides only for a whole number of spacings per period */
    const double period = w->period_hi - w->period_lo;
    if (w->periodic_x && fabs(period / spacing - round(period / spacing)) > 1e-6 * fmax(1.0, period / spacing))
        return sph_fail(w, SPH_ERR_INVALID, "periodic x: the period %g m (def.periodic_hi[0] - def.periodic_lo[0]) is "
                        "not a whole number of wall particle spacings (%g m)", period, spacing);
    if (w->dim == 3) return place3(w, wp, spacing, layers, depth, gap, stagger, overrun, mass);
    double total = 0.0;
    for (int k = 0; k < w->n_walls; k++) {
        const sph_wall_segment *s = &w->walls[k];
        total += (hypot(s->b[0] - s->a[0], s->b[1] - s->a[1]) + 2.0 * overrun) / spacing + 4.0;
    }
    total *= layers;
    if (!(total < 16777216.0))
        return sph_fail(w, SPH_ERR_INVALID, "the walls would need %.3g wall particles at a spacing of %g m (at most 2^24)",
                        total, spacing);
    const int periodic = w->periodic_x;
    candidates c = {0};
    sph_status st = SPH_OK;
    /* pass 0 places the rows along the walls, pass 1 their overruns past the
     * ends, each kept only inside the solid and clear of the particles placed */
    for (int pass = 0; pass < 2; pass++)
        for (int k = 0; k < w->n_walls && !st; k++) {
            const sph_wall_segment *s = &w->walls[k];
            const double tx0 = s->b[0] - s->a[0], ty0 = s->b[1] - s->a[1], len = hypot(tx0, ty0);
            const double tx = tx0 / len, ty = ty0 / len, nx = s->normal[0], ny = s->normal[1];
            const int along = (int)floor(len / spacing + 1e-9);
            /* a row's particles sit at (m + 1/2) spacing, centred on the wall */
            const double first = 0.5 * (len - along * spacing) + 0.5 * spacing;
            const int extra = (int)ceil(overrun / spacing - 1e-9) + 1;
            for (int row = 0; row < layers && !st; row++) {
                const double shift = fmod(row * stagger, spacing);
                for (int m = -extra; m < along + extra; m++) {
                    const double u = first + m * spacing + shift;
                    const int beyond = u < 0.0 || u > len;
                    if (beyond != pass || u < -overrun - 1e-9 * spacing || u > len + overrun + 1e-9 * spacing)
                        continue;
                    const double behind = depth + row * gap;
                    double px = s->a[0] + u * tx - behind * nx;
                    const double py = s->a[1] + u * ty - behind * ny;
                    int kk;
                    double l;
                    /* behind its own wall a row can still be in front of another at a
                     * solid corner sharper than 90 degrees (a wedge's apex): not in the fluid */
                    if (!sph_point_behind_walls(w, px, py, &kk, &l)) continue;
                    if (periodic && !into_period(w, &c, &px, py, 0.0, spacing)) continue;
                    if (beyond) {
                        int clash = 0;
                        for (int q = 0; q < c.n && !clash; q++)
                            clash = hypot(c.x[q] - px, c.y[q] - py) < 0.5 * spacing;
                        if (clash) continue;
                    }
                    if (!push(&c, px, py, 0.0, k)) st = sph_fail(w, SPH_ERR_NOMEM, "out of memory for wall particles");
                }
            }
        }
    return store(w, wp, &c, mass, depth, st);
}

/* 3D: sph_wall_safety_force's push (below) from each rectangle's plane, on a particle whose foot lies
 * within the rectangle. */
static void safety_force3(sph_world *w, double coef)
{
    const int nf = w->n_fluid, nw = w->n_walls;
    const double r0 = 0.5 * w->d0, D = coef * w->c * w->c, deepest = -w->wall_row_depth;
    const double *const *pos = (const double *const *)w->pos;
    double *const *acc = w->rates.acc;
    const sph_wall_segment *walls = w->walls;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        const double p[3] = {pos[0][i], pos[1][i], pos[2][i]};
        double f3[3] = {0.0, 0.0, 0.0};
        for (int k = 0; k < nw; k++) {
            const sph_rect r = sph_rect_of(&walls[k]);
            double u, v, l;
            sph_rect_coords(&r, p, &u, &v, &l);
            if (l >= r0 || l < deepest) continue;
            if (u < 0.0 || u > r.len1 || v < 0.0 || v > r.len2) continue; /* its foot off this rectangle */
            const double le = l > 0.5 * r0 ? l : 0.5 * r0, q = r0 / le, q2 = q * q;
            const double f = D * (q2 * q2 - q2) / le; /* Monaghan (1994)'s form, p1 = 4, p2 = 2 */
            for (int d = 0; d < 3; d++) f3[d] += f * r.n[d];
        }
        for (int d = 0; d < 3; d++) acc[d][i] += f3[d];
    }
}

/* A safety force against particles creeping into a wall of particles whose
 * pressure is extrapolated from the fluid (adami's `safety`; the non-discrete wall's, whose approach terms slow
 * a particle only as it moves, is the same push): there the wall's
 * pressure term and the fluid's nearly cancel on a particle that the fluid
 * behind pushes slowly in (issue 14: 0.1 to 1 % of either term, at positive
 * pressure), and nothing stiffens as it goes. The boundary force of
 * Monaghan (1994, J. Comput. Phys. 110, 399-406) in its Lennard-Jones form, from the wall
 * line instead of from boundary particles:
 *   a_i += D [(r0/l)^p1 - (r0/l)^p2] / l  n,   0 < l < r0,
 * l the particle's distance from the line (its foot within the segment),
 * n the wall's normal, r0 = d0/2 (the fluid's first row: zero at rest),
 * D = coef c^2; p1 = 4, p2 = 2, decided: the (12, 4) often used with this
 * form pushes 340 times harder at l = r0/2 (a force-limited step 18 times
 * smaller) and the creep needs only ~1 m/s^2. Below l = r0/2
 * (and behind the line, to the wall particles' first row, where the loss
 * rule takes over) it holds its value at r0/2, so that a particle already
 * behind the line is pushed out at a bounded rate. */
void sph_wall_safety_force(sph_world *w, double coef)
{
    if (!(coef > 0.0)) return;
    if (w->dim == 3) {
        safety_force3(w, coef);
        return;
    }
    const int nf = w->n_fluid, nw = w->n_walls;
    const double r0 = 0.5 * w->d0, D = coef * w->c * w->c, deepest = -w->wall_row_depth;
    const double *x = w->pos[0], *y = w->pos[1];
    double *ax = w->rates.acc[0], *ay = w->rates.acc[1];
    const sph_wall_segment *walls = w->walls;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        double fx = 0.0, fy = 0.0;
        for (int k = 0; k < nw; k++) {
            const sph_wall_segment *s = &walls[k];
            const double nx = s->normal[0], ny = s->normal[1];
            const double l = (x[i] - s->a[0]) * nx + (y[i] - s->a[1]) * ny;
            if (l >= r0 || l < deepest) continue;
            const double tx = s->b[0] - s->a[0], ty = s->b[1] - s->a[1];
            const double u = (x[i] - s->a[0]) * tx + (y[i] - s->a[1]) * ty;
            if (u < 0.0 || u > tx * tx + ty * ty) continue; /* its foot off this segment */
            const double le = l > 0.5 * r0 ? l : 0.5 * r0, q = r0 / le, q2 = q * q;
            const double f = D * (q2 * q2 - q2) / le; /* Monaghan (1994)'s form, p1 = 4, p2 = 2 */
            fx += f * nx;
            fy += f * ny;
        }
        ax[i] += fx;
        ay[i] += fy;
    }
}
