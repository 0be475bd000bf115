#!/usr/bin/env bash
# Regenerates docs/images/blender_bvh_import.png: the demo walk exported by `stmc export` as
# BVH, imported by Blender (headless, Workbench engine) and drawn at a few frames.
# Usage: tools/render_blender_bvh.sh [path/to/stmc] [out.png] [in.bvh [n_poses]]
#   with in.bvh: renders that BVH instead of the demo walk (e.g. a `stmc generate` output; the
#   picture of the shipped model's walk + wave in docs/ is made this way).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
stmc=${1:-$root/build/stmc}
out=${2:-$root/docs/images/blender_bvh_import.png}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
bvh=${3:-}
poses=${4:-7}
if [ -z "$bvh" ]; then
  "$stmc" export -q --demo walk --frames 120 -o "$tmp/walk.bvh"
  bvh=$tmp/walk.bvh
fi
blender -b --factory-startup --python "$root/tools/blender_render_bvh.py" -- "$bvh" "$out" "$poses" \
  > "$tmp/blender.log" 2>&1 || { tail -30 "$tmp/blender.log"; exit 1; }
grep -E "^\[ render" "$tmp/blender.log"
ls -l "$out"
