/*
 * Posture sweep with the tendon C library: the thesis' PDM network (built in) or a model
 * file, Toe1 from -30 to 60 degrees for Toe2 at -30, 0 and 60 degrees, printing one CSV row
 * per posture: the joint angles, every element force and every joint torque.
 *
 *   cargo xtask capi-install --prefix /usr/local        (or any prefix)
 *   cc -std=c11 -Wall -Wextra -Werror posture_sweep.c $(pkg-config --cflags --libs tendon) -o posture_sweep
 *   ./posture_sweep [MODEL.toml] > sweep.csv
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <tendon.h>

/* Caller-owned storage: static, aligned as the header asks. */
static _Alignas(TENDON_STORAGE_ALIGN) unsigned char storage[TENDON_STORAGE_SIZE];

static int check(tendon_status s, const tendon_simulator *sim, const char *what) {
    if (s != TENDON_OK) {
        const char *detail = sim ? tendon_last_message(sim) : NULL;
        fprintf(stderr, "%s: %s%s%s\n", what, tendon_status_message(s), detail && *detail ? ": " : "", detail ? detail : "");
        return 1;
    }
    return 0;
}

int main(int argc, char **argv) {
    tendon_simulator *sim = NULL;
    tendon_status s = argc > 1 ? tendon_init_file(storage, sizeof storage, argv[1], NULL, &sim)
                               : tendon_init_builtin(storage, sizeof storage, TENDON_MODEL_THESIS_PDM, NULL, &sim);
    if (check(s, NULL, "init")) return 1;
    tendon_counts n;
    if (check(tendon_get_counts(sim, &n), sim, "counts")) return 1;
    if (n.joints < 2) {
        fprintf(stderr, "the model needs two joints\n");
        return 1;
    }
    printf("toe1_deg,toe2_deg");
    for (uint32_t e = 0; e < n.elements; e++) printf(",force%u", (unsigned)e);
    for (uint32_t j = 0; j < n.joints; j++) printf(",torque%u", (unsigned)j);
    printf(",iterations\n");
    const double toe2[3] = {-30.0, 0.0, 60.0};
    for (int k = 0; k < 3; k++) {
        for (int a = -30; a <= 60; a += 5) {
            const double deg = 3.14159265358979323846 / 180.0;
            if (check(tendon_set_joint_angle(sim, 0, a * deg), sim, "toe1 angle")) return 1;
            if (check(tendon_set_joint_angle(sim, 1, toe2[k] * deg), sim, "toe2 angle")) return 1;
            /* The outputs follow the new posture without advancing time. */
            if (check(tendon_refresh(sim), sim, "refresh")) return 1;
            printf("%d,%g", a, toe2[k]);
            for (uint32_t e = 0; e < n.elements; e++) {
                double f;
                if (check(tendon_get_element_force(sim, e, &f), sim, "force")) return 1;
                printf(",%.17g", f);
            }
            for (uint32_t j = 0; j < n.joints; j++) {
                double t;
                if (check(tendon_get_joint_torque(sim, j, &t), sim, "torque")) return 1;
                printf(",%.17g", t);
            }
            tendon_solver_info info;
            if (check(tendon_get_solver_info(sim, &info), sim, "solver")) return 1;
            printf(",%u\n", (unsigned)info.iterations);
        }
    }
    /* Bad input is refused with its own status, and the simulator stays usable. */
    if (tendon_set_joint_angle(sim, 0, NAN) != TENDON_NOT_FINITE) return 2;
    if (tendon_step(sim, -1.0) != TENDON_OUT_OF_RANGE) return 2;
    if (tendon_set_joint_angle(sim, 9, 0.0) != TENDON_INDEX_OUT_OF_RANGE) return 2;
    if (tendon_step(NULL, 1e-3) != TENDON_NULL_POINTER) return 2;
    if (check(tendon_step(sim, 1e-3), sim, "step after refusals")) return 1;
    return 0;
}
