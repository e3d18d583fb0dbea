/* Events of an FMU exported by acausal from a hybrid model: the zero-crossing functions,
 * the event iteration and the schedule of time events, with the semantics of acausal's own
 * simulation (acausal/solvers/simulation/events.py, docs/events.md).
 *
 * The discrete entries (discrete variables, then the frozen relation values, the
 * "conditions") are p[ACFMU_DOFF .. ACFMU_DOFF + ACFMU_ND - 1]: constants between events.
 * The generated function acfmu_ev(t, x, z, p, flags) gives the zero-crossing functions, the
 * discrete entries and states after one event-iteration step (p holding the pre values),
 * the terminate() conditions and the instants of the fixed time events. An event repeats
 * that step, re-solving the torn blocks after each, until nothing changes (at most
 * ACFMU_MAX_ITER steps); the flags (initial(), terminal(), the samples due) are 1 in the
 * first step only. The start event first sets the conditions to their relations, so that a
 * when clause whose condition holds from the start does not fire.
 * For a continuous model every size here is 0 and these functions do nothing.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "acfmu_model.h"
#include "acfmu_internal.h"

#define ND ACFMU_ND
#define ACFMU_MAX_ITER 20

static int eval(Comp *c, double t, const double *x, const double *z) {
    const double *in[5] = {&t, x, z, c->p, c->flags};
    double *out[5] = {c->ev_zero, c->ev_d, c->ev_x, c->ev_term, c->ev_inst};
    return acfmu_call(c, acfmu_ev, in, 5, out, 5);
}

/* The event indicators at (t, x, z) into g (ACFMU_NZERO of them); 0 on success.
 * Indicator k is |a - b| of its relation (a < b, a >= b, ...), positive where the relation
 * holds and negative where it does not, and never 0 (DBL_MIN there): its sign changes
 * exactly where the relation, evaluated as the event iteration evaluates it, changes value.
 * A plain a - b would be 0 at a root found exactly (x = 1 of 1 < x, reached by a linear
 * x), where the strict relation has not changed yet; an importer restarting there from
 * an indicator 0 then never sees the crossing. */
int acfmu_zero(Comp *c, double t, const double *x, const double *z, double *g) {
    const double *in[5] = {&t, x, z, c->p, c->flags};
    double *out[2] = {g, c->ev_d};
    int k;
    if (ACFMU_NZERO == 0) return 0;
    memset(c->flags, 0, sizeof(double) * ACFMU_NFLAG);
    if (acfmu_call(c, acfmu_ev, in, 5, out, 2)) return 1;
    for (k = 0; k < ACFMU_NZERO; k++) {
        double a = fabs(g[k]);
        if (!(a >= DBL_MIN)) a = a != a ? a : DBL_MIN;   /* NaN stays NaN */
        g[k] = c->ev_d[ACFMU_ZERO_COND[k]] > 0.5 ? a : -a;
    }
    return 0;
}

static double tol_at(double t) { return 1e-12 * (1.0 + fabs(t)); }

/* c->next_time: the first time event after c->t (INFINITY if none). */
static void schedule(Comp *c) {
    double t = c->t, best = INFINITY, eps = tol_at(t);
    int k;
    for (k = 0; k < ACFMU_NSAMPLE; k++) {
        double s0 = ACFMU_SAMPLE_START[k], dt = ACFMU_SAMPLE_INTERVAL[k], n, tk;
        n = ceil((t - s0) / dt);
        if (n < 0.0) n = 0.0;
        tk = s0 + n * dt;
        while (tk <= t + eps) { n += 1.0; tk = s0 + n * dt; }
        if (tk < best) best = tk;
    }
    if (ACFMU_NINSTANT > 0) {
        memset(c->flags, 0, sizeof(double) * ACFMU_NFLAG);
        if (eval(c, t, c->x, c->z) == 0)
            for (k = 0; k < ACFMU_NINSTANT; k++)
                if (c->ev_inst[k] > t + eps && c->ev_inst[k] < best) best = c->ev_inst[k];
    }
    c->next_time = best;
}

/* Set the flags of the samples whose instants include c->t. */
static void sample_flags(Comp *c) {
    double t = c->t;
    int k;
    for (k = 0; k < ACFMU_NSAMPLE; k++) {
        double n = floor((t - ACFMU_SAMPLE_START[k]) / ACFMU_SAMPLE_INTERVAL[k] + 0.5);
        if (n >= 0.0 && fabs(ACFMU_SAMPLE_START[k] + n * ACFMU_SAMPLE_INTERVAL[k] - t)
                            <= tol_at(t))
            c->flags[ACFMU_SAMPLE_FLAG[k]] = 1.0;
    }
}

/* The event iteration at c->t from the flags in c->flags; 0 on success. */
static int iterate(Comp *c, int *x_changed, int *stop) {
    double *d = c->p + ACFMU_DOFF;
    int it, i;
    *x_changed = 0;
    for (it = 0; it < ACFMU_MAX_ITER; it++) {
        int nd = 0, nx = 0;
        if (eval(c, c->t, c->x, c->z)) return 1;
        for (i = 0; i < ACFMU_NTERM; i++)
            if (c->ev_term[i] > 0.5) {
                if (!*stop)
                    acfmu_log(c, fmi2OK, "logEvents", "%s: terminate() at t = %.12g: %s",
                              ACFMU_MODEL_NAME, c->t, ACFMU_TERM_MESSAGES[i]);
                *stop = 1;
            }
        for (i = 0; i < ND; i++) nd += !(c->ev_d[i] == d[i]);   /* NaN counts as a change */
        for (i = 0; i < ACFMU_NX; i++) nx += !(c->ev_x[i] == c->x[i]);
        if (!nd && !nx) break;
        if (it == ACFMU_MAX_ITER - 1) {
            char names[512];
            size_t used = 0;
            names[0] = '\0';
            for (i = 0; i < ND && used < sizeof names - 80; i++)
                if (!(c->ev_d[i] == d[i]))
                    used += (size_t)snprintf(names + used, sizeof names - used, "%s%s",
                                             used ? ", " : "", ACFMU_D_NAMES[i]);
            acfmu_log(c, fmi2Error, "logStatusError", "event iteration at t = %.12g in %s did "
                      "not converge in %d iterations; these keep changing: %s%s", c->t,
                      ACFMU_MODEL_NAME, ACFMU_MAX_ITER, names, nx ? " (and states)" : "");
            return 1;
        }
        memcpy(d, c->ev_d, sizeof(double) * ND);
        if (nx) { memcpy(c->x, c->ev_x, sizeof(double) * ACFMU_NX); *x_changed = 1; }
        if (ACFMU_NZ > 0 && acfmu_solve_z(c, c->t, c->x, c->z)) {
            acfmu_log(c, fmi2Error, "logStatusError", "%s: no consistent algebraic variables "
                      "after the event at t = %.12g", ACFMU_MODEL_NAME, c->t);
            return 1;
        }
        memset(c->flags, 0, sizeof(double) * ACFMU_NFLAG);
    }
    c->valid = 0;
    schedule(c);
    return 0;
}

/* An event at c->t: a time event sets the flags of the samples due there. */
int acfmu_event(Comp *c, int time_event, int *x_changed, int *stop) {
    if (!ACFMU_HYBRID) { *x_changed = 0; return 0; }
    memset(c->flags, 0, sizeof(double) * ACFMU_NFLAG);
    if (time_event) sample_flags(c);
    return iterate(c, x_changed, stop);
}

/* The start event (at the end of the initialization): the conditions set to their
 * relations, then the iteration with initial() and the samples due at the start. */
int acfmu_start_event(Comp *c, int *stop) {
    int changed = 0, i;
    c->terminated = 0;
    c->next_time = INFINITY;
    if (!ACFMU_HYBRID) return 0;
    memset(c->flags, 0, sizeof(double) * ACFMU_NFLAG);
    if (ACFMU_NCOND > 0) {
        double *cond = c->p + ACFMU_DOFF + ND - ACFMU_NCOND;
        const double *lit;
        if (eval(c, c->t, c->x, c->z)) return 1;
        lit = c->ev_d + ND - ACFMU_NCOND;
        for (i = 0; i < ACFMU_NCOND; i++)
            if (!(lit[i] == cond[i])) changed = 1;
        if (changed) {
            memcpy(cond, lit, sizeof(double) * ACFMU_NCOND);
            if (ACFMU_NZ > 0) {   /* keep the old z if the branch change has none */
                memcpy(c->iw_w, c->z, sizeof(double) * ACFMU_NZ);
                if (acfmu_solve_z(c, c->t, c->x, c->z))
                    memcpy(c->z, c->iw_w, sizeof(double) * ACFMU_NZ);
            }
        }
    }
    if (ACFMU_I_INITIAL >= 0) c->flags[ACFMU_I_INITIAL] = 1.0;
    sample_flags(c);
    return iterate(c, &changed, stop);
}

/* The terminal event (fmi2Terminate): the iteration with terminal(). */
int acfmu_terminal_event(Comp *c) {
    int changed = 0, stop = 0;
    if (!ACFMU_HYBRID || ACFMU_I_TERMINAL < 0) return 0;
    memset(c->flags, 0, sizeof(double) * ACFMU_NFLAG);
    c->flags[ACFMU_I_TERMINAL] = 1.0;
    return iterate(c, &changed, &stop);
}
