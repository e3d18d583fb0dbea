/* FMU state of an FMU exported by acausal (canGetAndSetFMUstate, canSerializeFMUstate):
 * a snapshot of everything an instance integrates or iterates on, as one array of doubles
 *
 *   [size, t, h_next, next_time, rtol, mode, init_done, terminated, x, xstart, z, p, vfix]
 *
 * (p holds the parameters, the inputs and the discrete entries of a hybrid model). The
 * serialized form is the same array as bytes; its first entry (the number of doubles)
 * guards against a state of another model. The counters of the Co-Simulation solver are
 * not part of it.
 */
#include <string.h>

#include "acfmu_model.h"
#include "acfmu_internal.h"

enum { S_SIZE, S_T, S_H, S_NEXT, S_RTOL, S_MODE, S_INIT, S_TERM, S_HEAD };

static size_t state_len(void) {
    return (size_t)S_HEAD + 2u * ACFMU_NX + ACFMU_NZ + ACFMU_NP + ACFMU_NFIX;
}

static void save(const Comp *c, double *s) {
    double *v = s + S_HEAD;
    s[S_SIZE] = (double)state_len();
    s[S_T] = c->t; s[S_H] = c->h_next; s[S_NEXT] = c->next_time; s[S_RTOL] = c->rtol;
    s[S_MODE] = c->mode; s[S_INIT] = c->init_done; s[S_TERM] = c->terminated;
    memcpy(v, c->x, sizeof(double) * ACFMU_NX); v += ACFMU_NX;
    memcpy(v, c->xstart, sizeof(double) * ACFMU_NX); v += ACFMU_NX;
    memcpy(v, c->z, sizeof(double) * ACFMU_NZ); v += ACFMU_NZ;
    memcpy(v, c->p, sizeof(double) * ACFMU_NP); v += ACFMU_NP;
    memcpy(v, c->vfix, sizeof(double) * ACFMU_NFIX);
}

static int valid_state(Comp *c, const double *s, const char *what) {
    if (s == NULL || s[S_SIZE] != (double)state_len()) {
        acfmu_log(c, fmi2Error, "logStatusError", "%s: not an FMU state of %s", what,
                  ACFMU_MODEL_NAME);
        return 0;
    }
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Comp *c = (Comp *)comp;
    double *s = (double *)*state;
    if (s == NULL) {
        s = (double *)c->cb->allocateMemory(state_len(), sizeof(double));
        if (s == NULL) {
            acfmu_log(c, fmi2Error, "logStatusError", "fmi2GetFMUstate: out of memory");
            return fmi2Error;
        }
    } else if (!valid_state(c, s, "fmi2GetFMUstate")) return fmi2Error;
    save(c, s);
    *state = (fmi2FMUstate)s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    Comp *c = (Comp *)comp;
    const double *s = (const double *)state, *v = s + S_HEAD;
    if (!valid_state(c, s, "fmi2SetFMUstate")) return fmi2Error;
    c->t = s[S_T]; c->h_next = s[S_H]; c->next_time = s[S_NEXT]; c->rtol = s[S_RTOL];
    c->mode = (int)s[S_MODE]; c->init_done = (int)s[S_INIT]; c->terminated = (int)s[S_TERM];
    memcpy(c->x, v, sizeof(double) * ACFMU_NX); v += ACFMU_NX;
    memcpy(c->xstart, v, sizeof(double) * ACFMU_NX); v += ACFMU_NX;
    memcpy(c->z, v, sizeof(double) * ACFMU_NZ); v += ACFMU_NZ;
    memcpy(c->p, v, sizeof(double) * ACFMU_NP); v += ACFMU_NP;
    memcpy(c->vfix, v, sizeof(double) * ACFMU_NFIX);
    c->valid = 0;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    Comp *c = (Comp *)comp;
    if (state != NULL && *state != NULL) {
        c->cb->freeMemory(*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    (void)comp; (void)state;
    *size = state_len() * sizeof(double);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    Comp *c = (Comp *)comp;
    if (!valid_state(c, (const double *)state, "fmi2SerializeFMUstate")) return fmi2Error;
    if (size < state_len() * sizeof(double)) {
        acfmu_log(c, fmi2Error, "logStatusError", "fmi2SerializeFMUstate: %u bytes given, "
                  "%u needed", (unsigned)size, (unsigned)(state_len() * sizeof(double)));
        return fmi2Error;
    }
    memcpy(bytes, state, state_len() * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    Comp *c = (Comp *)comp;
    double head;
    if (size != state_len() * sizeof(double)) {
        acfmu_log(c, fmi2Error, "logStatusError", "fmi2DeSerializeFMUstate: %u bytes are not "
                  "an FMU state of %s", (unsigned)size, ACFMU_MODEL_NAME);
        return fmi2Error;
    }
    memcpy(&head, bytes, sizeof head);
    if (!valid_state(c, &head, "fmi2DeSerializeFMUstate")) return fmi2Error;
    if (*state == NULL) {
        *state = c->cb->allocateMemory(state_len(), sizeof(double));
        if (*state == NULL) return fmi2Error;
    }
    memcpy(*state, bytes, size);
    return fmi2OK;
}
