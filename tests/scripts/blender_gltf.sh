#!/usr/bin/env bash
# Blender's glTF importer loads our GLB export: an armature of the 22 SMPL bones with its
# animation and the skinned body, moving like the npz joints (within 1 cm).
# Args: path to the stmc binary, a scratch folder. Exit 77 (skip) without Blender.
set -euo pipefail
stmc=$1
dir=$2
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v blender > /dev/null 2>&1; then
  echo "SKIP: blender is not installed (Debian: apt-get install blender)"
  exit 77
fi
rm -rf "$dir" && mkdir -p "$dir"
pairs=()
for demo in walk wave; do
  "$stmc" export -q --demo "$demo" --frames 60 -o "$dir/$demo.glb" -o "$dir/$demo.npz"
  pairs+=("$dir/$demo.glb" "$dir/$demo.npz")
done
rc=0
blender -b --factory-startup --python-exit-code 1 --python "$here/blender_gltf_check.py" \
  -- "${pairs[@]}" > "$dir/blender.log" 2>&1 || rc=$?
grep -E "^\[ blender \]|Error|Traceback|File \"|assert" "$dir/blender.log" || true
if [ "$rc" -ne 0 ]; then
  echo "FAIL: blender exited with $rc (log: $dir/blender.log)"
  exit 1
fi
