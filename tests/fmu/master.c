/* A minimal FMI 2.0 co-simulation master in C, as the drive's own code or a HIL rig
 * would be: dlopen the FMU's library, instantiate it on the unzipped resources, try a
 * step that is not a whole number of physics steps, then hold three voltages for
 * N steps of 1 ms and print the state as JSON.
 *
 * usage: master UNZIPPED_DIR GUID N VR_V1 VR_V2 VR_V3 VR_OUT... */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef struct {
    void (*logger)(void *, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(fmi2String, int, fmi2String, fmi2String, const fmi2CallbackFunctions *, int, int);
typedef fmi2Status (*Setup)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*Mode)(fmi2Component);
typedef fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
typedef fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef fmi2Status (*DoStep)(fmi2Component, double, double, int);
typedef void (*Free)(fmi2Component);

static char last_message[1024];

static void logger(void *env, fmi2String name, fmi2Status status, fmi2String category, fmi2String message, ...) {
    va_list ap;
    va_start(ap, message);
    vsnprintf(last_message, sizeof last_message, message, ap);
    va_end(ap);
    for (char *p = last_message; *p; p++)
        if (*p == '"' || *p == '\\') *p = '\'';
}

static void *symbol(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) { fprintf(stderr, "missing %s\n", name); exit(2); }
    return f;
}

int main(int argc, char **argv) {
    if (argc < 8) { fprintf(stderr, "usage: master DIR GUID N VR_V1 VR_V2 VR_V3 VR_OUT...\n"); return 2; }
    char path[4096], uri[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/delta_twin.so", argv[1]);
    snprintf(uri, sizeof uri, "file://%s/resources/", argv[1]);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    Instantiate instantiate = (Instantiate)symbol(lib, "fmi2Instantiate");
    Setup setup = (Setup)symbol(lib, "fmi2SetupExperiment");
    Mode enter = (Mode)symbol(lib, "fmi2EnterInitializationMode"), leave = (Mode)symbol(lib, "fmi2ExitInitializationMode");
    SetReal set_real = (SetReal)symbol(lib, "fmi2SetReal");
    GetReal get_real = (GetReal)symbol(lib, "fmi2GetReal");
    DoStep do_step = (DoStep)symbol(lib, "fmi2DoStep");
    Free free_instance = (Free)symbol(lib, "fmi2FreeInstance");

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("c_master", 1, argv[2], uri, &cb, 0, 0);
    if (!c) { fprintf(stderr, "instantiate: %s\n", last_message); return 1; }
    if (setup(c, 0, 0, 0, 0, 0) || enter(c) || leave(c)) { fprintf(stderr, "init: %s\n", last_message); return 1; }

    int n = atoi(argv[3]);
    fmi2ValueReference volts[3] = {atoi(argv[4]), atoi(argv[5]), atoi(argv[6])};
    double v[3] = {2.0, -1.0, 0.5};
    set_real(c, volts, 3, v);
    fmi2Status bad = do_step(c, 0.0, 0.0015, 1);
    char bad_message[1024];
    strcpy(bad_message, last_message);
    for (int k = 0; k < n; k++)
        if (do_step(c, k * 1e-3, 1e-3, 1) != fmi2OK) { fprintf(stderr, "step %d: %s\n", k, last_message); return 1; }

    int m = argc - 7;
    fmi2ValueReference out[64];
    double value[64];
    for (int i = 0; i < m && i < 64; i++) out[i] = atoi(argv[7 + i]);
    get_real(c, out, m, value);
    printf("{\"bad_step_status\": %d, \"bad_step_message\": \"%s\", \"state\": [", bad, bad_message);
    for (int i = 0; i < m; i++) printf("%s%.17g", i ? ", " : "", value[i]);
    printf("]}\n");
    free_instance(c);
    dlclose(lib);
    return 0;
}
