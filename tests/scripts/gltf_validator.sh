#!/usr/bin/env bash
# The Khronos glTF validator finds no errors and no warnings in our GLB export of the demo
# motions (it prints infos and hints, which do not fail the test).
# Args: path to the stmc binary, a scratch folder. Exit 77 (skip) without node or the validator
# (install it with `npm ci --prefix tools/gltf`, done by scripts/setup.sh).
set -euo pipefail
stmc=$1
dir=$2
here=$(cd "$(dirname "$0")" && pwd)
tools=$here/../../tools/gltf
if ! command -v node > /dev/null 2>&1; then
  echo "SKIP: node is not installed (Debian: apt-get install nodejs npm)"
  exit 77
fi
if [ ! -f "$tools/node_modules/gltf-validator/package.json" ]; then
  echo "SKIP: gltf-validator is not installed (run: npm ci --prefix tools/gltf)"
  exit 77
fi
rm -rf "$dir" && mkdir -p "$dir"
files=()
for demo in walk wave; do
  "$stmc" export -q --demo "$demo" -o "$dir/$demo.glb"
  files+=("$dir/$demo.glb")
done
"$stmc" export -q --demo walk --frames 1 -o "$dir/one_frame.glb"
files+=("$dir/one_frame.glb")
node "$tools/validate.js" "${files[@]}"
