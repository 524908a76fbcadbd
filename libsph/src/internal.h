/* Internals shared by the solver's source files. Not part of the API. */
#ifndef SPH_INTERNAL_H
#define SPH_INTERNAL_H

#include <math.h>

#include "sph/sph.h"

#define SPH_MAX_DIM 3
#define SPH_PI 3.14159265358979323846
#define SPH_MSG_LEN 512

/* a parallel region's share of the work: this thread's number and the team's size */
#ifdef _OPENMP
#include <omp.h>
static inline int thread_num(void) { return omp_get_thread_num(); }
static inline int thread_count(void) { return omp_get_num_threads(); }
#else
static inline int thread_num(void) { return 0; }
static inline int thread_count(void) { return 1; }
#endif

/* [*i0, *i1): this thread's contiguous, near-equal share of [0, n) */
static inline void thread_range(int n, int *i0, int *i1)
{
    const int t = thread_num(), nt = thread_count();
    *i0 = (int)((long long)n * t / nt);
    *i1 = (int)((long long)n * (t + 1) / nt);
}

/* Cell list over a box, cell size >= 2h (neighbours lie in the 3^dim block).
 * The cells are those of a lattice from lo (cell k along axis d spans
 * lo + [k, k + 1) / inv_cell), the ncell[d] of them from org[d] on: the whole
 * lattice (org = 0, sph_grid_build), or the window of it around the fluid
 * (sph_grid_build_near_fluid), whose cells and their order are those of the
 * whole lattice, so the sums over them are bitwise the same. */
typedef struct sph_grid {
    double lo[SPH_MAX_DIM];
    double inv_cell[SPH_MAX_DIM];
    int org[SPH_MAX_DIM];   /* the lattice's cell of this grid's cell 0, per axis */
    int ncell[SPH_MAX_DIM];
    int total_cells;
    int *cell_start;  /* total_cells + 1 offsets into index; cell_start[total_cells] entries held */
    int *index;       /* particle indices sorted by cell, ascending within a cell */
    int *cell_of;     /* cell of each particle; -1 for one outside the window (sph_grid_holds) */
    int *coord_y;     /* sph_grid_build_near_fluid's scratch: each entry's row */
    int capacity;     /* particles the index arrays hold */
    /* wall entries (source >= n_fluid: wall particles and their periodic images) in the cells
     * before each cell, total_cells + 1 of them (sph_grid_count_walls); a cell's wall entries are
     * its last ones, each kind's index ascending in it */
    int *walls_before, walls_cells;
    /* 1 where the cell's block (pair.h, block_around) holds a wall entry, per cell
     * (sph_grid_count_walls): a fluid particle elsewhere has no wall particle to gather from */
    unsigned char *walls_near;
    int particles;    /* entries in the last build, held or not */
} sph_grid;

/* Cells are 2h / SPH_ROW_SPLIT tall and 2h / SPH_CELL_SPLIT wide: the
 * neighbours of a particle are in the SPH_ROW_SPLIT rows above and below and
 * SPH_CELL_SPLIT cells either side, and a row of cells is one contiguous run of
 * the index. Thin rows let the fluid loop trim each row above a particle to
 * the chord of its support (fluid.c). */
#define SPH_CELL_SPLIT 4
#define SPH_ROW_SPLIT 1
static inline void sph_cell_size(double h, double cell[3])
{
    cell[0] = 2.0 * h / SPH_CELL_SPLIT;
    cell[1] = 2.0 * h / SPH_ROW_SPLIT;
    cell[2] = 2.0 * h / SPH_ROW_SPLIT;
}
/* The cell list holds at most max(SPH_GRID_MIN_CAP, 8 n) cells (grid.c). */
#define SPH_GRID_MIN_CAP 4194304.0

/* The particle data the fluid loop reads, copied in cell order once per rate
 * evaluation: a row of cells is then one contiguous run, which the loop
 * streams through SPH_VEC lanes at a time, and sums into the accumulators in
 * the same order. Each row is followed by SPH_VEC - 1 far-away entries, so a
 * run rounded up to whole vectors stays inside its own row (fluid.c). */
#define SPH_VEC 4
#define SPH_ROW_PAD (SPH_VEC - 1)
typedef struct sph_packed {
    int capacity;
    int rows;                           /* rows of cells (3D: ncy ncz of them, row = z ncy + y); row r starts at
                                           cell_start[r ncx] + r SPH_ROW_PAD */
    int *row_fluid, row_capacity;       /* fluid particles in each row: the threads' share of the work */
    double *x, *y, *vx, *vy, *rho, *pr; /* pr = P / rho^2 */
    double *fluid;                      /* 1 for a fluid particle, 0 for a wall particle */
    double *ax, *ay, *dr, *dd;          /* the fluid loop's sums, in the same order (3D: dd only, the rest in acc4) */
    /* laminar + SPS only (else NULL): the SPS stress / rho^2 (xx, xy, yy; 3D adds xz, yz, zz) of each
     * entry, 0 off the fluid */
    double *tau_xx, *tau_xy, *tau_yy, *tau_xz, *tau_yz, *tau_zz;
    double *z, *vz;                     /* 3D only (else NULL) */
    double *az;                         /* fluid3d.c's gathered views only (the world's 3D sums are in acc4) */
    /* 3D only (else NULL), 32-byte aligned: each entry's sums ax, ay, az, dr side by side, and a copy of its
     * x, y, z, vx, vy, vz, rho, pr side by side, so that fluid3d.c adds a neighbour's share back and copies
     * a listed neighbour a vector at a time */
    double *acc4, *rec8;
} sph_packed;

/* Time derivatives filled by one rate evaluation. */
typedef struct sph_rates {
    double *acc[SPH_MAX_DIM];
    double *drho;
    double *diff_diag;/* d(drho_i)/d(rho_i) of the density flux (Eq. 16), for the DuFort-Frankel step */
    double visc_max;  /* largest kinematic viscosity seen [m^2/s], for the viscous dt bound */
    double *xsph[SPH_MAX_DIM]; /* XSPH velocity correction of each fluid particle; zero when def.xsph = 0 */
} sph_rates;

typedef struct sph_wall_method sph_wall_method;

struct sph_world {
    sph_status status;
    char message[SPH_MSG_LEN];

    /* parameters, resolved from the def */
    int dim;
    double d0, h, rho0, c;
    double gravity[SPH_MAX_DIM];     /* the body force of this rate evaluation: gravity_def, ramped (step.c) */
    double gravity_def[SPH_MAX_DIM]; /* def.gravity: the sound speed, the energy's potential, the state's hash */
    double gravity_ramp;             /* def.gravity_ramp [s]; 0 = off */
    double eddy_a, diffusion, visc_eps;
    sph_eos eos;
    sph_kernel kernel;
    double tait_gamma, tait_b; /* Tait: gamma and B = c^2 rho0 / gamma */
    double xsph;               /* XSPH epsilon, 0 = off */
    sph_loss loss;             /* when a particle is lost through a wall (step.c check_state) */
    sph_momentum_form momentum_form;     /* pair.h, sph_pair_momentum */
    sph_continuity_form continuity_form; /* pair.h, sph_pair_continuity */
    int tensile;                         /* pair.h, Monaghan's (2000) tensile correction */
    double wall_row_depth;     /* depth of the wall particles' first row behind the wall line, set by
                                  sph_wall_particles_place; 0 for a wall without particles */
    sph_viscosity viscosity;
    double artificial_alpha, laminar_nu, sps_cs, sps_ci;
    int shepard_every;
    double *tau[6];  /* SPS stress / rho (xx, xy, yy; 3D adds xz, yz, zz) per particle, when SPS is on */
    double *scratch; /* one double per particle, for a stage's own use */
    int diffusion_hydrostatic;
    sph_integrator integrator;
    int verlet_euler_every, verlet_dufort_frankel;
    double cfl, force_cfl, visc_cfl, dt_fixed, dt_min;
    sph_dt_rule dt_rule;
    double domain_lo[SPH_MAX_DIM], domain_hi[SPH_MAX_DIM];
    int n_threads;
    /* periodic along x (periodic.c): the period [period_lo, period_hi) */
    int periodic_x;
    double period_lo, period_hi;

    sph_wall_segment *walls;
    int n_walls;
    const sph_wall_method *wall;
    void *wall_params; /* the method's parameter struct, filled from the def (wall_methods.c) */
    void *wall_state;  /* owned by the wall method */

    /* particles: the first n_fluid are fluid, the rest belong to the wall method */
    int n, n_fluid, capacity;
    double *pos[SPH_MAX_DIM], *vel[SPH_MAX_DIM], *rho, *p, *mass;
    /* gamma: the part of the kernel's support on the fluid side of the walls
     * (1 away from walls); kept by wall methods that need it */
    double *gamma;
    /* periodic images (periodic.c): entries n .. n + n_images - 1 of the particle arrays are
     * copies of the particles within 2h of a periodic side, shifted by the period; the cell
     * list holds them, no integrator moves them, every rate evaluation makes them anew.
     * source[j] is the particle entry j stands for (j itself for j < n): a neighbour j is
     * fluid when source[j] < n_fluid, and a wall method's own arrays are indexed by
     * source[j] - n_fluid. */
    int n_images, *source, source_capacity;
    /* integrator history: Verlet's previous level, or the predictor-corrector start level */
    double *pos_old[SPH_MAX_DIM], *vel_old[SPH_MAX_DIM], *rho_old;
    int have_history;

    sph_rates rates;
    sph_grid grid;
    sph_packed packed;

    double time, last_dt;
    long step;
    int in_substep; /* inside the predictor-corrector's second evaluation */
    sph_profile profile;
    double fluid_pairs; /* pairs found by the last fluid evaluation */
    int reference_loops; /* tests: run the reference loops instead of the fast ones */
};

/* A parameter of a wall method: its public description and where its value
 * goes in the method's parameter struct (a double for SPH_PARAM_REAL, an int
 * for the others). */
typedef struct sph_wall_param {
    sph_param_info info;
    size_t offset;
} sph_wall_param;

/* A wall method: one source file each, one const table each, listed once in
 * wall_methods.c. The method owns its parameters (their struct, defaults and
 * ranges), its state and its hooks; the solver calls the hooks in this order
 * and never asks which method is active. Any hook may be NULL. */
struct sph_wall_method {
    const char *name;
    const char *doc;
    const sph_wall_param *params; /* w->wall_params points at a struct of params_size bytes */
    int n_params;
    /* parameters k >= n_hashed (when > 0) are in a checkpoint's fingerprint only when not at their
     * default: added later, so that the states saved before them still load; 0 = all hashed */
    int n_hashed;
    size_t params_size;
    /* the dimensions it steps in, bit d for d = 2, 3 (SPH_DIMS_2D, SPH_DIMS_3D); 0 = 2D only */
    int dims;
    /* Once at creation, the fluid in place and the parameters in
     * w->wall_params: may append wall particles (sph_world_add_particles),
     * set wall_state, and refuse a fluid it cannot hold (sph_fail). */
    sph_status (*init)(sph_world *w);
    void (*destroy)(sph_world *w);
    /* Each rate evaluation, after the cell list and the pressures of Eq. 7,
     * before the fluid loop reads the particles: where a method sets its
     * wall particles' state from the fluid. */
    void (*before_rates)(sph_world *w);
    /* After the fluid loop: the wall's contribution to w->rates; raises
     * w->rates.visc_max if needed. */
    void (*add_rates)(sph_world *w);
    /* After every contribution is summed, before gravity: corrections of
     * the whole sums (e.g. a kernel renormalisation). */
    void (*after_rates)(sph_world *w);
    /* Each step, after the integrator moved the particles by dt: the
     * method's own evolving quantities. */
    void (*update)(sph_world *w, double dt);
    /* Verlet only, after its explicit update of x and v (step.c verlet_update; euler: this step was an
     * Euler one): where a method takes a stiff term of its own rates implicitly. NULL for most. */
    void (*verlet_implicit)(sph_world *w, double dt, int euler);
    /* The energy the wall's forces hold at the current positions [J], for
     * the diagnostics; NULL for a method whose wall holds none of its own. */
    double (*energy)(const sph_world *w);
};

#define SPH_DIMS_2D (1 << 2)
#define SPH_DIMS_3D (1 << 3)
const sph_wall_method *sph_find_wall_method(const char *name);
/* Fills w->wall_params from the defaults and def->wall_params (refusing an
 * unknown name, a repeated one or a value out of range). */
sph_status sph_wall_params_resolve(sph_world *w, const sph_world_def *def);
/* The value of the world's wall parameter k (0 <= k < w->wall->n_params), as a double. */
double sph_wall_param_value(const sph_world *w, int k);

/* The name of value i of an enum from its table of names (NULL out of range):
 * every sph_*_name function of the public API. */
static inline const char *sph_name_in(const char *const *names, int count, int i)
{
    return i >= 0 && i < count ? names[i] : NULL;
}
#define SPH_NAME_IN(names, i) sph_name_in((names), (int)(sizeof(names) / sizeof((names)[0])), (i))

/* world.c */
sph_status sph_fail(sph_world *w, sph_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* Refuses an input without putting the world in a failed state. */
sph_status sph_reject(sph_world *w, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
sph_status sph_world_add_particles(sph_world *w, int count);
/* Room for `total` entries in every particle array, the count unchanged (the periodic images). */
sph_status sph_world_reserve(sph_world *w, int total);
/* Is particle i behind the walls? Sets the wall and the (negative) distance. */
int sph_outside_walls(const sph_world *w, int i, int *wall, double *dist);
/* How far behind the walls' lines a fluid particle may be before it is lost:
 * the first row of wall particles under SPH_LOSS_WALL_PARTICLES, else 0. */
static inline double sph_loss_depth(const sph_world *w)
{
    return w->loss == SPH_LOSS_WALL_PARTICLES ? w->wall_row_depth : 0.0;
}
/* Is fluid particle i lost through the walls: behind them by more than sph_loss_depth? */
int sph_lost_through_walls(const sph_world *w, int i, int *wall, double *dist);
int sph_point_behind_walls(const sph_world *w, double x, double y, int *wall, double *dist);
/* Wall k's signed distance l from its line (3D: plane) along its normal, and the distance dd from p
 * (z ignored in 2D) to the wall's nearest point (the foot of the perpendicular clamped to its ends or edges). */
void sph_wall_distance(const sph_world *w, int k, const double p[3], double *l, double *dd);
/* The same in 3D, the walls rectangles (sph_wall_segment): p = (x, y, z). */
int sph_point_behind_walls3(const sph_world *w, const double p[3], int *wall, double *dist);

/* A 3D wall's frame (sph_wall_segment): the unit edges e1 = (b - a)/len1, e2 = span/len2 and the
 * normal; a point's coordinates in it: u along e1 and v along e2 from the corner a, l along the normal. */
typedef struct sph_rect {
    double a[3], e1[3], e2[3], n[3];
    double len1, len2;
} sph_rect;
static inline sph_rect sph_rect_of(const sph_wall_segment *s)
{
    sph_rect r;
    double t1[3], l1 = 0.0, l2 = 0.0;
    for (int d = 0; d < 3; d++) {
        t1[d] = s->b[d] - s->a[d];
        l1 += t1[d] * t1[d];
        l2 += s->span[d] * s->span[d];
    }
    r.len1 = sqrt(l1);
    r.len2 = sqrt(l2);
    for (int d = 0; d < 3; d++) {
        r.a[d] = s->a[d];
        r.e1[d] = t1[d] / r.len1;
        r.e2[d] = s->span[d] / r.len2;
        r.n[d] = s->normal[d];
    }
    return r;
}
static inline void sph_rect_coords(const sph_rect *r, const double p[3], double *u, double *v, double *l)
{
    const double dx = p[0] - r->a[0], dy = p[1] - r->a[1], dz = p[2] - r->a[2];
    *u = dx * r->e1[0] + dy * r->e1[1] + dz * r->e1[2];
    *v = dx * r->e2[0] + dy * r->e2[1] + dz * r->e2[2];
    *l = dx * r->n[0] + dy * r->n[1] + dz * r->n[2];
}
/* ", z" of particle i for a message's coordinates in 3D, "" in 2D */
typedef struct sph_ztext {
    char s[40];
} sph_ztext;
sph_ztext sph_z_text(const sph_world *w, int i);
/* A particle's position as a 3-vector (z = 0 in 2D). */
static inline void sph_pos3(const sph_world *w, int i, double p[3])
{
    p[0] = w->pos[0][i];
    p[1] = w->pos[1][i];
    p[2] = w->dim == 3 ? w->pos[2][i] : 0.0;
}

/* periodic.c */
/* Checks the def's periodic fields against the walls and the fluid (after the walls and the
 * fluid are in the world, before the wall method places its particles). */
sph_status sph_periodic_setup(sph_world *w, const sph_world_def *def);
/* The source array for the particles in place (identity); called once the wall particles are in. */
sph_status sph_periodic_init_source(sph_world *w);
/* Fluid positions (and the integrator's start level) back into the period. */
void sph_periodic_wrap(sph_world *w);
/* The images of the particles within 2h of a periodic side, from their current state. */
sph_status sph_periodic_images(sph_world *w);
/* The images' velocity, density and pressure again from their sources (after a stage set them). */
void sph_periodic_refresh(sph_world *w);
/* Every entry the cell list holds: the particles and their images. */
static inline int sph_entry_count(const sph_world *w) { return w->n + w->n_images; }

/* wall_particles.c: the wall particles of the particle methods. */
typedef struct sph_wall_particles {
    int count;
    double *normal[3]; /* unit normal into the fluid, of the wall each particle belongs to ([2]: 3D only) */
    int *wall;         /* that wall's index */
} sph_wall_particles;
/* Appends particles along every wall: `layers` rows, row k at
 * depth + k * gap behind the wall line and shifted along it by k * stagger, spacing
 * `spacing` along the wall. Rows run on past the wall's ends by `overrun`
 * so that corners are filled; a particle closer than spacing/2 to one
 * already placed, or on the fluid side of the walls, is left out. */
sph_status sph_wall_particles_place(sph_world *w, sph_wall_particles *wp, double spacing, int layers, double depth,
                                    double gap, double stagger, double overrun, double mass);
void sph_wall_particles_free(sph_wall_particles *wp);
/* The adami and non-discrete walls' `safety`: a Lennard-Jones-type push from each wall line on the fluid
 * particles closer to it than d0/2 (Monaghan 1994), strength D = coef c^2, added to rates.acc;
 * coef = 0 does nothing. */
void sph_wall_safety_force(sph_world *w, double coef);

/* grid.c */
sph_status sph_grid_build(sph_grid *g, int dim, const double *const pos[SPH_MAX_DIM], int n,
                          const double lo[SPH_MAX_DIM], const double hi[SPH_MAX_DIM],
                          const double cell[SPH_MAX_DIM], int threads);
void sph_grid_free(sph_grid *g);
/* The world's cell list (step.c): the cells of the lattice sph_grid_build would
 * make, only those within SPH_CELL_SPLIT + 2 columns and SPH_ROW_SPLIT + 1 rows
 * of a fluid entry's cell, from an even row so that fluid.c's row colours stay
 * the lattice's (the whole lattice when there is no fluid, or nothing else). An
 * entry outside them is further than 2h from every fluid entry: a wall
 * particle that sees no fluid, which the cell list does not hold (cell_of =
 * -1). The wall particles of the tank's far reaches would otherwise cost
 * every build, count and fluid loop their empty cells (the grid spans the
 * tank: several cells a particle). 2D. */
sph_status sph_grid_build_near_fluid(sph_grid *g, const double *const pos[SPH_MAX_DIM], int n,
                                     const double lo[SPH_MAX_DIM], const double hi[SPH_MAX_DIM],
                                     const double cell[SPH_MAX_DIM], int threads, int n_fluid, const int *source);
/* Does the cell list hold entry i? A wall particle it does not hold has no
 * fluid within 2h (sph_grid_build_near_fluid): a hook that gathers from the
 * fluid gives it the sums of no neighbours, and must not take its block_of. */
static inline int sph_grid_holds(const sph_grid *g, int i) { return g->cell_of[i] >= 0; }
/* Fills g->walls_before and g->walls_near for the first n_fluid particles being fluid. */
sph_status sph_grid_count_walls(sph_grid *g, int n_fluid, const int *source);
/* The wall particles' hooks visit only the entries of the other kind: in the
 * run of cells c0..c1 of one row, `walls` = 1 counts the wall entries, 0 the
 * fluid ones; in cell c those of that kind are [part_begin, part_end). Either
 * kind stays in the cell list's order, so the sums are bitwise those of a
 * scan of every entry that skips the other kind. */
static inline int sph_grid_run_count(const sph_grid *g, int c0, int c1, int walls)
{
    const int nw = g->walls_before[c1 + 1] - g->walls_before[c0];
    return walls ? nw : g->cell_start[c1 + 1] - g->cell_start[c0] - nw;
}
/* Does the block of fluid entry i hold any wall entry? When not, a hook's
 * SPH_FOR_KIND over the wall entries visits none: its sums stay the zeros
 * they start at (and adding a zero changes no sum: one that starts at +0
 * never becomes -0), so it may skip the particle. */
static inline int sph_grid_walls_near(const sph_grid *g, int i) { return g->walls_near[g->cell_of[i]]; }
static inline int sph_grid_first_wall(const sph_grid *g, int c)
{
    return g->cell_start[c + 1] - (g->walls_before[c + 1] - g->walls_before[c]);
}
static inline int sph_grid_part_begin(const sph_grid *g, int c, int walls)
{
    return walls ? sph_grid_first_wall(g, c) : g->cell_start[c];
}
static inline int sph_grid_part_end(const sph_grid *g, int c, int walls)
{
    return walls ? g->cell_start[c + 1] : sph_grid_first_wall(g, c);
}
/* for (kk ...) over the entries of one kind in the cell block b (pair.h's
 * cell_block), row by row, skipping the rows with none of them */
#define SPH_FOR_KIND(g, b, walls, kk)                                                                    \
    for (int yy_ = (b).y0; yy_ <= (b).y1; yy_++)                                                          \
        if (sph_grid_run_count((g), yy_ * (b).ncx + (b).x0, yy_ * (b).ncx + (b).x1, (walls)))            \
            for (int c_ = yy_ * (b).ncx + (b).x0; c_ <= yy_ * (b).ncx + (b).x1; c_++)                     \
                for (int kk = sph_grid_part_begin((g), c_, (walls)), ke_ = sph_grid_part_end((g), c_, (walls)); \
                     kk < ke_; kk++)
/* Cell coordinate along axis d, clamped into the grid (clamping keeps the
 * neighbourhood exact: it never moves two points further apart). */
static inline int sph_grid_coord(const sph_grid *g, int d, double x)
{
    double f = (x - g->lo[d]) * g->inv_cell[d];
    const double first = (double)g->org[d], last = (double)(g->org[d] + g->ncell[d] - 1);
    f = f >= first ? f : first; /* also NaN; branch-free, so the grid's loop vectorises */
    f = f < last ? f : last;
    return (int)f - g->org[d];
}

/* fluid.c: the packed copy of the particles, in the grid's order, the fluid loops' accumulators zeroed. */
sph_status sph_pack(sph_world *w);
void sph_packed_free(sph_packed *pk);
/* fluid.c: the packed sums back to the fluid particles' rates, this thread's share of the rows (called
 * by every thread of a parallel region, after the pair loop's barrier). */
void sph_rates_from_packed(sph_world *w);
/* fluid.c: particle-particle rates, Eqs. 7-10 and 16. */
void sph_fluid_rates(sph_world *w);
/* The Shepard filter: rho_i = sum m_j W_ij / sum (m_j / rho_j) W_ij over the fluid. */
void sph_shepard_filter(sph_world *w);
/* XSPH (Monaghan 1989): w->rates.xsph of each fluid particle from its fluid
 * neighbours; a wall method adds its particles' share in add_rates if its
 * reference does. */
void sph_xsph_fluid(sph_world *w);
/* fluid3d.c: the same three in 3D (the functions above call them when w->dim == 3) */
void sph_fluid_rates3(sph_world *w);
void sph_shepard_filter3(sph_world *w);
void sph_xsph_fluid3(sph_world *w);

/* step.c */
/* the rates of the current state at the world's time (a half step takes its own, step.c) */
sph_status sph_compute_rates(sph_world *w);
/* The box the cell list spans: the particles', grown by 2h, within the domain. */
void sph_particle_box(const sph_world *w, double lo[SPH_MAX_DIM], double hi[SPH_MAX_DIM]);
double sph_clock(void); /* seconds, for the stage profile */

/* The equation of state and its inverse (the wall methods that set a wall
 * particle's density from a pressure use it): Eq. 7, P = c^2 (rho - rho0),
 * or Tait's, P = B ((rho/rho0)^gamma - 1) with B = c^2 rho0 / gamma
 * (Monaghan 1994, Eq. 3.4; SPHysics 2D EoS_Tait_2D.f; DualSPHysics
 * JSphCpu::ComputePress); both have dP/drho = c^2 at rho0. */
static inline double sph_eos_pressure(const sph_world *w, double rho)
{
    if (w->eos == SPH_EOS_TAIT) return w->tait_b * (pow(rho / w->rho0, w->tait_gamma) - 1.0);
    return w->c * w->c * (rho - w->rho0);
}
/* The sound speed of a particle of density rho: c for Eq. 7; for Tait,
 * sqrt(dP/drho) = c (rho/rho0)^((gamma - 1)/2) (SPHysics EoS_Tait_2D.f writes the exponent 3, gamma = 7). */
static inline double sph_eos_sound_speed(const sph_world *w, double rho)
{
    if (w->eos == SPH_EOS_TAIT) return w->c * pow(rho / w->rho0, 0.5 * (w->tait_gamma - 1.0));
    return w->c;
}

static inline double sph_eos_density(const sph_world *w, double p)
{
    /* Tait has no density for a tension beyond -B: held at rho0 1e-6^(1/gamma) */
    if (w->eos == SPH_EOS_TAIT) return w->rho0 * pow(fmax(1.0 + p / w->tait_b, 1e-6), 1.0 / w->tait_gamma);
    return w->rho0 + p / (w->c * w->c);
}

/* The kernel, inline for the hot loops (kernel.c has the public versions). */
static inline double sph_kernel_sigma(int dim, double h)
{
    /* normalisation 1/w of the cubic spline (paper Sec. 1) */
    return dim == 2 ? 10.0 / (7.0 * SPH_PI * h * h)
                    : 1.0 / (SPH_PI * h * h * h);
}
/* f(q) of docs/method.md; W = sigma f(r/h) */
static inline double sph_spline_f(double q)
{
    if (q < 1.0) return 1.0 - 1.5 * q * q + 0.75 * q * q * q;
    if (q < 2.0) { double t = 2.0 - q; return 0.25 * t * t * t; }
    return 0.0;
}
/* f'(q) = df/dq */
static inline double sph_spline_df(double q)
{
    if (q < 1.0) return -3.0 * q + 2.25 * q * q;
    if (q < 2.0) { double t = 2.0 - q; return -0.75 * t * t; }
    return 0.0;
}

/* Wendland C2 (Wendland 1995), DualSPHysics' default kernel: W = alpha f_w(r/h),
 * f_w(q) = (1 - q/2)^4 (2q + 1) for q < 2, alpha = 7/(4 pi h^2) in 2D and
 * 21/(16 pi h^3) in 3D (DualSPHysics src/source/FunSphKernel.h,
 * GetKernelWendland_Ctes, _Wab, _Fac; there the constants are rounded to
 * 0.557 and 0.41778, here they are exact, so that W integrates to 1). */
static inline double sph_wendland_alpha(int dim, double h)
{
    return dim == 2 ? 7.0 / (4.0 * SPH_PI * h * h)
                    : 21.0 / (16.0 * SPH_PI * h * h * h);
}
static inline double sph_wendland_f(double q)
{
    if (!(q < 2.0)) return 0.0; /* the polynomial is positive again beyond 2 */
    const double t = 1.0 - 0.5 * q, t2 = t * t;
    return t2 * t2 * (2.0 * q + 1.0);
}
/* f_w'(q) = -5 q (1 - q/2)^3 */
static inline double sph_wendland_df(double q)
{
    if (!(q < 2.0)) return 0.0;
    const double t = 1.0 - 0.5 * q;
    return -5.0 * q * t * t * t;
}

/* The world's kernel: one branch on a value fixed for the whole run, so the
 * loops that call these see it as loop-invariant. */
static inline double sph_kernel_norm(sph_kernel k, int dim, double h)
{
    return k == SPH_KERNEL_WENDLAND ? sph_wendland_alpha(dim, h) : sph_kernel_sigma(dim, h);
}
static inline double sph_kernel_f(sph_kernel k, double q)
{
    return k == SPH_KERNEL_WENDLAND ? sph_wendland_f(q) : sph_spline_f(q);
}
static inline double sph_kernel_df(sph_kernel k, double q)
{
    return k == SPH_KERNEL_WENDLAND ? sph_wendland_df(q) : sph_spline_df(q);
}

/* kernel.c: int_0^q f(p) p dp of the kernel (f = W / norm), the kernel mass
 * within q h of a point per radian, in 2D; its value at q = 2 makes W integrate
 * to 1 (2 pi norm h^2 moment(2) = 1). */
double sph_kernel_moment(sph_kernel k, double q);
/* the same, each branch computed and one selected, so that a loop of them vectorises (the
 * quadrature of wall_integral3.c); the bits of sph_kernel_moment, which returns it */
static inline double sph_kernel_moment_lanes(sph_kernel k, double q)
{
    if (k == SPH_KERNEL_WENDLAND) {
        const double q2 = q * q, e = 2.0 - q, e5 = e * e * e * e * e;
        const double in = q2 * (0.5 + q2 * (-0.625 + q * (0.5 + q * (-5.0 / 32.0 + q / 56.0))));
        const double out = 2.0 / 7.0 - e5 / 16.0 * (2.0 - 1.5 * e + 2.0 / 7.0 * e * e);
        return q >= 2.0 ? 2.0 / 7.0 : q <= 1.0 ? in : out;
    }
    const double t = 2.0 - q, t4 = t * t * t * t;
    const double in = q * q * (0.5 - q * q * (0.375 - 0.15 * q));
    const double out = 0.275 + 0.25 * (0.3 - (0.5 * t4 - 0.2 * t4 * t));
    return q >= 2.0 ? 0.35 : q <= 1.0 ? in : out;
}
/* kernel.c: int_0^q f(p) p^2 dp, the kernel mass within q h of a point per
 * steradian, over norm h^3, in 3D (4 pi norm h^3 moment3(2) = 1). */
double sph_kernel_moment3(sph_kernel k, double q);
/* wall_integral3.c: WI h of either kernel over the rectangle [u0,u1] x [v0,v1] of a plane at q h
 * (units of h, from the foot of the perpendicular), as sph_wall_integral_rect_of, fast */
double sph_rect_integral(sph_kernel kern, double q, double u0, double u1, double v0, double v1);

#endif
