#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz) with clang under ASan + UBSan into build/fuzz and
# runs each over its seed corpus (tests/fuzz/corpus/<target>/) and then for a time budget.
# Fails on any crash, sanitizer report, broken promise (abort), timeout or out-of-memory.
#
#   scripts/fuzz.sh                      every target, PROBE_FUZZ_SECONDS (default 20) each
#   PROBE_FUZZ_SECONDS=600 scripts/fuzz.sh fuzz_convert fuzz_image_exr
#   PROBE_FUZZ_JOBS=1 scripts/fuzz.sh    one target at a time (default: nproc side by side)
#   PROBE_FUZZ_SEED=0 scripts/fuzz.sh    libFuzzer's own random seed per run (default: seed 1, so that
#                                        the test command's runs are reproducible: the same build
#                                        and corpus try the same inputs in the same order; explore
#                                        with random seeds and longer budgets by hand)
#   PROBE_FUZZ_REPLAY_ONLY="fuzz_a fuzz_b" scripts/fuzz.sh  these targets only replay their corpus
#                                        (no time budget): for a target whose library has a known
#                                        blow-up that probe cannot refuse (tests/fuzz/upstream/README.md);
#                                        none today
#
# New inputs that libFuzzer finds go to build/fuzz/corpus-new/<target>/ (never into the
# committed corpus); crashing inputs to build/fuzz/artifacts/<target>/, logs to
# build/fuzz/logs/<target>.log. Reproduce one with: build/fuzz/fuzz/<target> <file>.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build/fuzz"
seconds="${PROBE_FUZZ_SECONDS:-20}"
jobs="${PROBE_FUZZ_JOBS:-$(nproc)}"
replay_only="${PROBE_FUZZ_REPLAY_ONLY-}"
seed="${PROBE_FUZZ_SEED:-1}"
corpus="$root/tests/fuzz/corpus"

if ! command -v clang++ >/dev/null 2>&1; then
  echo "fuzz: clang++ not found" >&2
  exit 1
fi

"$root/scripts/install-deps.sh"
echo "== Fuzz build (clang, libFuzzer, ASan + UBSan) in $build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g" \
  -DPROBE_FUZZ=ON -DPROBE_SANITIZE=ON -DPROBE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --target probe_fuzz

if [ $# -gt 0 ]; then
  targets=("$@")
else
  targets=()
  for d in "$corpus"/*/; do targets+=("$(basename "$d")"); done
fi

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:print_suppressions=0"

run_one() {
  local t="$1"
  local bin="$build/fuzz/$t"
  [ -x "$bin" ] || { echo "fuzz: no target $t" >&2; return 1; }
  mkdir -p "$build/corpus-new/$t" "$build/artifacts/$t" "$build/logs"
  local log="$build/logs/$t.log"
  local dict=()
  [ -f "$root/tests/fuzz/$t.dict" ] && dict=("-dict=$root/tests/fuzz/$t.dict")
  local budget=(-max_total_time="$seconds")
  # Targets whose decoders have a known upstream blow-up probe cannot refuse replay their corpus
  # only: fuzzing them would re-find it within seconds.
  case " $replay_only " in *" $t "*) budget=(-runs=0) ;; esac
  if "$bin" -seed="$seed" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=30 "${budget[@]}" \
      -print_final_stats=1 "${dict[@]}" -artifact_prefix="$build/artifacts/$t/" \
      "$build/corpus-new/$t" "$corpus/$t" >"$log" 2>&1; then
    local stats
    stats="$(grep -E '^#[0-9]+.*(DONE|pulse|NEW|REDUCE|INITED)' "$log" | tail -1 || true)"
    echo "fuzz: $t ok: ${stats}"
  else
    echo "fuzz: $t FAILED (log: $log)"
    # The harness's own message (a broken promise) comes just before libFuzzer's report.
    grep -B3 -m1 -E '(ERROR|WARNING): (libFuzzer|AddressSanitizer|LeakSanitizer)|runtime error' "$log" | sed 's/^/    /'
    grep -E 'SUMMARY: |Test unit written' "$log" | head -3 | sed 's/^/    /'
    return 1
  fi
}

echo "== Fuzzing ${#targets[@]} targets, ${seconds} s each, $jobs at a time"
start=$SECONDS
rm -f "$build"/logs/*.status
for t in "${targets[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do sleep 0.2; done
  # Each run records its own result: `wait PID` cannot be trusted once `jobs` has reaped it.
  ( status=failed; if run_one "$t"; then status=ok; fi; echo "$status" >"$build/logs/$t.status" ) &
done
wait
echo "fuzz: $(( SECONDS - start )) s"
failed=()
for t in "${targets[@]}"; do
  [ "$(cat "$build/logs/$t.status" 2>/dev/null)" = ok ] || failed+=("$t")
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: ${#failed[@]} target(s) failed: ${failed[*]}" >&2
  exit 1
fi
