// Motion files by extension: what `stmc export`, `stmc generate`, the server and programs that
// embed stmc.cpp use to read a motion and write it in several formats at once, all or nothing
// (docs/formats.md).
//   read:  .json (motion JSON), .npz (AMASS-style with joints), .bvh (SMPL names)
//   write: .bvh, .glb (glTF binary), .npz, .json
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "stmc/motion.h"

namespace stmc {

// Error(kInvalidInput) for a missing file or an unknown extension; Error(kFormat) for a broken
// file (naming the file and field).
Motion load_motion_file(const std::string& path);

// A motion JSON document held in memory (a client's copy of a result, for the server's
// POST /api/export); Error(kFormat) naming `label` and the field, as load_motion_file.
Motion parse_motion_json_text(const std::string& text, const std::string& label);

// Checks each output path before any work: a known extension, an existing folder, no path
// twice. Error(kInvalidInput) naming the path.
void check_output_paths(const std::vector<std::string>& paths);

struct MotionWriteResult {
  std::vector<std::string> warnings;  // e.g. a BVH whose fixed bones miss the joints by > 2 cm
};

// Serialises the motion for every path in memory first, then stages every file in full
// (core::write_files_atomic) before renaming them into place one after the other; if one
// fails, the files already renamed by this call are removed and the error re-thrown (a failed
// call leaves no output; an output that existed before and was already replaced is removed
// too). Killed (kill -9) while staging, it leaves neither outputs nor temporary files.
MotionWriteResult save_motion_files(const Motion& motion, const std::vector<std::string>& paths);
// The same, with one more file written in the same all-or-nothing group: `extra_path` with the
// bytes `extra` makes from the writers' result (e.g. generate's --report, which lists their
// warnings). `extra_path` must not be one of `paths`. `bones_from`: the fixed-skeleton formats
// (BVH, glTF) take their bone lengths from this motion instead (an edit on its base's skeleton:
// the kept frames are then written exactly as the base's; docs/editing.md).
MotionWriteResult save_motion_files(
    const Motion& motion, const std::vector<std::string>& paths, const std::string& extra_path,
    const std::function<std::string(const MotionWriteResult&)>& extra,
    const Motion* bones_from = nullptr);

// The bytes of one format in memory ("bvh", "glb", "npz" or "json", as the extensions), for the
// server; `label` names the output in warnings. Error(kInvalidInput) for an unknown format.
std::string serialize_motion(const Motion& motion, const std::string& format,
                             const std::string& label, MotionWriteResult* result,
                             const Motion* bones_from = nullptr);

}  // namespace stmc
