#!/usr/bin/env bash
# Checks the one-way order of libprobe's modules (docs/ARCHITECTURE.md): a module's sources
# (libprobe/src/<module>/) and public headers (libprobe/include/probe/<module>/) include only
# the modules it stands on, by either path ("probe/<module>/..." or "../<module>/..."). Run by
# ctest (module_order); names every include that breaks the order, and a module missing here.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root/libprobe"

# Each module and the modules below it, as docs/ARCHITECTURE.md draws them:
# core <- ball <- layout <- lighting, display; core, ball <- assemble; core, ball, layout,
# assemble <- simulate. oiio is the OpenImageIO module, built on core alone.
declare -A below=(
  [core]=""
  [oiio]="core"
  [ball]="core"
  [layout]="core ball"
  [assemble]="core ball"
  [simulate]="core ball layout assemble"
  [lighting]="core ball layout"
  [display]="core ball layout"
)

status=0
for dir in src/*/ include/probe/*/; do
  module="$(basename "$dir")"
  if [[ ! -v below[$module] ]]; then
    echo "check-includes: libprobe/$dir is no module of scripts/check-includes.sh: give it its place" >&2
    status=1
    continue
  fi
  for other in "${!below[@]}"; do
    [[ "$other" == "$module" || " ${below[$module]} " == *" $other "* ]] && continue
    if hits="$(grep -rnE "^[[:space:]]*#[[:space:]]*include[[:space:]]*\"(probe|\.\.)/$other/" "$dir")"; then
      while IFS= read -r hit; do
        echo "check-includes: $module includes $other, above it: libprobe/$hit" >&2
      done <<<"$hits"
      status=1
    fi
  done
done
if [[ $status -eq 0 ]]; then echo "check-includes: every module includes only the modules below it"; fi
exit $status
