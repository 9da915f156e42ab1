#!/usr/bin/env bash
# The README's second command (and what .ci/run calls): install what is needed, check the
# formatting, build in Release, run the whole test suite; then build again under AddressSanitizer and
# UndefinedBehaviorSanitizer and run the unit tests and the bad-input integration tests there.
# Where clang++ is installed: a clang build (warnings as errors) and its unit tests, then the
# libFuzzer targets over their corpora for a short time each (scripts/fuzz.sh).
# The tests read ../shared/data beside the checkout.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="$(nproc)"

"$root/scripts/install-deps.sh"
echo "== Formatting (.clang-format, clang-format 14)"
"$root/scripts/check-format.sh"

echo "== Release build and tests"
"$root/scripts/build.sh" "$root/build/release"
ctest --test-dir "$root/build/release" --output-on-failure --parallel "$jobs"

echo "== ASan + UBSan build and tests"
# -O1 -g1 without NDEBUG: asserts on, line numbers in reports, and half the compile time of -O2 -g.
"$root/scripts/build.sh" "$root/build/asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" -DPROBE_SANITIZE=ON -DPROBE_BUILD_BENCHMARKS=OFF \
  -DPROBE_BUILD_GL_TESTS=OFF
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:print_suppressions=0"
# Every unit test; of the integration tests (whole `probe` runs, which the Release stage runs
# all of), those that feed the commands bad, hostile or refused input, where memory errors hide.
# The end-to-end accuracy runs cost 320 of the 500 s the integration tests took here under ASan.
bad_input="Bad|Hostile|Refus|Usage|Truncat|NoBall|Corrupt"
ctest --test-dir "$root/build/asan" --output-on-failure --parallel "$jobs" -L unit
ctest --test-dir "$root/build/asan" --output-on-failure --parallel "$jobs" -L integration -LE "gl-cli" -R "$bad_input"
# The commands that load the GL driver: leak detection off (see tests/integration/CMakeLists.txt).
ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0" \
  ctest --test-dir "$root/build/asan" --output-on-failure --parallel "$jobs" -L "gl-cli" -R "$bad_input"

if command -v clang++ >/dev/null 2>&1; then
  echo "== Clang build (warnings as errors) and unit tests"
  # The library, the apps and the unit tests (the GCC build checks the other tests' warnings).
  "$root/scripts/build.sh" "$root/build/clang" -DCMAKE_CXX_COMPILER=clang++ -DPROBE_BUILD_BENCHMARKS=OFF \
    -DPROBE_BUILD_INTEGRATION_TESTS=OFF -DPROBE_BUILD_GL_TESTS=OFF
  ctest --test-dir "$root/build/clang" --output-on-failure --parallel "$jobs" -L unit
  echo "== Fuzzing (libFuzzer, ASan + UBSan): scripts/fuzz.sh"
  # 8 s a target here (every target replays its whole corpus first): the test command stays under
  # 25 minutes on the 2-core machine; scripts/fuzz.sh alone defaults to 20 s, and longer budgets
  # are for exploring by hand.
  PROBE_FUZZ_SECONDS="${PROBE_FUZZ_SECONDS:-8}" "$root/scripts/fuzz.sh"
else
  echo "== clang++ not found: no clang build, no fuzzing"
fi
