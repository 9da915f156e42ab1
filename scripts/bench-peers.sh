#!/usr/bin/env bash
# Installs the peer programs the benchmarks run beside probe (never dependencies of probe):
# Luminance HDR's command line (luminance-hdr: its anti-ghosting) and Hugin's align_image_stack
# (hugin-tools: registration of hand-held brackets). Idempotent, as scripts/install-deps.sh.
set -euo pipefail

packages=(luminance-hdr hugin-tools)
exec "$(dirname "${BASH_SOURCE[0]}")/apt-install.sh" "${packages[@]}"
