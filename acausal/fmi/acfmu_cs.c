/* Co-Simulation solver of an FMU exported by acausal: the L-stable Rosenbrock (W-) method
 * of order 2 with an embedded order-3 error estimate of Shampine and Reichelt ("The MATLAB
 * ODE Suite", SIAM J. Sci. Comput. 18, 1997, section 3.1), on the ODE form of the model
 * (the torn blocks solved inside the right-hand side, as acausal's CVODES and scipy forms).
 *
 * It is linearly implicit: one LU of W = I - h d J per step and no Newton iteration, so a
 * stiff model costs three right-hand sides and one factorization per step whatever its
 * stiffness. J = d xdot / d x and T = d xdot / d t are exact, from the CasADi derivatives of
 * the residuals through the implicit function theorem (J = ode_x - ode_z alg_z^-1 alg_x).
 * Step control: error per state relative to rtol |x| + 0.01 rtol nominal (rtol from
 * fmi2SetupExperiment, default 1e-6), h_new = h min(5, max(0.1, 0.8 err^(-1/3))).
 */
#include <math.h>
#include <string.h>

#include "acfmu_model.h"
#include "acfmu_internal.h"

#define NX ACFMU_NX
#define NZ ACFMU_NZ

/* Offsets of the work vectors in c->cs */
enum { V_Y, V_YNEW, V_F0, V_F1, V_F2, V_K1, V_K2, V_K3, V_TMP, V_T, V_OT, V_N };

static size_t cs_size(void) {
    return (size_t)V_N * NX + 2u * NX * NX + (size_t)NX * NZ * 2 + 4u * NZ + 4;
}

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
    double *v = c->cs + (size_t)V_N * NX + 2u * NX * NX;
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

int acfmu_cs_step(Comp *c, double t_end) {
    const double d = 1.0 / (2.0 + sqrt(2.0)), e32 = 6.0 + sqrt(2.0);
    double *y = c->cs + V_Y * NX, *yn = c->cs + V_YNEW * NX, *F0 = c->cs + V_F0 * NX;
    double *F1 = c->cs + V_F1 * NX, *F2 = c->cs + V_F2 * NX, *k1 = c->cs + V_K1 * NX;
    double *k2 = c->cs + V_K2 * NX, *k3 = c->cs + V_K3 * NX, *tmp = c->cs + V_TMP * NX;
    double *T = c->cs + V_T * NX;
    double *J = c->cs + (size_t)V_N * NX, *W = J + (size_t)NX * NX;
    double *zv = c->cs + (size_t)V_N * NX + 2u * NX * NX + 2u * NX * NZ + 2u * NZ;
    double *z1 = zv, *z2 = zv + NZ;
    double t = c->t, h, atol_scale = 0.01 * c->rtol;
    int i, j, have_f0 = 0, have_jac = 0, steps = 0;
    if (NX == 0) { c->t = t_end; return acfmu_solve_z(c, t_end, c->x, c->z); }
    memcpy(y, c->x, sizeof(double) * NX);
    h = c->h_next > 0.0 ? c->h_next : 0.01 * (t_end - t);
    while (t < t_end) {
        double err = 0.0, hh;
        int fail = 0, clipped = 0;
        if (++steps > 1000000) {
            acfmu_log(c, fmi2Error, "logStatusError", "too many steps in fmi2DoStep");
            return 1;
        }
        if (t + h >= t_end - 1e-12 * fabs(t_end)) { hh = h; h = t_end - t; clipped = 1; }
        else hh = h;
        if (!have_f0) {
            if (acfmu_rhs(c, t, y, c->z, F0)) {
                acfmu_log(c, fmi2Error, "logStatusError", "%s: no solution of the torn blocks "
                          "at t = %g", ACFMU_MODEL_NAME, t);
                return 1;
            }
            have_f0 = 1;
            c->cs_rhs++;
        }
        if (!have_jac) {   /* J and T at (t, y): kept when the step is retried */
            if (jacobian(c, t, y, c->z, J, T)) fail = 1;
            else have_jac = 1;
        }
        if (!fail) {
            for (j = 0; j < NX; j++)
                for (i = 0; i < NX; i++)
                    W[i + (size_t)j * NX] = (i == j) - h * d * J[i + (size_t)j * NX];
            fail = acfmu_lu(W, NX, c->cs_piv);
        }
        if (!fail) {
            for (i = 0; i < NX; i++) k1[i] = F0[i] + h * d * T[i];
            acfmu_lu_solve(W, NX, c->cs_piv, k1);
            for (i = 0; i < NX; i++) tmp[i] = y[i] + 0.5 * h * k1[i];
            memcpy(z1, c->z, sizeof(double) * NZ);
            fail = acfmu_rhs(c, t + 0.5 * h, tmp, z1, F1);
        }
        if (!fail) {
            for (i = 0; i < NX; i++) k2[i] = F1[i] - k1[i];
            acfmu_lu_solve(W, NX, c->cs_piv, k2);
            for (i = 0; i < NX; i++) { k2[i] += k1[i]; yn[i] = y[i] + h * k2[i]; }
            memcpy(z2, z1, sizeof(double) * NZ);
            fail = acfmu_rhs(c, t + h, yn, z2, F2);
        }
        if (!fail) {
            for (i = 0; i < NX; i++)
                k3[i] = F2[i] - e32 * (k2[i] - F1[i]) - 2.0 * (k1[i] - F0[i]) + h * d * T[i];
            acfmu_lu_solve(W, NX, c->cs_piv, k3);
            for (i = 0; i < NX; i++) {
                double big = fabs(y[i]) > fabs(yn[i]) ? fabs(y[i]) : fabs(yn[i]);
                double sc = c->rtol * big + atol_scale * ACFMU_XNOMINAL[i];
                double e = fabs(h / 6.0 * (k1[i] - 2.0 * k2[i] + k3[i])) / sc;
                if (!(e <= err)) err = e;   /* also catches NaN */
            }
            if (!isfinite(err)) fail = 1;
        }
        c->cs_rhs += 2;
        if (fail || err > 1.0) {
            double f = fail ? 0.25 : 0.8 * pow(err, -1.0 / 3.0);
            h *= f < 0.1 ? 0.1 : f;
            c->cs_rejected++;
            if (h < 1e-14 * (fabs(t) > 1.0 ? fabs(t) : 1.0)) {
                acfmu_log(c, fmi2Error, "logStatusError", "%s: step size too small at t = %g "
                          "(the torn blocks have no solution, or the model is not smooth "
                          "there)", ACFMU_MODEL_NAME, t);
                return 1;
            }
            continue;
        }
        /* accepted: F2 is the next F0 (the method is first same as last) */
        c->cs_steps++;
        have_jac = 0;
        t = clipped ? t_end : t + h;
        memcpy(y, yn, sizeof(double) * NX);
        memcpy(F0, F2, sizeof(double) * NX);
        memcpy(c->z, z2, sizeof(double) * NZ);
        {
            double f = err > 0.0 ? 0.8 * pow(err, -1.0 / 3.0) : 5.0;
            if (f > 5.0) f = 5.0;
            if (f < 0.1) f = 0.1;
            h = (clipped && hh > h ? hh : h * f);
        }
    }
    memcpy(c->x, y, sizeof(double) * NX);
    c->t = t_end;
    c->h_next = h;
    return 0;
}
