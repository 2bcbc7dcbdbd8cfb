#!/usr/bin/env bash
# Renders the examples in a real window under Xvfb with Mesa's software Vulkan (no GPU needed) and
# writes their screenshots as PNG files into DIR:
#   minimal.png    the minimal example (the flag)
#   game.png       the character example, the game (idle, the sword in the hand, a foot on the
#                  hill's slope, the left arm aiming up and left)
#   walk.png       the game with the player walking right (the walk clip), the left arm aiming
#                  down and back
#   centre.png     the game with the pointer in the middle of the window (where Xvfb or a window
#                  manager puts it at launch): the arm raised on its own side, nothing folded
#   editor.png     the character example, the editor open on a prepared pose, overlays on
#   crowd.png      16 characters on screen; the frame time is printed
#   layered.png    the layered character, its left arm (a part of its own) swung across the chest
#                  toward a point right of the player
#   layered-cap.png the layered character walking right in its `cap` skin (HARMONIC_CAGE_SKIN)
#   editor-flag.png the editor example opened on another file (assets/flag.cage.ron)
#   scripts/screenshots.sh DIR
# Time advances 1/60 s per frame in this mode, so the pictures are the same on every machine.
# Needs: xvfb xauth mesa-vulkan-drivers (Debian packages; .ci/run installs them). The check of the
# pictures: HARMONIC_CAGE_SCREENSHOTS=DIR cargo test --locked --workspace --test it -- --ignored screenshots
set -euo pipefail
out=${1:?usage: scripts/screenshots.sh DIR}
mkdir -p "$out"
out=$(cd "$out" && pwd)
cd "$(dirname "$0")/.."
# Build exactly what the test command builds (examples included, uplifted to target/debug/examples):
# Cargo unifies features over the targets it builds, so a narrower `cargo build --examples` would
# pick a different feature set and rebuild Bevy (15 minutes here) right after the tests.
cargo test --locked --workspace --no-run
# Wherever cargo puts its output (`CARGO_TARGET_DIR`, a config's `build.target-dir`): ask it.
target=$(cargo metadata --locked --format-version 1 --no-deps |
  sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')
examples="${target:?cargo metadata named no target directory}/debug/examples"

shoot() { # NAME EXAMPLE FRAMES [VAR=VALUE...]
  local name=$1 example=$2 frames=$3
  shift 3
  env "$@" HARMONIC_CAGE_FRAMES="$frames" HARMONIC_CAGE_SCREENSHOT="$out/$name.png" \
    xvfb-run -a -s "-screen 0 1280x720x24" "$examples/$example" 2>"$out/$name.log" \
    | tee "$out/$name.txt"
  test -s "$out/$name.png" || { echo "no screenshot for $name; log:" >&2; tail -n 30 "$out/$name.log" >&2; exit 1; }
  echo "wrote $out/$name.png"
}

shoot minimal minimal 60
shoot game character 90 HARMONIC_CAGE_AIM=-420,40
shoot walk character 75 HARMONIC_CAGE_WALK=1 HARMONIC_CAGE_AIM=-300,-250
shoot centre character 90 HARMONIC_CAGE_POINTER=640,360
shoot editor character 90 HARMONIC_CAGE_EDITOR=demo
shoot crowd character 150 HARMONIC_CAGE_CHARACTERS=16
shoot layered character 90 HARMONIC_CAGE_LAYERED=1 HARMONIC_CAGE_AIM=-120,-50
shoot layered-cap character 75 HARMONIC_CAGE_LAYERED=1 HARMONIC_CAGE_SKIN=cap HARMONIC_CAGE_WALK=1 HARMONIC_CAGE_AIM=-300,-250
shoot editor-flag editor 60 HARMONIC_CAGE_OPEN="$PWD/assets/flag.cage.ron"
