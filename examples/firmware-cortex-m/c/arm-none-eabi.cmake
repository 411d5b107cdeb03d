# CMake toolchain file for the tendon firmware with the GNU Arm Embedded toolchain
# (Debian: gcc-arm-none-eabi, libnewlib-arm-none-eabi):
#   cmake -S examples/firmware-cortex-m/c -B build-fw \
#     -DCMAKE_TOOLCHAIN_FILE=$PWD/examples/firmware-cortex-m/c/arm-none-eabi.cmake \
#     -DTENDON_CPU=cortex-m4 -DTENDON_LIB=<libtendon.a built for the matching target>
# TENDON_CPU: cortex-m4 or cortex-m7 (thumbv7em-none-eabihf: hard float, single-precision
# FPU), cortex-m0 or cortex-m0plus (thumbv6m-none-eabi: soft float). The float ABI must be
# the Rust target's: a hard-float object and a soft-float one do not link ("uses VFP
# register arguments"). The toolchain file must be given as an absolute path, and each CPU
# needs a build directory of its own (CMake keeps a directory's first flags).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
# No host program can run: CMake's compiler check builds a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(TENDON_CPU cortex-m4 CACHE STRING "cortex-m4, cortex-m7 (hard float), cortex-m0, cortex-m0plus (soft float)")
if(TENDON_CPU STREQUAL "cortex-m4")
  set(_tendon_cpu_flags "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
elseif(TENDON_CPU STREQUAL "cortex-m7")
  set(_tendon_cpu_flags "-mcpu=cortex-m7 -mthumb -mfloat-abi=hard -mfpu=fpv5-sp-d16")
elseif(TENDON_CPU STREQUAL "cortex-m0" OR TENDON_CPU STREQUAL "cortex-m0plus")
  set(_tendon_cpu_flags "-mcpu=${TENDON_CPU} -mthumb -mfloat-abi=soft")
else()
  message(FATAL_ERROR "TENDON_CPU = ${TENDON_CPU}: cortex-m4, cortex-m7, cortex-m0 or cortex-m0plus")
endif()
set(CMAKE_C_FLAGS_INIT "${_tendon_cpu_flags}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_tendon_cpu_flags}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
