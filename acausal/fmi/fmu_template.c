/* FMI 2.0 wrapper of a model exported by acausal (acausal.fmi.export_fmu).
 *
 * The model equations are CasADi-generated C functions (acfmu_functions.c); the sizes,
 * default values and value-reference tables are in the generated acfmu_model.h. This file
 * is the same for every model: it implements the fmi2 functions of Model Exchange and of
 * Co-Simulation (the internal solver is in acfmu_cs.c, the events of a hybrid model in
 * acfmu_events.c, the FMU state in acfmu_state.c).
 *
 * Value references: 0 .. ACFMU_NP-1 are the parameters (including the top-level inputs and,
 * from ACFMU_DOFF on, the discrete entries of a hybrid model, which cannot be set);
 * ACFMU_NP .. ACFMU_NP+ACFMU_NOUT-1 are the computed variables (states, derivatives, every
 * other variable of the model), in the order of acfmu_out.
 *
 * The algebraic variables z of the torn blocks are solved by Newton's method on the
 * generated residual acfmu_alg and its Jacobian acfmu_alg_z, from the previous solution.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "acfmu_functions.h"
#include "acfmu_model.h"
#include "acfmu_internal.h"

/* ------------------------------------------------------------------ logging */
void acfmu_log(Comp *c, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (c == NULL || c->cb == NULL || c->cb->logger == NULL) return;
    if (!c->logging_on && status == fmi2OK) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->cb->logger(c->cb->componentEnvironment, c->name, status, category, "%s", buf);
}

static void *acfmu_alloc(Comp *c, size_t n) {
    if (n == 0) n = 1;
    return c->cb->allocateMemory(n, 1);
}

/* ------------------------------------------------------------------ CasADi calls */
typedef int (*work_fn)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);
static const work_fn WORK_FNS[] = {
    acfmu_alg_work, acfmu_alg_z_work, acfmu_ode_work, acfmu_out_work,
    acfmu_init_res_work, acfmu_init_jac_work, acfmu_jac_work, acfmu_alg_fwd_work,
    acfmu_out_fwd_work, acfmu_ev_work};

/* Call a generated function with the inputs `in` (n_in of them) and outputs `out`. */
int acfmu_call(Comp *c, casadi_fn f, const double **in, int n_in, double **out, int n_out) {
    int i;
    for (i = 0; i < c->sz_arg; i++) c->arg[i] = i < n_in ? in[i] : NULL;
    for (i = 0; i < c->sz_res; i++) c->res[i] = i < n_out ? out[i] : NULL;
    return f(c->arg, c->res, c->iw, c->w, 0);
}

/* ------------------------------------------------------------------ dense linear algebra */
/* LU with partial pivoting of the column-major n x n matrix A in place; 0 on success. */
int acfmu_lu(double *A, int n, int *piv) {
    int i, j, k;
    for (k = 0; k < n; k++) {
        int p = k;
        double best = fabs(A[k + k * n]);
        for (i = k + 1; i < n; i++)
            if (fabs(A[i + k * n]) > best) { best = fabs(A[i + k * n]); p = i; }
        if (!(best > 0.0) || !isfinite(best)) return 1;
        piv[k] = p;
        if (p != k)
            for (j = 0; j < n; j++) {
                double tmp = A[k + j * n]; A[k + j * n] = A[p + j * n]; A[p + j * n] = tmp;
            }
        for (i = k + 1; i < n; i++) {
            double l = A[i + k * n] / A[k + k * n];
            A[i + k * n] = l;
            for (j = k + 1; j < n; j++) A[i + j * n] -= l * A[k + j * n];
        }
    }
    return 0;
}

/* Solve with the factors of acfmu_lu: b is overwritten by A^-1 b. */
void acfmu_lu_solve(const double *A, int n, const int *piv, double *b) {
    int i, j;
    for (i = 0; i < n; i++) {
        if (piv[i] != i) { double tmp = b[i]; b[i] = b[piv[i]]; b[piv[i]] = tmp; }
        for (j = 0; j < i; j++) b[i] -= A[i + j * n] * b[j];
    }
    for (i = n - 1; i >= 0; i--) {
        for (j = i + 1; j < n; j++) b[i] -= A[i + j * n] * b[j];
        b[i] /= A[i + i * n];
    }
}

static double inf_norm(const double *v, int n) {
    double m = 0.0;
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(v[i])) return INFINITY;
        if (fabs(v[i]) > m) m = fabs(v[i]);
    }
    return m;
}

/* ------------------------------------------------------------------ the model */
/* Solve alg(z, t, x, p) = 0 for z by Newton from z (in place); 0 on success. The step test
 * is acausal's (|dz| <= 1e-8 (1 + |z|)); one more step after it passes. */
int acfmu_solve_z(Comp *c, double t, const double *x, double *z) {
    int it, i, passed = 0;
    if (ACFMU_NZ == 0) return 0;
    for (it = 0; it < 50; it++) {
        const double *in[4] = {z, &t, x, c->p};
        double *o1[1] = {c->zres};
        double *o2[1] = {c->zjac};
        double step;
        if (acfmu_call(c, acfmu_alg, in, 4, o1, 1) || acfmu_call(c, acfmu_alg_z, in, 4, o2, 1))
            return 1;
        if (acfmu_lu(c->zjac, ACFMU_NZ, c->zpiv)) return 1;
        acfmu_lu_solve(c->zjac, ACFMU_NZ, c->zpiv, c->zres);
        step = inf_norm(c->zres, ACFMU_NZ);
        if (!isfinite(step)) return 1;
        for (i = 0; i < ACFMU_NZ; i++) z[i] -= c->zres[i];
        if (passed) return 0;
        if (step <= 1e-8 * (1.0 + inf_norm(z, ACFMU_NZ))) {
            if (step <= 1e-14 * (1.0 + inf_norm(z, ACFMU_NZ))) return 0;
            passed = 1;
        }
    }
    return 1;
}

/* xdot = ode(t, x, z(t, x), p), z solved from c->z as the guess (into zout); 0 on success. */
int acfmu_rhs(Comp *c, double t, const double *x, double *zout, double *xdot) {
    const double *in[4];
    double *out[1];
    if (zout != c->z) memcpy(zout, c->z, sizeof(double) * ACFMU_NZ);
    if (acfmu_solve_z(c, t, x, zout)) return 1;
    in[0] = &t; in[1] = x; in[2] = zout; in[3] = c->p;
    out[0] = xdot;
    if (acfmu_call(c, acfmu_ode, in, 4, out, 1)) return 1;
    return !isfinite(inf_norm(xdot, ACFMU_NX));
}

/* Bring z, der(x) and every output up to date with t, x, p. */
static fmi2Status update(Comp *c) {
    const double *in[4];
    double *out[1];
    if (c->valid) return fmi2OK;
    if (acfmu_rhs(c, c->t, c->x, c->z, c->xdot)) {
        acfmu_log(c, fmi2Error, "logStatusError",
                  "the torn blocks (algebraic loops) of %s have no solution at t = %g, or "
                  "the derivatives are not finite there", ACFMU_MODEL_NAME, c->t);
        return fmi2Error;
    }
    in[0] = &c->t; in[1] = c->x; in[2] = c->z; in[3] = c->p;
    out[0] = c->out;
    if (acfmu_call(c, acfmu_out, in, 4, out, 1)) return fmi2Error;
    c->valid = 1;
    return fmi2OK;
}

/* The initialization of acausal (acausal.solvers.initialize, square case): Newton on the
 * residuals of the algebraic equations, the initial equations, the fixed start values and
 * the start values assumed fixed, for w = [x; z], from the current x and z. */
static fmi2Status initialize(Comp *c) {
    const int n = ACFMU_NX + ACFMU_NZ;
    int it, i, ok = 0;
    if (ACFMU_INIT_NEWTON && n > 0) {
        double *w = c->iw_w, *r = c->ires;
        memcpy(w, c->x, sizeof(double) * ACFMU_NX);
        memcpy(w + ACFMU_NX, c->z, sizeof(double) * ACFMU_NZ);
        for (it = 0; it < 100 && !ok; it++) {
            const double *in[5] = {w, &c->t, c->p, c->vfix, c->xstart};
            double *o1[1] = {r};
            double *o2[1] = {c->ijac};
            double res, scale;
            if (acfmu_call(c, acfmu_init_res, in, 5, o1, 1)) break;
            res = inf_norm(r, n);
            scale = inf_norm(w, n);
            if (!isfinite(res)) break;
            /* accepted at 1e-10 of the largest unknown (acausal's initialization accepts
             * 1e-8). No further step: from the same start this stops where acausal's
             * Newton stops, and a model started on a kink (a stop at x = 0) follows the
             * same branch as acausal's own run */
            if (res <= 1e-10 * (scale > 1.0 ? scale : 1.0)) { ok = 1; break; }
            if (acfmu_call(c, acfmu_init_jac, in, 5, o2, 1) || acfmu_lu(c->ijac, n, c->ipiv))
                break;
            acfmu_lu_solve(c->ijac, n, c->ipiv, r);
            for (i = 0; i < n; i++) w[i] -= r[i];
        }
        if (!ok) {
            acfmu_log(c, fmi2Error, "logStatusError",
                      "initialization of %s did not converge (Newton on the %d initial "
                      "conditions from the start values)", ACFMU_MODEL_NAME, n);
            return fmi2Error;
        }
        memcpy(c->x, w, sizeof(double) * ACFMU_NX);
        memcpy(c->z, w + ACFMU_NX, sizeof(double) * ACFMU_NZ);
    }
    c->valid = 0;
    c->init_done = 1;
    return update(c);
}

/* ------------------------------------------------------------------ instance */
fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Comp *c;
    int i;
    casadi_int a, r, iw, w;
    (void)fmuResourceLocation; (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL) return NULL;
    c = (Comp *)functions->allocateMemory(1, sizeof(Comp));
    if (c == NULL) return NULL;
    memset(c, 0, sizeof(Comp));
    c->cb = functions;
    c->name = instanceName ? instanceName : "acausal";
    c->logging_on = loggingOn;
    if (fmuGUID == NULL || strcmp(fmuGUID, ACFMU_GUID) != 0) {
        acfmu_log(c, fmi2Error, "logStatusError", "wrong GUID %s, expected %s",
                  fmuGUID ? fmuGUID : "(null)", ACFMU_GUID);
        functions->freeMemory(c);
        return NULL;
    }
    if ((fmuType == fmi2ModelExchange && !ACFMU_PROVIDES_ME)
        || (fmuType == fmi2CoSimulation && !ACFMU_PROVIDES_CS)) {
        acfmu_log(c, fmi2Error, "logStatusError", "%s was not exported for %s",
                  ACFMU_MODEL_NAME, fmuType == fmi2ModelExchange ? "Model Exchange"
                                                                  : "Co-Simulation");
        functions->freeMemory(c);
        return NULL;
    }
    c->type = fmuType;
    c->sz_arg = c->sz_res = 0;
    c->sz_w = c->sz_iw = 0;
    for (i = 0; i < (int)(sizeof WORK_FNS / sizeof WORK_FNS[0]); i++) {
        WORK_FNS[i](&a, &r, &iw, &w);
        if (a > c->sz_arg) c->sz_arg = (int)a;
        if (r > c->sz_res) c->sz_res = (int)r;
        if (iw > c->sz_iw) c->sz_iw = (int)iw;
        if (w > c->sz_w) c->sz_w = (int)w;
    }
    c->arg = (const double **)acfmu_alloc(c, sizeof(double *) * c->sz_arg);
    c->res = (double **)acfmu_alloc(c, sizeof(double *) * c->sz_res);
    c->iw = (casadi_int *)acfmu_alloc(c, sizeof(casadi_int) * c->sz_iw);
    c->w = (double *)acfmu_alloc(c, sizeof(double) * c->sz_w);
    c->x = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NX);
    c->xdot = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NX);
    c->xstart = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NX);
    c->z = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NZ);
    c->p = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NP);
    c->out = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NOUT);
    c->vfix = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NFIX);
    c->zres = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NZ);
    c->zjac = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NZ * ACFMU_NZ);
    c->zpiv = (int *)acfmu_alloc(c, sizeof(int) * ACFMU_NZ);
    c->iw_w = (double *)acfmu_alloc(c, sizeof(double) * (ACFMU_NX + ACFMU_NZ));
    c->ires = (double *)acfmu_alloc(c, sizeof(double) * (ACFMU_NX + ACFMU_NZ));
    c->ijac = (double *)acfmu_alloc(c, sizeof(double) * (ACFMU_NX + ACFMU_NZ)
                                                      * (ACFMU_NX + ACFMU_NZ));
    c->ipiv = (int *)acfmu_alloc(c, sizeof(int) * (ACFMU_NX + ACFMU_NZ));
    c->dd = (double *)acfmu_alloc(c, sizeof(double) * (ACFMU_NX + ACFMU_NP + ACFMU_NZ
                                                      + ACFMU_NOUT));
    c->flags = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NFLAG);
    c->ev_d = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_ND);
    c->ev_x = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NX);
    c->ev_term = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NTERM);
    c->ev_inst = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NINSTANT);
    c->ev_zero = (double *)acfmu_alloc(c, sizeof(double) * ACFMU_NZERO);
    if (acfmu_cs_alloc(c)) {
        acfmu_log(c, fmi2Error, "logStatusError", "out of memory");
        return NULL;
    }
    fmi2Reset(c);
    return c;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    memcpy(c->x, ACFMU_X0, sizeof(double) * ACFMU_NX);
    memcpy(c->xstart, ACFMU_XSTART, sizeof(double) * ACFMU_NX);
    memcpy(c->z, ACFMU_Z0, sizeof(double) * ACFMU_NZ);
    memcpy(c->p, ACFMU_P0, sizeof(double) * ACFMU_NP);
    memcpy(c->vfix, ACFMU_VFIX0, sizeof(double) * ACFMU_NFIX);
    c->t = 0.0;
    c->valid = 0;
    c->init_done = 0;
    c->mode = MODE_INSTANTIATED;
    c->rtol = 1e-6;
    c->h_next = 0.0;
    c->cs_steps = c->cs_rejected = c->cs_rhs = c->cs_events = 0;
    c->next_time = INFINITY;
    c->terminated = 0;
    return fmi2OK;
}

void fmi2FreeInstance(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    void (*f)(void *);
    if (c == NULL) return;
    f = c->cb->freeMemory;
    acfmu_cs_free(c);
    f((void *)c->arg); f(c->res); f(c->iw); f(c->w); f(c->x); f(c->xdot); f(c->xstart);
    f(c->z); f(c->p); f(c->out); f(c->vfix); f(c->zres); f(c->zjac); f(c->zpiv);
    f(c->iw_w); f(c->ires); f(c->ijac); f(c->ipiv); f(c->dd);
    f(c->flags); f(c->ev_d); f(c->ev_x); f(c->ev_term); f(c->ev_inst); f(c->ev_zero);
    f(c);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[]) {
    (void)n; (void)categories;
    ((Comp *)comp)->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Comp *c = (Comp *)comp;
    (void)stopTimeDefined; (void)stopTime;
    if (toleranceDefined && tolerance > 0.0) c->rtol = tolerance;
    c->t = startTime;
    c->valid = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    c->mode = MODE_INIT;
    c->init_done = 0;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    fmi2Status s = c->init_done ? update(c) : initialize(c);
    int stop = 0;
    if (s != fmi2OK) return s;
    if (acfmu_start_event(c, &stop)) return fmi2Error;   /* hybrid models: the start event */
    c->terminated = stop;
    c->valid = 0;
    c->mode = c->type == fmi2ModelExchange ? MODE_EVENT : MODE_STEP;
    return update(c);
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    if (c->type == fmi2CoSimulation)
        acfmu_log(c, fmi2OK, "logSolver", "%s: %ld steps, %ld rejected, %ld right-hand sides, "
                  "%ld events", ACFMU_MODEL_NAME, c->cs_steps, c->cs_rejected, c->cs_rhs,
                  c->cs_events);
    if (c->mode != MODE_INSTANTIATED && c->mode != MODE_TERMINATED && acfmu_terminal_event(c))
        return fmi2Error;
    c->mode = MODE_TERMINATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------ get / set */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Comp *c = (Comp *)comp;
    size_t i;
    fmi2Status s = fmi2OK;
    for (i = 0; i < nvr; i++)
        if (vr[i] >= (fmi2ValueReference)(ACFMU_NP + ACFMU_NOUT)) {
            acfmu_log(c, fmi2Error, "logStatusError",
                      "fmi2GetReal: %s has no variable with value reference %u",
                      ACFMU_MODEL_NAME, (unsigned)vr[i]);
            return fmi2Error;
        }
    if (nvr == 0) return fmi2OK;
    if (c->mode == MODE_INIT && !c->init_done) s = initialize(c);
    else if (c->mode != MODE_INSTANTIATED) s = update(c);
    for (i = 0; i < nvr; i++) {
        unsigned k = vr[i];
        if (k < ACFMU_NP) value[i] = c->p[k];
        else if (c->mode == MODE_INSTANTIATED) {
            int xi = ACFMU_OUT_STATE[k - ACFMU_NP];
            value[i] = xi >= 0 ? c->x[xi] : NAN;
        } else value[i] = c->out[k - ACFMU_NP];
    }
    return s;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Comp *c = (Comp *)comp;
    size_t i;
    for (i = 0; i < nvr; i++) {
        unsigned k = vr[i];
        if (k >= ACFMU_DOFF && k < ACFMU_DOFF + ACFMU_ND) {
            acfmu_log(c, fmi2Error, "logStatusError", "fmi2SetReal: %s of %s (value reference "
                      "%u) is a discrete variable, set by the model's events", ACFMU_NAMES[k],
                      ACFMU_MODEL_NAME, k);
            return fmi2Error;
        } else if (k < ACFMU_NP) {
            c->p[k] = value[i];
        } else if (k < ACFMU_NP + ACFMU_NOUT && ACFMU_OUT_STATE[k - ACFMU_NP] >= 0
                   && (c->mode == MODE_INSTANTIATED || c->mode == MODE_INIT)) {
            int xi = ACFMU_OUT_STATE[k - ACFMU_NP];
            c->x[xi] = value[i];
            c->xstart[xi] = value[i];
            if (ACFMU_FIX_OF_STATE[xi] >= 0) c->vfix[ACFMU_FIX_OF_STATE[xi]] = value[i];
            c->init_done = 0;
        } else {
            acfmu_log(c, fmi2Error, "logStatusError",
                      k < ACFMU_NP + ACFMU_NOUT
                          ? "fmi2SetReal: variable %s of %s (value reference %u) cannot be set"
                          : "fmi2SetReal: %s%s has no variable with value reference %u",
                      k < ACFMU_NP + ACFMU_NOUT ? ACFMU_NAMES[k] : "", ACFMU_MODEL_NAME,
                      (unsigned)k);
            return fmi2Error;
        }
    }
    c->valid = 0;
    return fmi2OK;
}

static fmi2Status no_variables(Comp *c, size_t nvr, const char *what) {
    if (nvr == 0) return fmi2OK;
    acfmu_log(c, fmi2Error, "logStatusError", "%s: %s has no variables of this type",
              what, ACFMU_MODEL_NAME);
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)vr; (void)value;
    return no_variables((Comp *)c, nvr, "fmi2GetInteger");
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)vr; (void)value;
    return no_variables((Comp *)c, nvr, "fmi2GetBoolean");
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)vr; (void)value;
    return no_variables((Comp *)c, nvr, "fmi2GetString");
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)vr; (void)value;
    return no_variables((Comp *)c, nvr, "fmi2SetInteger");
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)vr; (void)value;
    return no_variables((Comp *)c, nvr, "fmi2SetBoolean");
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)vr; (void)value;
    return no_variables((Comp *)c, nvr, "fmi2SetString");
}

/* ------------------------------------------------------------------ not provided */
static fmi2Status not_provided(fmi2Component c, const char *what) {
    acfmu_log((Comp *)c, fmi2Error, "logStatusError", "%s is not provided by this FMU", what);
    return fmi2Error;
}

/* fmi2GetFMUstate ... fmi2DeSerializeFMUstate: acfmu_state.c */

/* d unknowns / d knowns . dvKnown by CasADi's forward mode: the seeds of the states and
 * parameters (inputs) give d alg, the torn blocks d z = -alg_z^-1 d alg (implicit function
 * theorem), and every computed variable d out = out_x dx + out_z dz + out_p dp. */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vu[],
                                        size_t nu, const fmi2ValueReference vk[], size_t nk,
                                        const fmi2Real dvk[], fmi2Real dvu[]) {
    Comp *c = (Comp *)comp;
    double *dx = c->dd, *dp = dx + ACFMU_NX, *dz = dp + ACFMU_NP, *dout = dz + ACFMU_NZ;
    fmi2Status s = fmi2OK;
    size_t i;
    if (c->mode == MODE_INIT && !c->init_done) s = initialize(c);
    else if (c->mode != MODE_INSTANTIATED) s = update(c);
    if (s != fmi2OK) return s;
    memset(c->dd, 0, sizeof(double) * (ACFMU_NX + ACFMU_NP + ACFMU_NZ + ACFMU_NOUT));
    for (i = 0; i < nk; i++) {
        unsigned k = vk[i];
        if (k < ACFMU_NP) dp[k] += dvk[i];
        else if (k < ACFMU_NP + ACFMU_NOUT && ACFMU_OUT_STATE[k - ACFMU_NP] >= 0)
            dx[ACFMU_OUT_STATE[k - ACFMU_NP]] += dvk[i];
        else {
            acfmu_log(c, fmi2Error, "logStatusError", "fmi2GetDirectionalDerivative: value "
                      "reference %u of %s is not a known (a state, input or parameter)",
                      k, ACFMU_MODEL_NAME);
            return fmi2Error;
        }
    }
    if (ACFMU_NZ > 0) {
        const double *in[6] = {c->z, &c->t, c->x, c->p, dx, dp};
        const double *in2[4] = {c->z, &c->t, c->x, c->p};
        double *o1[1] = {dz};
        double *o2[1] = {c->zjac};
        int j;
        if (acfmu_call(c, acfmu_alg_fwd, in, 6, o1, 1)
            || acfmu_call(c, acfmu_alg_z, in2, 4, o2, 1) || acfmu_lu(c->zjac, ACFMU_NZ, c->zpiv)) {
            acfmu_log(c, fmi2Error, "logStatusError", "fmi2GetDirectionalDerivative: the "
                      "torn blocks of %s are singular at t = %g", ACFMU_MODEL_NAME, c->t);
            return fmi2Error;
        }
        acfmu_lu_solve(c->zjac, ACFMU_NZ, c->zpiv, dz);
        for (j = 0; j < ACFMU_NZ; j++) dz[j] = -dz[j];
    }
    {
        const double *in[7] = {&c->t, c->x, c->z, c->p, dx, dz, dp};
        double *o[1] = {dout};
        if (acfmu_call(c, acfmu_out_fwd, in, 7, o, 1)) return fmi2Error;
    }
    for (i = 0; i < nu; i++) {
        unsigned k = vu[i];
        if (k >= ACFMU_NP && k < ACFMU_NP + ACFMU_NOUT) dvu[i] = dout[k - ACFMU_NP];
        else {
            acfmu_log(c, fmi2Error, "logStatusError", "fmi2GetDirectionalDerivative: value "
                      "reference %u of %s is not an unknown", k, ACFMU_MODEL_NAME);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------ Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    ((Comp *)comp)->mode = MODE_EVENT;
    return fmi2OK;
}

/* The whole event iteration at the current time (acfmu_events.c) in one call: a time event
 * when the time is the scheduled one (then the samples due set their flags). */
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    Comp *c = (Comp *)comp;
    int changed = 0, stop = c->terminated;
    int time_event = c->t >= c->next_time - 1e-12 * (1.0 + fabs(c->t));
    if (update(c) != fmi2OK || acfmu_event(c, time_event, &changed, &stop)) return fmi2Error;
    c->terminated = stop;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = stop ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = isfinite(c->next_time) ? fmi2True : fmi2False;
    info->nextEventTime = isfinite(c->next_time) ? c->next_time : 0.0;
    return update(c);
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    ((Comp *)comp)->mode = MODE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSetFMUStatePrior,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    (void)comp; (void)noSetFMUStatePrior;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) {
    Comp *c = (Comp *)comp;
    c->t = time;
    c->valid = 0;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    Comp *c = (Comp *)comp;
    if (nx != ACFMU_NX) {
        acfmu_log(c, fmi2Error, "logStatusError", "fmi2SetContinuousStates: %u states given, "
                  "%s has %d", (unsigned)nx, ACFMU_MODEL_NAME, ACFMU_NX);
        return fmi2Error;
    }
    memcpy(c->x, x, sizeof(double) * nx);
    c->valid = 0;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real derivatives[], size_t nx) {
    Comp *c = (Comp *)comp;
    fmi2Status s;
    if (nx != ACFMU_NX) {
        acfmu_log(c, fmi2Error, "logStatusError", "fmi2GetDerivatives: %u states asked, "
                  "%s has %d", (unsigned)nx, ACFMU_MODEL_NAME, ACFMU_NX);
        return fmi2Error;
    }
    s = update(c);
    if (s == fmi2OK) memcpy(derivatives, c->xdot, sizeof(double) * nx);
    return s;
}

/* The event indicators: |a - b| of each relation a < b, ..., signed by its value (acfmu_zero
 * of acfmu_events.c). */
fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real indicators[], size_t ni) {
    Comp *c = (Comp *)comp;
    fmi2Status s;
    if (ni != ACFMU_NZERO) {
        acfmu_log(c, fmi2Error, "logStatusError", "fmi2GetEventIndicators: %u asked, %s has "
                  "%d", (unsigned)ni, ACFMU_MODEL_NAME, ACFMU_NZERO);
        return fmi2Error;
    }
    if (ni == 0) return fmi2OK;
    s = update(c);
    if (s != fmi2OK) return s;
    return acfmu_zero(c, c->t, c->x, c->z, indicators) ? fmi2Error : fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    Comp *c = (Comp *)comp;
    if (nx != ACFMU_NX) return fmi2Error;
    memcpy(x, c->x, sizeof(double) * nx);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x_nominal[],
                                             size_t nx) {
    (void)comp;
    if (nx != ACFMU_NX) return fmi2Error;
    memcpy(x_nominal, ACFMU_XNOMINAL, sizeof(double) * nx);
    return fmi2OK;
}

/* ------------------------------------------------------------------ Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePrior) {
    Comp *c = (Comp *)comp;
    (void)noSetFMUStatePrior;
    if (c->type != fmi2CoSimulation) return not_provided(c, "fmi2DoStep (Model Exchange)");
    if (c->terminated) return fmi2Discard;
    c->t = currentCommunicationPoint;
    c->valid = 0;
    if (ACFMU_HYBRID) {   /* inputs set since the last step may have changed a relation */
        int changed = 0, stop = 0;
        if (acfmu_solve_z(c, c->t, c->x, c->z) || acfmu_event(c, 0, &changed, &stop))
            return fmi2Error;
        c->h_next = changed ? 0.0 : c->h_next;
        if (stop) { c->terminated = 1; return fmi2Discard; }
    }
    if (acfmu_cs_step(c, currentCommunicationPoint + communicationStepSize)) {
        c->valid = 0;
        return fmi2Error;
    }
    c->valid = 0;
    if (update(c) != fmi2OK) return fmi2Error;
    return c->terminated ? fmi2Discard : fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return not_provided(c, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value; return not_provided(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Comp *c = (Comp *)comp;
    if (s == fmi2LastSuccessfulTime) { *value = c->t; return fmi2OK; }
    return not_provided(comp, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; return not_provided(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (s == fmi2Terminated) {
        *value = ((Comp *)c)->terminated ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return not_provided(c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; return not_provided(c, "fmi2GetStringStatus");
}
