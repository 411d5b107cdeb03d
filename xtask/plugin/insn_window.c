/* A QEMU TCG plugin that counts the guest instructions of every call of one function: a
 * window opens when the instruction at `start` (the function's entry) executes and closes
 * when one of the `end` addresses (the return sites of its calls) does, and each window's
 * count is printed at exit. `cargo xtask size-report --insns` builds it and reads it.
 *
 *   qemu-system-arm ... -plugin libinsn_window.so,start=0xe4,end=0x434 -d plugin -kernel fw.elf
 *   prints: insn_window: calls=61 counts 4972 11252 ...
 *
 * QEMU 7.2's plugin API, version 1. Debian ships the plugin support but not its header, so
 * the few declarations used are written out here, as docs/devel/tcg-plugins.rst and
 * include/qemu/qemu-plugin.h of QEMU 7.2 give them. */
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *insn);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *insn, qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void *userdata);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

#define MOST_ENDS 16
#define MOST_CALLS 100000

/* One vCPU (the Cortex-M boards have one), so no locking. */
static uint64_t start = UINT64_MAX, ends[MOST_ENDS];
static int n_ends;
static bool open_window;
static uint64_t count, counts[MOST_CALLS];
static size_t calls, dropped;

/* Every instruction: close a window at an end, open one at the start, count inside. */
static void executed(unsigned int vcpu, void *userdata) {
    (void)vcpu;
    uint64_t pc = (uint64_t)(uintptr_t)userdata;
    if (open_window) {
        for (int i = 0; i < n_ends; i++) {
            if (pc == ends[i]) {
                open_window = false;
                if (calls < MOST_CALLS) counts[calls++] = count;
                else dropped++;
                break;
            }
        }
    }
    if (!open_window && pc == start) {
        open_window = true;
        count = 0;
    }
    if (open_window) count++;
}

static void translated(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    for (size_t i = 0; i < n; i++) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        uint64_t pc = qemu_plugin_insn_vaddr(insn);
        qemu_plugin_register_vcpu_insn_exec_cb(insn, executed, QEMU_PLUGIN_CB_NO_REGS, (void *)(uintptr_t)pc);
    }
}

static void report(qemu_plugin_id_t id, void *userdata) {
    (void)id;
    (void)userdata;
    char line[64];
    snprintf(line, sizeof line, "insn_window: calls=%zu%s counts", calls, dropped ? " (more dropped)" : "");
    qemu_plugin_outs(line);
    for (size_t i = 0; i < calls; i++) {
        snprintf(line, sizeof line, " %llu", (unsigned long long)counts[i]);
        qemu_plugin_outs(line);
    }
    qemu_plugin_outs("\n");
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const void *info, int argc,
                                                               char **argv) {
    (void)info;
    for (int i = 0; i < argc; i++) {
        /* Addresses in hex, with or without 0x (as nm prints them); the low bit of a Thumb
           function's symbol is not part of its address. */
        if (!strncmp(argv[i], "start=", 6)) {
            start = strtoull(argv[i] + 6, NULL, 16) & ~1ull;
        } else if (!strncmp(argv[i], "end=", 4) && n_ends < MOST_ENDS) {
            ends[n_ends++] = strtoull(argv[i] + 4, NULL, 16) & ~1ull;
        } else {
            fprintf(stderr, "insn_window: unknown argument %s (start=ADDR, end=ADDR ...)\n", argv[i]);
            return 1;
        }
    }
    if (start == UINT64_MAX || n_ends == 0) {
        fprintf(stderr, "insn_window: needs start=ADDR and at least one end=ADDR\n");
        return 1;
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, translated);
    qemu_plugin_register_atexit_cb(id, report, NULL);
    return 0;
}
