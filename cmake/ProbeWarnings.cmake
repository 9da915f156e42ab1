# One place for warning and sanitizer flags, applied to probe's own targets only
# (third-party headers come in through imported targets, which CMake treats as SYSTEM).
add_library(probe_build_flags INTERFACE)
add_library(probe::build_flags ALIAS probe_build_flags)
target_compile_options(probe_build_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wnon-virtual-dtor
  $<$<BOOL:${PROBE_WERROR}>:-Werror>)
# Shadowed locals: GCC's -Wshadow=local; Clang's nearest is -Wshadow-uncaptured-local.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(probe_build_flags INTERFACE -Wshadow=local)
elseif(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_options(probe_build_flags INTERFACE -Wshadow-uncaptured-local)
endif()
# GCC 12 at -O2/-O3 reports a false -Wrestrict inside std::string's operator+ ("c" + str),
# GCC bug 105329, fixed in GCC 13.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(probe_build_flags INTERFACE -Wno-restrict)
endif()

if(PROBE_SANITIZE)
  target_compile_options(probe_build_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(probe_build_flags INTERFACE -fsanitize=address,undefined)
  # Code that would hide a sanitizer's report (apps/probe/quiet_stderr.h) checks this.
  target_compile_definitions(probe_build_flags INTERFACE PROBE_SANITIZED=1)
endif()

# Fuzzing builds (tests/fuzz): coverage instrumentation for libFuzzer in every probe target;
# only the fuzz targets themselves link libFuzzer's main (-fsanitize=fuzzer).
if(PROBE_FUZZ)
  target_compile_options(probe_build_flags INTERFACE -fsanitize=fuzzer-no-link)
  target_link_options(probe_build_flags INTERFACE -fsanitize=fuzzer-no-link)
endif()
