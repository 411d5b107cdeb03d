/*
 * Closed-loop FES control with the model as the plant inverse, the way a stimulator's
 * controller would use tendon. Every 20 ms control period it chooses the pulse amplitude
 * that brings the index tendon's force to a target: a few safeguarded secant steps on the
 * model (each one the model's next step tried from the saved state), aimed at the target
 * plus the integral of the error measured on the plant. The plant here is another simulator
 * whose electrode recruits less than the model expects (its FES threshold and saturation
 * charges 30 % higher: an electrode that moved), with the index MCP flexing and extending.
 *
 * Two loops run side by side on two plants: closed loop (the above), and open loop (the
 * same model inverse without the measured error). Each period prints
 * "ctl,k,target_N,closed_N,open_N,amplitude_closed_mA,amplitude_open_mA,trials,angle_rad",
 * then the RMS tracking errors, and the program exits 0. The model and the plant start at
 * rest: SETTLE periods without stimulation, the joint at 0.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "tendon.h"

#define DT 0.02
#define PERIODS 75
#define SETTLE 25 /* periods at rest before the control starts (0.5 s) */
#define WIDTH_US 300.0
#define FREQUENCY_HZ 40.0
#define MAX_AMPLITUDE_MA 20.0 /* the stimulator's limit */
#define TOLERANCE_N 0.25      /* a trial this close to its aim is taken */
#define MAX_TRIALS 4          /* model steps tried per period at most */
#define INTEGRAL_GAIN 1.0     /* of the measured error added to the aim each period */
#define MUSCLE 0              /* element 0: the ECRL */
#define INDEX_TENDON 1        /* element 1: the tendon to the index finger */

/* Four simulators: a model and a plant for each loop. */
static _Alignas(TENDON_STORAGE_ALIGN) unsigned char storage[4][TENDON_STORAGE_SIZE];
/* The model's state at the start of a period, restored before each trial. */
static uint8_t saved[1024];

/* The target force profile (N): up to 30 N in 0.4 s, held, down to 15 N at 1.0 s. */
static double target(int k) {
    double t = (k + 1) * DT;
    if (t < 0.4) return 30.0 * t / 0.4;
    if (t < 1.0) return 30.0;
    if (t < 1.2) return 30.0 - 15.0 * (t - 1.0) / 0.2;
    return 15.0;
}

/* The posture the plant and the model are in during period k (rad). */
static double index_angle(int k) { return 0.2 * sin(4.0 * (k + 1) * DT); }

/* One step of `sim` at `amplitude`; its index tendon force after it. */
static tendon_status step_at(tendon_simulator *sim, double amplitude, double angle, double *force) {
    tendon_status s;
    if ((s = tendon_set_stimulation(sim, MUSCLE, amplitude, WIDTH_US, FREQUENCY_HZ)) != TENDON_OK) return s;
    if ((s = tendon_set_joint_angle(sim, 0, angle)) != TENDON_OK) return s;
    if ((s = tendon_step(sim, DT)) != TENDON_OK) return s;
    return tendon_get_element_force(sim, INDEX_TENDON, force);
}

/* The amplitude that brings the model's index tendon force to `aim` at the end of this
   period: secant steps from the last amplitude, each a trial step of the model from its
   saved state, kept inside [0, MAX_AMPLITUDE_MA] and inside the bracket the trials have
   found (bisection when a secant step would leave it). The model ends stepped at the
   amplitude chosen. Not inlined, for `cargo xtask size-report --insns` (control_period). */
__attribute__((noinline)) static tendon_status control_period(tendon_simulator *model, double aim, double angle,
                                                              double *amplitude, int *trials) {
    size_t written;
    tendon_status s = tendon_save_state(model, saved, sizeof saved, &written);
    if (s != TENDON_OK) return s;
    double lo = 0.0, hi = MAX_AMPLITUDE_MA; /* the bracket */
    double a0 = *amplitude, f0 = 0.0, best = a0, best_error = INFINITY;
    double a = a0;
    int n = 0;
    for (; n < MAX_TRIALS; n++) {
        double force;
        if (n > 0 && (s = tendon_load_state(model, saved, written)) != TENDON_OK) return s;
        if ((s = step_at(model, a, angle, &force)) != TENDON_OK) return s;
        double error = force - aim;
        if (fabs(error) < best_error) {
            best = a;
            best_error = fabs(error);
        }
        if (fabs(error) <= TOLERANCE_N) break;
        if (error < 0.0) lo = a; else hi = a;
        if (lo >= MAX_AMPLITUDE_MA || hi <= 0.0) break; /* out of reach: the limit is best */
        double next;
        if (n == 0 || error == f0) {
            next = a + (error < 0.0 ? 1.0 : -1.0); /* a first probe, 1 mA towards the aim */
        } else {
            next = a - error * (a - a0) / (error - f0); /* secant */
        }
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi); /* stay in the bracket */
        a0 = a;
        f0 = error;
        a = next;
    }
    *trials = n + (n < MAX_TRIALS ? 1 : 0);
    if (best != a || n == MAX_TRIALS) {
        /* The model is at the last trial: step it again at the best one. */
        double force;
        if ((s = tendon_load_state(model, saved, written)) != TENDON_OK) return s;
        if ((s = step_at(model, best, angle, &force)) != TENDON_OK) return s;
    }
    *amplitude = best;
    return TENDON_OK;
}

static int fail(tendon_status s, const tendon_simulator *sim, const char *what) {
    printf("error: %s: %s %s\n", what, tendon_status_message(s), sim ? tendon_last_message(sim) : "");
    return 1;
}

int main(void) {
    if (tendon_build_storage_size() != TENDON_STORAGE_SIZE) {
        printf("error: the library needs %u bytes of storage, the header says %u: set TENDON_SINGLE and TENDON_SMALL as the library was built\n",
               (unsigned)tendon_build_storage_size(), (unsigned)TENDON_STORAGE_SIZE);
        return 2;
    }
    tendon_settings moved;
    tendon_default_settings(&moved);
    moved.fes_threshold_charge *= 1.3;
    moved.fes_saturation_charge *= 1.3;
    tendon_simulator *sim[4] = {NULL, NULL, NULL, NULL};
    for (int i = 0; i < 4; i++) {
        /* 0, 2: the models (default settings); 1, 3: the plants (the moved electrode). */
        tendon_status s = tendon_init_builtin(storage[i], sizeof storage[i], TENDON_MODEL_ECRL_TO_TWO_TENDONS,
                                              i % 2 ? &moved : NULL, &sim[i]);
        if (s != TENDON_OK) return fail(s, sim[i], "init");
    }
    if (tendon_state_size() > sizeof saved) return fail(TENDON_BUFFER_TOO_SMALL, NULL, "saved state");
    /* Rest first: the model files start the muscle at its model-file activation, which
       decays without stimulation; the control starts from the resting force. */
    for (int k = 0; k < SETTLE; k++) {
        for (int i = 0; i < 4; i++) {
            double force;
            tendon_status s = step_at(sim[i], 0.0, 0.0, &force);
            if (s != TENDON_OK) return fail(s, sim[i], "rest");
        }
    }
    printf("tendon closed-loop FES controller\n");
    double amplitude[2] = {0.0, 0.0}, integral = 0.0, squared[2] = {0.0, 0.0};
    for (int k = 0; k < PERIODS; k++) {
        double angle = index_angle(k), aim[2] = {target(k) + integral, target(k)};
        double measured[2];
        int trials[2];
        for (int loop = 0; loop < 2; loop++) {
            tendon_simulator *model = sim[2 * loop], *plant = sim[2 * loop + 1];
            tendon_status s = control_period(model, aim[loop], angle, &amplitude[loop], &trials[loop]);
            if (s != TENDON_OK) return fail(s, model, "control");
            if ((s = step_at(plant, amplitude[loop], angle, &measured[loop])) != TENDON_OK) return fail(s, plant, "plant");
            double e = measured[loop] - target(k);
            squared[loop] += e * e;
        }
        /* The measured error of this period corrects the next period's aim (bounded: no
           wind-up while the amplitude is at its limit). */
        integral += INTEGRAL_GAIN * (target(k) - measured[0]);
        integral = fmax(-30.0, fmin(30.0, integral));
        /* The inputs with 17 digits (every double reads back exactly), the forces (floats
           inside) with 9. */
        printf("ctl,%d,%.9g,%.9g,%.9g,%.17g,%.17g,%d,%.17g\n", k, target(k), measured[0], measured[1],
               amplitude[0], amplitude[1], trials[0], angle);
    }
    printf("rms_closed_N=%.6f\n", sqrt(squared[0] / PERIODS));
    printf("rms_open_N=%.6f\n", sqrt(squared[1] / PERIODS));
    return 0;
}
