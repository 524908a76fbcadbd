/* The world: defaults, validation of a def, memory, accessors, checkpoints. */
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "internal.h"

/* def.n_threads above this is refused (docs/hardening.md, D3) */
#define SPH_MAX_THREADS 1024

/* sph.h's version, changed whenever results change (the last bits included):
 * a sweep's keys hold it */
#define SPH_STR_(x) #x
#define SPH_STR(x) SPH_STR_(x)
const char *sph_version(void)
{
    return SPH_STR(SPH_VERSION_MAJOR) "." SPH_STR(SPH_VERSION_MINOR) "." SPH_STR(SPH_VERSION_PATCH);
}

const char *sph_status_name(sph_status st)
{
    switch (st) {
    case SPH_OK: return "SPH_OK";
    case SPH_ERR_INVALID: return "SPH_ERR_INVALID";
    case SPH_ERR_NOMEM: return "SPH_ERR_NOMEM";
    case SPH_ERR_UNSUPPORTED: return "SPH_ERR_UNSUPPORTED";
    case SPH_ERR_BLOWUP: return "SPH_ERR_BLOWUP";
    case SPH_ERR_STATE: return "SPH_ERR_STATE";
    }
    return "unknown status";
}

sph_world_def sph_default_world_def(void)
{
    sph_world_def d;
    memset(&d, 0, sizeof d);
    d.dim = 2;
    d.h_over_d0 = 1.2;  /* paper Sec. 1 */
    d.rho0 = 1000.0;
    d.gravity[1] = -9.81;
    d.viscosity = SPH_VISCOSITY_EDDY;
    d.eddy_a = 0.01;    /* Table 1 */
    d.artificial_alpha = 0.01;
    d.laminar_nu = 1e-6;
    d.sps_smagorinsky = 0.12;
    d.sps_blin = 0.0066;
    d.diffusion = 0.4;  /* Eq. 16 */
    d.visc_eps = 0.1;
    d.eos = SPH_EOS_LINEAR;
    d.kernel = SPH_KERNEL_CUBIC;
    d.momentum_form = SPH_MOMENTUM_RHO2;
    d.continuity_form = SPH_CONTINUITY_MASS;
    d.tensile = 0;
    d.tait_gamma = 7.0;
    d.xsph = 0.0;
    d.loss = SPH_LOSS_WALL_PARTICLES;
    d.dt_rule = SPH_DT_LIBSPH;
    d.integrator = SPH_INTEGRATOR_VERLET;
    d.verlet_euler_every = 40;
    d.verlet_dufort_frankel = 1;
    d.diffusion_hydrostatic = 1;
    d.cfl = 0.2;
    d.force_cfl = 0.25;
    d.visc_cfl = 0.125;
    d.wall_method = "nondiscrete";
    d.cookie = SPH_DEF_COOKIE;
    return d;
}

sph_status sph_fail(sph_world *w, sph_status st, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(w->message, sizeof w->message, fmt, ap);
    va_end(ap);
    w->status = st;
    return st;
}

sph_status sph_reject(sph_world *w, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(w->message, sizeof w->message, fmt, ap);
    va_end(ap);
    return SPH_ERR_INVALID;
}

static const char *const field_names[SPH_FIELD_COUNT] = {
    "x", "y", "z", "vx", "vy", "vz", "rho", "p", "mass", "ax", "ay", "az", "drho", "gamma"};

/* The array behind a field, or NULL when the field does not exist in this dim. */
static double *field_array(const sph_world *w, sph_field f)
{
    switch (f) {
    case SPH_FIELD_X: case SPH_FIELD_Y: case SPH_FIELD_Z:
        return (int)(f - SPH_FIELD_X) < w->dim ? w->pos[f - SPH_FIELD_X] : NULL;
    case SPH_FIELD_VX: case SPH_FIELD_VY: case SPH_FIELD_VZ:
        return (int)(f - SPH_FIELD_VX) < w->dim ? w->vel[f - SPH_FIELD_VX] : NULL;
    case SPH_FIELD_AX: case SPH_FIELD_AY: case SPH_FIELD_AZ:
        return (int)(f - SPH_FIELD_AX) < w->dim ? w->rates.acc[f - SPH_FIELD_AX] : NULL;
    case SPH_FIELD_RHO: return w->rho;
    case SPH_FIELD_P: return w->p;
    case SPH_FIELD_MASS: return w->mass;
    case SPH_FIELD_DRHO: return w->rates.drho;
    case SPH_FIELD_GAMMA: return w->gamma;
    default: return NULL;
    }
}

/* Every per-particle array, for (re)allocation and checkpoints. */
static int particle_arrays(sph_world *w, double ***out)
{
    int k = 0;
    for (int d = 0; d < w->dim; d++) {
        out[k++] = &w->pos[d];
        out[k++] = &w->vel[d];
        out[k++] = &w->pos_old[d];
        out[k++] = &w->vel_old[d];
        out[k++] = &w->rates.acc[d];
    }
    out[k++] = &w->rho;
    out[k++] = &w->rho_old;
    out[k++] = &w->p;
    out[k++] = &w->mass;
    out[k++] = &w->rates.drho;
    out[k++] = &w->gamma;
    out[k++] = &w->rates.diff_diag;
    return k;
}
#define SPH_MAX_ARRAYS (5 * SPH_MAX_DIM + 7)

sph_status sph_world_reserve(sph_world *w, int total)
{
    if (total <= w->capacity) return SPH_OK;
    double **arr[SPH_MAX_ARRAYS];
    int na = particle_arrays(w, arr);
    for (int a = 0; a < na; a++) {
        double *q = realloc(*arr[a], (size_t)total * sizeof(double));
        if (!q) return sph_fail(w, SPH_ERR_NOMEM, "out of memory for %d particles", total);
        memset(q + w->capacity, 0, (size_t)(total - w->capacity) * sizeof(double));
        *arr[a] = q;
    }
    w->capacity = total;
    return SPH_OK;
}

sph_status sph_world_add_particles(sph_world *w, int count)
{
    if (count < 0) return sph_reject(w, "cannot add %d particles", count);
    if (count > INT_MAX - w->n) /* the count is an int */
        return sph_fail(w, SPH_ERR_NOMEM, "%d + %d particles is more than one world holds", w->n, count);
    const int need = w->n + count;
    sph_status st = sph_world_reserve(w, need);
    if (st) return st;
    double **arr[SPH_MAX_ARRAYS];
    int na = particle_arrays(w, arr);
    for (int a = 0; a < na; a++) memset(*arr[a] + w->n, 0, (size_t)count * sizeof(double));
    w->n = need;
    return SPH_OK;
}

static int finite3(const double *v, int dim)
{
    for (int d = 0; d < dim; d++)
        if (!isfinite(v[d])) return 0;
    return 1;
}

/* Checks a positive finite parameter. */
#define NEED_POSITIVE(field)                                                                  \
    do {                                                                                      \
        if (!(isfinite(def->field) && def->field > 0.0))                                      \
            return sph_fail(w, SPH_ERR_INVALID, "def." #field " must be positive and finite, " \
                            "got %g", def->field);                                             \
    } while (0)
#define NEED_NONNEGATIVE(field)                                                                   \
    do {                                                                                          \
        if (!(isfinite(def->field) && def->field >= 0.0))                                         \
            return sph_fail(w, SPH_ERR_INVALID, "def." #field " must be finite and >= 0, got %g", \
                            def->field);                                                          \
    } while (0)

sph_ztext sph_z_text(const sph_world *w, int i)
{
    sph_ztext t = {""};
    if (w->dim == 3) snprintf(t.s, sizeof t.s, ", %g", w->pos[2][i]);
    return t;
}

/* What 3D worlds do not do yet: refused as SPH_ERR_UNSUPPORTED, naming the field. */
static sph_status refuse_unsupported_3d(sph_world *w, const sph_world_def *def)
{
    if (def->dim != 3) return SPH_OK;
    const sph_wall_method *m = sph_find_wall_method(def->wall_method);
    if (!(m->dims & SPH_DIMS_3D)) {
        char names[256] = "";
        for (int i = 0; i < sph_wall_method_count(); i++)
            if (sph_wall_method_dims(i) & SPH_DIMS_3D) {
                strncat(names, names[0] ? ", " : "", sizeof names - strlen(names) - 1);
                strncat(names, sph_wall_method_name(i), sizeof names - strlen(names) - 1);
            }
        return sph_fail(w, SPH_ERR_UNSUPPORTED, "def.wall_method '%s' is 2D only for now; in 3D: %s", m->name, names);
    }
    return SPH_OK;
}

/* A 3D wall: a rectangle with two perpendicular edges of positive length and a unit normal
 * perpendicular to both (sph_wall_segment). */
static sph_status validate_rect(sph_world *w, const sph_wall_segment *s, int k, double d0)
{
    if (!finite3(s->span, 3))
        return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d].span has a value that is not finite", k);
    const double t[3] = {s->b[0] - s->a[0], s->b[1] - s->a[1], s->b[2] - s->a[2]};
    const double l1 = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    const double l2 = sqrt(s->span[0] * s->span[0] + s->span[1] * s->span[1] + s->span[2] * s->span[2]);
    if (!isfinite(l1) || !isfinite(l2))
        return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d] is too large: an edge's length overflows", k);
    if (!(l1 > 1e-12 * d0) || !(l2 > 1e-12 * d0))
        return sph_fail(w, SPH_ERR_INVALID,
                        "def.walls[%d] has an edge of zero length (|b - a| = %g m, |span| = %g m): a 3D wall is the "
                        "rectangle a + s (b - a) + t span", k, l1, l2);
    const double nn = sqrt(s->normal[0] * s->normal[0] + s->normal[1] * s->normal[1] + s->normal[2] * s->normal[2]);
    if (fabs(nn - 1.0) > 1e-9)
        return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d].normal is not a unit vector (length %.12g)", k, nn);
    const double e12 = t[0] * s->span[0] + t[1] * s->span[1] + t[2] * s->span[2];
    if (fabs(e12) > 1e-9 * l1 * l2)
        return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d]: the edges b - a and span are not perpendicular", k);
    const double n1 = t[0] * s->normal[0] + t[1] * s->normal[1] + t[2] * s->normal[2];
    const double n2 = s->span[0] * s->normal[0] + s->span[1] * s->normal[1] + s->span[2] * s->normal[2];
    if (fabs(n1) > 1e-9 * l1 || fabs(n2) > 1e-9 * l2)
        return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d].normal is not perpendicular to the wall's edges", k);
    if (!(isfinite(s->roughness) && s->roughness >= 0.0))
        return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d].roughness must be finite and >= 0, got %g", k,
                        s->roughness);
    return SPH_OK;
}

static sph_status validate_def(sph_world *w, const sph_world_def *def)
{
    if (def->cookie != SPH_DEF_COOKIE)
        return sph_fail(w, SPH_ERR_INVALID, "def was not initialised with sph_default_world_def()");
    if (def->dim != 2 && def->dim != 3) return sph_fail(w, SPH_ERR_INVALID, "def.dim must be 2 or 3, got %d", def->dim);
    const int dim = def->dim;
    NEED_POSITIVE(d0);
    NEED_POSITIVE(h_over_d0);
    NEED_POSITIVE(rho0);
    NEED_NONNEGATIVE(sound_speed);
    if (!finite3(def->gravity, dim))
        return sph_fail(w, SPH_ERR_INVALID, "def.gravity must be finite");
    if (!sph_viscosity_name((int)def->viscosity))
        return sph_fail(w, SPH_ERR_INVALID, "def.viscosity %d is not a known viscosity", (int)def->viscosity);
    NEED_NONNEGATIVE(eddy_a);
    NEED_NONNEGATIVE(artificial_alpha);
    NEED_NONNEGATIVE(laminar_nu);
    NEED_NONNEGATIVE(sps_smagorinsky);
    NEED_NONNEGATIVE(sps_blin);
    if (def->shepard_every < 0)
        return sph_fail(w, SPH_ERR_INVALID, "def.shepard_every must be >= 0, got %d", def->shepard_every);
    NEED_NONNEGATIVE(diffusion);
    NEED_POSITIVE(visc_eps);
    if (!sph_eos_name((int)def->eos))
        return sph_fail(w, SPH_ERR_INVALID, "def.eos %d is not a known equation of state", (int)def->eos);
    if (!sph_kernel_name((int)def->kernel))
        return sph_fail(w, SPH_ERR_INVALID, "def.kernel %d is not a known kernel (0 = cubic, 1 = wendland)",
                        (int)def->kernel);
    if (!(def->tait_gamma >= 1.0 && def->tait_gamma <= 20.0))
        return sph_fail(w, SPH_ERR_INVALID, "def.tait_gamma must be in [1, 20], got %g", def->tait_gamma);
    if (!sph_dt_rule_name((int)def->dt_rule))
        return sph_fail(w, SPH_ERR_INVALID, "def.dt_rule %d is not a known time-step rule", (int)def->dt_rule);
    if (!sph_loss_name((int)def->loss))
        return sph_fail(w, SPH_ERR_INVALID, "def.loss %d is not a known loss rule", (int)def->loss);
    if (!sph_momentum_form_name((int)def->momentum_form))
        return sph_fail(w, SPH_ERR_INVALID, "def.momentum_form %d is not a known form (0 = rho2, 1 = rho-product)",
                        (int)def->momentum_form);
    if (!sph_continuity_form_name((int)def->continuity_form))
        return sph_fail(w, SPH_ERR_INVALID,
                        "def.continuity_form %d is not a known form (0 = mass, 1 = density-ratio)",
                        (int)def->continuity_form);
    if (def->tensile != 0 && def->tensile != 1)
        return sph_fail(w, SPH_ERR_INVALID, "def.tensile must be 0 or 1, got %d", def->tensile);
    if (!(def->xsph >= 0.0 && def->xsph <= 1.0))
        return sph_fail(w, SPH_ERR_INVALID, "def.xsph must be in [0, 1], got %g", def->xsph);
    if (def->diffusion_hydrostatic != 0 && def->diffusion_hydrostatic != 1)
        return sph_fail(w, SPH_ERR_INVALID, "def.diffusion_hydrostatic must be 0 or 1, got %d",
                        def->diffusion_hydrostatic);
    if (!sph_integrator_name((int)def->integrator))
        return sph_fail(w, SPH_ERR_INVALID, "def.integrator %d is not a known integrator", (int)def->integrator);
    if (def->verlet_euler_every < 1)
        return sph_fail(w, SPH_ERR_INVALID, "def.verlet_euler_every must be >= 1, got %d",
                        def->verlet_euler_every);
    if (def->verlet_dufort_frankel != 0 && def->verlet_dufort_frankel != 1)
        return sph_fail(w, SPH_ERR_INVALID, "def.verlet_dufort_frankel must be 0 or 1, got %d",
                        def->verlet_dufort_frankel);
    NEED_POSITIVE(cfl);
    NEED_POSITIVE(force_cfl);
    NEED_POSITIVE(visc_cfl);
    NEED_NONNEGATIVE(dt_fixed);
    NEED_NONNEGATIVE(dt_min);
    NEED_NONNEGATIVE(gravity_ramp);
    if (!finite3(def->periodic_lo, 3) || !finite3(def->periodic_hi, 3))
        return sph_fail(w, SPH_ERR_INVALID, "def.periodic_lo and def.periodic_hi must be finite");
    if (!finite3(def->domain_lo, dim) || !finite3(def->domain_hi, dim))
        return sph_fail(w, SPH_ERR_INVALID, "def.domain_lo and def.domain_hi must be finite");
    /* far more threads than any machine has: libgomp would exit the process
     * when it cannot create them */
    if (def->n_threads < 0 || def->n_threads > SPH_MAX_THREADS)
        return sph_fail(w, SPH_ERR_INVALID, "def.n_threads must be 0 to %d, got %d", SPH_MAX_THREADS,
                        def->n_threads);
    if (!def->wall_method || !sph_find_wall_method(def->wall_method)) {
        char names[256] = "";
        for (int i = 0; i < sph_wall_method_count(); i++) {
            strncat(names, i ? ", " : "", sizeof names - strlen(names) - 1);
            strncat(names, sph_wall_method_name(i), sizeof names - strlen(names) - 1);
        }
        return sph_fail(w, SPH_ERR_INVALID, "def.wall_method '%s' is not one of: %s",
                        def->wall_method ? def->wall_method : "(null)", names);
    }
    const sph_status st3 = refuse_unsupported_3d(w, def);
    if (st3) return st3;
    if (def->n_walls < 0 || (def->n_walls > 0 && !def->walls))
        return sph_fail(w, SPH_ERR_INVALID, "def.walls is NULL but def.n_walls = %d", def->n_walls);
    for (int k = 0; k < def->n_walls; k++) {
        const sph_wall_segment *s = &def->walls[k];
        if (!finite3(s->a, dim) || !finite3(s->b, dim) || !finite3(s->normal, dim) || !finite3(s->velocity, dim))
            return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d] has a value that is not finite", k);
        if (dim == 3) {
            const sph_status st = validate_rect(w, s, k, def->d0);
            if (st) return st;
            continue;
        }
        double t[2] = {s->b[0] - s->a[0], s->b[1] - s->a[1]};
        double len = hypot(t[0], t[1]);
        if (!(len > 1e-12 * def->d0))
            return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d] has zero length", k);
        /* b - a overflowing: the normal and distance tests below would see inf * 0 = NaN and pass */
        if (!isfinite(len))
            return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d] is too long: |b - a| overflows", k);
        double nn = hypot(s->normal[0], s->normal[1]);
        if (fabs(nn - 1.0) > 1e-9)
            return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d].normal is not a unit vector (length %.12g)", k, nn);
        if (fabs(t[0] * s->normal[0] + t[1] * s->normal[1]) > 1e-9 * len)
            return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d].normal is not perpendicular to the wall", k);
        if (!(isfinite(s->roughness) && s->roughness >= 0.0))
            return sph_fail(w, SPH_ERR_INVALID, "def.walls[%d].roughness must be finite and >= 0, got %g", k,
                            s->roughness);
    }
    if (def->n_particles <= 0)
        return sph_fail(w, SPH_ERR_INVALID, "def.n_particles must be > 0, got %d", def->n_particles);
    if (!def->pos) return sph_fail(w, SPH_ERR_INVALID, "def.pos is NULL");
    for (int i = 0; i < def->n_particles; i++) {
        if (!finite3(def->pos + (size_t)i * dim, dim))
            return sph_fail(w, SPH_ERR_INVALID, "def.pos of particle %d is not finite", i);
        if (def->vel && !finite3(def->vel + (size_t)i * dim, dim))
            return sph_fail(w, SPH_ERR_INVALID, "def.vel of particle %d is not finite", i);
        if (def->rho && !(isfinite(def->rho[i]) && def->rho[i] > 0.0))
            return sph_fail(w, SPH_ERR_INVALID, "def.rho of particle %d must be positive and finite, got %g", i,
                            def->rho[i]);
    }
    return SPH_OK;
}

/* Signed distance of point x from wall k's line along its normal, and the
 * position of the foot along the wall (0 at a, len at b). */
static void wall_coords(const sph_wall_segment *s, double x, double y, double *l, double *along, double *len)
{
    double tx = s->b[0] - s->a[0], ty = s->b[1] - s->a[1];
    *len = hypot(tx, ty);
    double dx = x - s->a[0], dy = y - s->a[1];
    *l = dx * s->normal[0] + dy * s->normal[1];
    *along = (dx * tx + dy * ty) / *len;
}

void sph_wall_distance(const sph_world *w, int k, const double p[3], double *l, double *dd)
{
    if (w->dim == 3) {
        const sph_rect r = sph_rect_of(&w->walls[k]);
        double u, v;
        sph_rect_coords(&r, p, &u, &v, l);
        const double tu = u < 0.0 ? -u : (u > r.len1 ? u - r.len1 : 0.0);
        const double tv = v < 0.0 ? -v : (v > r.len2 ? v - r.len2 : 0.0);
        *dd = sqrt(*l * *l + tu * tu + tv * tv);
        return;
    }
    double s, len;
    wall_coords(&w->walls[k], p[0], p[1], l, &s, &len);
    const double t = s < 0.0 ? -s : (s > len ? s - len : 0.0); /* past an end */
    *dd = hypot(*l, t);
}

/* Is the point p behind the walls? The nearest walls decide: it is behind when
 * it lies behind (l <= 0) every wall at the smallest distance. This is exact
 * for closed tanks and for obstacles, and at corners and edges, where the
 * nearest point is shared. *dist is then the signed distance from the nearest
 * wall's line or plane (<= 0). */
static int behind_nearest(const sph_world *w, const double p[3], int *wall, double *dist)
{
    /* in front of every wall's line: in front of the nearest one too */
    int front_of_all = 1;
    for (int k = 0; k < w->n_walls && front_of_all; k++) {
        const sph_wall_segment *s = &w->walls[k];
        double l = (p[0] - s->a[0]) * s->normal[0] + (p[1] - s->a[1]) * s->normal[1];
        if (w->dim == 3) l += (p[2] - s->a[2]) * s->normal[2];
        front_of_all = l > 0.0;
    }
    if (front_of_all) return 0;
    double best = INFINITY;
    int behind_all = 0, k_best = -1;
    double l_best = 0.0;
    for (int k = 0; k < w->n_walls; k++) {
        double l, dd;
        sph_wall_distance(w, k, p, &l, &dd);
        double tol = 1e-12 * (dd + w->h);
        if (dd < best - tol) {
            best = dd;
            behind_all = l <= 0.0;
            k_best = k;
            l_best = l;
        } else if (dd <= best + tol) {
            behind_all = behind_all && l <= 0.0;
        }
    }
    if (k_best >= 0 && behind_all) {
        *wall = k_best;
        *dist = l_best; /* the nearest wall's line: step.c's quick test is then conservative */
        return 1;
    }
    return 0;
}

int sph_point_behind_walls(const sph_world *w, double x, double y, int *wall, double *dist)
{
    const double p[3] = {x, y, 0.0};
    return behind_nearest(w, p, wall, dist);
}

int sph_point_behind_walls3(const sph_world *w, const double p[3], int *wall, double *dist)
{
    return behind_nearest(w, p, wall, dist);
}

int sph_outside_walls(const sph_world *w, int i, int *wall, double *dist)
{
    if (w->dim == 3) {
        double p[3];
        sph_pos3(w, i, p);
        return sph_point_behind_walls3(w, p, wall, dist);
    }
    return sph_point_behind_walls(w, w->pos[0][i], w->pos[1][i], wall, dist);
}

int sph_lost_through_walls(const sph_world *w, int i, int *wall, double *dist)
{
    return sph_outside_walls(w, i, wall, dist) && -*dist >= sph_loss_depth(w);
}

static sph_status setup(sph_world *w, const sph_world_def *def)
{
    sph_status st = validate_def(w, def);
    if (st) return st;
    const int dim = def->dim;
    w->dim = dim;
    w->d0 = def->d0;
    w->h = def->h_over_d0 * def->d0;
    /* each factor may be fine and the product still overflow or underflow */
    if (!(isfinite(w->h) && w->h > 0.0))
        return sph_fail(w, SPH_ERR_INVALID, "def.h_over_d0 * def.d0 = h must be positive and finite, got %g (%g x %g)",
                        w->h, def->h_over_d0, def->d0);
    w->rho0 = def->rho0;
    for (int d = 0; d < dim; d++) w->gravity[d] = w->gravity_def[d] = def->gravity[d];
    w->gravity_ramp = def->gravity_ramp;
    w->eddy_a = def->eddy_a;
    w->viscosity = def->viscosity;
    w->artificial_alpha = def->artificial_alpha;
    w->laminar_nu = def->laminar_nu;
    w->sps_cs = def->sps_smagorinsky;
    w->sps_ci = def->sps_blin;
    w->shepard_every = def->shepard_every;
    w->diffusion = def->diffusion;
    w->diffusion_hydrostatic = def->diffusion_hydrostatic;
    w->visc_eps = def->visc_eps;
    w->eos = def->eos;
    w->kernel = def->kernel;
    w->tait_gamma = def->tait_gamma;
    w->xsph = def->xsph;
    w->loss = def->loss;
    w->momentum_form = def->momentum_form;
    w->continuity_form = def->continuity_form;
    w->tensile = def->tensile;
    w->integrator = def->integrator;
    w->verlet_euler_every = def->verlet_euler_every;
    w->verlet_dufort_frankel = def->verlet_dufort_frankel;
    w->cfl = def->cfl;
    w->force_cfl = def->force_cfl;
    w->visc_cfl = def->visc_cfl;
    w->dt_fixed = def->dt_fixed;
    w->dt_rule = def->dt_rule;
#ifdef _OPENMP
    w->n_threads = def->n_threads > 0 ? def->n_threads : omp_get_max_threads();
#else
    w->n_threads = 1;
#endif

    w->n_walls = def->n_walls;
    if (w->n_walls > 0) {
        w->walls = malloc((size_t)w->n_walls * sizeof *w->walls);
        if (!w->walls) return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the walls");
        memcpy(w->walls, def->walls, (size_t)w->n_walls * sizeof *w->walls);
    }

    if ((st = sph_world_add_particles(w, def->n_particles))) return st;
    w->n_fluid = def->n_particles;
    const double mass = def->rho0 * pow(def->d0, dim);  /* m = rho0 d0^dim */
    if (!(isfinite(mass) && mass > 0.0))
        return sph_fail(w, SPH_ERR_INVALID, "def.rho0 * def.d0^%d = the particle mass must be positive and finite, got %g",
                        dim, mass);
    double ylo = INFINITY, yhi = -INFINITY;
    for (int i = 0; i < w->n_fluid; i++) {
        for (int d = 0; d < dim; d++) {
            w->pos[d][i] = def->pos[(size_t)i * dim + d];
            w->vel[d][i] = def->vel ? def->vel[(size_t)i * dim + d] : 0.0;
        }
        w->rho[i] = def->rho ? def->rho[i] : def->rho0;
        w->mass[i] = mass;
        w->gamma[i] = 1.0;
        /* height along gravity, for the default sound speed */
        double gy = 0.0, gn = 0.0;
        for (int d = 0; d < dim; d++) {
            gy -= w->pos[d][i] * w->gravity[d];
            gn += w->gravity[d] * w->gravity[d];
        }
        if (gn > 0.0) gy /= sqrt(gn);
        if (gy < ylo) ylo = gy;
        if (gy > yhi) yhi = gy;
    }
    for (int i = 0; i < w->n_fluid; i++) {
        int k;
        double l;
        if (sph_outside_walls(w, i, &k, &l))
            return sph_fail(w, SPH_ERR_INVALID,
                            "def.pos: particle %d at (%g, %g%s) is outside the walls (behind wall %d by %g m)", i,
                            w->pos[0][i], w->pos[1][i], sph_z_text(w, i).s, k, -l);
    }

    double g = 0.0;
    for (int d = 0; d < dim; d++) g += w->gravity[d] * w->gravity[d];
    g = sqrt(g);
    if (def->sound_speed > 0.0) {
        w->c = def->sound_speed;
    } else {
        /* c = 10 x the largest expected speed sqrt(2 g H) (Eq. 7, docs/method.md) */
        double H = yhi - ylo + def->d0;
        if (!(g > 0.0))
            return sph_fail(w, SPH_ERR_INVALID, "def.sound_speed is 0 and cannot be derived without gravity");
        w->c = 10.0 * sqrt(2.0 * g * H);
        if (!(isfinite(w->c) && w->c > 0.0))
            return sph_fail(w, SPH_ERR_INVALID,
                            "def.sound_speed = 0 and c = 10 sqrt(2 |g| H) = %g m/s is not positive and finite "
                            "(|g| = %g m/s^2, H = %g m)", w->c, g, H);
    }
    /* the pressure scale of Eq. 7: an overflow here is NaN at the first step */
    if (!isfinite(w->c * w->c) || !isfinite(w->rho0 * w->c * w->c))
        return sph_fail(w, SPH_ERR_INVALID, "c = %g m/s: c^2 or the pressure scale rho0 c^2 overflows", w->c);
    w->tait_b = w->c * w->c * w->rho0 / w->tait_gamma;
    w->dt_min = def->dt_min > 0.0 ? def->dt_min : 1e-3 * w->cfl * w->h / w->c;
    /* dt_min = 0 would let dt = 0 through, and sph_world_advance would never reach t_end */
    if (!(w->dt_min > 0.0))
        return sph_fail(w, SPH_ERR_INVALID, "dt_min = 1e-3 cfl h / c = %g s underflows (h = %g m, c = %g m/s); set def.dt_min",
                        w->dt_min, w->h, w->c);

    if ((st = sph_periodic_setup(w, def))) return st;
    w->wall = sph_find_wall_method(def->wall_method);
    if ((st = sph_wall_params_resolve(w, def))) return st;
    if (w->wall->init && (st = w->wall->init(w))) return st;
    if ((st = sph_periodic_init_source(w))) return st;
    /* work arrays, sized once the wall particles are in */
    w->scratch = calloc((size_t)w->n, sizeof(double));
    if (!w->scratch) return sph_fail(w, SPH_ERR_NOMEM, "out of memory for %d particles", w->n);
    /* the XSPH correction, zero unless def.xsph > 0 (a rate: not checkpointed) */
    for (int d = 0; d < dim; d++)
        if (!(w->rates.xsph[d] = calloc((size_t)w->n, sizeof(double))))
            return sph_fail(w, SPH_ERR_NOMEM, "out of memory for %d particles", w->n);
    if (w->viscosity == SPH_VISCOSITY_LAMINAR_SPS)
        for (int k = 0; k < (dim == 3 ? 6 : 3); k++)
            if (!(w->tau[k] = calloc((size_t)w->n, sizeof(double))))
                return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the SPS stress");

    /* the domain: given, or the box of walls and particles grown by half its size */
    int given = 0;
    for (int d = 0; d < dim; d++) given |= def->domain_lo[d] != 0.0 || def->domain_hi[d] != 0.0;
    if (given) {
        for (int d = 0; d < dim; d++) {
            w->domain_lo[d] = def->domain_lo[d];
            w->domain_hi[d] = def->domain_hi[d];
            if (!(w->domain_hi[d] > w->domain_lo[d]))
                return sph_fail(w, SPH_ERR_INVALID, "def.domain_hi[%d] must exceed def.domain_lo[%d]", d, d);
        }
        for (int i = 0; i < w->n; i++)
            for (int d = 0; d < dim; d++)
                if (w->pos[d][i] < w->domain_lo[d] || w->pos[d][i] > w->domain_hi[d])
                    return sph_fail(w, SPH_ERR_INVALID, "def.pos: particle %d lies outside the domain", i);
    } else {
        double lo[SPH_MAX_DIM], hi[SPH_MAX_DIM];
        for (int d = 0; d < dim; d++) { lo[d] = INFINITY; hi[d] = -INFINITY; }
        for (int i = 0; i < w->n; i++)
            for (int d = 0; d < dim; d++) {
                lo[d] = fmin(lo[d], w->pos[d][i]);
                hi[d] = fmax(hi[d], w->pos[d][i]);
            }
        for (int k = 0; k < w->n_walls; k++)
            for (int d = 0; d < dim; d++) {
                lo[d] = fmin(lo[d], fmin(w->walls[k].a[d], w->walls[k].b[d]));
                hi[d] = fmax(hi[d], fmax(w->walls[k].a[d], w->walls[k].b[d]));
                if (dim == 3) { /* the rectangle's other two corners */
                    const double sp = w->walls[k].span[d];
                    lo[d] = fmin(lo[d], fmin(w->walls[k].a[d] + sp, w->walls[k].b[d] + sp));
                    hi[d] = fmax(hi[d], fmax(w->walls[k].a[d] + sp, w->walls[k].b[d] + sp));
                }
            }
        double size = 0.0;
        for (int d = 0; d < dim; d++) size = fmax(size, hi[d] - lo[d]);
        size = fmax(size, 4.0 * w->h);
        for (int d = 0; d < dim; d++) {
            w->domain_lo[d] = lo[d] - 0.5 * size;
            w->domain_hi[d] = hi[d] + 0.5 * size;
        }
    }
    /* a periodic x: the period grown by 4h (its images lie within 2h of it; the fluid never leaves it) */
    if (w->periodic_x) {
        w->domain_lo[0] = w->period_lo - 4.0 * w->h;
        w->domain_hi[0] = w->period_hi + 4.0 * w->h;
    }
    /* pressure from Eq. 7 so that the field is meaningful before the first step;
     * a finite density can still overflow c^2 (rho - rho0) */
    for (int i = 0; i < w->n; i++) {
        w->p[i] = sph_eos_pressure(w, w->rho[i]);
        if (!isfinite(w->p[i]))
            return sph_fail(w, SPH_ERR_INVALID, "particle %d: rho = %g kg/m^3 gives p = c^2 (rho - rho0) = %g (Eq. 7)",
                            i, w->rho[i], w->p[i]);
    }
    return SPH_OK;
}

sph_status sph_world_create(const sph_world_def *def, sph_world **world)
{
    if (!world) return SPH_ERR_INVALID;
    sph_world *w = calloc(1, sizeof *w);
    *world = w;
    if (!w) return SPH_ERR_NOMEM;
    if (!def) return sph_fail(w, SPH_ERR_INVALID, "def is NULL");
    return setup(w, def);
}

void sph_world_destroy(sph_world *w)
{
    if (!w) return;
    if (w->wall && w->wall->destroy) w->wall->destroy(w);
    free(w->wall_params);
    double **arr[SPH_MAX_ARRAYS];
    if (w->dim > 0) {
        int na = particle_arrays(w, arr);
        for (int a = 0; a < na; a++) free(*arr[a]);
    }
    sph_grid_free(&w->grid);
    sph_packed_free(&w->packed);
    for (int k = 0; k < 6; k++) free(w->tau[k]);
    free(w->scratch);
    for (int d = 0; d < SPH_MAX_DIM; d++) free(w->rates.xsph[d]);
    free(w->walls);
    free(w->source);
    free(w);
}

const char *sph_world_message(const sph_world *w) { return w ? w->message : "world is NULL"; }
sph_status sph_world_status(const sph_world *w) { return w ? w->status : SPH_ERR_INVALID; }
int sph_world_dim(const sph_world *w) { return w->dim; }
int sph_world_particle_count(const sph_world *w) { return w->n; }
int sph_world_fluid_count(const sph_world *w) { return w->n_fluid; }
double sph_world_time(const sph_world *w) { return w->time; }
long sph_world_step_count(const sph_world *w) { return w->step; }
double sph_world_last_dt(const sph_world *w) { return w->last_dt; }
double sph_world_h(const sph_world *w) { return w->h; }
double sph_world_loss_depth(const sph_world *w) { return sph_loss_depth(w); }
double sph_world_sound_speed(const sph_world *w) { return w->c; }
int sph_world_thread_count(const sph_world *w) { return w->n_threads; }
const char *sph_world_wall_method(const sph_world *w) { return w->wall ? w->wall->name : ""; }

sph_status sph_world_field(const sph_world *w, sph_field f, const double **data)
{
    if (!w || !data) return SPH_ERR_INVALID;
    if (w->status) return w->status == SPH_ERR_BLOWUP ? (*data = field_array(w, f), *data ? SPH_OK : SPH_ERR_INVALID)
                                                      : SPH_ERR_STATE;
    *data = field_array(w, f);
    if (!*data) return SPH_ERR_INVALID;
    return SPH_OK;
}

sph_status sph_world_set_field(sph_world *w, sph_field f, const double *data, int n)
{
    if (!w) return SPH_ERR_INVALID;
    if (w->status) return SPH_ERR_STATE;
    double *dst = field_array(w, f);
    if (!dst || f == SPH_FIELD_P || f >= SPH_FIELD_AX || f == SPH_FIELD_MASS)
        return sph_reject(w, "set_field: field %d cannot be set", (int)f);
    if (n != w->n_fluid || !data)
        return sph_reject(w, "set_field %s: expected %d values, got %d", field_names[f], w->n_fluid, n);
    for (int i = 0; i < n; i++) {
        if (!isfinite(data[i]) || ((f == SPH_FIELD_RHO || f == SPH_FIELD_MASS) && !(data[i] > 0.0)))
            return sph_reject(w, "set_field %s: value %d is %g", field_names[f], i, data[i]);
        if (f == SPH_FIELD_RHO && !isfinite(sph_eos_pressure(w, data[i])))
            return sph_reject(w, "set_field rho: value %d = %g gives an infinite pressure (the equation of state)", i,
                              data[i]);
    }
    memcpy(dst, data, (size_t)n * sizeof(double));
    w->have_history = 0;
    if (f == SPH_FIELD_RHO)
        for (int i = 0; i < n; i++) w->p[i] = sph_eos_pressure(w, w->rho[i]);
    return SPH_OK;
}

/* Checkpoint layout: a header, then every particle array in a fixed order. */
typedef struct state_header {
    uint64_t magic, n, dim, have_history, step, params;
    double time, last_dt;
} state_header;

/* FNV-1a over the parameters a state only makes sense with. */
static uint64_t hash_bytes(uint64_t hsh, const void *p, size_t len)
{
    const unsigned char *b = p;
    for (size_t k = 0; k < len; k++) {
        hsh ^= b[k];
        hsh *= 1099511628211ull;
    }
    return hsh;
}

static uint64_t params_hash(const sph_world *w)
{
    uint64_t hsh = 1469598103934665603ull;
    const double num[] = {w->d0, w->h, w->rho0, w->c, w->gravity_def[0], w->gravity_def[1], w->gravity_def[2], w->eddy_a,
                          w->diffusion, w->visc_eps, w->cfl, w->force_cfl, w->visc_cfl, w->dt_fixed,
                          w->artificial_alpha, w->laminar_nu, w->sps_cs, w->sps_ci};
    const int ints[] = {w->n, w->n_fluid, w->dim, (int)w->integrator, w->verlet_euler_every,
                        w->verlet_dufort_frankel, w->diffusion_hydrostatic, (int)w->viscosity, w->shepard_every,
                        w->n_walls};
    hsh = hash_bytes(hsh, num, sizeof num);
    hsh = hash_bytes(hsh, ints, sizeof ints);
    /* added in 0.6: hashed only when not the default, so a state saved before still loads */
    if (w->eos != SPH_EOS_LINEAR || w->xsph != 0.0) {
        const double more[] = {(double)w->eos, w->tait_gamma, w->xsph};
        hsh = hash_bytes(hsh, more, sizeof more);
    }
    if (w->dt_rule != SPH_DT_LIBSPH) { /* likewise; the loss rule changes no state, so it is not hashed */
        const int rule = (int)w->dt_rule;
        hsh = hash_bytes(hsh, &rule, sizeof rule);
    }
    /* the kernel, likewise: only when not the cubic spline */
    if (w->kernel != SPH_KERNEL_CUBIC) {
        const double kern = (double)w->kernel;
        hsh = hash_bytes(hsh, &kern, sizeof kern);
    }
    /* DualSPHysics' pair forms (0.7), likewise: only when not the defaults */
    if (w->momentum_form != SPH_MOMENTUM_RHO2 || w->continuity_form != SPH_CONTINUITY_MASS || w->tensile) {
        const int forms[] = {(int)w->momentum_form, (int)w->continuity_form, w->tensile};
        hsh = hash_bytes(hsh, forms, sizeof forms);
    }
    /* the gravity ramp (0.8), likewise: only when on */
    if (w->gravity_ramp > 0.0) hsh = hash_bytes(hsh, &w->gravity_ramp, sizeof w->gravity_ramp);
    /* the period, likewise: only when periodic */
    if (w->periodic_x) {
        const double period[] = {w->period_lo, w->period_hi};
        hsh = hash_bytes(hsh, period, sizeof period);
    }
    /* the wall method and its own parameters */
    hsh = hash_bytes(hsh, w->wall->name, strlen(w->wall->name));
    for (int k = 0; k < w->wall->n_params; k++) {
        const double v = sph_wall_param_value(w, k);
        if (w->wall->n_hashed > 0 && k >= w->wall->n_hashed && v == w->wall->params[k].info.default_value) continue;
        hsh = hash_bytes(hsh, &v, sizeof v);
    }
    for (int k = 0; k < w->n_walls; k++) {
        const sph_wall_segment *s = &w->walls[k];
        hsh = hash_bytes(hsh, s->a, sizeof s->a);
        hsh = hash_bytes(hsh, s->b, sizeof s->b);
        hsh = hash_bytes(hsh, s->normal, sizeof s->normal);
        hsh = hash_bytes(hsh, s->velocity, sizeof s->velocity);
        hsh = hash_bytes(hsh, &s->roughness, sizeof s->roughness);
        if (w->dim == 3) hsh = hash_bytes(hsh, s->span, sizeof s->span);
    }
    return hsh;
}
#define STATE_MAGIC 0x5350485354415432ull /* "SPHSTAT2": no d gamma / dt since 0.3.1 */

size_t sph_world_state_size(const sph_world *w)
{
    double **arr[SPH_MAX_ARRAYS];
    int na = particle_arrays((sph_world *)w, arr);
    return sizeof(state_header) + (size_t)na * (size_t)w->n * sizeof(double);
}

sph_status sph_world_save_state(const sph_world *w, void *buffer, size_t size)
{
    if (!w || !buffer) return SPH_ERR_INVALID;
    if (w->status) return SPH_ERR_STATE;
    if (size != sph_world_state_size(w))
        return sph_reject((sph_world *)w, "save_state: buffer of %zu bytes, state needs %zu", size,
                          sph_world_state_size(w));
    state_header hd = {STATE_MAGIC,        (uint64_t)w->n, (uint64_t)w->dim, (uint64_t)w->have_history,
                       (uint64_t)w->step, params_hash(w), w->time,      w->last_dt};
    char *out = buffer;
    memcpy(out, &hd, sizeof hd);
    out += sizeof hd;
    double **arr[SPH_MAX_ARRAYS];
    int na = particle_arrays((sph_world *)w, arr);
    for (int a = 0; a < na; a++) {
        memcpy(out, *arr[a], (size_t)w->n * sizeof(double));
        out += (size_t)w->n * sizeof(double);
    }
    return SPH_OK;
}

/* The name of a particle array, for messages. */
static const char *array_name(const sph_world *w, double *const *a)
{
    static const char *const pos[] = {"x", "y", "z"}, *const vel[] = {"vx", "vy", "vz"},
                             *const acc[] = {"ax", "ay", "az"};
    for (int d = 0; d < w->dim; d++) {
        if (a == &w->pos[d]) return pos[d];
        if (a == &w->vel[d]) return vel[d];
        if (a == &w->pos_old[d]) return "the position history";
        if (a == &w->vel_old[d]) return "the velocity history";
        if (a == &w->rates.acc[d]) return acc[d];
    }
    if (a == &w->rho) return "rho";
    if (a == &w->rho_old) return "the density history";
    if (a == &w->p) return "p";
    if (a == &w->mass) return "mass";
    if (a == &w->gamma) return "gamma";
    return "a rate";
}

/* The value of particle i in array a of a checkpoint's body (which need not be aligned). */
static double body_value(const char *body, int n, int a, int i)
{
    double v;
    memcpy(&v, body + ((size_t)a * (size_t)n + (size_t)i) * sizeof(double), sizeof v);
    return v;
}

/* What every state saved by a world that had not failed satisfies: the
 * header's counters and times in range, every value finite, masses and
 * fluid densities positive, gamma in (0, 1], the fluid inside the domain
 * and in front of the walls (the blow-up checks of the last step). A
 * checkpoint damaged on disk, or bytes that are not a checkpoint behind a
 * good header, are refused here with the first bad value, before anything
 * is copied: the world stays as it was. */
static sph_status check_state_values(sph_world *w, const state_header *hd, const char *body)
{
    if (hd->have_history > 1 || hd->step > (uint64_t)LONG_MAX || !(isfinite(hd->time) && hd->time >= 0.0) ||
        !(isfinite(hd->last_dt) && hd->last_dt >= 0.0))
        return sph_reject(w, "checkpoint is damaged: header has history %llu, step %llu, t = %g s, last dt = %g s",
                          (unsigned long long)hd->have_history, (unsigned long long)hd->step, hd->time, hd->last_dt);
    double **arr[SPH_MAX_ARRAYS];
    const int na = particle_arrays(w, arr), n = w->n, dim = w->dim;
    /* the arrays' places in the body follow particle_arrays */
    int a_pos[SPH_MAX_DIM] = {0}, a_rho = 0, a_mass = 0, a_gamma = 0;
    for (int a = 0; a < na; a++) {
        for (int d = 0; d < dim; d++)
            if (arr[a] == &w->pos[d]) a_pos[d] = a;
        if (arr[a] == &w->rho) a_rho = a;
        if (arr[a] == &w->mass) a_mass = a;
        if (arr[a] == &w->gamma) a_gamma = a;
    }
    for (int a = 0; a < na; a++)
        for (int i = 0; i < n; i++)
            if (!isfinite(body_value(body, n, a, i)))
                return sph_reject(w, "checkpoint is damaged: %s of particle %d is %g", array_name(w, arr[a]), i,
                                  body_value(body, n, a, i));
    for (int i = 0; i < n; i++) {
        const double m = body_value(body, n, a_mass, i), g = body_value(body, n, a_gamma, i);
        if (!(m > 0.0) || !(g > 0.0 && g <= 1.0))
            return sph_reject(w, "checkpoint is damaged: particle %d has mass %g, gamma %g", i, m, g);
    }
    for (int i = 0; i < w->n_fluid; i++) {
        double x[SPH_MAX_DIM] = {0};
        int inside = 1;
        for (int d = 0; d < dim; d++) {
            x[d] = body_value(body, n, a_pos[d], i);
            inside = inside && x[d] >= w->domain_lo[d] && x[d] <= w->domain_hi[d];
        }
        const double rho = body_value(body, n, a_rho, i);
        int k;
        double l;
        if (!(rho > 0.0) || !inside ||
            (w->n_walls > 0 &&
             (dim == 3 ? sph_point_behind_walls3(w, x, &k, &l) : sph_point_behind_walls(w, x[0], x[1], &k, &l)) &&
             -l >= sph_loss_depth(w)))
        {
            char zt[40] = "";
            if (dim == 3) snprintf(zt, sizeof zt, ", %g", x[2]);
            return sph_reject(w, "checkpoint is damaged: fluid particle %d at (%g, %g%s) with rho = %g is outside "
                                 "the domain or the walls, or its density is not positive", i, x[0], x[1], zt, rho);
        }
    }
    return SPH_OK;
}

sph_status sph_world_load_state(sph_world *w, const void *buffer, size_t size)
{
    if (!w || !buffer) return SPH_ERR_INVALID;
    if (w->status) return SPH_ERR_STATE;
    sph_status st;
    state_header hd;
    if (size < sizeof hd) return sph_reject(w, "checkpoint: %zu bytes is too short", size);
    memcpy(&hd, buffer, sizeof hd);
    if (hd.magic != STATE_MAGIC || hd.n != (uint64_t)w->n || hd.dim != (uint64_t)w->dim ||
        size != sph_world_state_size(w)) {
        return sph_reject(w, "checkpoint does not match this world (%llu particles, dim %llu; world has %d, %d)",
                          (unsigned long long)hd.n, (unsigned long long)hd.dim, w->n, w->dim);
    }
    if (hd.params != params_hash(w))
        return sph_reject(w, "checkpoint was saved by a world with other parameters (h, c, integrator, walls, ...)");
    const char *in = (const char *)buffer + sizeof hd;
    if ((st = check_state_values(w, &hd, in))) return st;
    double **arr[SPH_MAX_ARRAYS];
    int na = particle_arrays(w, arr);
    for (int a = 0; a < na; a++) {
        memcpy(*arr[a], in, (size_t)w->n * sizeof(double));
        in += (size_t)w->n * sizeof(double);
    }
    w->have_history = (int)hd.have_history;
    w->step = (long)hd.step;
    w->time = hd.time;
    w->last_dt = hd.last_dt;
    return SPH_OK;
}
