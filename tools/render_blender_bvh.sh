#!/usr/bin/env bash
# Regenerates docs/images/blender_bvh_import.png: the demo walk exported by `stmc export` as
# BVH, imported by Blender (headless, Workbench engine) and drawn at a few frames.
# Usage: tools/render_blender_bvh.sh [path/to/stmc] [out.png]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
stmc=${1:-$root/build/stmc}
out=${2:-$root/docs/images/blender_bvh_import.png}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$stmc" export -q --demo walk --frames 120 -o "$tmp/walk.bvh"
blender -b --factory-startup --python "$root/tools/blender_render_bvh.py" -- "$tmp/walk.bvh" "$out" 7 \
  > "$tmp/blender.log" 2>&1 || { tail -30 "$tmp/blender.log"; exit 1; }
grep -E "^\[ render" "$tmp/blender.log"
ls -l "$out"
