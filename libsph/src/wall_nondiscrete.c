/* The non-discrete wall with friction:
 *   G. Petkovsek, E. Dzebo, M. Cetina, D. Zagar (2010), "Application of
 *   non-discrete boundaries with friction to smoothed particle
 *   hydrodynamics", Strojniski vestnik - J. Mech. Eng. 56, Eqs. 11-15.
 *
 * No wall particles: each wall segment acts on a fluid particle through the
 * kernel integrated over the part of the wall inside the particle's support
 * (WI, Eq. 11). Going beyond the paper, WI is integrated over the finite
 * segment rather than the infinite line, so that walls meeting in a corner
 * add up to exactly the kernel's integral over the true boundary. Beside a
 * convex corner (2D) or edge (3D: a box on the floor) a segment or face counts
 * for a particle behind its line or plane too, with the pressure and
 * continuity terms only (beyond_edge_terms): only then is the sum the integral
 * over the true boundary there (tests convex_corner_wi_2d, convex_edge_wi_3d).
 *
 * Decisions (docs/method.md gives the reasons):
 * - Eq. 13 as printed, max(0, P_i, c v_p / l), is not a pressure. We use the
 *   Joukowsky form P_b = max(0, P_i, rho_i c v_p) (pressure = joukowsky),
 *   or, as the option joukowsky-hl, rho_i c v_p h / l, which stiffens as the
 *   particle nears the wall like the printed 1/l. v_p > 0 only when approaching.
 * - l -> 0: every 1/l is taken as 1/sqrt(l^2 + (eps h)^2), eps = 0.1
 *   by default, the same regularisation as the fluid's eddy viscosity.
 * - Signs: with e_n the unit normal into the fluid, the pressure term of
 *   Eq. 14 is +(P_b + P_i)/rho_i WI e_n, which with P_b = P_i cancels the
 *   one-sided particle sum of a fluid at rest exactly (the half-space
 *   integral of the symmetric pressure term is -2 P/rho WI e_n). Eq. 15
 *   comes from the same surface term of Eq. 6: drho_i/dt = -rho_i (v_ib.e_n) WI,
 *   i.e. Eq. 15 with e_ib the unit vector from the particle to the wall, so
 *   that a particle moving into the wall is compressed.
 *
 * Beyond the paper, as an option (renormalise): near a wall the
 * kernel is cut, so the particle sums give gamma grad(P) rather than grad(P),
 * gamma being the fluid-side part of the kernel support. Tangential to a wall
 * nothing makes up for it, and the fluid next to a side wall is held up by
 * only about half the hydrostatic gradient. Dividing the sums by gamma
 * (Ferrand et al. 2013, Int. J. Numer. Meth. Fluids 71, the "unified
 * semi-analytical" wall; the correction factor of Kulasegaram et al. 2004
 * that the paper cites) removes it. grad(gamma) = sum over walls of WI n
 * exactly, so gamma is carried along with dgamma/dt = grad(gamma) . v_ib
 * from an initial value integrated over the kernel support at creation.
 *
 * Beyond the paper, as an option (laminar_shear, off by default): Eq. 14's
 * nu_b vanishes as |v_ib| -> 0, so in laminar flow the wall holds no shear
 * (Morris et al. 1997's Couette and Poiseuille flows slip freely); the option
 * adds the laminar wall stress tau_w / rho = nu_0 v_t / l (a linear profile
 * between the wall and the particle) through the same WI as Eq. 14's nu_b term.
 *
 * Beyond the paper, as an option (safety, off by default): the approach terms of
 * Eqs. 13-14 grow with the speed a particle nears the wall at, not with how
 * near it is, so a steady pull (the fluid's own pressure gradient where the
 * flow turns round a convex edge, or presses a bottom row down) drives it in
 * at the speed where they balance it: SPHERIC's box face, 7 cm/s at 2.4 kPa of
 * tension (docs/method.md). The walls' safety push of the particle walls'
 * remedy (wall_particles.c, sph_wall_safety_force: Monaghan 1994's form,
 * zero at d0/2 and beyond) holds it.
 *
 * Beyond the paper, as an option (friction = wall-law, off by default): in
 * place of Eq. 14's nu_b (whose b has to be re-calibrated with np, the
 * paper's Fig. 10), the wall shear stress of the law of the wall, from a
 * physical roughness k_s and the fluid's laminar viscosity nu_0:
 *   log layer (Pope 2000, Turbulent Flows, Sec. 7.1, the law of the wall; with the roughness
 *   function Delta B = ln(1 + C_s k_s+)/kappa, the Cebeci-Bradshaw form of the
 *   ANSYS Fluent theory guide, wall functions for rough walls):
 *     v_t / u_tau = ln(y+ / (1 + C_s k_s+)) / kappa + B,
 *     y+ = y u_tau / nu_0, k_s+ = k_s u_tau / nu_0,
 *   with C_s = exp(-kappa (B_r - B)) so that the fully rough limit is
 *   Nikuradse's v_t / u_tau = ln(y / k_s) / kappa + B_r (B_r = 8.5: Pope Ch. 7,
 *   rough walls; Schlichting, Boundary-Layer Theory) and the smooth one Pope's (kappa = 0.41, B = 5.2);
 *   viscous sublayer (Pope Sec. 7.1): v_t / u_tau = y+, i.e. u_tau^2 = nu_0 v_t / y;
 *   the sublayer up to y+ = 11.1, where it meets the smooth log law, the log
 *   law above (the two-layer profile; as an option, profile = spalding, Spalding's
 *   1961 formula through the buffer layer). y = the particle's softened distance from the wall, at least
 *   k_s (the log law starts above the roughness). tau_w / rho = u_tau^2
 *   opposes the slip v_t and enters as -2 (tau_w / rho) WI t: the part of the
 *   particle's viscous sum (Morris et al. 1997 / Lo & Shao 2002 form) that lies
 *   behind the wall, for a fluid sheared at the wall with tau_w, is exactly that
 *   (the half-space integral of 2 nu S r_y W'/r is -2 nu S WI, S = tau_w / (rho nu)),
 *   as Eq. 14's pressure term is the half-space integral (P_b + P_i) / rho_i WI;
 *   and the weight 2 WI integrates to 1 over the distance from the wall, so the
 *   fluid next to a plane wall feels tau_w per unit of wall (before the division
 *   by gamma). docs/method.md gives the reasons.
 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>

#include "internal.h"

enum { JOUKOWSKY = 0, JOUKOWSKY_HL = 1 }; /* the closures of Eq. 13, as the choice "pressure" */
enum { FRICTION_EQ14 = 0, FRICTION_WALL_LAW = 1 }; /* the wall's shear, as the choice "friction" */
enum { PROFILE_TWO_LAYER = 0, PROFILE_SPALDING = 1 }; /* the wall law's profile, as the choice "profile" */

typedef struct nondiscrete_params {
    double eps;      /* 1/l -> 1/sqrt(l^2 + (eps h)^2) */
    int pressure;    /* JOUKOWSKY or JOUKOWSKY_HL */
    int renormalise; /* divide the particle's sums by gamma */
    int laminar_shear; /* add the laminar wall shear nu v_t / l WI */
    int friction;      /* FRICTION_EQ14 or FRICTION_WALL_LAW */
    double ks;         /* the wall law's equivalent sand roughness k_s [m] */
    double kappa;      /* von Karman's constant */
    double log_b;      /* B of the smooth wall's log law */
    double rough_b;    /* B_r of the fully rough wall's log law */
    int profile;       /* PROFILE_TWO_LAYER or PROFILE_SPALDING */
    double safety;     /* D = safety c^2 of the walls' safety push (sph_wall_safety_force); 0: off */
} nondiscrete_params;

static const sph_wall_param params[] = {
    {{"eps", SPH_PARAM_REAL, 0.1, 0.0, INFINITY, 1, "h", "",
      "softening of every 1/l: 1/sqrt(l^2 + (eps h)^2)"},
     offsetof(nondiscrete_params, eps)},
    {{"pressure", SPH_PARAM_CHOICE, JOUKOWSKY, 0, 1, 0, "", "joukowsky|joukowsky-hl",
      "closure of Eq. 13: P_b = max(0, P_i, rho_i c v_p), or with the factor h/l"},
     offsetof(nondiscrete_params, pressure)},
    {{"renormalise", SPH_PARAM_FLAG, 1, 0, 1, 0, "", "",
      "divide the particle's sums by gamma, its kernel's fluid-side part (Ferrand et al. 2013); off = the paper as printed"},
     offsetof(nondiscrete_params, renormalise)},
    {{"laminar_shear", SPH_PARAM_FLAG, 0, 0, 1, 0, "", "",
      "add the laminar wall shear nu_0 v_t / l WI (def.laminar_nu), Eq. 14's wall term with the fluid's own viscosity: "
      "holds no-slip in laminar flow, where Eq. 14's nu_b vanishes with the slip; off = the paper"},
     offsetof(nondiscrete_params, laminar_shear)},
    {{"friction", SPH_PARAM_CHOICE, FRICTION_EQ14, 0, 1, 0, "", "eq14|wall-law",
      "the wall's shear: Eq. 14's wall viscosity nu_b = b h^2 |v_ib| / l (b = the wall's roughness), or the law of "
      "the wall: tau_w from the roughness ks and def.laminar_nu (log law with the viscous sublayer), "
      "-2 tau_w/rho WI along the slip"},
     offsetof(nondiscrete_params, friction)},
    {{"ks", SPH_PARAM_REAL, 1.5e-6, 0.0, INFINITY, 0, "m", "",
      "wall-law: the walls' equivalent sand roughness k_s (1.5e-6 m: drawn tubing, glass, plastic, Moody 1944; "
      "below about 5 nu_0 / u_tau the wall is hydraulically smooth)"},
     offsetof(nondiscrete_params, ks)},
    {{"kappa", SPH_PARAM_REAL, 0.41, 0.0, 1.0, 1, "", "",
      "wall-law: von Karman's constant of the log law (Pope 2000, Sec. 7.1)"},
     offsetof(nondiscrete_params, kappa)},
    {{"log_b", SPH_PARAM_REAL, 5.2, 0.0, 20.0, 0, "", "",
      "wall-law: B of the smooth wall's log law u+ = ln(y+)/kappa + B (Pope 2000, Sec. 7.1)"},
     offsetof(nondiscrete_params, log_b)},
    {{"rough_b", SPH_PARAM_REAL, 8.5, 0.0, 20.0, 1, "", "",
      "wall-law: B_r of the fully rough wall's u+ = ln(y/k_s)/kappa + B_r (Nikuradse; Pope 2000, Ch. 7, rough walls)"},
     offsetof(nondiscrete_params, rough_b)},
    {{"profile", SPH_PARAM_CHOICE, PROFILE_TWO_LAYER, 0, 1, 0, "", "two-layer|spalding",
      "wall-law: the velocity profile: the viscous sublayer u+ = y+ up to y+ = 11.1, the log law above (two-layer), "
      "or Spalding's (1961) one formula through the buffer layer (spalding)"},
     offsetof(nondiscrete_params, profile)},
    {{"safety", SPH_PARAM_REAL, 0.0, 0.0, 1.0, 0, "c^2", "",
      "strength D = safety c^2 of a Lennard-Jones-type push (Monaghan 1994's form, p1 = 4, p2 = 2) from the wall plane on "
      "fluid closer than d0/2, after the division by gamma: holds a particle that the fluid's pressure gradient pulls "
      "steadily into the wall, which the approach terms (proportional to its speed) only slow; 0: off (the paper)"},
     offsetof(nondiscrete_params, safety)},
};

/* gamma is kept above this: a particle that far into a wall is caught as a blow-up */
#define GAMMA_MIN 0.05

typedef struct nondiscrete_state {
    double *dgamma; /* d gamma / dt of the last rate evaluation, per fluid particle */
    sph_rect *rects; /* 3D: each wall's frame (the walls do not move; their velocity is along them) */
    double law_yc, law_cs; /* the wall law's constants (wall_law_yc, wall_law_cs), set once at init */
} nondiscrete_state;

/* gamma at particle i: one minus the kernel mass behind the walls, summed
 * over rays from the particle (the solid starts where the ray first enters
 * a wall); the midpoint rule in angle converges as 1/K^2 here. */
static double initial_gamma(const sph_world *w, int i)
{
    enum { K = 2048 };
    const double h = w->h, xi = w->pos[0][i], yi = w->pos[1][i];
    const double whole = sph_kernel_moment(w->kernel, 2.0); /* the kernel mass per radian */
    double solid = 0.0;
    for (int a = 0; a < K; a++) {
        const double th = (a + 0.5) * (2.0 * SPH_PI / K);
        const double dx = cos(th), dy = sin(th);
        double smin = 2.0 * h;
        for (int k = 0; k < w->n_walls; k++) {
            const sph_wall_segment *s = &w->walls[k];
            const double dn = dx * s->normal[0] + dy * s->normal[1];
            if (dn >= 0.0) continue; /* the ray leaves or runs along this wall */
            const double l = (xi - s->a[0]) * s->normal[0] + (yi - s->a[1]) * s->normal[1];
            const double d = l / -dn;
            if (d < 0.0 || d >= smin) continue;
            const double tx = s->b[0] - s->a[0], ty = s->b[1] - s->a[1];
            const double len2 = tx * tx + ty * ty;
            const double along = ((xi + d * dx - s->a[0]) * tx + (yi + d * dy - s->a[1]) * ty) / len2;
            if (along >= 0.0 && along <= 1.0) smin = d;
        }
        solid += whole - sph_kernel_moment(w->kernel, smin / h);
    }
    /* the whole support holds 2 pi norm h^2 * moment(2) = 1 */
    return 1.0 - solid / (K * whole);
}

/* The same in 3D: the kernel mass behind the rectangles, summed over rays from the particle on a
 * grid in (cos theta, phi), the midpoint rule in each. Where the faces close the solid (a tank's
 * inside, its edges and corners) the mass along a ray is continuous in its direction and the rule
 * converges as 1/K^2: within 3.4e-5 of a 240^3 midpoint quadrature of W at a face, an edge and a
 * corner of a tank (test gamma_3d_quadrature; most of that is the cube's own error). */
static double initial_gamma3(const sph_world *w, const sph_rect *rects, int i)
{
    enum { K_MU = 64, K_PHI = 128, MAX_RECTS = 64 };
    const double h = w->h;
    double p[3];
    sph_pos3(w, i, p);
    const double whole = sph_kernel_moment3(w->kernel, 2.0); /* the kernel mass per steradian */
    /* what does not change from ray to ray, once: the azimuths' cos and sin, the particle's
     * coordinates on each face (up to MAX_RECTS faces; the rest in the loop, to the same bits) */
    double cph[K_PHI], sph[K_PHI], ru[MAX_RECTS], rv[MAX_RECTS], rl[MAX_RECTS];
    for (int b = 0; b < K_PHI; b++) {
        const double ph = (b + 0.5) * (2.0 * SPH_PI / K_PHI);
        cph[b] = cos(ph);
        sph[b] = sin(ph);
    }
    for (int k = 0; k < w->n_walls && k < MAX_RECTS; k++) sph_rect_coords(&rects[k], p, &ru[k], &rv[k], &rl[k]);
    double solid = 0.0;
    for (int a = 0; a < K_MU; a++) {
        const double mu = -1.0 + (a + 0.5) * (2.0 / K_MU), st = sqrt(1.0 - mu * mu);
        for (int b = 0; b < K_PHI; b++) {
            const double dir[3] = {st * cph[b], st * sph[b], mu};
            double smin = 2.0 * h;
            for (int k = 0; k < w->n_walls; k++) {
                const sph_rect *r = &rects[k];
                const double dn = dir[0] * r->n[0] + dir[1] * r->n[1] + dir[2] * r->n[2];
                if (dn >= 0.0) continue; /* the ray leaves or runs along this wall */
                double u, v, l;
                if (k < MAX_RECTS) u = ru[k], v = rv[k], l = rl[k];
                else sph_rect_coords(r, p, &u, &v, &l);
                const double d = l / -dn;
                if (d < 0.0 || d >= smin) continue;
                const double hu = u + d * (dir[0] * r->e1[0] + dir[1] * r->e1[1] + dir[2] * r->e1[2]);
                const double hv = v + d * (dir[0] * r->e2[0] + dir[1] * r->e2[1] + dir[2] * r->e2[2]);
                if (hu >= 0.0 && hu <= r->len1 && hv >= 0.0 && hv <= r->len2) smin = d;
            }
            solid += whole - sph_kernel_moment3(w->kernel, smin / h);
        }
    }
    /* the whole support holds 4 pi norm h^3 moment3(2) = 1 */
    return 1.0 - solid / ((double)K_MU * K_PHI * whole);
}

/* Is particle i within 2h of a wall (its nearest point, not only its line or plane)? */
static int near_a_wall(const sph_world *w, int i)
{
    double p[3];
    sph_pos3(w, i, p);
    for (int k = 0; k < w->n_walls; k++) {
        double l, dd;
        sph_wall_distance(w, k, p, &l, &dd);
        if (dd < 2.0 * w->h) return 1;
    }
    return 0;
}

/* The wall law's constant C_s of the roughness function Delta B = ln(1 + C_s k_s+) / kappa, set by the
 * fully rough limit: ln(y+ / (C_s k_s+)) / kappa + B = ln(y / k_s) / kappa + B_r (Pope 2000, Ch. 7, rough walls) */
static double wall_law_cs(const nondiscrete_params *pm) { return exp(-pm->kappa * (pm->rough_b - pm->log_b)); }

/* y+ where the sublayer meets the smooth wall's log law, the upper root of y+ = ln(y+)/kappa + B
 * (11.1 at kappa = 0.41, B = 5.2): fixed-point iteration, which contracts there (1/(kappa y+) < 1);
 * 0 when the two never meet (then the log law lies below u+ = y+ everywhere: init refuses it) */
static double wall_law_yc(const nondiscrete_params *pm)
{
    const double ik = 1.0 / pm->kappa;
    /* the gap ln(y)/kappa + B - y is largest at y = kappa^-1; the upper root lies beyond it */
    if (ik * log(ik) + pm->log_b - ik < 0.0) return 0.0;
    double y = ik + pm->log_b + 10.0;
    for (int it = 0; it < 200; it++) y = ik * log(y) + pm->log_b;
    return y;
}

/* u_tau^2 = tau_w / rho of the law of the wall (the header gives the law) for the slip vt >= 0 at the
 * distance y from the wall, nu the laminar viscosity, cs = wall_law_cs, yc = wall_law_yc. The sublayer
 * holds up to y+ = yc (Pope 2000, Sec. 7.1: the two-layer profile); above, the log law
 * psi(x) = ln(y u / (nu + cs ks u)) / kappa + B - vt / u, u = e^x, is increasing and concave in x, and
 * psi < 0 at the sublayer's u_tau (y+ > yc there, and the roughness only lowers the log law), so Newton
 * from there climbs to the root monotonically. */
static double wall_law_utau2(const nondiscrete_params *pm, double nu, double cs, double yc, double y, double vt)
{
    if (!(vt > 0.0)) return 0.0;
    if (y < pm->ks) y = pm->ks; /* the log law holds above the roughness */
    const double ik = 1.0 / pm->kappa, cks = cs * pm->ks;
    if (nu == 0.0) { /* no sublayer: the fully rough law ln(y / (cs ks)) / kappa + B (init: ks > 0 then) */
        const double u = vt / (ik * log(y / cks) + pm->log_b);
        return u * u;
    }
    const double lam2 = nu * vt / y; /* the sublayer: v_t / u_tau = y+ (Pope 2000, Sec. 7.1) */
    double u = sqrt(lam2);
    if (y * u / nu <= yc) return lam2;
    double x = log(u);
    for (int it = 0; it < 100; it++) {
        const double f = ik * log(y * u / (nu + cks * u)) + pm->log_b - vt / u;
        const double dx = -f / (ik * nu / (nu + cks * u) + vt / u);
        x += dx;
        u = exp(x);
        if (fabs(dx) < 1e-14) break;
    }
    return u * u > lam2 ? u * u : lam2;
}

/* u_tau^2 of Spalding's law (D. B. Spalding 1961, "A single formula for the law of the wall", J. Appl.
 * Mech. 28, 455-458, Eq. 3), y+ = u+ + E^-1 [e^(k u+) - 1 - k u+ - (k u+)^2/2 - (k u+)^3/6], k = kappa,
 * E^-1 = exp(-kappa B) (1 + cs ks+) (the roughness function of the log law, so that the two share their log
 * layer): the sublayer, the buffer layer and the log layer in one. G(x) = y+ - S(u+), u = e^x, changes
 * sign in the bracket below; Newton kept inside it, bisecting when it would leave it. */
static double spalding_utau2(const nondiscrete_params *pm, double nu, double cs, double y, double vt)
{
    if (!(vt > 0.0)) return 0.0;
    if (y < pm->ks) y = pm->ks;
    const double k = pm->kappa, e0 = exp(-k * pm->log_b), cks = cs * pm->ks;
    /* the bracket: G <= 0 at the sublayer's u_tau (y+ = u+ <= S(u+)); G > 0 at the larger of vt (u+ = 1,
     * y+ = (y vt / nu) >= 16 when vt is the larger) and twice the sublayer's u_tau (y+ = 4 u+) */
    const double lam = sqrt(nu * vt / y);
    double lo = log(lam), hi = log(vt > 2.0 * lam ? vt : 2.0 * lam);
    double x = lo;
    for (int it = 0; it < 200 && hi - lo > 1e-14; it++) {
        const double u = exp(x), up = vt / u, yp = y * u / nu, ku = k * up;
        const double ex = exp(ku), poly = ex - 1.0 - ku - 0.5 * ku * ku - ku * ku * ku / 6.0;
        const double einv = e0 * (1.0 + cks * u / nu);
        const double g = yp - up - einv * poly;
        if (g < 0.0) lo = x;
        else hi = x;
        if (g == 0.0) break;
        /* dG/dx: dy+/dx = y+, du+/dx = -u+, d(einv)/dx = e0 cks u / nu */
        const double dg = yp + up * (1.0 + einv * k * (ex - 1.0 - ku - 0.5 * ku * ku)) - e0 * cks * u / nu * poly;
        double xn = dg > 0.0 ? x - g / dg : 0.5 * (lo + hi);
        if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
        if (fabs(xn - x) < 1e-14) {
            x = xn;
            break;
        }
        x = xn;
    }
    const double u = exp(x);
    return u * u;
}

static sph_status init(sph_world *w)
{
    const nondiscrete_params *pm = w->wall_params;
    double yc = 0.0;
    if (pm->friction == FRICTION_WALL_LAW) {
        if (pm->laminar_shear)
            return sph_fail(w, SPH_ERR_INVALID,
                            "nondiscrete.laminar_shear: the wall law (nondiscrete.friction = wall-law) holds the "
                            "laminar sublayer itself; turn laminar_shear off");
        if (pm->profile == PROFILE_SPALDING && !(w->laminar_nu > 0.0))
            return sph_fail(w, SPH_ERR_INVALID,
                            "nondiscrete.profile: Spalding's law needs a laminar viscosity def.laminar_nu > 0");
        if (!(w->laminar_nu > 0.0) && !(pm->ks > 0.0))
            return sph_fail(w, SPH_ERR_INVALID,
                            "nondiscrete.ks: the wall law needs a roughness ks > 0 or a laminar viscosity "
                            "def.laminar_nu > 0 (both are 0)");
        yc = wall_law_yc(pm);
        if (!(yc > 0.0))
            return sph_fail(w, SPH_ERR_INVALID,
                            "nondiscrete.log_b: with kappa = %g and B = %g the log law u+ = ln(y+)/kappa + B lies "
                            "below the sublayer's u+ = y+ at every y+, so they never meet",
                            pm->kappa, pm->log_b);
    }
    nondiscrete_state *ns = calloc(1, sizeof *ns);
    if (!ns) return sph_fail(w, SPH_ERR_NOMEM, "out of memory");
    w->wall_state = ns;
    ns->law_yc = yc;
    ns->law_cs = wall_law_cs(pm);
    if (!(ns->dgamma = calloc((size_t)w->n_fluid, sizeof(double))))
        return sph_fail(w, SPH_ERR_NOMEM, "out of memory for %d particles", w->n_fluid);
    if (w->dim == 3) {
        if (!(ns->rects = malloc((size_t)(w->n_walls ? w->n_walls : 1) * sizeof *ns->rects)))
            return sph_fail(w, SPH_ERR_NOMEM, "out of memory for %d walls", w->n_walls);
        for (int k = 0; k < w->n_walls; k++) ns->rects[k] = sph_rect_of(&w->walls[k]);
    }
    const int nf = w->n_fluid;
    double *gamma = w->gamma;
    const sph_rect *rects = ns->rects;
    /* each particle on its own, in parallel in 3D only (its rays cost 8,192 a particle near a wall; any
     * order gives the same): a 2D world starts no threads before its first step */
#pragma omp parallel for schedule(dynamic, 64) num_threads(w->n_threads) if (w->dim == 3)
    for (int i = 0; i < nf; i++)
        gamma[i] = !near_a_wall(w, i) ? 1.0 : w->dim == 3 ? initial_gamma3(w, rects, i) : initial_gamma(w, i);
    for (int i = 0; i < nf; i++)
        /* (almost) all of the kernel behind the walls: the sums are divided by
         * gamma, and rounding can even make it negative */
        if (!(w->gamma[i] >= GAMMA_MIN))
            return sph_fail(w, SPH_ERR_INVALID,
                            "def.pos: particle %d at (%g, %g%s) has only %.3g of its kernel on the fluid side of the "
                            "walls (at least %g is needed): h = %g m is too large for the gap it is in",
                            i, w->pos[0][i], w->pos[1][i], sph_z_text(w, i).s, w->gamma[i], GAMMA_MIN, w->h);
    return SPH_OK;
}

static void destroy(sph_world *w)
{
    nondiscrete_state *ns = w->wall_state;
    if (!ns) return;
    free(ns->dgamma);
    free(ns->rects);
    free(ns);
    w->wall_state = NULL;
}

/* What every wall's terms read, resolved once per rate evaluation. */
typedef struct wall_consts {
    double h, c, eps2;
    int hl;          /* the joukowsky-hl closure */
    double nu_lam;   /* laminar_shear's nu_0, 0 = off */
    int wall_law;
    double nu0, cs, yc;
    const nondiscrete_params *pm;
} wall_consts;

static wall_consts wall_consts_of(const sph_world *w)
{
    const nondiscrete_params *pm = w->wall_params;
    const nondiscrete_state *ns = w->wall_state;
    const wall_consts k = {w->h, w->c, pm->eps * pm->eps * w->h * w->h, pm->pressure == JOUKOWSKY_HL,
                           pm->laminar_shear ? w->laminar_nu : 0.0, pm->friction == FRICTION_WALL_LAW,
                           w->laminar_nu, ns->law_cs, ns->law_yc, pm};
    return k;
}

/* One wall's terms on a fluid particle, Eqs. 13-15 and the options above, in `dim` components (a
 * constant at each call site): n the wall's unit normal, vb = v_i - v_wall, l its distance from the
 * wall (0 < l < 2h), wi its WI [1/m]. Adds to acc, *sdr (drho/dt) and *sdg (dgamma/dt); raises *visc_max.
 * The sums run in the order the 2D loop always had, so 2D results keep their bits. */
static inline void wall_terms(const wall_consts *k, int dim, const double n[3], const double vb[3],
                              double roughness, double l, double wi, double rhoi, double pi, double acc[3],
                              double *sdr, double *sdg, double *visc_max)
{
    const double h = k->h;
    double vn = vb[0] * n[0], vb2 = vb[0] * vb[0];
    for (int d = 1; d < dim; d++) {
        vn += vb[d] * n[d];
        vb2 += vb[d] * vb[d];
    }
    const double le = sqrt(l * l + k->eps2);
    /* wall viscosity nu_b = b h^2 |v_ib| / l (Eq. 10 with b); none with the wall law */
    const double nub = k->wall_law ? 0.0 : roughness * h * h * sqrt(vb2) / le;
    if (nub > *visc_max) *visc_max = nub;
    /* Eq. 13, Joukowsky reading; v_p = -vn > 0 when approaching */
    double pb = pi > 0.0 ? pi : 0.0;
    if (vn < 0.0) {
        double pj = -rhoi * k->c * vn * (k->hl ? h / le : 1.0);
        if (pj > pb) pb = pj;
    }
    /* Eq. 14 */
    const double normal = (pb + pi) / rhoi - nub / 3.0 * vn / le;
    double t[3] = {0.0, 0.0, 0.0}; /* v_t, the slip along the wall */
    for (int d = 0; d < dim; d++) {
        acc[d] += (normal * n[d] - nub * vb[d] / le) * wi;
        t[d] = vb[d] - vn * n[d];
    }
    /* the laminar wall shear, tau_w / rho = nu_0 v_t / l (v_t the slip along the wall, a linear
     * profile between the wall and the particle), spread over the support by WI as Eq. 14 spreads
     * its nu_b term; our addition: Eq. 14's nu_b vanishes as |v_ib| -> 0, so it cannot hold no-slip */
    if (k->nu_lam > 0.0) {
        const double s_lam = k->nu_lam / le * wi;
        for (int d = 0; d < dim; d++) acc[d] -= s_lam * t[d];
    }
    /* the law of the wall: -2 u_tau^2 WI along the slip v_t (the header says why 2 WI) */
    if (k->wall_law) {
        double vt2 = t[0] * t[0];
        for (int d = 1; d < dim; d++) vt2 += t[d] * t[d];
        const double vt = sqrt(vt2);
        const nondiscrete_params *pm = k->pm;
        const double ut2 = pm->profile == PROFILE_SPALDING ? spalding_utau2(pm, k->nu0, k->cs, le, vt)
                                                           : wall_law_utau2(pm, k->nu0, k->cs, k->yc, le, vt);
        if (ut2 > 0.0) {
            const double k_t = 2.0 * ut2 / vt * wi; /* the drag rate [1/s] */
            for (int d = 0; d < dim; d++) acc[d] -= k_t * t[d];
            /* for the time step, the viscosity of Eq. 14's form that gives this drag (nu_eq v_t / l WI) */
            const double nu_eq = 2.0 * ut2 * le / vt;
            if (nu_eq > *visc_max) *visc_max = nu_eq;
        }
    }
    /* Eq. 15, sign as derived above */
    *sdr -= rhoi * vn * wi;
    *sdg += vn * wi; /* grad(gamma) . v_ib, grad(gamma) = WI e_n */
}

/* 3D: a face whose plane the particle is behind (l <= 0) but whose rectangle is inside its
 * support, beside a convex edge or corner of an obstacle: the part of the boundary integral that
 * makes sum_k WI_k n_k the gradient of gamma over the true boundary (the divergence theorem over the
 * solid: its faces, front and back alike). It brings the pressure of Eq. 14 at P_b = max(0, P_i)
 * and Eq. 15; the approach terms (Joukowsky, Eq. 14's nu_b, the laminar and wall-law shear) come
 * from the faces the particle is in front of only: their l is the distance from a wall it can move
 * against, and beside an edge it moves against the other face. */
static inline void beyond_edge_terms(const double n[3], const double vb[3], double wi, double rhoi, double pi,
                                     double acc[3], double *sdr, double *sdg)
{
    const double vn = vb[0] * n[0] + vb[1] * n[1] + vb[2] * n[2];
    const double normal = 2.0 * (pi > 0.0 ? pi : 0.0) / rhoi;
    for (int d = 0; d < 3; d++) acc[d] += normal * n[d] * wi;
    *sdr -= rhoi * vn * wi;
    *sdg += vn * wi;
}

/* Which fluid particles are near a wall's plane (line in 2D), 0 < l < 2h: one vectorised pass a
 * wall, the count in `near`, so that the wall loops skip the rest (most of the fluid). A
 * particle within 2h of a face it is behind (beyond_edge_terms) is outside the solid, so in front
 * of one of the faces that meet at that edge, nearer than the edge: it is counted there. Called
 * by every thread of a parallel region (its loops are worksharing, each ending in a barrier). */
static void near_walls(const sph_world *w, double *near)
{
    const int nf = w->n_fluid, nw = w->n_walls, dim = w->dim;
    const double two_h = 2.0 * w->h;
    const sph_wall_segment *walls = w->walls;
    const double *x = w->pos[0], *y = w->pos[1], *z = dim == 3 ? w->pos[2] : w->pos[1];
#pragma omp for simd schedule(static)
    for (int i = 0; i < nf; i++) near[i] = 0.0;
    for (int k = 0; k < nw; k++) {
        const double nx = walls[k].normal[0], ny = walls[k].normal[1], ax0 = walls[k].a[0], ay0 = walls[k].a[1];
        if (dim == 3) {
            const double nz = walls[k].normal[2], az0 = walls[k].a[2];
#pragma omp for simd schedule(static)
            for (int i = 0; i < nf; i++) {
                const double l = (x[i] - ax0) * nx + (y[i] - ay0) * ny + (z[i] - az0) * nz;
                near[i] += ((l > 0.0) & (l < two_h)) ? 1.0 : 0.0;
            }
        } else {
#pragma omp for simd schedule(static)
            for (int i = 0; i < nf; i++) {
                const double l = (x[i] - ax0) * nx + (y[i] - ay0) * ny;
                near[i] += ((l > 0.0) & (l < two_h)) ? 1.0 : 0.0;
            }
        }
    }
}

/* WI of a rectangle (Eq. 12 over the finite face) at distance q h, its foot at the origin */
static double rect_wi(sph_kernel kern, double q, double u0, double u1, double v0, double v1)
{
    /* the support's disc on the plane, radius sqrt(4 - q^2), inside the face: the infinite plane's WI */
    const double rad = sqrt(fmax(0.0, 4.0 - q * q));
    if (u0 <= -rad && u1 >= rad && v0 <= -rad && v1 >= rad) return sph_wall_integral_of(kern, 3, q);
    /* the cubic's polar form (wall_integral3.c), 10x faster than its reference; the Wendland's edge
     * sums (kernel.c) are fast and exact already */
    return kern == SPH_KERNEL_CUBIC ? sph_rect_integral(kern, q, u0, u1, v0, v1)
                                    : sph_wall_integral_rect_of(kern, q, u0, u1, v0, v1);
}

/* Each wall's terms on each fluid particle near it: WI over the finite segment (2D, Eq. 11) or
 * the finite face (3D, Eq. 12 over the rectangle), the terms of wall_terms. */
static void add_rates(sph_world *w)
{
    const int nf = w->n_fluid, nw = w->n_walls, dim = w->dim;
    const double h = w->h, inv_h = 1.0 / h;
    const wall_consts kc = wall_consts_of(w);
    if (kc.nu_lam > w->rates.visc_max) w->rates.visc_max = kc.nu_lam;
    const nondiscrete_state *ns = w->wall_state;
    const sph_kernel kern = w->kernel;
    double *dgamma = ns->dgamma;
    const sph_wall_segment *walls = w->walls;
    const sph_rect *rects = ns->rects;
    const double *x = w->pos[0], *y = w->pos[1], *vx = w->vel[0], *vy = w->vel[1];
    const double *rho = w->rho, *p = w->p;
    double visc_max = w->rates.visc_max, *near = w->scratch;
    /* one parallel region for both passes */
#pragma omp parallel num_threads(w->n_threads)
    {
        near_walls(w, near);
        /* dynamic: the work is the particles near a wall, bunched in index order (a static share of
         * the indices left one thread the floor); each particle's sums are its own, so the bits are
         * the same for any schedule */
#pragma omp for schedule(dynamic, 64) reduction(max : visc_max)
        for (int i = 0; i < nf; i++) {
            if (near[i] == 0.0) {
                dgamma[i] = 0.0;
                continue;
            }
            double sa[3] = {0.0, 0.0, 0.0}, sdr = 0.0, sdg = 0.0;
            for (int k = 0; k < nw; k++) {
                const sph_wall_segment *s = &walls[k];
                double l, wi, vb[3] = {0.0, 0.0, 0.0}; /* vb = v_ib */
                if (dim == 3) {
                    const double pi3[3] = {x[i], y[i], w->pos[2][i]};
                    double u, v;
                    sph_rect_coords(&rects[k], pi3, &u, &v, &l);
                    if (l >= 2.0 * h || l <= -2.0 * h) continue;
                    const sph_rect *r = &rects[k];
                    if (l <= 0.0 &&
                        (u <= -2.0 * h || u >= r->len1 + 2.0 * h || v <= -2.0 * h || v >= r->len2 + 2.0 * h))
                        continue; /* behind the plane, the face out of reach */
                    wi = rect_wi(kern, fabs(l) * inv_h, -u * inv_h, (r->len1 - u) * inv_h, -v * inv_h,
                                 (r->len2 - v) * inv_h) * inv_h;
                    for (int d = 0; d < 3; d++) vb[d] = w->vel[d][i] - s->velocity[d];
                    if (l <= 0.0) {
                        if (wi > 0.0) beyond_edge_terms(s->normal, vb, wi, rho[i], p[i], sa, &sdr, &sdg);
                        continue;
                    }
                } else {
                    const double nx = s->normal[0], ny = s->normal[1];
                    const double dx = x[i] - s->a[0], dy = y[i] - s->a[1];
                    l = dx * nx + dy * ny; /* distance from the wall's line */
                    if (l >= 2.0 * h || l <= -2.0 * h) continue;
                    const double tx = s->b[0] - s->a[0], ty = s->b[1] - s->a[1];
                    const double len = sqrt(tx * tx + ty * ty);
                    const double along = (dx * tx + dy * ty) / len; /* foot of the perpendicular */
                    if (l <= 0.0 && (along <= -2.0 * h || along >= len + 2.0 * h))
                        continue; /* behind the line, the segment out of reach */
                    /* WI of Eq. 11 over the segment, units 1/m */
                    wi = sph_wall_integral_segment_of(kern, fabs(l) * inv_h, -along * inv_h, (len - along) * inv_h) *
                         inv_h;
                    vb[0] = vx[i] - s->velocity[0];
                    vb[1] = vy[i] - s->velocity[1];
                    if (l <= 0.0) { /* beside a convex corner, as the 3D faces beside an edge */
                        if (wi > 0.0) beyond_edge_terms(s->normal, vb, wi, rho[i], p[i], sa, &sdr, &sdg);
                        continue;
                    }
                }
                if (!(wi > 0.0)) continue;
                if (dim == 3)
                    wall_terms(&kc, 3, s->normal, vb, s->roughness, l, wi, rho[i], p[i], sa, &sdr, &sdg, &visc_max);
                else
                    wall_terms(&kc, 2, s->normal, vb, s->roughness, l, wi, rho[i], p[i], sa, &sdr, &sdg, &visc_max);
            }
            dgamma[i] = sdg;
            for (int d = 0; d < dim; d++) w->rates.acc[d][i] += sa[d];
            w->rates.drho[i] += sdr;
        }
    }
    w->rates.visc_max = visc_max;
}

/* A particle's whole sums (fluid and wall) over its fluid-side kernel; then the safety push, a
 * force of its own (not a share of the kernel's sums) */
static void after_rates(sph_world *w)
{
    const nondiscrete_params *pm = w->wall_params;
    if (pm->renormalise) {
        const int nf = w->n_fluid, dim = w->dim;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
        for (int i = 0; i < nf; i++) {
            const double s = 1.0 / w->gamma[i];
            for (int d = 0; d < dim; d++) w->rates.acc[d][i] *= s;
            w->rates.drho[i] *= s;
            w->rates.diff_diag[i] *= s;
        }
    }
    sph_wall_safety_force(w, pm->safety);
}

/* gamma follows the particle: dgamma/dt = grad(gamma) . v_ib (Ferrand et al.
 * 2013), with the rate of the last evaluation; it is exactly 1 away from walls. */
static void update(sph_world *w, double dt)
{
    const int nf = w->n_fluid;
    const double *dgamma = ((const nondiscrete_state *)w->wall_state)->dgamma;
    double *gamma = w->gamma;
#pragma omp parallel for schedule(static) num_threads(w->n_threads)
    for (int i = 0; i < nf; i++) {
        const double dg = dgamma[i];
        if (dg == 0.0 && gamma[i] == 1.0) continue;
        const double g = gamma[i] + dt * dg;
        gamma[i] = g > 1.0 ? 1.0 : (g < GAMMA_MIN ? GAMMA_MIN : g);
    }
}

const sph_wall_method sph_wall_nondiscrete = {
    .name = "nondiscrete",
    .doc = "Non-discrete wall with friction (Petkovsek et al. 2010): the kernel integrated over each "
           "wall segment, no wall particles",
    .params = params,
    .n_params = (int)(sizeof params / sizeof params[0]),
    .n_hashed = 3, /* laminar_shear came later */
    .params_size = sizeof(nondiscrete_params),
    .init = init,
    .destroy = destroy,
    .dims = SPH_DIMS_2D | SPH_DIMS_3D,
    .add_rates = add_rates,
    .after_rates = after_rates,
    .update = update,
};
