# The C firmware built with CMake (the Makefile builds the same, for the Cortex-M4F only):
#   cargo build --release -p tendon-capi --no-default-features --features single,small \
#     --target thumbv7em-none-eabihf            # or thumbv6m-none-eabi for a Cortex-M0
#   cmake -S examples/firmware-cortex-m/c -B build-fw \
#     -DCMAKE_TOOLCHAIN_FILE=$PWD/examples/firmware-cortex-m/c/arm-none-eabi.cmake \
#     -DTENDON_CPU=cortex-m4 -DTENDON_LIB=$PWD/target/thumbv7em-none-eabihf/release/libtendon.a
#   cmake --build build-fw
#   qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
#     -semihosting-config enable=on,target=native -kernel build-fw/tendon-firmware-c.elf
# (a Cortex-M0 image runs on -machine mps2-an385, a Cortex-M3, which executes ARMv6-M code).
# One build directory per CPU: CMake keeps a directory's first compiler flags.
cmake_minimum_required(VERSION 3.13)
project(tendon_firmware C)

set(TENDON_LIB "" CACHE FILEPATH "libtendon.a built for the target (--features single,small)")
if(NOT EXISTS "${TENDON_LIB}")
  message(FATAL_ERROR "TENDON_LIB = '${TENDON_LIB}': build it first (see the top of this file)")
endif()
get_filename_component(_tendon_root "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
# Where tendon.h is: the repository's capi/include, or wherever a copied template has it.
set(TENDON_INCLUDE "${_tendon_root}/capi/include" CACHE PATH "the directory holding tendon.h")
if(NOT EXISTS "${TENDON_INCLUDE}/tendon.h")
  message(FATAL_ERROR "TENDON_INCLUDE = '${TENDON_INCLUDE}' holds no tendon.h (set -DTENDON_INCLUDE=...)")
endif()

# The FES schedule (main.c) and the closed-loop FES controller (controller.c).
foreach(program IN ITEMS tendon-firmware-c tendon-controller)
  if(program STREQUAL "tendon-firmware-c")
    add_executable(${program} startup.c main.c)
  else()
    add_executable(${program} startup.c controller.c)
  endif()
  set_target_properties(${program} PROPERTIES SUFFIX ".elf")
  target_compile_options(${program} PRIVATE -std=c11 -O2 -Wall -Wextra -Werror)
  # The library's build: single precision, the small capacity (the header follows these).
  target_compile_definitions(${program} PRIVATE TENDON_SINGLE TENDON_SMALL)
  target_include_directories(${program} PRIVATE "${TENDON_INCLUDE}")
  target_link_options(${program} PRIVATE
    -T "${CMAKE_CURRENT_LIST_DIR}/mps2-an386.ld"
    --specs=rdimon.specs -nostartfiles -Wl,--gc-sections -Wl,--no-warn-rwx-segments)
  target_link_libraries(${program} PRIVATE "${TENDON_LIB}" m)
endforeach()
