/* Every byte of a storage is defined and follows from the calls made: two storages filled
 * with different bytes (0x00, 0xff) before init are given the same calls, and after init and
 * after each call (a load of the state saved at init among them) they compare equal with
 * memcmp and have the same CRC-32. Run under
 * valgrind (cli/tests/capi_examples.rs): a byte left undefined (padding a copy carried into
 * the storage) makes memcmp or the CRC's table lookup an error. Exits 0 when all hold. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "tendon.h"

static uint32_t table[256];

static void crc_table(void) {
    for (uint32_t i = 0; i < 256; i++) {
        uint32_t c = i;
        for (int k = 0; k < 8; k++) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
}

static uint32_t crc32(const unsigned char *p, size_t n) {
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; i++) c = table[(c ^ p[i]) & 0xff] ^ (c >> 8);
    return c ^ 0xffffffffu;
}

static unsigned char *storage[2];
static tendon_simulator *sim[2];
static int failures;

static void same(const char *model, const char *after) {
    uint32_t a = crc32(storage[0], TENDON_STORAGE_SIZE), b = crc32(storage[1], TENDON_STORAGE_SIZE);
    if (memcmp(storage[0], storage[1], TENDON_STORAGE_SIZE) != 0 || a != b) {
        printf("%s: the storages differ after %s\n", model, after);
        failures++;
    } else {
        printf("%s, %s: crc32 %08x\n", model, after, (unsigned)a);
    }
}

static void run(const char *model) {
    static unsigned char state[1 << 16];
    tendon_counts c;
    tendon_get_counts(sim[0], &c);
    same(model, "init");
    for (int s = 0; s < 2; s++) {
        /* A state saved before any step (fibers at rest) loaded. */
        size_t written = 0;
        tendon_save_state(sim[s], state, sizeof state, &written);
        tendon_load_state(sim[s], state, written);
    }
    same(model, "a load of the initial state");
    for (int k = 0; k < 4; k++) {
        for (int s = 0; s < 2; s++) {
            for (uint32_t j = 0; j < c.joints; j++) tendon_set_joint_angle(sim[s], j, 0.05 * k);
            for (uint32_t e = 0; e < c.elements; e++)
                if (tendon_set_excitation(sim[s], e, 0.2 + 0.1 * k) == TENDON_OK && e > 0)
                    tendon_set_stimulation(sim[s], e, 3.0, 300.0, 40.0);
            tendon_step(sim[s], 0.01);
        }
        same(model, "a step");
    }
    for (int s = 0; s < 2; s++) {
        tendon_set_joint_angle(sim[s], 0, 0.3);
        tendon_refresh(sim[s]);
    }
    same(model, "a refresh");
    for (int s = 0; s < 2; s++) {
        tendon_step(sim[s], -1.0);
        tendon_set_joint_angle(sim[s], 99, 0.0);
    }
    same(model, "refused calls");
    for (int s = 0; s < 2; s++) {
        size_t written = 0;
        tendon_save_state(sim[s], state, sizeof state, &written);
        tendon_step(sim[s], 0.02);
        tendon_load_state(sim[s], state, written);
    }
    same(model, "a save, a step and a load");
    for (int s = 0; s < 2; s++) tendon_reset(sim[s]);
    same(model, "a reset");
    for (int s = 0; s < 2; s++) {
        tendon_step(sim[s], 0.01);
        if (tendon_check_constants(sim[s]) != TENDON_OK) failures++;
    }
    same(model, "a step and the full check");
}

int main(int argc, char **argv) {
    crc_table();
    for (int s = 0; s < 2; s++) storage[s] = aligned_alloc(TENDON_STORAGE_ALIGN, TENDON_STORAGE_SIZE);
    for (int m = 0; m <= TENDON_MODEL_HUMAN_PDM; m++) {
        char name[32];
        snprintf(name, sizeof name, "model %d", m);
        for (int s = 0; s < 2; s++) {
            memset(storage[s], s ? 0xff : 0x00, TENDON_STORAGE_SIZE);
            if (tendon_init_builtin(storage[s], TENDON_STORAGE_SIZE, (uint32_t)m, NULL, &sim[s]) != TENDON_OK) {
                printf("%s: init failed\n", name);
                return 1;
            }
        }
        run(name);
    }
    if (argc > 1) {
        for (int s = 0; s < 2; s++) {
            memset(storage[s], s ? 0xff : 0x00, TENDON_STORAGE_SIZE);
            if (tendon_init_file(storage[s], TENDON_STORAGE_SIZE, argv[1], NULL, &sim[s]) != TENDON_OK) {
                printf("%s: %s\n", argv[1], tendon_last_message(sim[s]));
                return 1;
            }
        }
        run(argv[1]);
    }
    for (int s = 0; s < 2; s++) free(storage[s]);
    return failures != 0;
}
