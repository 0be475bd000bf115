# Sourced by the Blender client tests (blender_bvh.sh, blender_gltf.sh); not a test itself (the
# tests are tests/scripts/*.sh).

# blender_test_setup DIR: exits 77 (ctest's skip) when Blender is not installed, else makes DIR
# a fresh empty folder.
blender_test_setup() {
  if ! command -v blender > /dev/null 2>&1; then
    echo "SKIP: blender is not installed (Debian: apt-get install blender)"
    exit 77
  fi
  rm -rf "$1" && mkdir -p "$1"
}

# add_demo_pairs STMC DIR EXT FRAMES: exports the walk and wave demos (FRAMES frames) as .EXT and
# .npz into DIR and appends each (motion, npz) pair to the array `pairs`.
add_demo_pairs() {
  local stmc=$1 dir=$2 ext=$3 frames=$4 demo
  for demo in walk wave; do
    "$stmc" export -q --demo "$demo" --frames "$frames" -o "$dir/$demo.$ext" -o "$dir/$demo.npz"
    pairs+=("$dir/$demo.$ext" "$dir/$demo.npz")
  done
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
