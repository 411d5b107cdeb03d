/*
 * What a call costs against the work it spent, measured by the firmware itself: every
 * `tendon_step` is timed with SysTick, under QEMU with `-icount shift=0` (one instruction
 * per nanosecond of virtual time; the mps2-an386's SysTick runs at 25 MHz, so one tick is
 * 40 instructions). On a Cortex-M4 board, read DWT->CYCCNT around the call instead.
 *
 * For each model of the small build, with each run's inputs set before every call:
 *  - "cal" (calibration): each call tried with a budget of 1, 2, 3, ... units until it is
 *    accepted (`tendon_set_max_work`). A refused call changes nothing, so every try starts
 *    from the same state and takes the same path until its budget runs out: two
 *    consecutive refused tries differ by one unit's cost. The ECRL model allows one
 *    solve per step here (`max_fiber_substeps = 1`), so that the budget does not change
 *    how a step is cut.
 *  - "run": the same inputs with the default settings under a fixed budget (several), each
 *    call measured whether accepted or refused.
 * The schedules, 100 calls each: the ECRL transfer's FES schedule (../schedule.rs), then
 * random stimulation and posture, square-wave stimulation with the index MCP jumping, and
 * random excitations with both joints anywhere in +-0.6 rad; the thesis models' Toe1
 * swept 0...30 degrees, then random jumps of both toes, both toes alternating between
 * their extremes, and a slow motion of both.
 * Prints "work,<model>,<run>,<budget>,<call>,<status>,<work>,<ticks>" per call and exits
 * with 0 (builtin/tests/work_bound_qemu.rs reads it).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "tendon.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

static _Alignas(TENDON_STORAGE_ALIGN) unsigned char storage[TENDON_STORAGE_SIZE];

#define DT 0.02
#define CALLS 100
#define MOST_TRIES 1000u

static uint32_t rng = 12345u;

/* Uniform in [lo, hi) (a 32-bit LCG: the same sequence on every run). */
static double uniform(double lo, double hi) {
    rng = rng * 1664525u + 1013904223u;
    return lo + (hi - lo) * (double)(rng >> 8) / 16777216.0;
}

/* Sets call k's inputs (the generator is reseeded for each run). */
static tendon_status inputs(tendon_simulator *sim, int model, int k) {
    tendon_status s;
    if (model == TENDON_MODEL_ECRL_TO_TWO_TENDONS) {
        double t = k * DT, index = 0.3 * sin(6.0 * t), middle = 0.0;
        if (k < 25) {
            s = tendon_set_stimulation(sim, 0, t < 0.3 ? 20.0 * t : 6.0, 300.0, 40.0);
        } else if (k < 50) {
            s = tendon_set_stimulation(sim, 0, uniform(0.0, 8.0), 300.0, 40.0);
            index = uniform(-0.4, 0.4);
        } else if (k < 75) {
            s = tendon_set_stimulation(sim, 0, (k / 2) % 2 ? 18.0 : 0.0, 500.0, 25.0);
            index = (k / 5) % 2 ? 0.5 : -0.5;
            middle = 0.4 * sin(0.9 * k);
        } else {
            s = tendon_set_excitation(sim, 0, uniform(0.0, 1.0));
            index = uniform(-0.6, 0.6);
            middle = uniform(-0.6, 0.6);
        }
        if (s != TENDON_OK) return s;
        if ((s = tendon_set_joint_angle(sim, 0, index)) != TENDON_OK) return s;
        return tendon_set_joint_angle(sim, 1, middle);
    }
    double toe1 = k * 0.017453292519943295, toe2 = 0.0;
    if (k > 30 && k < 50) {
        toe1 = uniform(-0.2, 0.7);
        toe2 = uniform(-0.2, 0.7);
    } else if (k >= 50 && k < 75) {
        toe1 = k % 2 ? 0.9 : -0.3;
        toe2 = k % 2 ? -0.3 : 0.9;
    } else if (k >= 75) {
        toe1 = 0.5 * sin(0.5 * k);
        toe2 = 0.5 * cos(0.3 * k);
    }
    if ((s = tendon_set_joint_angle(sim, 0, toe1)) != TENDON_OK) return s;
    tendon_counts counts;
    if ((s = tendon_get_counts(sim, &counts)) != TENDON_OK) return s;
    return counts.joints > 1 ? tendon_set_joint_angle(sim, 1, toe2) : TENDON_OK;
}

/* One step, timed: SysTick ticks (40 instructions each under -icount shift=0). */
__attribute__((noinline)) static uint32_t timed_step(tendon_simulator *sim, tendon_status *status) {
    uint32_t before = SYST_CVR;
    *status = tendon_step(sim, DT);
    return (before - SYST_CVR) & 0xFFFFFFu;
}

static void report(int model, const char *run, uint32_t budget, int k, tendon_simulator *sim, tendon_status s,
                   uint32_t ticks) {
    tendon_solver_info info = {0};
    if (s == TENDON_OK) tendon_get_solver_info(sim, &info);
    /* A refused call spent its whole budget. */
    unsigned work = s == TENDON_OK ? (unsigned)info.work : (unsigned)budget;
    printf("work,%d,%s,%u,%d,%d,%u,%u\n", model, run, (unsigned)budget, k, (int)s, work, (unsigned)ticks);
}

static tendon_simulator *init(int model, uint32_t max_fiber_substeps) {
    tendon_settings settings;
    tendon_default_settings(&settings);
    settings.max_fiber_substeps = max_fiber_substeps;
    tendon_simulator *sim = NULL;
    tendon_status s = tendon_init_builtin(storage, sizeof storage, (uint32_t)model, &settings, &sim);
    if (s != TENDON_OK) {
        printf("error: init of model %d: %s\n", model, tendon_last_message(sim));
        exit(1);
    }
    return sim;
}

static void calibrate(int model) {
    tendon_simulator *sim = init(model, model == TENDON_MODEL_ECRL_TO_TWO_TENDONS ? 1 : 16);
    rng = 12345u;
    for (int k = 0; k < CALLS; k++) {
        if (inputs(sim, model, k) != TENDON_OK) exit(1);
        for (uint32_t b = 1;; b++) {
            tendon_status s;
            tendon_set_max_work(sim, b);
            uint32_t ticks = timed_step(sim, &s);
            report(model, "cal", b, k, sim, s, ticks);
            if (s == TENDON_OK) break;
            if (s != TENDON_WORK_SPENT || b == MOST_TRIES) {
                printf("error: model %d call %d: %s\n", model, k, tendon_last_message(sim));
                exit(1);
            }
        }
    }
}

static void run(int model, uint32_t budget) {
    tendon_simulator *sim = init(model, 16);
    tendon_set_max_work(sim, budget);
    rng = 12345u;
    for (int k = 0; k < CALLS; k++) {
        if (inputs(sim, model, k) != TENDON_OK) exit(1);
        tendon_status s;
        uint32_t ticks = timed_step(sim, &s);
        report(model, "run", budget, k, sim, s, ticks);
        if (s != TENDON_OK && s != TENDON_WORK_SPENT) {
            printf("error: model %d call %d: %s\n", model, k, tendon_last_message(sim));
            exit(1);
        }
    }
}

int main(void) {
    printf("tendon work bound\n");
    if (tendon_build_storage_size() != TENDON_STORAGE_SIZE) exit(2);
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* enabled, the processor clock, no interrupt */
    static const uint32_t budgets[] = {4, 8, 12, 16, 24, 32, 48, 64, 96, 0xFFFFFFFFu};
    static const int models[] = {TENDON_MODEL_ECRL_TO_TWO_TENDONS, TENDON_MODEL_THESIS_SINGLE,
                                 TENDON_MODEL_THESIS_PARALLEL, TENDON_MODEL_THESIS_PDM};
    for (unsigned m = 0; m < sizeof models / sizeof models[0]; m++) {
        calibrate(models[m]);
        for (unsigned b = 0; b < sizeof budgets / sizeof budgets[0]; b++) run(models[m], budgets[b]);
    }
    printf("work_bound_done\n");
    exit(0);
}
