#!/usr/bin/env bash
# Renders the examples in a real window under Xvfb with Mesa's software Vulkan (no GPU needed) and
# writes their screenshots as PNG files into DIR.
#   scripts/screenshots.sh DIR
# Needs: xvfb xauth mesa-vulkan-drivers (Debian packages; .ci/run installs them).
set -euo pipefail
out=${1:?usage: scripts/screenshots.sh DIR}
mkdir -p "$out"
out=$(cd "$out" && pwd)
cd "$(dirname "$0")/.."
cargo build --locked -p harmonic_cage_examples --examples
for example in minimal; do
  HARMONIC_CAGE_FRAMES=60 HARMONIC_CAGE_SCREENSHOT="$out/$example.png" \
    xvfb-run -a -s "-screen 0 1280x720x24" "target/debug/examples/$example"
  echo "wrote $out/$example.png"
done
