/* FMI 3.0 Model Exchange layer of an FMU exported by acausal (acausal.fmi.export_fmu with
 * fmi_version="3.0").
 *
 * One core, two API layers: the model, its initialization, the torn blocks, the event
 * iteration, the directional derivatives and the FMU state live in the core that the FMI 2.0
 * wrapper is written on (fmu.c, acfmu_events.c, acfmu_state.c, acfmu_cs.c). This file only
 * maps the fmi3 functions onto the core's entry points, which are the fmi2 functions of
 * fmu.c (in an FMI 3.0 FMU a linker script keeps them internal on Linux):
 *
 *   - the fmi3 logger (no varargs, an instance environment, no memory callbacks) is adapted
 *     to the core's fmi2 callbacks (calloc/free, a printf-style logger that formats the
 *     message and names the fmi3 function, fmi2GetReal -> fmi3GetFloat64, ...);
 *   - value references are those of FMI 2.0 (parameters and inputs, then every computed
 *     variable), followed by the independent variable `time` (ACFMU3_TIME_VR) and, for a
 *     hybrid model, one Float64 variable per event indicator (FMI 3.0 names the event
 *     indicators in ModelStructure by value reference);
 *   - only Float64 variables exist; the other types answer as "no variables of this type";
 *     Co-Simulation, Scheduled Execution, clocks, configuration mode, adjoint derivatives
 *     and per-element dependencies are not provided (an error with a message).
 */
#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "acfmu_model.h"
#include "acfmu_internal.h"

#define ACFMU3_TIME_VR (ACFMU_NP + ACFMU_NOUT)
#define ACFMU3_EI_VR (ACFMU3_TIME_VR + 1)
#define ACFMU3_N_VR (ACFMU3_EI_VR + ACFMU_NZERO)

/* The core's callbacks (first member: the core keeps a pointer to it) and the fmi3 ones. */
typedef struct {
    fmi2CallbackFunctions cb;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    double *indicators;
} Env3;

static Env3 *env_of(fmi3Instance instance) {
    return (Env3 *)((Comp *)instance)->cb;
}

/* The core's messages name fmi2 functions; the importer called their fmi3 counterparts. */
static const char *const RENAMED[][2] = {
    {"fmi2GetReal", "fmi3GetFloat64"}, {"fmi2SetReal", "fmi3SetFloat64"},
    {"fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"},
    {"fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"},
    {"fmi2GetFMUstate", "fmi3GetFMUState"}, {"fmi2SetFMUstate", "fmi3SetFMUState"},
    {"fmi2SerializeFMUstate", "fmi3SerializeFMUState"},
    {"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"},
    {"fmi2Terminate", "fmi3Terminate"}};

static void rename_fmi2(const char *in, char *out, size_t size) {
    size_t used = 0, k;
    while (*in && used + 1 < size) {
        if (strncmp(in, "fmi2", 4) == 0) {
            const char *to = "fmi3";
            size_t skip = 4;
            for (k = 0; k < sizeof RENAMED / sizeof RENAMED[0]; k++) {
                size_t n = strlen(RENAMED[k][0]);
                if (strncmp(in, RENAMED[k][0], n) == 0 && !isalnum((unsigned char)in[n])) {
                    to = RENAMED[k][1];
                    skip = n;
                    break;
                }
            }
            while (*to && used + 1 < size) out[used++] = *to++;
            in += skip;
        } else out[used++] = *in++;
    }
    out[used] = '\0';
}

static void log_to_fmi3(fmi2ComponentEnvironment environment, fmi2String instanceName,
                        fmi2Status status, fmi2String category, fmi2String message, ...) {
    Env3 *e = (Env3 *)environment;
    char text[1024], renamed[1200];
    va_list ap;
    (void)instanceName;
    if (e == NULL || e->log == NULL) return;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    rename_fmi2(text, renamed, sizeof renamed);
    e->log(e->env, (fmi3Status)status, category, renamed);
}

static fmi3Status error3(fmi3Instance instance, const char *fmt, ...) {
    Env3 *e = instance ? env_of(instance) : NULL;
    char text[1024];
    va_list ap;
    if (e == NULL || e->log == NULL) return fmi3Error;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    e->log(e->env, fmi3Error, "logStatusError", text);
    return fmi3Error;
}

static fmi3Status worst(fmi3Status a, fmi2Status b) {
    return (int)b > (int)a ? (fmi3Status)b : a;
}

/* ------------------------------------------------------------------ instance */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[]) {
    return (fmi3Status)fmi2SetDebugLogging(instance, loggingOn, nCategories, categories);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    Env3 *e = (Env3 *)calloc(1, sizeof(Env3));
    fmi2Component c;
    if (e == NULL) return NULL;
    e->cb.logger = log_to_fmi3;
    e->cb.allocateMemory = calloc;
    e->cb.freeMemory = free;
    e->cb.componentEnvironment = e;
    e->env = instanceEnvironment;
    e->log = logMessage;
    e->indicators = (double *)calloc(ACFMU_NZERO > 0 ? ACFMU_NZERO : 1, sizeof(double));
    c = e->indicators ? fmi2Instantiate(instanceName, fmi2ModelExchange, instantiationToken,
                                        resourcePath, &e->cb, visible, loggingOn) : NULL;
    if (c == NULL) {
        free(e->indicators);
        free(e);
    }
    return c;
}

static fmi3Instance not_exported(fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                 const char *kind) {
    if (log != NULL) {
        char text[256];
        snprintf(text, sizeof text, "%s was exported for FMI 3.0 Model Exchange only; "
                 "%s is not supported by acausal's FMI 3.0 export yet", ACFMU_MODEL_NAME,
                 kind);
        log(env, fmi3Error, "logStatusError", text);
    }
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)eventModeUsed; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    return not_exported(instanceEnvironment, logMessage, "Co-Simulation");
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    return not_exported(instanceEnvironment, logMessage, "Scheduled Execution");
}

void fmi3FreeInstance(fmi3Instance instance) {
    Env3 *e;
    if (instance == NULL) return;
    e = env_of(instance);
    fmi2FreeInstance(instance);
    free(e->indicators);
    free(e);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    fmi2Status s = fmi2SetupExperiment(instance, toleranceDefined, tolerance, startTime,
                                       stopTimeDefined, stopTime);
    if (s != fmi2OK) return (fmi3Status)s;
    return (fmi3Status)fmi2EnterInitializationMode(instance);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    return (fmi3Status)fmi2ExitInitializationMode(instance);
}
fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return (fmi3Status)fmi2EnterEventMode(instance);
}
fmi3Status fmi3Terminate(fmi3Instance instance) {
    return (fmi3Status)fmi2Terminate(instance);
}
fmi3Status fmi3Reset(fmi3Instance instance) { return (fmi3Status)fmi2Reset(instance); }

/* ------------------------------------------------------------------ Float64 */
static int scalars(fmi3Instance instance, const char *what, size_t nvr, size_t nValues) {
    if (nvr == nValues) return 1;
    error3(instance, "%s: %u values for %u value references (the variables of %s are "
           "scalars)", what, (unsigned)nValues, (unsigned)nvr, ACFMU_MODEL_NAME);
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    Comp *c = (Comp *)instance;
    fmi3Status s = fmi3OK;
    size_t i;
    int have_indicators = 0;
    if (!scalars(instance, "fmi3GetFloat64", nValueReferences, nValues)) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        if (valueReferences[i] >= (fmi3ValueReference)ACFMU3_N_VR)
            return error3(instance, "fmi3GetFloat64: %s has no variable with value reference "
                          "%u", ACFMU_MODEL_NAME, (unsigned)valueReferences[i]);
    for (i = 0; i < nValueReferences && s < fmi3Error; i++) {
        fmi3ValueReference k = valueReferences[i];
        if (k == ACFMU3_TIME_VR) values[i] = c->t;
        else if (k >= ACFMU3_EI_VR) {
            Env3 *e = env_of(instance);
            if (!have_indicators) {
                s = worst(s, fmi2GetEventIndicators(instance, e->indicators, ACFMU_NZERO));
                have_indicators = 1;
            }
            values[i] = e->indicators[k - ACFMU3_EI_VR];
        } else s = worst(s, fmi2GetReal(instance, &valueReferences[i], 1, &values[i]));
    }
    return s;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[],
                          size_t nValues) {
    size_t i;
    if (!scalars(instance, "fmi3SetFloat64", nValueReferences, nValues)) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {
        fmi3ValueReference k = valueReferences[i];
        if (k >= (fmi3ValueReference)ACFMU3_TIME_VR && k < (fmi3ValueReference)ACFMU3_N_VR)
            return error3(instance, "fmi3SetFloat64: %s of %s (value reference %u) cannot be "
                          "set", k == ACFMU3_TIME_VR ? "the independent variable time"
                                                     : "an event indicator",
                          ACFMU_MODEL_NAME, (unsigned)k);
    }
    return (fmi3Status)fmi2SetReal(instance, valueReferences, nValueReferences, values);
}

/* ------------------------------------------------------------------ other types: none */
static fmi3Status no_variables(fmi3Instance instance, size_t nvr, const char *what) {
    if (nvr == 0) return fmi3OK;
    return error3(instance, "%s: %s has no variables of this type", what, ACFMU_MODEL_NAME);
}

#define ACFMU3_NO_TYPE(T)                                                                   \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,  \
                          fmi3##T values[], size_t nValues) {                               \
        (void)vr; (void)values; (void)nValues;                                              \
        return no_variables(instance, nvr, "fmi3Get" #T);                                   \
    }                                                                                       \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,  \
                          const fmi3##T values[], size_t nValues) {                         \
        (void)vr; (void)values; (void)nValues;                                              \
        return no_variables(instance, nvr, "fmi3Set" #T);                                   \
    }
ACFMU3_NO_TYPE(Float32)
ACFMU3_NO_TYPE(Int8)
ACFMU3_NO_TYPE(UInt8)
ACFMU3_NO_TYPE(Int16)
ACFMU3_NO_TYPE(UInt16)
ACFMU3_NO_TYPE(Int32)
ACFMU3_NO_TYPE(UInt32)
ACFMU3_NO_TYPE(Int64)
ACFMU3_NO_TYPE(UInt64)
ACFMU3_NO_TYPE(Boolean)
ACFMU3_NO_TYPE(String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return no_variables(instance, nvr, "fmi3GetBinary");
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[],
                         size_t nValues) {
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return no_variables(instance, nvr, "fmi3SetBinary");
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
    (void)vr; (void)values;
    return no_variables(instance, nvr, "fmi3GetClock");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    (void)vr; (void)values;
    return no_variables(instance, nvr, "fmi3SetClock");
}

/* ------------------------------------------------------------------ not provided */
static fmi3Status not_provided(fmi3Instance instance, const char *what) {
    return error3(instance, "%s is not provided by %s (an FMI 3.0 Model Exchange FMU "
                  "exported by acausal)", what, ACFMU_MODEL_NAME);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    return not_provided(instance, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return not_provided(instance, "fmi3GetVariableDependencies");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return not_provided(instance, "fmi3GetAdjointDerivative");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return not_provided(instance, "fmi3EnterConfigurationMode (no structural parameters)");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return not_provided(instance, "fmi3ExitConfigurationMode (no structural parameters)");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)intervals; (void)qualifiers;
    return no_variables(instance, nvr, "fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)counters; (void)resolutions; (void)qualifiers;
    return no_variables(instance, nvr, "fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, fmi3Float64 shifts[]) {
    (void)vr; (void)shifts;
    return no_variables(instance, nvr, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)counters; (void)resolutions;
    return no_variables(instance, nvr, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[]) {
    (void)vr; (void)intervals;
    return no_variables(instance, nvr, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)vr; (void)counters; (void)resolutions;
    return no_variables(instance, nvr, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, const fmi3Float64 shifts[]) {
    (void)vr; (void)shifts;
    return no_variables(instance, nvr, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)vr; (void)counters; (void)resolutions;
    return no_variables(instance, nvr, "fmi3SetShiftFraction");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return not_provided(instance, "fmi3EvaluateDiscreteStates");
}
fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return not_provided(instance, "fmi3EnterStepMode (Co-Simulation)");
}
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return not_provided(instance, "fmi3GetOutputDerivatives (Co-Simulation)");
}
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)currentCommunicationPoint; (void)communicationStepSize;
    (void)noSetFMUStatePriorToCurrentPoint; (void)eventHandlingNeeded;
    (void)terminateSimulation; (void)earlyReturn; (void)lastSuccessfulTime;
    return not_provided(instance, "fmi3DoStep (Co-Simulation)");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return not_provided(instance, "fmi3ActivateModelPartition (Scheduled Execution)");
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    return (fmi3Status)fmi2GetFMUstate(instance, (fmi2FMUstate *)FMUState);
}
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    return (fmi3Status)fmi2SetFMUstate(instance, (fmi2FMUstate)FMUState);
}
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    return (fmi3Status)fmi2FreeFMUstate(instance, (fmi2FMUstate *)FMUState);
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    return (fmi3Status)fmi2SerializedFMUstateSize(instance, (fmi2FMUstate)FMUState, size);
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    return (fmi3Status)fmi2SerializeFMUstate(instance, (fmi2FMUstate)FMUState,
                                             (fmi2Byte *)serializedState, size);
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    return (fmi3Status)fmi2DeSerializeFMUstate(instance, (const fmi2Byte *)serializedState,
                                               size, (fmi2FMUstate *)FMUState);
}

/* ------------------------------------------------------------------ derivatives */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    if (nSeed != nKnowns || nSensitivity != nUnknowns)
        return error3(instance, "fmi3GetDirectionalDerivative: %u seeds for %u knowns and %u "
                      "sensitivities for %u unknowns (the variables of %s are scalars)",
                      (unsigned)nSeed, (unsigned)nKnowns, (unsigned)nSensitivity,
                      (unsigned)nUnknowns, ACFMU_MODEL_NAME);
    return (fmi3Status)fmi2GetDirectionalDerivative(instance, unknowns, nUnknowns, knowns,
                                                    nKnowns, seed, sensitivity);
}

/* ------------------------------------------------------------------ Model Exchange */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance,
                                    fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    fmi2EventInfo info;
    fmi2Status s;
    memset(&info, 0, sizeof info);
    s = fmi2NewDiscreteStates(instance, &info);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = info.newDiscreteStatesNeeded;
    if (terminateSimulation) *terminateSimulation = info.terminateSimulation;
    if (nominalsOfContinuousStatesChanged)
        *nominalsOfContinuousStatesChanged = info.nominalsOfContinuousStatesChanged;
    if (valuesOfContinuousStatesChanged)
        *valuesOfContinuousStatesChanged = info.valuesOfContinuousStatesChanged;
    if (nextEventTimeDefined) *nextEventTimeDefined = info.nextEventTimeDefined;
    if (nextEventTime) *nextEventTime = info.nextEventTime;
    return (fmi3Status)s;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return (fmi3Status)fmi2EnterContinuousTimeMode(instance);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    fmi2Boolean enter = fmi2False, stop = fmi2False;
    fmi2Status s = fmi2CompletedIntegratorStep(instance, noSetFMUStatePriorToCurrentPoint,
                                               &enter, &stop);
    if (enterEventMode) *enterEventMode = enter != fmi2False;
    if (terminateSimulation) *terminateSimulation = stop != fmi2False;
    return (fmi3Status)s;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    return (fmi3Status)fmi2SetTime(instance, time);
}
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    return (fmi3Status)fmi2SetContinuousStates(instance, continuousStates, nContinuousStates);
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    return (fmi3Status)fmi2GetDerivatives(instance, derivatives, nContinuousStates);
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    return (fmi3Status)fmi2GetEventIndicators(instance, eventIndicators, nEventIndicators);
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    return (fmi3Status)fmi2GetContinuousStates(instance, continuousStates, nContinuousStates);
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    return (fmi3Status)fmi2GetNominalsOfContinuousStates(instance, nominals,
                                                         nContinuousStates);
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)instance;
    *nEventIndicators = ACFMU_NZERO;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)instance;
    *nContinuousStates = ACFMU_NX;
    return fmi3OK;
}
