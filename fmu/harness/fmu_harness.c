/* fmu_harness: a C importer for co-simulation FMUs, written against the FMI 2.0 and 3.0
 * function signatures alone (no FMU source, no FMI headers: the few types it needs are
 * declared below as the standards define them). It runs an unzipped FMU's binary for the
 * platform it was itself compiled for, as an FMI importer would:
 *
 *   fmu_harness DIR fmi2|fmi3 [STEPS [STEP_SIZE]]
 *   fmu_harness DIR fmi2|fmi3 --time [constant|moving]   (the cost per call: `timing`)
 *
 * DIR is the unzipped FMU. The harness reads DIR/modelDescription.xml (modelIdentifier,
 * token, the Real/Float64 variables), loads DIR/binaries/<platform>/<modelIdentifier>.<ext>,
 * and runs two instances in lock step: every step it sets each `joint.*.angle` input to a
 * slow sine and each `muscle.*.excitation` input to a ramped sine, calls DoStep, and reads
 * every continuous output. It prints one line per step (the step, the time, the outputs,
 * each %.17g), after a `#` line of the outputs' names. It fails (exit status 1, reason on
 * stderr) on any status other than OK, if the two instances differ in any bit, or if a
 * state saved half-way and restored does not replay the second half bit for bit.
 */
#define _XOPEN_SOURCE 700 /* realpath, clock_gettime */
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define LIB_EXT "dll"
#define PLATFORM2 "win64"
#define PLATFORM3 "x86_64-windows"
typedef HMODULE library;
static library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static void close_library(library lib) { FreeLibrary(lib); }
static double now_ns(void) {
    LARGE_INTEGER t, f;
    QueryPerformanceCounter(&t);
    QueryPerformanceFrequency(&f);
    return (double)t.QuadPart * 1e9 / (double)f.QuadPart;
}
#else
#include <dlfcn.h>
#include <limits.h>
#include <time.h>
static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}
typedef void *library;
static library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library lib, const char *name) { return dlsym(lib, name); }
static void close_library(library lib) { dlclose(lib); }
#if defined(__APPLE__)
#define LIB_EXT "dylib"
#if defined(__aarch64__)
#define PLATFORM2 "aarch64-darwin"
#define PLATFORM3 "aarch64-darwin"
#else
#define PLATFORM2 "darwin64"
#define PLATFORM3 "x86_64-darwin"
#endif
#else
#define LIB_EXT "so"
#if defined(__aarch64__)
#define PLATFORM2 "aarch64-linux"
#define PLATFORM3 "aarch64-linux"
#else
#define PLATFORM2 "linux64"
#define PLATFORM3 "x86_64-linux"
#endif
#endif
#endif

/* ---- FMI 2.0 (fmi2FunctionTypes.h, as the standard defines them) ---- */
typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef int fmi2Status; /* fmi2OK = 0 */
typedef void (*fmi2Logger)(void *env, const char *instance, fmi2Status status,
                           const char *category, const char *message, ...);
typedef struct {
    fmi2Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

/* ---- FMI 3.0 (fmi3FunctionTypes.h) ---- */
typedef void *fmi3Instance;
typedef void *fmi3FMUState;
typedef int fmi3Status; /* fmi3OK = 0 */
typedef void (*fmi3LogMessage)(void *env, fmi3Status status, const char *category,
                               const char *message);

#define MAX_VARS 512
#define MAX_XML (4 << 20)

static void fail(const char *what) {
    fprintf(stderr, "fmu_harness: %s\n", what);
    exit(1);
}

/* The value of attribute `name` inside [tag, end), copied into out. */
static bool attribute(const char *tag, const char *end, const char *name, char *out, size_t n) {
    char key[64];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *p = strstr(tag, key);
    if (!p || p >= end) return false;
    p += strlen(key);
    const char *q = strchr(p, '"');
    if (!q || q >= end || (size_t)(q - p) >= n) return false;
    memcpy(out, p, (size_t)(q - p));
    out[q - p] = 0;
    return true;
}

typedef struct {
    char name[128];
    unsigned vr;
    char causality[16];
} variable;

static char xml[MAX_XML];
static variable vars[MAX_VARS];
static size_t nvars;

/* Real (FMI 2) or Float64 (FMI 3) variables, with their names and causalities. */
static void read_description(const char *dir, bool fmi3, char *identifier, char *token) {
    char path[4096];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE *f = fopen(path, "rb");
    if (!f) fail("cannot open modelDescription.xml");
    size_t len = fread(xml, 1, MAX_XML - 1, f);
    fclose(f);
    xml[len] = 0;
    const char *root = strstr(xml, "<fmiModelDescription");
    const char *cs = strstr(xml, "<CoSimulation");
    if (!root || !cs) fail("no fmiModelDescription or CoSimulation element");
    if (!attribute(root, strchr(root, '>'), fmi3 ? "instantiationToken" : "guid", token, 128))
        fail("no token");
    if (!attribute(cs, strchr(cs, '>'), "modelIdentifier", identifier, 128))
        fail("no modelIdentifier");
    const char *open = fmi3 ? "<Float64 " : "<ScalarVariable ";
    for (const char *p = strstr(xml, open); p; p = strstr(p + 1, open)) {
        const char *end = strchr(p, '>');
        if (!end) fail("unterminated variable");
        if (!fmi3) {
            const char *child = strchr(end, '<');
            if (!child || strncmp(child, "<Real", 5) != 0) continue;
        }
        variable *v = &vars[nvars];
        char vr[32];
        if (!attribute(p, end, "name", v->name, sizeof v->name) ||
            !attribute(p, end, "valueReference", vr, sizeof vr) ||
            !attribute(p, end, "causality", v->causality, sizeof v->causality))
            fail("a variable without name, valueReference or causality");
        v->vr = (unsigned)strtoul(vr, NULL, 10);
        if (++nvars == MAX_VARS) fail("too many variables");
    }
}

static bool has_suffix(const char *s, const char *prefix, const char *suffix) {
    size_t n = strlen(s), m = strlen(suffix);
    return strncmp(s, prefix, strlen(prefix)) == 0 && n >= m && strcmp(s + n - m, suffix) == 0;
}

/* The inputs at step k: joint angles and excitations move, the rest keep their start. */
static size_t inputs(int k, unsigned *vr, double *value) {
    size_t n = 0;
    for (size_t i = 0; i < nvars; i++) {
        const char *name = vars[i].name;
        if (strcmp(vars[i].causality, "input") != 0) continue;
        if (has_suffix(name, "joint.", ".angle")) {
            vr[n] = vars[i].vr;
            value[n] = 0.35 * sin(0.08 * k + 0.7 * (double)n);
            n++;
        } else if (has_suffix(name, "muscle.", ".excitation")) {
            vr[n] = vars[i].vr;
            value[n] = k < 5 ? 0.02 : 0.5 + 0.45 * sin(0.11 * k);
            n++;
        }
    }
    return n;
}

static size_t outputs(unsigned *vr) {
    size_t n = 0;
    for (size_t i = 0; i < nvars; i++)
        if (strcmp(vars[i].causality, "output") == 0) vr[n++] = vars[i].vr;
    return n;
}

static void logger2(void *env, const char *instance, fmi2Status status, const char *category,
                 const char *message, ...) {
    (void)env;
    fprintf(stderr, "[%s %d %s] %s\n", instance, status, category, message);
}

static void logger3(void *env, fmi3Status status, const char *category, const char *message) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", status, category, message);
}

/* The absolute resources folder: FMI 2 as a file URI, FMI 3 as a path ending in a
 * separator. */
static void resources(const char *dir, bool fmi3, char *out, size_t n) {
    char full[4096];
#ifdef _WIN32
    if (!GetFullPathNameA(dir, sizeof full, full, NULL)) fail("GetFullPathName");
    if (fmi3) {
        snprintf(out, n, "%s\\resources\\", full);
        return;
    }
    for (char *c = full; *c; c++)
        if (*c == '\\') *c = '/';
    snprintf(out, n, "file:///%s/resources", full);
#else
    if (!realpath(dir, full)) fail("realpath");
    snprintf(out, n, fmi3 ? "%s/resources/" : "file://%s/resources", full);
#endif
}

#define CHECK(call)                                                                     \
    do {                                                                                \
        int s_ = (call);                                                                \
        if (s_ != 0) {                                                                  \
            fprintf(stderr, "fmu_harness: %s returned status %d at step %d\n", #call, s_, \
                    k);                                                                 \
            exit(1);                                                                    \
        }                                                                               \
    } while (0)

typedef struct {
    void *instance[2];
    int (*set)(void *, const unsigned *, size_t, const double *);
    int (*get)(void *, const unsigned *, size_t, double *);
    int (*step)(void *, double, double);
    int (*get_state)(void *, void **);
    int (*set_state)(void *, void *);
    int (*free_state)(void *, void **);
    void (*free_instance)(void *);
    int (*terminate)(void *);
} fmu;

/* FMI 3's DoStep, Get/SetFloat64 and FreeFMUState behind the FMI 2 shapes above. */
static int (*do_step3)(void *, double, double, bool, bool *, bool *, bool *, double *);
static int step3(void *c, double t, double h) {
    bool event, terminate, early;
    double last;
    return do_step3(c, t, h, false, &event, &terminate, &early, &last);
}
static int (*set3_fn)(void *, const unsigned *, size_t, const double *, size_t);
static int (*get3_fn)(void *, const unsigned *, size_t, double *, size_t);
static int set3(void *c, const unsigned *vr, size_t n, const double *v) { return set3_fn(c, vr, n, v, n); }
static int get3(void *c, const unsigned *vr, size_t n, double *v) { return get3_fn(c, vr, n, v, n); }

static void *need(library lib, const char *name) {
    void *f = symbol(lib, name);
    if (!f) {
        fprintf(stderr, "fmu_harness: the binary exports no %s\n", name);
        exit(1);
    }
    return f;
}

static void instantiate(library lib, bool fmi3, const char *dir, const char *token, fmu *m) {
    char where[4200];
    int k = -1;
    resources(dir, fmi3, where, sizeof where);
    if (!fmi3) {
        static fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
        void *(*inst)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *,
                      int, int) = need(lib, "fmi2Instantiate");
        int (*setup)(void *, int, double, double, int, double) = need(lib, "fmi2SetupExperiment");
        int (*enter)(void *) = need(lib, "fmi2EnterInitializationMode");
        int (*exit_)(void *) = need(lib, "fmi2ExitInitializationMode");
        for (int i = 0; i < 2; i++) {
            m->instance[i] = inst(i ? "b" : "a", 1 /* fmi2CoSimulation */, token, where, &callbacks, 0, 0);
            if (!m->instance[i]) fail("fmi2Instantiate returned NULL");
            CHECK(setup(m->instance[i], 0, 0.0, 0.0, 0, 0.0));
            CHECK(enter(m->instance[i]));
            CHECK(exit_(m->instance[i]));
        }
        m->set = need(lib, "fmi2SetReal");
        m->get = need(lib, "fmi2GetReal");
        m->step = need(lib, "fmi2DoStep");
        m->get_state = need(lib, "fmi2GetFMUstate");
        m->set_state = need(lib, "fmi2SetFMUstate");
        m->free_state = need(lib, "fmi2FreeFMUstate");
        m->free_instance = need(lib, "fmi2FreeInstance");
        m->terminate = need(lib, "fmi2Terminate");
        return;
    }
    void *(*inst)(const char *, const char *, const char *, bool, bool, bool, bool,
                  const unsigned *, size_t, void *, fmi3LogMessage, void *) =
        need(lib, "fmi3InstantiateCoSimulation");
    int (*enter)(void *, bool, double, double, bool, double) = need(lib, "fmi3EnterInitializationMode");
    int (*exit_)(void *) = need(lib, "fmi3ExitInitializationMode");
    for (int i = 0; i < 2; i++) {
        m->instance[i] = inst(i ? "b" : "a", token, where, false, false, false, false, NULL, 0, NULL, logger3, NULL);
        if (!m->instance[i]) fail("fmi3InstantiateCoSimulation returned NULL");
        CHECK(enter(m->instance[i], false, 0.0, 0.0, false, 0.0));
        CHECK(exit_(m->instance[i]));
    }
    set3_fn = need(lib, "fmi3SetFloat64");
    get3_fn = need(lib, "fmi3GetFloat64");
    do_step3 = need(lib, "fmi3DoStep");
    m->set = set3;
    m->get = get3;
    m->step = step3;
    m->get_state = need(lib, "fmi3GetFMUState");
    m->set_state = need(lib, "fmi3SetFMUState");
    m->free_state = need(lib, "fmi3FreeFMUState");
    m->free_instance = need(lib, "fmi3FreeInstance");
    m->terminate = need(lib, "fmi3Terminate");
}

static double ya[MAX_VARS], yb[MAX_VARS];

/* One communication step of both instances: inputs, DoStep, outputs (checked equal). */
static size_t step_both(fmu *m, int k, double h, const unsigned *out_vr, size_t nout) {
    unsigned in_vr[MAX_VARS];
    double in[MAX_VARS];
    size_t nin = inputs(k, in_vr, in);
    for (int i = 0; i < 2; i++) {
        if (nin) CHECK(m->set(m->instance[i], in_vr, nin, in));
        CHECK(m->step(m->instance[i], k * h, h));
        CHECK(m->get(m->instance[i], out_vr, nout, i ? yb : ya));
    }
    if (memcmp(ya, yb, nout * sizeof(double)) != 0) {
        fprintf(stderr, "fmu_harness: two instances differ at step %d\n", k);
        exit(1);
    }
    return nout;
}

/* The cost per call on one instance at 1 ms steps and an excitation of 0.5, after 0.5 s
 * to settle: a DoStep at constant inputs, and the loop an importer runs, the joint
 * angles set (moving at 1 Hz), DoStep, every continuous output read. The median of 7
 * runs of 5000 calls each; `only` (constant or moving) runs just that loop, for an
 * instruction count under callgrind. */
static void timing(fmu *m, const unsigned *out_vr, size_t nout, const char *only) {
    int constant = !only || strcmp(only, "constant") == 0;
    int moving = !only || strcmp(only, "moving") == 0;
    unsigned vr[MAX_VARS];
    double value[MAX_VARS], sample[2][7];
    size_t n = 0;
    int k = 0;
    void *c = m->instance[0];
    for (size_t i = 0; i < nvars; i++) {
        if (strcmp(vars[i].causality, "input") != 0) continue;
        if (has_suffix(vars[i].name, "muscle.", ".excitation")) {
            vr[0] = vars[i].vr;
            value[0] = 0.5;
            CHECK(m->set(c, vr, 1, value));
        }
    }
    for (size_t i = 0; i < nvars; i++)
        if (strcmp(vars[i].causality, "input") == 0 && has_suffix(vars[i].name, "joint.", ".angle"))
            vr[n++] = vars[i].vr;
    double h = 1e-3, t = 0;
    for (; k < 500; k++, t += h) CHECK(m->step(c, t, h));
    for (int run = 0; run < 7; run++) {
        double start = now_ns();
        for (int j = 0; j < 5000 * constant; j++, k++, t += h) CHECK(m->step(c, t, h));
        sample[0][run] = (now_ns() - start) / 5000;
        start = now_ns();
        for (int j = 0; j < 5000 * moving; j++, k++, t += h) {
            for (size_t i = 0; i < n; i++) value[i] = 0.3 * sin(6.283185307179586 * t + (double)i);
            CHECK(m->set(c, vr, n, value));
            CHECK(m->step(c, t, h));
            CHECK(m->get(c, out_vr, nout, ya));
        }
        sample[1][run] = (now_ns() - start) / 5000;
    }
    for (int r = 0; r < 2; r++)
        for (int i = 0; i < 7; i++)
            for (int j = i + 1; j < 7; j++)
                if (sample[r][j] < sample[r][i]) {
                    double x = sample[r][i];
                    sample[r][i] = sample[r][j];
                    sample[r][j] = x;
                }
    if (constant) printf("DoStep, constant inputs: %.0f ns\n", sample[0][3]);
    if (moving) printf("set %zu joint angles + DoStep + get %zu outputs, moving: %.0f ns\n", n, nout, sample[1][3]);
    if (constant && moving) printf("ratio: %.2f\n", sample[1][3] / sample[0][3]);
}

int main(int argc, char **argv) {
    if (argc < 3) fail("usage: fmu_harness DIR fmi2|fmi3 [STEPS [STEP_SIZE]]");
    const char *dir = argv[1];
    bool fmi3 = strcmp(argv[2], "fmi3") == 0;
    if (!fmi3 && strcmp(argv[2], "fmi2") != 0) fail("the second argument is fmi2 or fmi3");
    bool time_calls = argc > 3 && strcmp(argv[3], "--time") == 0;
    int steps = argc > 3 && !time_calls ? atoi(argv[3]) : 200;
    double h = argc > 4 && !time_calls ? atof(argv[4]) : 5e-3;
    if (steps < 2 || steps > 100000 || !(h > 0)) fail("STEPS is 2..100000 and STEP_SIZE positive");
    char identifier[128], token[128], path[4400];
    read_description(dir, fmi3, identifier, token);
    snprintf(path, sizeof path, "%s/binaries/%s/%s.%s", dir, fmi3 ? PLATFORM3 : PLATFORM2,
             identifier, LIB_EXT);
    library lib = open_library(path);
    if (!lib) {
        fprintf(stderr, "fmu_harness: cannot load %s\n", path);
        return 1;
    }
    fmu m;
    instantiate(lib, fmi3, dir, token, &m);
    unsigned out_vr[MAX_VARS];
    size_t nout = outputs(out_vr);
    if (time_calls) {
        timing(&m, out_vr, nout, argc > 4 ? argv[4] : NULL);
        return 0;
    }
    printf("# step time");
    for (size_t i = 0; i < nvars; i++)
        if (strcmp(vars[i].causality, "output") == 0) printf(" %s", vars[i].name);
    printf("\n");
    size_t half = (size_t)(steps - steps / 2);
    double *second_half = malloc(half * nout * sizeof(double) + 1);
    if (!second_half) fail("out of memory");
    void *saved[2] = {NULL, NULL};
    int k = 0;
    for (; k < steps; k++) {
        if (k == steps / 2)
            for (int i = 0; i < 2; i++) CHECK(m.get_state(m.instance[i], &saved[i]));
        step_both(&m, k, h, out_vr, nout);
        if (k >= steps / 2) memcpy(second_half + (size_t)(k - steps / 2) * nout, ya, nout * sizeof(double));
        printf("%d %.17g", k, (k + 1) * h);
        for (size_t i = 0; i < nout; i++) printf(" %.17g", ya[i]);
        printf("\n");
    }
    /* Replay the second half from the saved states: the same outputs, bit for bit. */
    for (int i = 0; i < 2; i++) CHECK(m.set_state(m.instance[i], saved[i]));
    for (k = steps / 2; k < steps; k++) {
        step_both(&m, k, h, out_vr, nout);
        if (memcmp(second_half + (size_t)(k - steps / 2) * nout, ya, nout * sizeof(double)) != 0) {
            fprintf(stderr, "fmu_harness: the restored state replays differently at step %d\n", k);
            return 1;
        }
    }
    free(second_half);
    for (int i = 0; i < 2; i++) CHECK(m.free_state(m.instance[i], &saved[i]));
    for (int i = 0; i < 2; i++) {
        CHECK(m.terminate(m.instance[i]));
        m.free_instance(m.instance[i]);
    }
    close_library(lib);
    return 0;
}
