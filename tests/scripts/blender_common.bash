# Sourced by the Blender client tests (blender_bvh.sh, blender_gltf.sh); not a test itself (the
# tests are tests/scripts/*.sh).

# Exit 77 (ctest's skip) when Blender is not installed.
require_blender() {
  if ! command -v blender > /dev/null 2>&1; then
    echo "SKIP: blender is not installed (Debian: apt-get install blender)"
    exit 77
  fi
}

# run_blender_check SCRIPT DIR ARGS...: runs SCRIPT inside `blender -b` with ARGS after "--",
# shows its "[ blender ]" lines and any error (not Blender's chatter; the full log stays in
# DIR/blender.log) and fails the test when the script fails.
run_blender_check() {
  local script=$1 dir=$2 rc=0
  shift 2
  blender -b --factory-startup --python-exit-code 1 --python "$script" -- "$@" \
    > "$dir/blender.log" 2>&1 || rc=$?
  grep -E "^\[ blender \]|Error|Traceback|File \"|assert" "$dir/blender.log" || true
  if [ "$rc" -ne 0 ]; then
    echo "FAIL: blender exited with $rc (log: $dir/blender.log)"
    exit 1
  fi
}
