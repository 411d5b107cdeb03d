/*
 * FES stimulator firmware sketch in C, the way a stimulator's firmware would use tendon:
 * the C ABI's static library (built no_std, single precision, for thumbv7em-none-eabihf)
 * with caller-owned static storage. Runs the schedule of ../schedule.rs (the same numbers,
 * written in C), prints each step over semihosting, then the stack high-water mark (painted
 * stack) and the simulator's size, and exits with a status.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "tendon.h"

static _Alignas(TENDON_STORAGE_ALIGN) unsigned char storage[TENDON_STORAGE_SIZE];

#define DT 0.02f
#define STEPS 25
#define PAINT 0x5a5aa5a5u

extern uint32_t __stack_top;
extern void *_sbrk(int);

/* The stack grows down towards the heap (newlib's printf buffers); paint what lies
   between the heap's current end (plus a margin) and the stack pointer. */
static uint32_t *paint_bottom;

static void paint_stack(void) {
    uint32_t sp;
    __asm volatile("mov %0, sp" : "=r"(sp));
    paint_bottom = (uint32_t *)(((uintptr_t)_sbrk(0) + 1024 + 3) & ~(uintptr_t)3);
    for (uint32_t *p = paint_bottom; (uintptr_t)p < sp - 64; p++) *p = PAINT;
}

static unsigned stack_high_water(void) {
    uint32_t *p = paint_bottom;
    while (p < &__stack_top && *p == PAINT) p++;
    return (unsigned)((uintptr_t)&__stack_top - (uintptr_t)p);
}

static int fail(tendon_status s, const tendon_simulator *sim, const char *what) {
    printf("error: %s: %s %s\n", what, tendon_status_message(s), sim ? tendon_last_message(sim) : "");
    return 1;
}

/* One control period of the FES schedule: inputs in, one step. Not inlined, so that
   `cargo xtask size-report --insns` (muscle_step) counts exactly one period (BENCHMARKS.md). */
__attribute__((noinline)) static tendon_status muscle_step(tendon_simulator *sim, float amplitude, float angle) {
    tendon_status s;
    if ((s = tendon_set_stimulation(sim, 0, amplitude, 300.0, 40.0)) != TENDON_OK) return s;
    if ((s = tendon_set_joint_angle(sim, 0, angle)) != TENDON_OK) return s;
    return tendon_step(sim, DT);
}

/* The same period on a simulator allowed one equilibrium solve per step
   (`max_fiber_substeps = 1`): the worst case of a tight budget, for
   `cargo xtask size-report --insns` (muscle_step_one_solve) (`noipa`: never folded into its twin). */
__attribute__((noinline, noipa)) static tendon_status muscle_step_one_solve(tendon_simulator *sim, float amplitude, float angle) {
    tendon_status s;
    if ((s = tendon_set_stimulation(sim, 0, amplitude, 300.0, 40.0)) != TENDON_OK) return s;
    if ((s = tendon_set_joint_angle(sim, 0, angle)) != TENDON_OK) return s;
    return tendon_step(sim, DT);
}

/* One posture of the nonlinear PDM (the thesis network with anatomical slack lengths):
   Toe1 moved, the equilibrium re-solved warm from the previous posture. Not inlined, for
   `cargo xtask size-report --insns` (pdm_step). */
__attribute__((noinline)) static tendon_status pdm_step(tendon_simulator *sim, float toe1_angle) {
    tendon_status s;
    if ((s = tendon_set_joint_angle(sim, 0, toe1_angle)) != TENDON_OK) return s;
    return tendon_step(sim, DT);
}

/* The full check of the model's constants (a stray write into a number), once per period
   here. Not inlined, for `cargo xtask size-report --insns` (check_model_constants). */
__attribute__((noinline)) static tendon_status check_model_constants(tendon_simulator *sim) {
    return tendon_check_constants(sim);
}

#define PDM_POSTURES 61

/* Toe1 from 0 to 30 degrees and back in 1-degree steps (up past the tendons going slack at
   24 degrees, the reversal, down past them going taut again); lines start with "pdm," (the
   schedule's rows start with a digit). */
static int pdm_sweep(void) {
    tendon_simulator *sim = NULL;
    tendon_status s = tendon_init_builtin(storage, sizeof storage, TENDON_MODEL_THESIS_PDM, NULL, &sim);
    if (s != TENDON_OK) return fail(s, sim, "init pdm");
    for (int k = 0; k < PDM_POSTURES; k++) {
        float angle = (float)(k <= 30 ? k : 60 - k) * 0.017453292f;
        if ((s = pdm_step(sim, angle)) != TENDON_OK) return fail(s, sim, "pdm step");
        double f1, f2;
        tendon_solver_info info;
        tendon_get_joint_torque(sim, 0, &f1);
        tendon_get_joint_torque(sim, 1, &f2);
        tendon_get_solver_info(sim, &info);
        printf("pdm,%d,%.9g,%.9g,%.9g,%u\n", k, (double)angle, f1, f2, (unsigned)info.iterations);
    }
    return 0;
}

/* The deepest stack of init, and of the steps after it (each painted afresh). */
static unsigned stack_init, stack_steps;

static int run(void) {
    tendon_simulator *sim = NULL;
    tendon_status s = tendon_init_builtin(storage, sizeof storage, TENDON_MODEL_ECRL_TO_TWO_TENDONS, NULL, &sim);
    if (s != TENDON_OK) return fail(s, sim, "init");
    stack_init = stack_high_water();
    paint_stack();
    printf("step,time,amplitude_mA,index_angle_rad,activation,muscle_force_N,index_torque_Nm,middle_torque_Nm,iterations\n");
    for (int k = 0; k < STEPS; k++) {
        float t = (float)k * DT;
        float amplitude = t < 0.3f ? 20.0f * t : 6.0f;
        float angle = 0.3f * sinf(6.0f * t);
        if ((s = muscle_step(sim, amplitude, angle)) != TENDON_OK) return fail(s, sim, "step");
        if ((s = check_model_constants(sim)) != TENDON_OK) return fail(s, sim, "constants");
        double time, act, force, t0, t1;
        tendon_solver_info info;
        tendon_get_time(sim, &time);
        tendon_get_activation(sim, 0, &act);
        tendon_get_element_force(sim, 0, &force);
        tendon_get_joint_torque(sim, 0, &t0);
        tendon_get_joint_torque(sim, 1, &t1);
        tendon_get_solver_info(sim, &info);
        /* 9 significant digits: every float reads back exactly. */
        printf("%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u\n", k, time, (double)amplitude, (double)angle, act, force, t0, t1, (unsigned)info.iterations);
    }
    stack_steps = stack_high_water();
    /* Bad input: its own status, and the simulator goes on. */
    if (tendon_step(sim, -1.0) != TENDON_OUT_OF_RANGE) return 1;
    if (tendon_set_joint_angle(sim, 0, NAN) != TENDON_NOT_FINITE) return 1;
    if (tendon_step(sim, DT) != TENDON_OK) return 1;
    return 0;
}

/* The FES schedule again with one solve per step; lines start with "one,". */
static int one_solve_run(void) {
    tendon_settings settings;
    tendon_default_settings(&settings);
    settings.max_fiber_substeps = 1;
    tendon_simulator *sim = NULL;
    tendon_status s = tendon_init_builtin(storage, sizeof storage, TENDON_MODEL_ECRL_TO_TWO_TENDONS, &settings, &sim);
    if (s != TENDON_OK) return fail(s, sim, "init (one solve per step)");
    for (int k = 0; k < STEPS; k++) {
        float t = (float)k * DT;
        float amplitude = t < 0.3f ? 20.0f * t : 6.0f;
        float angle = 0.3f * sinf(6.0f * t);
        if ((s = muscle_step_one_solve(sim, amplitude, angle)) != TENDON_OK) return fail(s, sim, "step (one solve per step)");
        double force;
        tendon_get_element_force(sim, 0, &force);
        printf("one,%d,%.9g\n", k, force);
    }
    return 0;
}

int main(void) {
    printf("tendon C firmware\n"); /* allocates newlib's stdout buffer first */
    /* The header's storage size is the library's only if TENDON_SINGLE and TENDON_SMALL
       match its build. */
    if (tendon_build_storage_size() != TENDON_STORAGE_SIZE) {
        printf("error: the library needs %u bytes of storage, the header says %u: set TENDON_SINGLE and TENDON_SMALL as the library was built\n",
               (unsigned)tendon_build_storage_size(), (unsigned)TENDON_STORAGE_SIZE);
        exit(2);
    }
    paint_stack();
    int status = run();
    if (status == 0) status = pdm_sweep();
    if (status == 0) status = one_solve_run();
    unsigned rest = stack_high_water();
    printf("stack_init_bytes=%u\nstack_step_bytes=%u\n", stack_init, stack_steps);
    printf("stack_high_water_bytes=%u\n", stack_init > rest ? stack_init : rest);
    printf("simulator_state_bytes=%u\n", (unsigned)tendon_storage_size());
    exit(status);
}
