/* Co-Simulation solver of an FMU exported by acausal: the L-stable, stiffly accurate
 * Rosenbrock method RODAS4 of order 4 with an embedded order-3 error estimate (E. Hairer,
 * G. Wanner, "Solving Ordinary Differential Equations II", 2nd ed., Springer 1996, section
 * IV.7, the coefficients of their code RODAS), on the ODE form of the model (the torn
 * blocks solved inside the right-hand side, as acausal's CVODES and scipy forms).
 *
 * It is linearly implicit: one LU of E = I / (h gamma) - J per step and no Newton
 * iteration; six right-hand sides per step. Being a Rosenbrock (not a W-) method, it needs
 * the exact J = d xdot / d x and T = d xdot / d t: both come from the CasADi derivatives of
 * the residuals through the implicit function theorem (J = ode_x - ode_z alg_z^-1 alg_x).
 * Step control: the error of each state (the last stage) relative to rtol max(|x|, |x_new|)
 * + 0.01 rtol nominal (rtol from fmi2SetupExperiment, default 1e-6), in the max norm;
 * h_new = h min(6, max(0.2, 0.9 err^(-1/4))).
 *
 * Events (hybrid models): the step is cut at the next time event; after each accepted step
 * the zero-crossing functions are compared with their values at the step's start, and a
 * sign change is located by retaking the step from its start with shorter lengths (secant
 * steps alternating with bisection) down to 1e-11 (1 + |t|) s; the integration stops just
 * past the first crossing, where the event iteration of fmu.c (acfmu_event) runs, as
 * acausal's own simulation does (docs/events.md).
 */
#include <math.h>
#include <string.h>

#include "acfmu_model.h"
#include "acfmu_internal.h"

#define NX ACFMU_NX
#define NZ ACFMU_NZ
#define NG ACFMU_NZERO

/* RODAS4 (Hairer and Wanner's RODAS, METH = 1) */
static const double GAM = 0.25, C2 = 0.386, C3 = 0.21, C4 = 0.63;
static const double D1 = 0.25, D2 = -0.1043, D3 = 0.1035, D4 = -0.3620000000000023e-01;
static const double A21 = 1.544, A31 = 0.9466785280815826, A32 = 0.2557011698983284;
static const double A41 = 3.314825187068521, A42 = 2.896124015972201,
                    A43 = 0.9986419139977817;
static const double A51 = 1.221224509226641, A52 = 6.019134481288629,
                    A53 = 12.53708332932087, A54 = -0.6878860361058950;
static const double C21 = -5.6688, C31 = -2.430093356833875, C32 = -0.2063599157091915;
static const double C41 = -0.1073529058151375, C42 = -9.594562251023355,
                    C43 = -20.47028614809616;
static const double C51 = 7.496443313967647, C52 = -10.24680431464352,
                    C53 = -33.99990352819905, C54 = 11.70890893206160;
static const double C61 = 8.083246795921522, C62 = -7.981132988064893,
                    C63 = -31.52159432874371, C64 = 16.31930543123136,
                    C65 = -6.058818238834054;

/* Offsets of the work vectors (length NX) in c->cs */
enum { V_Y, V_YNEW, V_F0, V_K1, V_K2, V_K3, V_K4, V_K5, V_K6, V_TMP, V_T, V_OT, V_N };

static size_t mat_off(void) { return (size_t)V_N * NX; }                  /* J, E */
static size_t jz_off(void) { return mat_off() + 2u * NX * NX; }           /* oz, ax, at, s */
static size_t zv_off(void) { return jz_off() + 2u * NX * NZ + 2u * NZ; }  /* z stage, z new */
static size_t g_off(void) { return zv_off() + 2u * NZ; }                  /* g0, g1, gs */

static size_t cs_size(void) { return g_off() + 4u * NG + 4; }

int acfmu_cs_alloc(Comp *c) {
    c->cs = (double *)c->cb->allocateMemory(cs_size(), sizeof(double));
    c->cs_piv = (int *)c->cb->allocateMemory(NX + 1, sizeof(int));
    return c->cs == NULL || c->cs_piv == NULL;
}

void acfmu_cs_free(Comp *c) {
    if (c->cs) c->cb->freeMemory(c->cs);
    if (c->cs_piv) c->cb->freeMemory(c->cs_piv);
}

/* J (column-major NX x NX) and T at (t, x, z); z must solve the torn blocks. */
static int jacobian(Comp *c, double t, const double *x, const double *z, double *J,
                    double *T) {
    double *v = c->cs + jz_off();
    double *oz = v, *ax = oz + (size_t)NX * NZ, *at = ax + (size_t)NX * NZ, *s = at + NZ;
    double *ot = c->cs + (size_t)V_OT * NX;
    const double *in[4] = {&t, x, z, c->p};
    double *out[5] = {J, oz, ax, ot, at};
    int i, j, k;
    if (acfmu_call(c, acfmu_jac, in, 4, out, 5)) return 1;
    memcpy(T, ot, sizeof(double) * NX);
    if (NZ == 0) return 0;
    {
        const double *in2[4] = {z, &t, x, c->p};
        double *o2[1] = {c->zjac};
        if (acfmu_call(c, acfmu_alg_z, in2, 4, o2, 1) || acfmu_lu(c->zjac, NZ, c->zpiv))
            return 1;
    }
    for (j = 0; j <= NX; j++) {          /* columns of alg_x, then alg_t */
        memcpy(s, j < NX ? ax + (size_t)j * NZ : at, sizeof(double) * NZ);
        acfmu_lu_solve(c->zjac, NZ, c->zpiv, s);
        for (i = 0; i < NX; i++) {
            double acc = 0.0;
            for (k = 0; k < NZ; k++) acc += oz[i + (size_t)k * NX] * s[k];
            if (j < NX) J[i + (size_t)j * NX] -= acc; else T[i] -= acc;
        }
    }
    return 0;
}

/* One RODAS4 step of length h from (t, y) with F0 = f(t, y), J and T at (t, y): the new
 * state in yn, its torn-block solution in zn, the scaled error (max norm) in *err.
 * 0 on success. */
static int rodas_step(Comp *c, double t, double h, double *err) {
    double *y = c->cs + V_Y * NX, *yn = c->cs + V_YNEW * NX, *F0 = c->cs + V_F0 * NX;
    double *k1 = c->cs + V_K1 * NX, *k2 = c->cs + V_K2 * NX, *k3 = c->cs + V_K3 * NX;
    double *k4 = c->cs + V_K4 * NX, *k5 = c->cs + V_K5 * NX, *k6 = c->cs + V_K6 * NX;
    double *tmp = c->cs + V_TMP * NX, *T = c->cs + V_T * NX;
    double *J = c->cs + mat_off(), *E = J + (size_t)NX * NX;
    double *zs = c->cs + zv_off(), *zn = zs + NZ;
    double fac = 1.0 / (h * GAM), ih = 1.0 / h, atol_scale = 0.01 * c->rtol, e = 0.0;
    int i, j;
    for (j = 0; j < NX; j++)
        for (i = 0; i < NX; i++)
            E[i + (size_t)j * NX] = (i == j ? fac : 0.0) - J[i + (size_t)j * NX];
    if (acfmu_lu(E, NX, c->cs_piv)) return 1;
    memcpy(zs, c->z, sizeof(double) * NZ);
#define STAGE(tt, K) (c->cs_rhs++, acfmu_rhs(c, (tt), tmp, zs, K))
    for (i = 0; i < NX; i++) k1[i] = F0[i] + h * D1 * T[i];
    acfmu_lu_solve(E, NX, c->cs_piv, k1);
    for (i = 0; i < NX; i++) tmp[i] = y[i] + A21 * k1[i];
    if (STAGE(t + C2 * h, k2)) return 1;
    for (i = 0; i < NX; i++) k2[i] += ih * C21 * k1[i] + h * D2 * T[i];
    acfmu_lu_solve(E, NX, c->cs_piv, k2);
    for (i = 0; i < NX; i++) tmp[i] = y[i] + A31 * k1[i] + A32 * k2[i];
    if (STAGE(t + C3 * h, k3)) return 1;
    for (i = 0; i < NX; i++) k3[i] += ih * (C31 * k1[i] + C32 * k2[i]) + h * D3 * T[i];
    acfmu_lu_solve(E, NX, c->cs_piv, k3);
    for (i = 0; i < NX; i++) tmp[i] = y[i] + A41 * k1[i] + A42 * k2[i] + A43 * k3[i];
    if (STAGE(t + C4 * h, k4)) return 1;
    for (i = 0; i < NX; i++)
        k4[i] += ih * (C41 * k1[i] + C42 * k2[i] + C43 * k3[i]) + h * D4 * T[i];
    acfmu_lu_solve(E, NX, c->cs_piv, k4);
    for (i = 0; i < NX; i++)
        tmp[i] = y[i] + A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i];
    if (STAGE(t + h, k5)) return 1;
    for (i = 0; i < NX; i++)
        k5[i] += ih * (C51 * k1[i] + C52 * k2[i] + C53 * k3[i] + C54 * k4[i]);
    acfmu_lu_solve(E, NX, c->cs_piv, k5);
    for (i = 0; i < NX; i++) tmp[i] += k5[i];
    if (STAGE(t + h, k6)) return 1;
    for (i = 0; i < NX; i++)
        k6[i] += ih * (C61 * k1[i] + C62 * k2[i] + C63 * k3[i] + C64 * k4[i] + C65 * k5[i]);
    acfmu_lu_solve(E, NX, c->cs_piv, k6);
#undef STAGE
    for (i = 0; i < NX; i++) {
        double big, sc, ei;
        yn[i] = tmp[i] + k6[i];
        big = fabs(y[i]) > fabs(yn[i]) ? fabs(y[i]) : fabs(yn[i]);
        sc = c->rtol * big + atol_scale * ACFMU_XNOMINAL[i];
        ei = fabs(k6[i]) / sc;
        if (!(ei <= e)) e = ei;   /* also catches NaN */
    }
    /* the torn blocks at the new state (the next step's start) */
    memcpy(zn, zs, sizeof(double) * NZ);
    if (NZ > 0 && acfmu_solve_z(c, t + h, yn, zn)) return 1;
    *err = e;
    return !isfinite(e);
}

/* Whether an event indicator changed sign from g0 to g1 (they are never 0: acfmu_zero). */
static int crossed(double g0, double g1) {
    return (g0 > 0.0) != (g1 > 0.0) && g0 == g0 && g1 == g1;
}

static int any_crossing(const double *g0, const double *g1) {
    int k;
    for (k = 0; k < NG; k++)
        if (crossed(g0[k], g1[k])) return 1;
    return 0;
}

/* The first crossing inside the step of length h from (t, y) whose end has the zero
 * functions g1 (g0 at its start): retake the step with shorter lengths (a secant estimate
 * of the earliest crossing, then a bisection, in turn) until the crossing lies within
 * 1e-11 (1 + |t|); yn and zn then hold the point just past it and *h_out its length. */
static int locate(Comp *c, double t, double h, const double *g0, double *h_out) {
    double *g1 = c->cs + g_off() + NG, *gs = g1 + NG, *glo = gs + NG;
    double *yn = c->cs + V_YNEW * NX, *zn = c->cs + zv_off() + NZ;
    double lo = 0.0, hi = h, tol = 1e-11 * (1.0 + fabs(t)), err;
    int it, k;
    memcpy(glo, g0, sizeof(double) * NG);
    for (it = 0; it < 400 && hi - lo > tol; it++) {
        double w = hi - lo, s = lo + 0.5 * w;
        if (it % 2 == 0) {
            double best = hi;
            for (k = 0; k < NG; k++)
                if (crossed(glo[k], g1[k])) {
                    double r = lo + w * glo[k] / (glo[k] - g1[k]);
                    if (r < best) best = r;
                }
            s = best;
            if (!(s > lo + 0.01 * w)) s = lo + 0.01 * w;
            if (!(s < hi - 0.01 * w)) s = hi - 0.01 * w;
        }
        if (rodas_step(c, t, s, &err) || acfmu_zero(c, t + s, yn, zn, gs)) return 1;
        if (any_crossing(glo, gs)) { hi = s; memcpy(g1, gs, sizeof(double) * NG); }
        else { lo = s; memcpy(glo, gs, sizeof(double) * NG); }
    }
    if (rodas_step(c, t, hi, &err) || acfmu_zero(c, t + hi, yn, zn, gs)) return 1;
    *h_out = hi;
    return 0;
}

/* An event at c->t (time event: the sample flags due there are set); 1 on failure. */
static int event_at(Comp *c, double *y, int time_event) {
    int changed = 0, stop = 0;
    memcpy(c->x, y, sizeof(double) * NX);
    if (acfmu_event(c, time_event, &changed, &stop)) return 1;
    memcpy(y, c->x, sizeof(double) * NX);
    if (stop) c->terminated = 1;
    if (++c->cs_events > 1000000) {
        acfmu_log(c, fmi2Error, "logStatusError", "%s: more than 10^6 events (chattering?) "
                  "at t = %g", ACFMU_MODEL_NAME, c->t);
        return 1;
    }
    return 0;
}

int acfmu_cs_step(Comp *c, double t_end) {
    double *y = c->cs + V_Y * NX, *yn = c->cs + V_YNEW * NX, *F0 = c->cs + V_F0 * NX;
    double *T = c->cs + V_T * NX, *J = c->cs + mat_off();
    double *zn = c->cs + zv_off() + NZ, *g0 = c->cs + g_off(), *g1 = g0 + NG;
    double t = c->t, h, tol_end = 1e-12 * (1.0 + fabs(t_end));
    int have_f0 = 0, have_jac = 0, have_g0 = 0;
    long steps = 0;
    memcpy(y, c->x, sizeof(double) * NX);
    /* (without states the same loop steps the time: the torn blocks solved at each end,
     * the events located by the same retaken steps; the error is 0) */
    h = c->h_next > 0.0 ? c->h_next : 0.01 * (t_end - t);
    while (t < t_end && !c->terminated) {
        double err = 0.0, hh = h, target = t_end;
        int fail = 0, clipped = 0, at_time_event = 0, state_event = 0;
        if (++steps > 1000000) {
            acfmu_log(c, fmi2Error, "logStatusError", "too many steps in fmi2DoStep");
            return 1;
        }
        if (c->next_time <= t_end + tol_end) {   /* a time event within tol_end: at t_end */
            target = c->next_time < t_end - tol_end ? c->next_time : t_end;
            at_time_event = 1;
        }
        if (t + h >= target - 1e-12 * fabs(target)) { h = target - t; clipped = 1; }
        if (!have_f0) {
            c->cs_rhs++;
            if (acfmu_rhs(c, t, y, c->z, F0)) {
                acfmu_log(c, fmi2Error, "logStatusError", "%s: no solution of the torn blocks "
                          "at t = %g", ACFMU_MODEL_NAME, t);
                return 1;
            }
            have_f0 = 1;
        }
        if (NG > 0 && !have_g0) {
            if (acfmu_zero(c, t, y, c->z, g0)) return 1;
            have_g0 = 1;
        }
        if (!have_jac) {   /* J and T at (t, y): kept when the step is retried */
            if (jacobian(c, t, y, c->z, J, T)) fail = 1;
            else have_jac = 1;
        }
        if (!fail) fail = rodas_step(c, t, h, &err);
        if (!fail && err <= 1.0 && NG > 0) {
            fail = acfmu_zero(c, t + h, yn, zn, g1);
            if (!fail && any_crossing(g0, g1)) {   /* a state event inside the step */
                double hs = h;
                fail = locate(c, t, h, g0, &hs);
                if (!fail && hs < h) clipped = 0;
                h = hs;
                state_event = 1;
            }
        }
        if (fail || err > 1.0) {
            double f = fail ? 0.25 : 0.9 * pow(err, -0.25);
            h *= f < 0.2 ? 0.2 : f;
            c->cs_rejected++;
            if (h < 1e-14 * (fabs(t) > 1.0 ? fabs(t) : 1.0)) {
                acfmu_log(c, fmi2Error, "logStatusError", "%s: step size too small at t = %g "
                          "(the torn blocks have no solution, or the model is not smooth "
                          "there)", ACFMU_MODEL_NAME, t);
                return 1;
            }
            continue;
        }
        c->cs_steps++;
        have_jac = have_f0 = have_g0 = 0;
        t = clipped ? target : t + h;
        memcpy(y, yn, sizeof(double) * NX);
        memcpy(c->z, zn, sizeof(double) * NZ);
        if (state_event) h = hh;   /* restart from the step that found the crossing */
        else {
            double f = err > 0.0 ? 0.9 * pow(err, -0.25) : 6.0;
            if (f > 6.0) f = 6.0;
            if (f < 0.2) f = 0.2;
            h = (clipped && hh > h ? hh : h * f);
        }
        at_time_event = at_time_event && clipped;
        if (state_event || at_time_event) {
            c->t = t;
            if (event_at(c, y, at_time_event)) return 1;
        }
    }
    memcpy(c->x, y, sizeof(double) * NX);
    c->t = t;
    c->h_next = h;
    return 0;
}
