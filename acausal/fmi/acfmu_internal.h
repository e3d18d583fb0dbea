/* Internal declarations shared by the FMI wrapper (fmu.c) and its Co-Simulation solver
 * (acfmu_cs.c) of an FMU exported by acausal. */
#ifndef ACFMU_INTERNAL_H
#define ACFMU_INTERNAL_H

#include "fmi2Functions.h"
#include "acfmu_functions.h"

enum { MODE_INSTANTIATED, MODE_INIT, MODE_EVENT, MODE_CONTINUOUS, MODE_STEP,
       MODE_TERMINATED };

typedef int (*casadi_fn)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *,
                         int);

typedef struct {
    const fmi2CallbackFunctions *cb;
    const char *name;
    fmi2Type type;
    int logging_on, mode, valid, init_done;
    double t;
    double *x, *xdot, *xstart, *z, *p, *out, *vfix;
    /* CasADi work */
    int sz_arg, sz_res, sz_iw, sz_w;
    const double **arg;
    double **res;
    casadi_int *iw;
    double *w;
    /* Newton of the torn blocks and of the initialization */
    double *zres, *zjac, *iw_w, *ires, *ijac;
    int *zpiv, *ipiv;
    double *dd;   /* seeds and results of the directional derivatives */
    /* Co-Simulation */
    double rtol, h_next;
    long cs_steps, cs_rejected, cs_rhs, cs_events;   /* counters, logged by fmi2Terminate */
    /* Events (hybrid models): the next time event (INFINITY: none), the flags of one
     * event-iteration step, the new discrete entries and states, terminate() fired */
    double next_time;
    double *flags, *ev_d, *ev_x, *ev_term, *ev_inst, *ev_zero;
    int terminated;
    double *cs;   /* work vectors of the internal solver */
    int *cs_piv;
} Comp;

void acfmu_log(Comp *c, fmi2Status status, const char *category, const char *fmt, ...);
int acfmu_call(Comp *c, casadi_fn f, const double **in, int n_in, double **out, int n_out);
int acfmu_lu(double *A, int n, int *piv);
void acfmu_lu_solve(const double *A, int n, const int *piv, double *b);
int acfmu_solve_z(Comp *c, double t, const double *x, double *z);
int acfmu_rhs(Comp *c, double t, const double *x, double *zout, double *xdot);
int acfmu_zero(Comp *c, double t, const double *x, const double *z, double *g);
int acfmu_event(Comp *c, int time_event, int *x_changed, int *stop);
int acfmu_start_event(Comp *c, int *stop);
int acfmu_terminal_event(Comp *c);
int acfmu_cs_alloc(Comp *c);
void acfmu_cs_free(Comp *c);
int acfmu_cs_step(Comp *c, double t_end);

#endif
