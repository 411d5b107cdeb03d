# The C posture sweep built against the installed tendon package:
#   cmake -S examples/c -B build -DCMAKE_PREFIX_PATH=<prefix of cargo xtask capi-install>
#   cmake --build build
cmake_minimum_required(VERSION 3.13)
project(tendon_posture_sweep C)
find_package(tendon 0.1 REQUIRED)
add_executable(posture_sweep posture_sweep.c)
target_compile_options(posture_sweep PRIVATE -std=c11 -Wall -Wextra -Werror)
target_link_libraries(posture_sweep PRIVATE tendon::tendon)
add_executable(posture_sweep_static posture_sweep.c)
target_compile_options(posture_sweep_static PRIVATE -std=c11 -Wall -Wextra -Werror)
target_link_libraries(posture_sweep_static PRIVATE tendon::tendon_static)
