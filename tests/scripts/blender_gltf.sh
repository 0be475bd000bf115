#!/usr/bin/env bash
# Blender's glTF importer loads our GLB export: an armature of the 22 SMPL bones with its
# animation and the skinned body, moving like the npz joints (within 1 cm).
# Args: path to the stmc binary, a scratch folder. Exit 77 (skip) without Blender.
set -euo pipefail
stmc=$1
dir=$2
here=$(cd "$(dirname "$0")" && pwd)
. "$here/blender_common.bash"
blender_test_setup "$dir"
pairs=()
add_demo_pairs "$stmc" "$dir" glb 60
run_blender_check "$here/blender_gltf_check.py" "$dir" "${pairs[@]}"
