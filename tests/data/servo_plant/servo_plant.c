/* A test plant for scanpost cosim: six joint servos, each a second-order system
 *     y'' = omega^2 (u - y) - 2 zeta omega y'
 * (critically damped for zeta = 1). Inputs u1..u6 (rad), outputs y1..y6 (rad), parameters
 * omega (rad/s) and zeta. At the exit of the initialization mode y = u and y' = 0. Each doStep
 * holds u constant and integrates with RK4 substeps of at most 0.05 / omega. */

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{5e7a3b1c-2d4f-4e6a-9b8c-0d1e2f3a4b5c}"
#define N 6
enum { VR_U = 1, VR_Y = 11, VR_OMEGA = 21, VR_ZETA = 22 };
#define OMEGA_START 50.0
#define ZETA_START 1.0

typedef struct {
    fmi2CallbackFunctions cb;
    char name[64];
    int initializing, ready;
    double omega, zeta, u[N], y[N], v[N];
} Servo;

static fmi2Status fail(Servo *s, const char *message) {
    if (s->cb.logger) s->cb.logger(s->cb.componentEnvironment, s->name, fmi2Error, "logStatusError", "%s", message);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String k[]) {
    (void)c; (void)on; (void)n; (void)k; return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    Servo *s;
    (void)resources; (void)visible; (void)logging;
    if (cb == NULL || type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) return NULL;
    s = (Servo *)calloc(1, sizeof(Servo));
    if (s == NULL) return NULL;
    s->cb = *cb;
    strncpy(s->name, name ? name : "servo", sizeof s->name - 1);
    s->omega = OMEGA_START;
    s->zeta = ZETA_START;
    return s;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real t0, fmi2Boolean d, fmi2Real e) {
    (void)c; (void)a; (void)b; (void)t0; (void)d; (void)e; return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { ((Servo *)c)->initializing = 1; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Servo *s = (Servo *)c;
    int j;
    if (!(s->omega > 0.0) || !(s->zeta >= 0.0)) return fail(s, "omega must be > 0 and zeta >= 0");
    for (j = 0; j < N; j++) { s->y[j] = s->u[j]; s->v[j] = 0.0; }
    s->initializing = 0;
    s->ready = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) {
    Servo *s = (Servo *)c;
    fmi2CallbackFunctions cb = s->cb;
    char name[64];
    memcpy(name, s->name, sizeof name);
    memset(s, 0, sizeof *s);
    s->cb = cb;
    memcpy(s->name, name, sizeof name);
    s->omega = OMEGA_START;
    s->zeta = ZETA_START;
    return fmi2OK;
}

static double *real_at(Servo *s, fmi2ValueReference vr) {
    if (vr >= VR_U && vr < VR_U + N) return &s->u[vr - VR_U];
    if (vr >= VR_Y && vr < VR_Y + N) return s->initializing ? &s->u[vr - VR_Y] : &s->y[vr - VR_Y];
    if (vr == VR_OMEGA) return &s->omega;
    if (vr == VR_ZETA) return &s->zeta;
    return NULL;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    size_t k;
    for (k = 0; k < nvr; k++) {
        double *p = real_at((Servo *)c, vr[k]);
        if (p == NULL) return fail((Servo *)c, "fmi2GetReal: unknown value reference");
        value[k] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Servo *s = (Servo *)c;
    size_t k;
    for (k = 0; k < nvr; k++) {
        int parameter = vr[k] == VR_OMEGA || vr[k] == VR_ZETA;
        if ((vr[k] >= VR_Y && vr[k] < VR_Y + N) || real_at(s, vr[k]) == NULL)
            return fail(s, "fmi2SetReal: not an input or parameter");
        if (parameter && s->ready) return fail(s, "fmi2SetReal: omega and zeta are fixed after initialization");
        *real_at(s, vr[k]) = value[k];
    }
    return fmi2OK;
}

static fmi2Status none(fmi2Component c, size_t nvr) {
    return nvr == 0 ? fmi2OK : fail((Servo *)c, "this FMU has only Real variables");
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2Integer v[]) { (void)r; (void)v; return none(c, n); }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2Boolean v[]) { (void)r; (void)v; return none(c, n); }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2String v[]) { (void)r; (void)v; return none(c, n); }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2Integer v[]) { (void)r; (void)v; return none(c, n); }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2Boolean v[]) { (void)r; (void)v; return none(c, n); }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2String v[]) { (void)r; (void)v; return none(c, n); }

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return fail((Servo *)c, "no FMU state"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return fail((Servo *)c, "no FMU state"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return fail((Servo *)c, "no FMU state"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)s; (void)n; return fail((Servo *)c, "no FMU state"); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { (void)s; (void)b; (void)n; return fail((Servo *)c, "no FMU state"); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { (void)b; (void)n; (void)s; return fail((Servo *)c, "no FMU state"); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na, const fmi2ValueReference b[],
                                        size_t nb, const fmi2Real d[], fmi2Real e[]) {
    (void)a; (void)na; (void)b; (void)nb; (void)d; (void)e; return fail((Servo *)c, "no directional derivatives");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2Integer o[], const fmi2Real v[]) {
    (void)r; (void)n; (void)o; (void)v; return fail((Servo *)c, "the inputs are held constant over a step");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference r[], size_t n, const fmi2Integer o[], fmi2Real v[]) {
    (void)r; (void)n; (void)o; (void)v; return fail((Servo *)c, "no output derivatives");
}

/* One RK4 step of length h of joint j: state (y, v), input u held. */
static void rk4(Servo *s, int j, double h) {
    double w2 = s->omega * s->omega, d = 2.0 * s->zeta * s->omega, u = s->u[j];
    double y = s->y[j], v = s->v[j];
    double k1y = v, k1v = w2 * (u - y) - d * v;
    double k2y = v + 0.5 * h * k1v, k2v = w2 * (u - (y + 0.5 * h * k1y)) - d * k2y;
    double k3y = v + 0.5 * h * k2v, k3v = w2 * (u - (y + 0.5 * h * k2y)) - d * k3y;
    double k4y = v + h * k3v, k4v = w2 * (u - (y + h * k3y)) - d * k4y;
    s->y[j] = y + h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
    s->v[j] = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noPrior) {
    Servo *s = (Servo *)c;
    int j, k, n;
    (void)t; (void)noPrior;
    if (!s->ready) return fail(s, "fmi2DoStep before the initialization");
    if (!(h >= 0.0)) return fail(s, "fmi2DoStep: negative step");
    n = (int)ceil(h * s->omega / 0.05);
    if (n < 4) n = 4;
    for (k = 0; k < n; k++)
        for (j = 0; j < N; j++) rk4(s, j, h / n);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return fail((Servo *)c, "doStep is synchronous"); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)c;
    if (k != fmi2Terminated) return fmi2Discard;
    *v = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { (void)c; (void)k; (void)v; return fmi2Discard; }
