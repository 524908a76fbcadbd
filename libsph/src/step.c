/* The time step: rates, the variable step size, the integrators, and the
 * blow-up checks. A step is a fixed list of stages, the wall method's hooks
 * (internal.h) in their places:
 *   grid -> pressure (Eq. 7) -> wall.before_rates -> fluid rates ->
 *   wall.add_rates -> wall.after_rates -> gravity -> dt -> update ->
 *   wall.update -> checks. */
#include <math.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "pair.h"

double sph_clock(void)
{
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return 0.0;
#endif
}

/* sph_integrator's names and docs, in its order */
static const char *const integrator_names[] = {"verlet", "predictor-corrector", "symplectic"};
static const char *const integrator_docs[] = {
    "SPHysics Verlet: leapfrog over 2 dt with an Euler step every verlet_euler_every steps (one rate evaluation)",
    "predictor-corrector of Monaghan (1989), as SPHysics (two rate evaluations a step)",
    "symplectic kick-drift-kick position Verlet, as DualSPHysics by default (two rate evaluations a step)"};

const char *sph_integrator_name(int i)
{
    return SPH_NAME_IN(integrator_names, i);
}

const char *sph_integrator_doc(int i) { return sph_integrator_name(i) ? integrator_docs[i] : NULL; }

static const char *const stage_names[] = {"neighbours", "fluid", "wall", "integrate", "check"};

const char *sph_stage_name(sph_stage s)
{
    return (unsigned)s < sizeof stage_names / sizeof stage_names[0] ? stage_names[s] : NULL;
}

sph_status sph_world_profile(const sph_world *w, sph_profile *out)
{
    if (!w || !out) return SPH_ERR_INVALID;
    *out = w->profile;
    return SPH_OK;
}

void sph_world_reset_profile(sph_world *w)
{
    if (w) memset(&w->profile, 0, sizeof w->profile);
}

/* time since *t0 goes to the stage; *t0 moves on */
static void lap(sph_world *w, sph_stage s, double *t0)
{
    const double t = sph_clock();
    w->profile.seconds[s] += t - *t0;
    *t0 = t;
}

/* The grid spans the particles' own box (a fraction of the domain while the
 * fluid is gathered), grown by 2h and clamped to the domain; NaN positions,
 * or everything outside, give the domain (the checks report them). */
void sph_particle_box(const sph_world *w, double lo[SPH_MAX_DIM], double hi[SPH_MAX_DIM])
{
    const int n = sph_entry_count(w), dim = w->dim; /* the periodic images too */
    double a[SPH_MAX_DIM] = {INFINITY, INFINITY, INFINITY}, b[SPH_MAX_DIM] = {-INFINITY, -INFINITY, -INFINITY};
    /* one region for every axis, each thread over its share (a minimum is exact in any order) */
#pragma omp parallel num_threads(w->n_threads) reduction(min : a[:SPH_MAX_DIM]) reduction(max : b[:SPH_MAX_DIM])
    {
        int i0, i1;
        thread_range(n, &i0, &i1);
        for (int d = 0; d < dim; d++) {
            const double *x = w->pos[d];
            double ad = INFINITY, bd = -INFINITY;
#pragma omp simd reduction(min : ad) reduction(max : bd)
            for (int i = i0; i < i1; i++) {
                ad = x[i] < ad ? x[i] : ad;
                bd = x[i] > bd ? x[i] : bd;
            }
            a[d] = ad; /* this thread's private copy, each axis set once */
            b[d] = bd;
        }
    }
    for (int d = 0; d < dim; d++) {
        lo[d] = fmax(a[d] - 2.0 * w->h, w->domain_lo[d]);
        hi[d] = fmin(b[d] + 2.0 * w->h, w->domain_hi[d]);
        if (!(hi[d] > lo[d])) { /* NaN positions, or everything outside: the checks report it */
            lo[d] = w->domain_lo[d];
            hi[d] = w->domain_hi[d];
        }
    }
}

/* The body force's share at time t with def.gravity_ramp = T > 0:
 * 0.5 (sin((t/T - 0.5) pi) + 1) for t < T, then 1, the damping with which
 * Adami, Hu & Adams (2012, Sec. 6, the hydrostatic tank) let still water settle
 * (the form of PySPH's examples/hydrostatic_tank.py, damping_factor): it starts
 * and ends with zero slope, so it launches no pressure wave. */
double sph_gravity_share(double ramp, double t)
{
    if (!(ramp > 0.0) || t >= ramp) return 1.0;
    return 0.5 * (sin((t / ramp - 0.5) * SPH_PI) + 1.0);
}

/* The rates of the current state, taken as at time t (the body force's ramp reads it). */
static sph_status compute_rates_at(sph_world *w, double t)
{
    const int n = w->n, nf = w->n_fluid, dim = w->dim;
    double t0 = sph_clock();
    /* the body force of this evaluation: every term that reads w->gravity (Eq. 16's hydrostatic part,
     * the walls' pressure extrapolations, the time step) sees the same ramped value */
    const double share = sph_gravity_share(w->gravity_ramp, t);
    for (int d = 0; d < dim; d++) w->gravity[d] = share * w->gravity_def[d];
    /* periodic x: the fluid back into the period, then the images the cell list holds (periodic.c) */
    sph_periodic_wrap(w);
    if (sph_periodic_images(w)) return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the periodic images");
    double lo[SPH_MAX_DIM] = {0}, hi[SPH_MAX_DIM] = {0};
    sph_particle_box(w, lo, hi);
    double cell[SPH_MAX_DIM];
    sph_cell_size(w->h, cell);
    /* 3D: the whole lattice */
    const sph_status grid_st =
        (dim == 3 ? sph_grid_build(&w->grid, 3, (const double *const *)w->pos, sph_entry_count(w), lo, hi, cell,
                                   w->n_threads)
                  : sph_grid_build_near_fluid(&w->grid, (const double *const *)w->pos, sph_entry_count(w), lo, hi,
                                              cell, w->n_threads, nf, w->source)) ||
        sph_grid_count_walls(&w->grid, nf, w->source);
    if (grid_st) return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the cell list");
    /* the Shepard filter every N steps (SPHysics), on the state the step starts from */
    if (w->shepard_every > 0 && w->step > 0 && w->step % w->shepard_every == 0 && !w->in_substep)
        sph_shepard_filter(w);
    /* the equation of state (Eq. 7, or Tait's) */
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < n; i++) w->p[i] = sph_eos_pressure(w, w->rho[i]);
    sph_periodic_refresh(w); /* the Shepard densities and the pressures */
    const sph_wall_method *wall = w->wall;
    if (wall->before_rates) wall->before_rates(w);
    sph_periodic_refresh(w); /* what the wall method set on its particles */
    if (sph_pack(w)) return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the packed particles");
    for (int d = 0; d < dim; d++)
        for (int i = nf; i < n; i++) w->rates.acc[d][i] = 0.0;
    for (int i = nf; i < n; i++) w->rates.drho[i] = 0.0;
    lap(w, SPH_STAGE_NEIGHBOURS, &t0);
    sph_fluid_rates(w);
    if (w->xsph > 0.0) sph_xsph_fluid(w);
    w->profile.fluid_pairs += w->fluid_pairs;
    w->profile.rate_evaluations++;
    lap(w, SPH_STAGE_FLUID, &t0);
    if (wall->add_rates) wall->add_rates(w);
    if (wall->after_rates) wall->after_rates(w);
    lap(w, SPH_STAGE_WALL, &t0);
    for (int d = 0; d < dim; d++) {
        const double g = w->gravity[d];
        double *a = w->rates.acc[d];
        for (int i = 0; i < nf; i++) a[i] += g;
    }
    lap(w, SPH_STAGE_INTEGRATE, &t0);
    return SPH_OK;
}

sph_status sph_compute_rates(sph_world *w) { return compute_rates_at(w, w->time); }

/* sph_dt_rule's names and docs, in its order */
static const char *const dt_rule_names[] = {"libsph", "sphysics", "dualsphysics"};
static const char *const dt_rule_docs[] = {
    "min(cfl h/(c + |v|max), force_cfl sqrt(h/|a|max), visc_cfl h^2/nu_max) (Monaghan & Kos 1999; Morris et al. 1997)",
    "SPHysics 2D's (variable_time_step_2D.f): cfl min(sqrt(h/|a|), h/(c_max + h max_ij v_ij.r_ij/(r_ij^2 + (0.1h)^2)))",
    "DualSPHysics' (JSphCpu::DtVariable): cfl min(sqrt(h/|a - g|max), h/(max(c, 10 |v|max) + h max_ij "
    "v_ij.r_ij/(r_ij^2 + (0.1h)^2)))"};

const char *sph_dt_rule_name(int rule)
{
    return SPH_NAME_IN(dt_rule_names, rule);
}

const char *sph_dt_rule_doc(int rule) { return sph_dt_rule_name(rule) ? dt_rule_docs[rule] : NULL; }

/* max(0, max_ij v_ij.r_ij / (r_ij^2 + eta^2)), eta = 0.1 h, over the pairs
 * closer than 2h of a fluid particle with any particle (SPHysics
 * celij_BC_Dalrymple_2D.f and celij_BC_Monaghan_2D.f; DualSPHysics' ViscDtMax,
 * JSphCpu::InteractionForcesFluid and InteractionForcesBound), and the
 * fluid's largest density. Each fluid particle's block, row by row, on the
 * packed copy of this evaluation (sph_pack: its rows are the cell list's, each
 * followed by far-away padding), SPH_VEC lanes at a time rounded up to whole
 * vectors: the lanes past a row's block are beyond 2h (a whole cell past it) or
 * padding. A maximum is exact in any order, so the lanes change no bit. */
static double pair_rate_max(const sph_world *w, double *rho_max_out)
{
    const int nf = w->n_fluid, pad = SPH_ROW_PAD;
    const double h = w->h, eta2 = 0.01 * h * h, h2x4 = 4.0 * h * h;
    const double *x = w->pos[0], *y = w->pos[1], *vx = w->vel[0], *vy = w->vel[1];
    const sph_packed *pk = &w->packed;
    const double *restrict px = pk->x, *restrict py = pk->y, *restrict pvx = pk->vx, *restrict pvy = pk->vy;
    const sph_grid *grid = &w->grid;
    double rate = 0.0, rho_max = 0.0;
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : rate, rho_max)
    for (int i = 0; i < nf; i++) {
        if (w->rho[i] > rho_max) rho_max = w->rho[i];
        const double xi = x[i], yi = y[i], vxi = vx[i], vyi = vy[i];
        double lane[SPH_VEC] = {0};
        const cell_block b = block_of(grid, i);
        for (int yy = b.y0; yy <= b.y1; yy++) {
            const int off = yy * pad;
            const int kb = grid->cell_start[yy * b.ncx + b.x0] + off, ke = grid->cell_start[yy * b.ncx + b.x1 + 1] + off;
            for (int kv = kb; kv < ke; kv += SPH_VEC) {
#pragma omp simd
                for (int l = 0; l < SPH_VEC; l++) {
                    const int kk = kv + l;
                    const double dx = xi - px[kk], dy = yi - py[kk], r2 = dx * dx + dy * dy;
                    const double q = (dx * (vxi - pvx[kk]) + dy * (vyi - pvy[kk])) / (r2 + eta2);
                    const int in = (r2 < h2x4) & (r2 > 1e-18);
                    lane[l] = (in & (q > lane[l])) ? q : lane[l];
                }
            }
        }
        for (int l = 0; l < SPH_VEC; l++)
            if (lane[l] > rate) rate = lane[l];
    }
    *rho_max_out = rho_max;
    return rate;
}

/* pair_rate_max in 3D: each fluid particle's block (block_of3) row by row, a row (y, z) of the
 * packed copy being the cell list's run of cells x0..x1 shifted by the padding of the rows
 * before it; SPH_VEC lanes at a time past the run's end read entries of the same row beyond
 * 2h or padding, which the r^2 < 4h^2 test leaves out. */
static double pair_rate_max3(const sph_world *w, double *rho_max_out)
{
    const int nf = w->n_fluid, pad = SPH_ROW_PAD;
    const double h = w->h, eta2 = 0.01 * h * h, h2x4 = 4.0 * h * h;
    const sph_packed *pk = &w->packed;
    const double *restrict px = pk->x, *restrict py = pk->y, *restrict pz = pk->z;
    const double *restrict pvx = pk->vx, *restrict pvy = pk->vy, *restrict pvz = pk->vz;
    const sph_grid *grid = &w->grid;
    double rate = 0.0, rho_max = 0.0;
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : rate, rho_max)
    for (int i = 0; i < nf; i++) {
        if (w->rho[i] > rho_max) rho_max = w->rho[i];
        const double xi = w->pos[0][i], yi = w->pos[1][i], zi = w->pos[2][i];
        const double vxi = w->vel[0][i], vyi = w->vel[1][i], vzi = w->vel[2][i];
        double lane[SPH_VEC] = {0};
        const cell_block3 b = block_of3(grid, i);
        for (int zz = b.z0; zz <= b.z1; zz++)
            for (int yy = b.y0; yy <= b.y1; yy++) {
                int kb, ke;
                block3_run(grid, &b, yy, zz, &kb, &ke);
                const int off = (zz * b.ncy + yy) * pad;
                for (int kv = kb + off; kv < ke + off; kv += SPH_VEC) {
#pragma omp simd
                    for (int l = 0; l < SPH_VEC; l++) {
                        const int kk = kv + l;
                        const double dx = xi - px[kk], dy = yi - py[kk], dz = zi - pz[kk];
                        const double r2 = dx * dx + dy * dy + dz * dz;
                        const double q = (dx * (vxi - pvx[kk]) + dy * (vyi - pvy[kk]) + dz * (vzi - pvz[kk])) / (r2 + eta2);
                        const int in = (r2 < h2x4) & (r2 > 1e-18);
                        lane[l] = (in & (q > lane[l])) ? q : lane[l];
                    }
                }
            }
        for (int l = 0; l < SPH_VEC; l++)
            if (lane[l] > rate) rate = lane[l];
    }
    *rho_max_out = rho_max;
    return rate;
}

/* |(a, b, c)|, c only in 3D: 2D keeps hypot's bits */
static inline double norm_of(int dim, double a, double b, double c)
{
    return dim == 3 ? sqrt(a * a + b * b + c * c) : hypot(a, b);
}

/* SPHysics 2D's step (variable_time_step_2D.f, after Monaghan 1989 and
 * Monaghan & Kos 1999): dt = CFL min(dt_1, dt_2) with
 *   dt_1 = sqrt(h) / |a_k + g|^(1/2), k the particle of the largest |a - g|
 *          (its pair and boundary forces; the last such index, as its .ge.),
 *   dt_2 = h / (c_max + h pair_rate_max),
 * and c_max the largest sound speed of the fluid, c (rho/rho0)^((gamma-1)/2)
 * for Tait (EoS_Tait_2D.f writes the exponent 3, gamma = 7). SPHysics has no
 * viscous bound. In 3D the same with z (decided here: the 2D file's rule with
 * |a|, |a - g| and v_ij.r_ij of three components, the pairs of the 3D cell
 * block, pair_rate_max3). Departure: for the repulsive wall SPHysics' c_max also
 * takes its boundary particles' c0; the fluid's is used here. */
static double sphysics_dt(const sph_world *w)
{
    const int nf = w->n_fluid, dim = w->dim;
    const double h = w->h, g0 = w->gravity[0], g1 = w->gravity[1], g2 = dim == 3 ? w->gravity[2] : 0.0;
    const double *ax = w->rates.acc[0], *ay = w->rates.acc[1], *az = dim == 3 ? w->rates.acc[2] : NULL;
    double rho_max = 0.0;
    const double rate = dim == 3 ? pair_rate_max3(w, &rho_max) : pair_rate_max(w, &rho_max);
    /* the particle of the largest |a - g|, serially so that a tie picks the same one for any threads */
    int k = -1;
    double f_max = -1.0;
    for (int i = 0; i < nf; i++) {
        const double f = norm_of(dim, ax[i] - g0, ay[i] - g1, az ? az[i] - g2 : 0.0);
        if (f >= f_max) {
            f_max = f;
            k = i;
        }
    }
    const double a = k >= 0 ? norm_of(dim, ax[k], ay[k], az ? az[k] : 0.0) : norm_of(dim, g0, g1, g2);
    const double dt_1 = a > 0.0 ? sqrt(h / a) : INFINITY;
    const double c_max = sph_eos_sound_speed(w, rho_max);
    const double dt_2 = h / (c_max + h * rate);
    return w->cfl * fmin(dt_1, dt_2);
}

/* DualSPHysics' step (JSphCpu.cpp, JSphCpu::DtVariable): dt = CFL min(dt_1, dt_2),
 *   dt_1 = sqrt(h / |a - g|max)  (its Ace holds no gravity: JSphCpuSingle::ComputeAceMax),
 *   dt_2 = h / (max(c0, 10 |v|max) + h pair_rate_max),
 * c0 the reference sound speed (Cs0), |v|max over the fluid (CalcVelMax with
 * DtAllParticles off). Departure: DualSPHysics' symplectic step takes the
 * smaller of the values its two evaluations found in the step before
 * (JSphCpuSingle::ComputeStep_Sym, SymplecticDtPre; h/c0 for the first, DtIni);
 * here, as for every integrator, the value at the step's first evaluation, so
 * that a step carries no state to the next and checkpoints keep their layout.
 * DualSPHysics is a 3D code (its 2D runs are 3D with y frozen): in 3D every
 * vector above has its z. */
static double dualsphysics_dt(const sph_world *w)
{
    const int nf = w->n_fluid, d3 = w->dim == 3;
    const double h = w->h, g0 = w->gravity[0], g1 = w->gravity[1], g2 = d3 ? w->gravity[2] : 0.0;
    const double *ax = w->rates.acc[0], *ay = w->rates.acc[1], *vx = w->vel[0], *vy = w->vel[1];
    const double *az = d3 ? w->rates.acc[2] : NULL, *vz = d3 ? w->vel[2] : NULL;
    double rho_max = 0.0;
    const double rate = d3 ? pair_rate_max3(w, &rho_max) : pair_rate_max(w, &rho_max);
    double a2 = 0.0, v2 = 0.0;
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : a2, v2)
    for (int i = 0; i < nf; i++) {
        const double bx = ax[i] - g0, by = ay[i] - g1, bz = d3 ? az[i] - g2 : 0.0;
        const double s = bx * bx + by * by + bz * bz;
        const double u = vx[i] * vx[i] + vy[i] * vy[i] + (d3 ? vz[i] * vz[i] : 0.0);
        if (s > a2) a2 = s;
        if (u > v2) v2 = u;
    }
    const double dt_1 = a2 > 0.0 ? sqrt(h / sqrt(a2)) : INFINITY;
    const double dt_2 = h / (fmax(w->c, 10.0 * sqrt(v2)) + h * rate);
    return w->cfl * fmin(dt_1, dt_2);
}

/* The variable step: SPHysics' or DualSPHysics' (above) or, by default, after Monaghan & Kos
 * (1999) with the viscous bound of Morris et al. (1997):
 * dt = min(cfl h / (c + |v|max), force_cfl sqrt(h / |a|max), visc_cfl h^2 / nu_max).
 * Every rule is the same for either kernel (sph_kernel): both have support 2h,
 * and DualSPHysics bounds its step by these h-based forms whatever its kernel
 * (JSphCpu.cpp, JSphCpu::DtVariable). */
static sph_status choose_dt(sph_world *w, double *dt_out)
{
    if (w->dt_fixed > 0.0) {
        *dt_out = w->dt_fixed;
        return SPH_OK;
    }
    if (w->dt_rule != SPH_DT_LIBSPH) {
        const double dt = w->dt_rule == SPH_DT_SPHYSICS ? sphysics_dt(w) : dualsphysics_dt(w);
        if (!(dt >= w->dt_min))
            return sph_fail(w, SPH_ERR_BLOWUP, "time step collapsed at step %ld (t = %.6g s): dt = %.3g s < dt_min = "
                            "%.3g s (the %s rule)", w->step + 1, w->time, dt, w->dt_min, sph_dt_rule_name(w->dt_rule));
        *dt_out = dt;
        return SPH_OK;
    }
    const int nf = w->n_fluid;
    const double *vx = w->vel[0], *vy = w->vel[1], *ax = w->rates.acc[0], *ay = w->rates.acc[1];
    double v2max = 0.0, a2max = 0.0;
    if (w->dim == 3) {
        const double *vz = w->vel[2], *az = w->rates.acc[2];
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : v2max, a2max)
        for (int i = 0; i < nf; i++) {
            const double v2 = vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i];
            const double a2 = ax[i] * ax[i] + ay[i] * ay[i] + az[i] * az[i];
            if (v2 > v2max) v2max = v2;
            if (a2 > a2max) a2max = a2;
        }
    } else {
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(max : v2max, a2max)
        for (int i = 0; i < nf; i++) {
            const double v2 = vx[i] * vx[i] + vy[i] * vy[i], a2 = ax[i] * ax[i] + ay[i] * ay[i];
            if (v2 > v2max) v2max = v2;
            if (a2 > a2max) a2max = a2;
        }
    }
    const double h = w->h;
    const double dt_c = w->cfl * h / (w->c + sqrt(v2max));
    const double dt_f = a2max > 0.0 ? w->force_cfl * sqrt(h / sqrt(a2max)) : INFINITY;
    const double dt_v = w->rates.visc_max > 0.0 ? w->visc_cfl * h * h / w->rates.visc_max : INFINITY;
    double dt = fmin(dt_c, fmin(dt_f, dt_v));
    if (!(dt >= w->dt_min)) {
        /* name the particle with the largest acceleration: the usual culprit */
        int worst = 0;
        for (int i = 0; i < nf; i++)
            if (ax[i] * ax[i] + ay[i] * ay[i] + (w->dim == 3 ? w->rates.acc[2][i] * w->rates.acc[2][i] : 0.0) ==
                a2max) {
                worst = i;
                break;
            }
        const char *why = dt == dt_c ? "sound speed and flow speed" : dt == dt_f ? "acceleration" : "viscosity";
        return sph_fail(w, SPH_ERR_BLOWUP,
                        "time step collapsed at step %ld (t = %.6g s): dt = %.3g s < dt_min = %.3g s, limited by %s; "
                        "particle %d at (%.6g, %.6g%s) has |a| = %.3g m/s^2",
                        w->step + 1, w->time, dt, w->dt_min, why, worst, w->pos[0][worst], w->pos[1][worst],
                        sph_z_text(w, worst).s, sqrt(a2max));
    }
    *dt_out = dt;
    return SPH_OK;
}

/* sph_loss's names and docs, in its order */
static const char *const loss_names[] = {"wall-particles", "wall-line"};
static const char *const loss_docs[] = {
    "lost once behind the wall method's first row of wall particles (the wall line for a wall without particles): "
    "the wall is then crossed; SPHysics and DualSPHysics count a particle lost only when it leaves the domain",
    "lost once behind the wall line at all"};

const char *sph_loss_name(int loss)
{
    return SPH_NAME_IN(loss_names, loss);
}

const char *sph_loss_doc(int loss) { return sph_loss_name(loss) ? loss_docs[loss] : NULL; }

/* The quick test on fluid particles [i0, i1): sane (finite, inside the
 * domain) and in front of every wall's line by more than `allowed`. The first
 * that fails it, or `none`: one vectorised pass for sanity and one a wall. */
static int first_suspect(const sph_world *w, int i0, int i1, double allowed, int none)
{
    const double *x = w->pos[0], *y = w->pos[1], *rho = w->rho;
    int bad = none;
#pragma omp simd reduction(min : bad)
    for (int i = i0; i < i1; i++) bad = !(isfinite(sph_eos_pressure(w, rho[i])) & (rho[i] > 0.0)) && i < bad ? i : bad;
    for (int d = 0; d < w->dim; d++) {
        const double *xd = w->pos[d], *vd = w->vel[d], lo = w->domain_lo[d], hi = w->domain_hi[d];
#pragma omp simd reduction(min : bad)
        for (int i = i0; i < i1; i++)
            bad = !(isfinite(xd[i]) & isfinite(vd[i]) & (xd[i] >= lo) & (xd[i] <= hi)) && i < bad ? i : bad;
    }
    for (int k = 0; k < w->n_walls; k++) {
        const double ax = w->walls[k].a[0], ay = w->walls[k].a[1];
        const double nx = w->walls[k].normal[0], ny = w->walls[k].normal[1];
        if (w->dim == 3) {
            const double *z = w->pos[2], az = w->walls[k].a[2], nz = w->walls[k].normal[2];
#pragma omp simd reduction(min : bad)
            for (int i = i0; i < i1; i++)
                bad = !((x[i] - ax) * nx + (y[i] - ay) * ny + (z[i] - az) * nz > -allowed) && i < bad ? i : bad;
            continue;
        }
#pragma omp simd reduction(min : bad)
        for (int i = i0; i < i1; i++) bad = !((x[i] - ax) * nx + (y[i] - ay) * ny > -allowed) && i < bad ? i : bad;
    }
    return bad;
}

/* After an update: the first fluid particle (lowest index, so the message
 * does not depend on the threads) that is not finite, left the domain, or
 * crossed a wall (w->loss) stops the run. The quick test runs in one parallel
 * region, each thread over its share: a region per pass cost a thread wake-up
 * each (tens of microseconds with a passive wait on a VM), more than the passes. */
static sph_status check_state(sph_world *w, double t_new)
{
    const int nf = w->n_fluid;
    const double allowed = sph_loss_depth(w); /* behind a line by less is not lost */
    int bad = nf;
#pragma omp parallel num_threads(w->n_threads) reduction(min : bad)
    {
        int i0, i1;
        thread_range(nf, &i0, &i1);
        bad = first_suspect(w, i0, i1, allowed, nf);
    }
    if (bad == nf) return SPH_OK;
    /* from the first suspect on, the exact test: behind a wall's line is not
     * yet behind the walls (an obstacle's far side, a corner) */
    const int first = bad;
    bad = nf;
#pragma omp parallel for schedule(static) num_threads(w->n_threads) reduction(min : bad)
    for (int i = first; i < nf; i++) {
        /* rho finite can still give an infinite pressure */
        int ok = isfinite(sph_eos_pressure(w, w->rho[i])) && w->rho[i] > 0.0, k;
        for (int d = 0; d < w->dim; d++) {
            const double xd = w->pos[d][i];
            ok = ok && isfinite(xd) && isfinite(w->vel[d][i]) && xd >= w->domain_lo[d] && xd <= w->domain_hi[d];
        }
        double l;
        if (ok && sph_lost_through_walls(w, i, &k, &l)) ok = 0;
        if (!ok && i < bad) bad = i;
    }
    if (bad == nf) return SPH_OK;
    const int i = bad;
    const double xi = w->pos[0][i], yi = w->pos[1][i];
    int k;
    double l;
    const char *what;
    int finite = isfinite(sph_eos_pressure(w, w->rho[i]));
    for (int d = 0; d < w->dim; d++) finite = finite && isfinite(w->pos[d][i]) && isfinite(w->vel[d][i]);
    if (!finite)
        what = "is not finite (NaN or infinity)";
    else if (!(w->rho[i] > 0.0))
        what = "has a density <= 0";
    else if (sph_lost_through_walls(w, i, &k, &l))
        return sph_fail(w, SPH_ERR_BLOWUP,
                        "particle %d crossed wall %d at step %ld (t = %.6g s): at (%.6g, %.6g%s), %.3g m behind its %s%s",
                        i, k, w->step + 1, t_new, xi, yi, sph_z_text(w, i).s, -l, w->dim == 3 ? "plane" : "line",
                        w->loss == SPH_LOSS_WALL_PARTICLES && w->wall_row_depth > 0.0 ? ", past the wall particles' first row"
                                                                                       : "");
    else
        what = "left the domain";
    if (w->dim == 3)
        return sph_fail(w, SPH_ERR_BLOWUP,
                        "particle %d %s at step %ld (t = %.6g s): x = (%.6g, %.6g, %.6g), v = (%.6g, %.6g, %.6g), "
                        "rho = %.6g", i, what, w->step + 1, t_new, xi, yi, w->pos[2][i], w->vel[0][i], w->vel[1][i],
                        w->vel[2][i], w->rho[i]);
    return sph_fail(w, SPH_ERR_BLOWUP,
                    "particle %d %s at step %ld (t = %.6g s): x = (%.6g, %.6g), v = (%.6g, %.6g), rho = %.6g", i, what,
                    w->step + 1, t_new, xi, yi, w->vel[0][i], w->vel[1][i], w->rho[i]);
}

/* SPHysics Verlet: v^{n+1} = v^{n-1} + 2 dt a^n, rho likewise,
 * x^{n+1} = x^n + dt v^n + dt^2/2 a^n; every verlet_euler_every steps (and
 * on the first) an Euler step v^{n+1} = v^n + dt a^n decouples the two
 * interleaved solutions.
 * The 2 dt leapfrog is unstable for any diffusion term, and the density flux
 * of Eq. 16 (rate ~ 0.4 c / h) grows its parasitic mode faster than an Euler
 * step every 40 steps can remove it. Its diagonal part is therefore taken
 * DuFort-Frankel style, rho_i^n -> (rho_i^{n+1} + rho_i^{n-1}) / 2, which is
 * unconditionally stable and still explicit (def.verlet_dufort_frankel). */
static void verlet_update(sph_world *w, double dt)
{
    const int n = w->n, nf = w->n_fluid, dim = w->dim;
    const int euler = !w->have_history || w->step % w->verlet_euler_every == 0;
    const double f = euler ? 1.0 : 2.0, hdt2 = 0.5 * dt * dt;
    double *rho = w->rho, *ro = w->rho_old;
    const double *drho = w->rates.drho, *diag = w->rates.diff_diag;
    const int dufort = w->verlet_dufort_frankel && !euler;
    /* one parallel region for every component and the density (each i touches
     * only its own entries, so the loops need no barrier between them) */
#pragma omp parallel num_threads(w->n_threads)
    {
        for (int d = 0; d < dim; d++) {
            double *x = w->pos[d], *v = w->vel[d], *vo = w->vel_old[d];
            const double *a = w->rates.acc[d], *xs = w->rates.xsph[d];
#pragma omp for schedule(static) nowait
            for (int i = 0; i < nf; i++) {
                const double v_now = v[i];
                x[i] += dt * (v_now + xs[i]) + hdt2 * a[i];
                v[i] = (euler ? v_now : vo[i]) + f * dt * a[i];
                vo[i] = v_now;
            }
        }
#pragma omp for schedule(static) nowait
        for (int i = 0; i < n; i++) {
            const double r_now = rho[i];
            if (dufort) {
                const double s = dt * diag[i]; /* <= 0 */
                rho[i] = (ro[i] * (1.0 + s) + 2.0 * dt * (drho[i] - diag[i] * r_now)) / (1.0 - s);
            } else {
                rho[i] = (euler ? r_now : ro[i]) + f * dt * drho[i];
            }
            ro[i] = r_now;
        }
    }
    /* after the explicit update; it reads no density */
    if (w->wall->verlet_implicit) w->wall->verlet_implicit(w, dt, euler);
    w->have_history = 1;
}

/* The half step both two-stage integrators start with: the start level y^n
 * goes into the *_old arrays, then x, v, rho move by dt/2 with the rates at
 * n, and the rates are evaluated there. */
static sph_status half_step(sph_world *w, double dt)
{
    const int n = w->n, nf = w->n_fluid, dim = w->dim;
    const double half = 0.5 * dt;
#pragma omp parallel num_threads(w->n_threads) /* one region, no barriers: as in verlet_update */
    {
        for (int d = 0; d < dim; d++) {
            double *x = w->pos[d], *v = w->vel[d], *vo = w->vel_old[d], *xo = w->pos_old[d];
            const double *a = w->rates.acc[d], *xs = w->rates.xsph[d];
#pragma omp for schedule(static) nowait
            for (int i = 0; i < nf; i++) {
                xo[i] = x[i];
                vo[i] = v[i];
                x[i] += half * (v[i] + xs[i]);
                v[i] += half * a[i];
            }
        }
#pragma omp for schedule(static) nowait
        for (int i = 0; i < n; i++) {
            w->rho_old[i] = w->rho[i];
            w->rho[i] += half * w->rates.drho[i];
        }
    }
    w->in_substep = 1;
    sph_status st = compute_rates_at(w, w->time + half);
    w->in_substep = 0;
    return st;
}

/* Predictor-corrector (Monaghan 1989; the SPHysics form): the half step,
 * then the half step corrected with the rates there and extrapolated:
 * y^{n+1} = 2 y^{n+1/2} - y^n. Positions use the corrected half-step
 * velocity. Two rate evaluations per step. */
static sph_status pc_update(sph_world *w, double dt)
{
    const int n = w->n, nf = w->n_fluid, dim = w->dim;
    const double half = 0.5 * dt;
    sph_status st = half_step(w, dt);
    if (st) return st;
#pragma omp parallel num_threads(w->n_threads) /* one region, no barriers: as in verlet_update */
    {
        for (int d = 0; d < dim; d++) {
            double *x = w->pos[d], *v = w->vel[d];
            const double *vo = w->vel_old[d], *xo = w->pos_old[d], *a = w->rates.acc[d], *xs = w->rates.xsph[d];
#pragma omp for schedule(static) nowait
            for (int i = 0; i < nf; i++) {
                const double vh = vo[i] + half * a[i];
                const double xh = xo[i] + half * (vh + xs[i]);
                v[i] = 2.0 * vh - vo[i];
                x[i] = 2.0 * xh - xo[i];
            }
        }
#pragma omp for schedule(static) nowait
        for (int i = 0; i < n; i++) {
            const double rh = w->rho_old[i] + half * w->rates.drho[i];
            w->rho[i] = 2.0 * rh - w->rho_old[i];
        }
    }
    w->have_history = 0; /* the PC step needs no history; a switch to Verlet starts with Euler */
    return SPH_OK;
}

/* Symplectic position Verlet, kick-drift-kick (Leimkuhler, Reich & Skeel
 * 1996), in the form DualSPHysics runs by default (JSphCpu.cpp,
 * JSphCpu::ComputeSymplecticPre and JSphCpu::ComputeSymplecticCorr): the
 * half step, then with the rates at n+1/2
 *   v^{n+1} = v^n + dt a^{n+1/2},   x^{n+1} = x^n + dt (v^n + v^{n+1}) / 2,
 *   rho^{n+1} = rho^n (2 - e) / (2 + e),   e = -dt (drho / rho)^{n+1/2},
 * the density from d ln(rho)/dt by the trapezoidal rule (it stays positive).
 * Positions and velocities are the predictor-corrector's in exact
 * arithmetic (2 y^{n+1/2} - y^n is the same update); the density is not, and
 * neither are the rounding errors. Two rate evaluations per step. */
static sph_status symplectic_update(sph_world *w, double dt)
{
    const int n = w->n, nf = w->n_fluid, dim = w->dim;
    const double half = 0.5 * dt;
    sph_status st = half_step(w, dt);
    if (st) return st;
#pragma omp parallel num_threads(w->n_threads) /* one region, no barriers: as in verlet_update */
    {
        for (int d = 0; d < dim; d++) {
            double *x = w->pos[d], *v = w->vel[d];
            const double *vo = w->vel_old[d], *xo = w->pos_old[d], *a = w->rates.acc[d], *xs = w->rates.xsph[d];
#pragma omp for schedule(static) nowait
            for (int i = 0; i < nf; i++) {
                const double v_new = vo[i] + dt * a[i];
                x[i] = xo[i] + half * (vo[i] + v_new) + dt * xs[i];
                v[i] = v_new;
            }
        }
#pragma omp for schedule(static) nowait
        for (int i = 0; i < n; i++) {
            const double e = -dt * w->rates.drho[i] / w->rho[i];
            w->rho[i] = w->rho_old[i] * (2.0 - e) / (2.0 + e);
        }
    }
    w->have_history = 0; /* needs no history; a switch to Verlet starts with Euler */
    return SPH_OK;
}

sph_status sph_world_step(sph_world *w)
{
    if (!w) return SPH_ERR_INVALID;
    if (w->status) return SPH_ERR_STATE;
    sph_status st = sph_compute_rates(w);
    if (st) return st;
    double dt = 0.0, t0 = sph_clock();
    if ((st = choose_dt(w, &dt))) return st;
    if (w->integrator == SPH_INTEGRATOR_VERLET) {
        verlet_update(w, dt);
    } else {
        lap(w, SPH_STAGE_INTEGRATE, &t0);
        /* each times its own second rate evaluation */
        st = w->integrator == SPH_INTEGRATOR_SYMPLECTIC ? symplectic_update(w, dt) : pc_update(w, dt);
        if (st) return st;
        t0 = sph_clock();
    }
    if (w->wall->update) w->wall->update(w, dt);
    sph_periodic_wrap(w);
    lap(w, SPH_STAGE_INTEGRATE, &t0);
    const double t_new = w->time + dt;
    if (!(t_new > w->time)) /* dt below the resolution of t: advance() would never end */
        return sph_fail(w, SPH_ERR_BLOWUP,
                        "time step at step %ld (t = %.17g s): dt = %.3g s no longer advances t; particle 0 at "
                        "(%.6g, %.6g)",
                        w->step + 1, w->time, dt, w->pos[0][0], w->pos[1][0]);
    st = check_state(w, t_new);
    lap(w, SPH_STAGE_CHECK, &t0);
    if (st) return st;
    w->time = t_new;
    w->last_dt = dt;
    w->step++;
    w->profile.steps++;
    return SPH_OK;
}

sph_status sph_world_advance(sph_world *w, double t_end, long max_steps)
{
    if (!w) return SPH_ERR_INVALID;
    if (w->status) return SPH_ERR_STATE;
    if (!isfinite(t_end)) return sph_reject(w, "advance: t_end must be finite, got %g", t_end);
    for (long k = 0; w->time < t_end && (max_steps <= 0 || k < max_steps); k++) {
        sph_status st = sph_world_step(w);
        if (st) return st;
    }
    return SPH_OK;
}
