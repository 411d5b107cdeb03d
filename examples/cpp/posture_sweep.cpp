// The posture sweep of examples/c in C++: the same CSV, with RAII-free caller-owned
// storage (std::aligned_storage is deprecated; alignas on a byte array instead).
//
//   g++ -std=c++17 -Wall -Wextra -Werror posture_sweep.cpp $(pkg-config --cflags --libs tendon)
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <tendon.h>

namespace {

alignas(TENDON_STORAGE_ALIGN) unsigned char storage[TENDON_STORAGE_SIZE];

void check(tendon_status s, const tendon_simulator *sim, const char *what) {
    if (s != TENDON_OK) {
        std::string msg = std::string(what) + ": " + tendon_status_message(s);
        if (sim && tendon_last_message(sim)) msg += std::string(": ") + tendon_last_message(sim);
        throw std::runtime_error(msg);
    }
}

}  // namespace

int main(int argc, char **argv) {
    try {
        tendon_simulator *sim = nullptr;
        check(argc > 1 ? tendon_init_file(storage, sizeof storage, argv[1], nullptr, &sim)
                       : tendon_init_builtin(storage, sizeof storage, TENDON_MODEL_THESIS_PDM, nullptr, &sim),
              nullptr, "init");
        tendon_counts n{};
        check(tendon_get_counts(sim, &n), sim, "counts");
        std::printf("toe1_deg,toe2_deg");
        for (uint32_t e = 0; e < n.elements; e++) std::printf(",force%u", static_cast<unsigned>(e));
        for (uint32_t j = 0; j < n.joints; j++) std::printf(",torque%u", static_cast<unsigned>(j));
        std::printf(",iterations\n");
        for (double toe2 : {-30.0, 0.0, 60.0}) {
            for (int a = -30; a <= 60; a += 5) {
                const double deg = 3.14159265358979323846 / 180.0;
                check(tendon_set_joint_angle(sim, 0, a * deg), sim, "toe1 angle");
                check(tendon_set_joint_angle(sim, 1, toe2 * deg), sim, "toe2 angle");
                check(tendon_refresh(sim), sim, "refresh");
                std::printf("%d,%g", a, toe2);
                for (uint32_t e = 0; e < n.elements; e++) {
                    double f = 0;
                    check(tendon_get_element_force(sim, e, &f), sim, "force");
                    std::printf(",%.17g", f);
                }
                for (uint32_t j = 0; j < n.joints; j++) {
                    double t = 0;
                    check(tendon_get_joint_torque(sim, j, &t), sim, "torque");
                    std::printf(",%.17g", t);
                }
                tendon_solver_info info{};
                check(tendon_get_solver_info(sim, &info), sim, "solver");
                std::printf(",%u\n", static_cast<unsigned>(info.iterations));
            }
        }
        if (tendon_set_joint_angle(sim, 0, NAN) != TENDON_NOT_FINITE) return 2;
        if (tendon_step(sim, -1.0) != TENDON_OUT_OF_RANGE) return 2;
        check(tendon_step(sim, 1e-3), sim, "step after refusals");
    } catch (const std::exception &e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
