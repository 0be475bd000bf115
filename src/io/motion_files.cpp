#include "stmc/motion_files.h"

#include <cstdio>
#include <filesystem>

#include "core/file_util.h"
#include "io/amass_npz.h"
#include "io/bvh_motion.h"
#include "io/bvh_reader.h"
#include "io/bvh_writer.h"
#include "io/gltf_writer.h"
#include "io/motion_json.h"
#include "stmc/error.h"

namespace stmc {

// The public functions (stmc/motion_files.h) over the readers and writers of this module.
using namespace io;

namespace {

constexpr double kBvhWarnErrorM = 0.02;  // m, fixed-skeleton formats (BVH, glTF)

// Fixed-skeleton formats (BVH, glTF) cannot follow bone lengths that vary over time: say so when
// the written skeleton misses the motion's joints by more than kBvhWarnErrorM.
void warn_fixed_skeleton_error(const char* format, double max_error_m, const std::string& path,
                               MotionWriteResult& result) {
  if (max_error_m <= kBvhWarnErrorM) return;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%s: %s joints differ from the motion's by up to %.1f cm (its bone lengths "
                "vary over time; the %s skeleton has fixed bones)",
                path.c_str(), format, 100 * max_error_m, format);
  result.warnings.emplace_back(buf);
}

std::string serialize(const Motion& m, const std::string& path, MotionWriteResult& result,
                      const Motion* bones_from = nullptr) {
  const std::string ext = core::file_extension(path);
  if (ext == "bvh") {
    BvhWriteReport report;
    std::string text = write_bvh(m, &report, bones_from);
    warn_fixed_skeleton_error("BVH", report.max_joint_error_m, path, result);
    return text;
  }
  if (ext == "glb") {
    GltfWriteReport report;
    std::string bytes = write_glb(m, &report, bones_from);
    warn_fixed_skeleton_error("glTF", report.max_joint_error_m, path, result);
    return bytes;
  }
  if (ext == "npz") return motion_to_amass_npz(m).serialize(true);
  if (ext == "json") return write_motion_json(m);
  throw_internal("save_motion_files: unchecked extension '" + ext + "'");
}

}  // namespace

std::string serialize_motion(const Motion& motion, const std::string& format,
                             const std::string& label, MotionWriteResult* result,
                             const Motion* bones_from) {
  if (format != "bvh" && format != "glb" && format != "npz" && format != "json")
    throw_invalid("unknown motion format '" + format + "' (expected bvh, glb, npz or json)");
  MotionWriteResult local;
  MotionWriteResult& r = result != nullptr ? *result : local;
  // serialize() picks the writer from the extension and names `label` in its warnings.
  return serialize(motion, label.empty() ? "motion." + format : label + "." + format, r,
                   bones_from);
}

Motion parse_motion_json_text(const std::string& text, const std::string& label) {
  return parse_motion_json(text, label);
}

Motion load_motion_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw_invalid(path + ": no such file (the input must be a motion .json, .npz or .bvh)");
  const std::string ext = core::file_extension(path);
  if (ext == "json") return load_motion_json(path);
  if (ext == "npz") return load_amass_npz(path);
  if (ext == "bvh") return motion_from_smpl_bvh(load_bvh(path), path);
  throw_invalid(path + ": unknown input format '." + ext +
                "' (expected a motion .json, an AMASS-style .npz or a .bvh written by stmc)");
}

void check_output_paths(const std::vector<std::string>& paths) {
  if (paths.empty()) throw_invalid("no output: give at least one file (.bvh, .glb, .npz or .json)");
  namespace fs = std::filesystem;
  for (size_t i = 0; i < paths.size(); ++i) {
    const std::string ext = core::file_extension(paths[i]);
    if (ext != "bvh" && ext != "glb" && ext != "npz" && ext != "json")
      throw_invalid(paths[i] + ": unknown output format '." + ext +
                    "' (expected .bvh, .glb, .npz or .json)");
    const auto parent = fs::path(paths[i]).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
      throw_invalid(paths[i] + ": the folder " + parent.string() + " does not exist");
    for (size_t k = 0; k < i; ++k)
      if (fs::weakly_canonical(paths[k], ec) == fs::weakly_canonical(paths[i], ec))
        throw_invalid(paths[i] + ": given twice as an output");
  }
}

MotionWriteResult save_motion_files(const Motion& motion, const std::vector<std::string>& paths) {
  return save_motion_files(motion, paths, "", nullptr);
}

MotionWriteResult save_motion_files(
    const Motion& motion, const std::vector<std::string>& paths, const std::string& extra_path,
    const std::function<std::string(const MotionWriteResult&)>& extra, const Motion* bones_from) {
  check_output_paths(paths);
  MotionWriteResult result;
  std::vector<std::string> data;
  for (const auto& p : paths) data.push_back(serialize(motion, p, result, bones_from));
  std::vector<std::string> all = paths;
  if (!extra_path.empty() && extra) {
    all.push_back(extra_path);
    data.push_back(extra(result));
  }
  // Every file staged (unnamed, flushed) before the first is renamed into place: killed
  // before that, no output and no temporary is left; a failed rename removes the others.
  core::write_files_atomic(all, data);
  return result;
}

}  // namespace stmc
