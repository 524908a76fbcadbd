/* The one list of wall methods, and what the library does with any method's
 * parameters: list them, fill them from a def, fingerprint them.
 * Adding a method: write wall_<name>.c with a const sph_wall_method
 * sph_wall_<name>, and add X(name) here. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

#define SPH_WALL_METHODS(X) \
    X(nondiscrete)        \
    X(repulsive)          \
    X(dynamic)            \
    X(adami)              \
    X(mdbc)

/* The probe build of the tests appends a method of its own (libsph/tests/probe). */
#ifndef SPH_EXTRA_WALL_METHODS
#define SPH_EXTRA_WALL_METHODS(X)
#endif

#define DECLARE(name) extern const sph_wall_method sph_wall_##name;
SPH_WALL_METHODS(DECLARE)
SPH_EXTRA_WALL_METHODS(DECLARE)
#define REFERENCE(name) &sph_wall_##name,
static const sph_wall_method *const methods[] = {SPH_WALL_METHODS(REFERENCE) SPH_EXTRA_WALL_METHODS(REFERENCE)};
static const int n_methods = (int)(sizeof methods / sizeof methods[0]);

int sph_wall_method_count(void) { return n_methods; }

const char *sph_wall_method_name(int i) { return i >= 0 && i < n_methods ? methods[i]->name : NULL; }

const char *sph_wall_method_doc(int i) { return i >= 0 && i < n_methods ? methods[i]->doc : NULL; }
int sph_wall_method_dims(int i)
{
    if (!(i >= 0 && i < n_methods)) return 0;
    return methods[i]->dims ? methods[i]->dims : SPH_DIMS_2D;
}

int sph_wall_method_param_count(int i) { return i >= 0 && i < n_methods ? methods[i]->n_params : 0; }

const sph_param_info *sph_wall_method_param(int i, int k)
{
    if (i < 0 || i >= n_methods || k < 0 || k >= methods[i]->n_params) return NULL;
    return &methods[i]->params[k].info;
}

const sph_wall_method *sph_find_wall_method(const char *name)
{
    for (int i = 0; name && i < n_methods; i++)
        if (strcmp(methods[i]->name, name) == 0) return methods[i];
    return NULL;
}

static int find_param(const sph_wall_method *m, const char *name)
{
    for (int k = 0; name && k < m->n_params; k++)
        if (strcmp(m->params[k].info.name, name) == 0) return k;
    return -1;
}

static void store(void *params, const sph_wall_param *p, double v)
{
    char *at = (char *)params + p->offset;
    if (p->info.kind == SPH_PARAM_REAL) {
        memcpy(at, &v, sizeof v);
    } else {
        const int iv = (int)v;
        memcpy(at, &iv, sizeof iv);
    }
}

static double load(const void *params, const sph_wall_param *p)
{
    const char *at = (const char *)params + p->offset;
    if (p->info.kind == SPH_PARAM_REAL) {
        double v;
        memcpy(&v, at, sizeof v);
        return v;
    }
    int iv;
    memcpy(&iv, at, sizeof iv);
    return iv;
}

/* "a, b, c": the method's parameter names, for messages */
static void param_names(const sph_wall_method *m, char *out, size_t size)
{
    out[0] = '\0';
    for (int k = 0; k < m->n_params; k++) {
        strncat(out, k ? ", " : "", size - strlen(out) - 1);
        strncat(out, m->params[k].info.name, size - strlen(out) - 1);
    }
    if (!m->n_params) strncat(out, "none", size - strlen(out) - 1);
}

sph_status sph_wall_params_resolve(sph_world *w, const sph_world_def *def)
{
    const sph_wall_method *m = w->wall;
    w->wall_params = calloc(1, m->params_size ? m->params_size : 1);
    if (!w->wall_params) return sph_fail(w, SPH_ERR_NOMEM, "out of memory for the wall parameters");
    for (int k = 0; k < m->n_params; k++) store(w->wall_params, &m->params[k], m->params[k].info.default_value);
    if (def->n_wall_params < 0 || (def->n_wall_params > 0 && !def->wall_params))
        return sph_fail(w, SPH_ERR_INVALID, "def.wall_params is NULL but def.n_wall_params = %d", def->n_wall_params);
    for (int j = 0; j < def->n_wall_params; j++) {
        const sph_param_value *pv = &def->wall_params[j];
        const int k = find_param(m, pv->name);
        if (k < 0) {
            char names[256];
            param_names(m, names, sizeof names);
            return sph_fail(w, SPH_ERR_INVALID, "def.wall_params[%d]: '%s' is not a parameter of wall method '%s' "
                            "(its parameters: %s)", j, pv->name ? pv->name : "(null)", m->name, names);
        }
        for (int i = 0; i < j; i++)
            if (strcmp(def->wall_params[i].name, pv->name) == 0)
                return sph_fail(w, SPH_ERR_INVALID, "def.wall_params[%d]: '%s' is given twice (also at [%d])", j,
                                pv->name, i);
        const sph_param_info *p = &m->params[k].info;
        const double v = pv->value;
        const int whole = p->kind != SPH_PARAM_REAL;
        /* a whole number must also fit the int it is stored in */
        const int bad_whole = whole && (v != floor(v) || !(v >= INT_MIN && v <= INT_MAX));
        if (!isfinite(v) || bad_whole || v < p->min || v > p->max || (p->min_exclusive && v == p->min)) {
            char upper[64] = "";
            if (isfinite(p->max)) snprintf(upper, sizeof upper, " and <= %g", p->max);
            return sph_fail(w, SPH_ERR_INVALID, "def.wall_params: %s.%s = %g must be %s %s %g%s%s%s%s", m->name, p->name,
                            v, whole ? "a whole number" : "finite and", p->min_exclusive ? ">" : ">=", p->min, upper,
                            *p->unit ? " (in " : "", *p->unit ? p->unit : "", *p->unit ? ")" : "");
        }
        store(w->wall_params, &m->params[k], v);
    }
    return SPH_OK;
}

double sph_wall_param_value(const sph_world *w, int k) { return load(w->wall_params, &w->wall->params[k]); }

sph_status sph_world_wall_param(const sph_world *w, const char *name, double *value)
{
    if (!w || !value || !w->wall || !w->wall_params) return SPH_ERR_INVALID;
    const int k = find_param(w->wall, name);
    if (k < 0) return SPH_ERR_INVALID;
    *value = load(w->wall_params, &w->wall->params[k]);
    return SPH_OK;
}
