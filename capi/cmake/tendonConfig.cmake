# CMake package for the tendon C library: find_package(tendon) then link tendon::tendon
# (shared) or tendon::tendon_static. Installed by `cargo xtask capi-install --prefix P`
# as P/lib/cmake/tendon/tendonConfig.cmake.
get_filename_component(_tendon_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)

if(NOT TARGET tendon::tendon)
  add_library(tendon::tendon SHARED IMPORTED)
  set_target_properties(tendon::tendon PROPERTIES
    IMPORTED_LOCATION "${_tendon_prefix}/lib/libtendon.so"
    INTERFACE_INCLUDE_DIRECTORIES "${_tendon_prefix}/include"
    INTERFACE_COMPILE_DEFINITIONS "TENDON_HOSTED")
  add_library(tendon::tendon_static STATIC IMPORTED)
  set_target_properties(tendon::tendon_static PROPERTIES
    IMPORTED_LOCATION "${_tendon_prefix}/lib/libtendon.a"
    INTERFACE_INCLUDE_DIRECTORIES "${_tendon_prefix}/include"
    INTERFACE_COMPILE_DEFINITIONS "TENDON_HOSTED"
    INTERFACE_LINK_LIBRARIES "gcc_s;util;rt;pthread;m;dl;c")
endif()
set(tendon_FOUND TRUE)
unset(_tendon_prefix)
