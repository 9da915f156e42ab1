# One place for warning and sanitizer flags, applied to probe's own targets only
# (third-party headers come in through imported targets, which CMake treats as SYSTEM).
add_library(probe_build_flags INTERFACE)
add_library(probe::build_flags ALIAS probe_build_flags)
target_compile_options(probe_build_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor
  $<$<BOOL:${PROBE_WERROR}>:-Werror>)
# GCC 12 at -O2/-O3 reports a false -Wrestrict inside std::string's operator+ ("c" + str),
# GCC bug 105329, fixed in GCC 13.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(probe_build_flags INTERFACE -Wno-restrict)
endif()

if(PROBE_SANITIZE)
  target_compile_options(probe_build_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(probe_build_flags INTERFACE -fsanitize=address,undefined)
endif()
