/* The project's own test FMUs: one Model Exchange implementation of FMI 2.0 or 3.0
   (FMI_VERSION) around a plant header (MODEL_HEADER: its storage, start values and
   equations). The C types are declared here from the published standards. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include MODEL_HEADER

#if defined(_WIN32)
#define EXPORT __declspec(dllexport)
#else
#define EXPORT __attribute__((visibility("default")))
#endif

typedef struct {
  double v[NV];
  double time;
  void (*log2)(void*, const char*, int, const char*, const char*, ...);
  void (*log3)(void*, int, const char*, const char*);
  void* env;
} Instance;

static Instance* make(void) {
  Instance* s = (Instance*)calloc(1, sizeof(Instance));
  if (s) memcpy(s->v, kStart, sizeof kStart);
  return s;
}

#if FMI_VERSION == 2
typedef void* fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Boolean;
typedef struct {
  void (*logger)(void*, const char*, int, const char*, const char*, ...);
  void* (*allocateMemory)(size_t, size_t);
  void (*freeMemory)(void*);
  void (*stepFinished)(void*, int);
  void* componentEnvironment;
} fmi2CallbackFunctions;
typedef struct {
  fmi2Boolean newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
      valuesOfContinuousStatesChanged, nextEventTimeDefined;
  double nextEventTime;
} fmi2EventInfo;
enum { OK = 0, ERR = 3 };

static int bad_vr(Instance* s, fmi2ValueReference vr) {
  if (s->log2) s->log2(s->env, "test", ERR, "logStatusError", "no variable with value reference %u", vr);
  return ERR;
}

EXPORT const char* fmi2GetVersion(void) { return "2.0"; }
EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
EXPORT fmi2Component fmi2Instantiate(const char* name, int type, const char* guid, const char* res,
                                     const fmi2CallbackFunctions* cb, fmi2Boolean visible, fmi2Boolean logging) {
  (void)name, (void)guid, (void)res, (void)visible, (void)logging;
  if (type != 0) return NULL;
  Instance* s = make();
  if (s && cb) s->log2 = cb->logger, s->env = cb->componentEnvironment;
  return s;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT int fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, double b, double t0, fmi2Boolean d, double e) {
  (void)a, (void)b, (void)d, (void)e;
  ((Instance*)c)->time = t0;
  return OK;
}
EXPORT int fmi2EnterInitializationMode(fmi2Component c) { return (void)c, OK; }
EXPORT int fmi2ExitInitializationMode(fmi2Component c) {
  model_eval(((Instance*)c)->time, ((Instance*)c)->v);
  return OK;
}
EXPORT int fmi2Terminate(fmi2Component c) { return (void)c, OK; }
EXPORT int fmi2Reset(fmi2Component c) {
  memcpy(((Instance*)c)->v, kStart, sizeof kStart);
  return OK;
}
EXPORT int fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, double value[]) {
  Instance* s = (Instance*)c;
  model_eval(s->time, s->v);
  for (size_t i = 0; i < n; ++i) {
    if (vr[i] >= NV) return bad_vr(s, vr[i]);
    value[i] = s->v[vr[i]];
  }
  return OK;
}
EXPORT int fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const double value[]) {
  Instance* s = (Instance*)c;
  for (size_t i = 0; i < n; ++i) {
    if (vr[i] >= NV) return bad_vr(s, vr[i]);
    s->v[vr[i]] = value[i];
  }
  return OK;
}
EXPORT int fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* e) {
  (void)c;
  memset(e, 0, sizeof *e);
  return OK;
}
EXPORT int fmi2EnterEventMode(fmi2Component c) { return (void)c, OK; }
EXPORT int fmi2EnterContinuousTimeMode(fmi2Component c) { return (void)c, OK; }
EXPORT int fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean a, fmi2Boolean* enter, fmi2Boolean* term) {
  (void)c, (void)a;
  *enter = 0;
  *term = 0;
  return OK;
}
EXPORT int fmi2SetTime(fmi2Component c, double t) {
  ((Instance*)c)->time = t;
  return OK;
}
EXPORT int fmi2SetContinuousStates(fmi2Component c, const double x[], size_t n) {
  if (n != NX) return ERR;
  memcpy(((Instance*)c)->v + STATE0, x, NX * sizeof(double));
  return OK;
}
EXPORT int fmi2GetDerivatives(fmi2Component c, double dx[], size_t n) {
  Instance* s = (Instance*)c;
  if (n != NX) return ERR;
  model_eval(s->time, s->v);
  memcpy(dx, s->v + DER0, NX * sizeof(double));
  return OK;
}
EXPORT int fmi2GetContinuousStates(fmi2Component c, double x[], size_t n) {
  if (n != NX) return ERR;
  memcpy(x, ((Instance*)c)->v + STATE0, NX * sizeof(double));
  return OK;
}
EXPORT int fmi2GetEventIndicators(fmi2Component c, double z[], size_t n) { return (void)c, (void)z, n == 0 ? OK : ERR; }
EXPORT int fmi2GetNominalsOfContinuousStates(fmi2Component c, double x[], size_t n) {
  (void)c;
  for (size_t i = 0; i < n; ++i) x[i] = 1.0;
  return OK;
}
#else
typedef void* fmi3Instance;
typedef uint32_t fmi3ValueReference;
enum { OK = 0, ERR = 3 };

static int find3(Instance* s, fmi3ValueReference vr, unsigned* off, unsigned* count) {
  for (int i = 0; i < NVARS3; ++i)
    if (kVars3[i][0] == vr) {
      *off = kVars3[i][1];
      *count = kVars3[i][2];
      return 1;
    }
  if (s->log3) {
    char msg[64];
    snprintf(msg, sizeof msg, "no variable with value reference %u", (unsigned)vr);
    s->log3(s->env, ERR, "logStatusError", msg);
  }
  return 0;
}

EXPORT const char* fmi3GetVersion(void) { return "3.0"; }
EXPORT fmi3Instance fmi3InstantiateModelExchange(const char* name, const char* token, const char* res, _Bool visible,
                                                 _Bool logging, void* env,
                                                 void (*logger)(void*, int, const char*, const char*)) {
  (void)name, (void)token, (void)res, (void)visible, (void)logging;
  Instance* s = make();
  if (s) s->log3 = logger, s->env = env;
  return s;
}
EXPORT void fmi3FreeInstance(fmi3Instance c) { free(c); }
EXPORT int fmi3EnterInitializationMode(fmi3Instance c, _Bool a, double b, double t0, _Bool d, double e) {
  (void)a, (void)b, (void)d, (void)e;
  ((Instance*)c)->time = t0;
  return OK;
}
EXPORT int fmi3ExitInitializationMode(fmi3Instance c) {
  model_eval(((Instance*)c)->time, ((Instance*)c)->v);
  return OK;
}
EXPORT int fmi3Terminate(fmi3Instance c) { return (void)c, OK; }
EXPORT int fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, double values[], size_t nv) {
  Instance* s = (Instance*)c;
  size_t at = 0;
  model_eval(s->time, s->v);
  for (size_t i = 0; i < n; ++i) {
    unsigned off, count;
    if (vr[i] == 0) {
      if (at + 1 > nv) return ERR;
      values[at++] = s->time;
      continue;
    }
    if (!find3(s, vr[i], &off, &count) || at + count > nv) return ERR;
    memcpy(values + at, s->v + off, count * sizeof(double));
    at += count;
  }
  return at == nv ? OK : ERR;
}
EXPORT int fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const double values[], size_t nv) {
  Instance* s = (Instance*)c;
  size_t at = 0;
  for (size_t i = 0; i < n; ++i) {
    unsigned off, count;
    if (!find3(s, vr[i], &off, &count) || at + count > nv) return ERR;
    memcpy(s->v + off, values + at, count * sizeof(double));
    at += count;
  }
  return at == nv ? OK : ERR;
}
EXPORT int fmi3UpdateDiscreteStates(fmi3Instance c, _Bool* update, _Bool* term, _Bool* nominals, _Bool* values,
                                    _Bool* next_defined, double* next) {
  (void)c;
  *update = *term = *nominals = *values = *next_defined = 0;
  *next = 0;
  return OK;
}
EXPORT int fmi3EnterEventMode(fmi3Instance c) { return (void)c, OK; }
EXPORT int fmi3EnterContinuousTimeMode(fmi3Instance c) { return (void)c, OK; }
EXPORT int fmi3CompletedIntegratorStep(fmi3Instance c, _Bool a, _Bool* enter, _Bool* term) {
  (void)c, (void)a;
  *enter = *term = 0;
  return OK;
}
EXPORT int fmi3SetTime(fmi3Instance c, double t) {
  ((Instance*)c)->time = t;
  return OK;
}
EXPORT int fmi3SetContinuousStates(fmi3Instance c, const double x[], size_t n) {
  if (n != NX) return ERR;
  memcpy(((Instance*)c)->v + STATE0, x, NX * sizeof(double));
  return OK;
}
EXPORT int fmi3GetContinuousStateDerivatives(fmi3Instance c, double dx[], size_t n) {
  Instance* s = (Instance*)c;
  if (n != NX) return ERR;
  model_eval(s->time, s->v);
  memcpy(dx, s->v + DER0, NX * sizeof(double));
  return OK;
}
EXPORT int fmi3GetContinuousStates(fmi3Instance c, double x[], size_t n) {
  if (n != NX) return ERR;
  memcpy(x, ((Instance*)c)->v + STATE0, NX * sizeof(double));
  return OK;
}
EXPORT int fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t* n) {
  (void)c;
  *n = NX;
  return OK;
}
EXPORT int fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t* n) {
  (void)c;
  *n = 0;
  return OK;
}
EXPORT int fmi3GetEventIndicators(fmi3Instance c, double z[], size_t n) { return (void)c, (void)z, n == 0 ? OK : ERR; }
EXPORT int fmi3GetNominalsOfContinuousStates(fmi3Instance c, double x[], size_t n) {
  (void)c;
  for (size_t i = 0; i < n; ++i) x[i] = 1.0;
  return OK;
}
#endif
