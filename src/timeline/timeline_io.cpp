// Format detection and file access for timelines.
#include <cstddef>
#include <filesystem>

#include "core/file_util.h"
#include "core/py_text.h"
#include "stmc/error.h"
#include "stmc/timeline.h"
#include "timeline/timeline_json_format.h"
#include "timeline/timeline_text_format.h"

namespace stmc {

namespace {

TimelineFormat detect_by_content(std::string_view content) {
  if (content.size() >= 3 && content.substr(0, 3) == "\xEF\xBB\xBF") content.remove_prefix(3);
  for (char c : content) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') continue;
    return (c == '{' || c == '[') ? TimelineFormat::kJson : TimelineFormat::kText;
  }
  return TimelineFormat::kText;
}

}  // namespace

std::vector<Timeline> parse_timelines(std::string_view content, const std::string& label,
                                      TimelineFormat format) {
  if (format == TimelineFormat::kAuto) format = detect_by_content(content);
  if (format == TimelineFormat::kJson) return timeline::parse_json_timelines(content, label);
  return timeline::parse_text_timelines(content, label);
}

std::vector<Timeline> read_timelines_file(const std::string& path, TimelineFormat format) {
  const std::string content = core::read_file(path, kMaxTimelineFileBytes, "a timeline file");
  if (format == TimelineFormat::kAuto) {
    const std::string ext = core::file_extension(path);
    if (ext == "json") format = TimelineFormat::kJson;
    if (ext == "txt") format = TimelineFormat::kText;
  }
  std::vector<Timeline> out = parse_timelines(content, path, format);
  // Keyframe motion files are named relative to the timeline file's folder.
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  for (Timeline& tl : out)
    for (PoseKeyframe& k : tl.keyframes)
      if (!k.motion.empty() && std::filesystem::path(k.motion).is_relative() && !dir.empty())
        k.motion = (dir / k.motion).string();
  return out;
}

void write_timelines_file(const std::string& path, const std::vector<Timeline>& timelines,
                          TimelineFormat format) {
  if (format == TimelineFormat::kAuto) {
    format = core::file_extension(path) == "json" ? TimelineFormat::kJson : TimelineFormat::kText;
  }
  const std::string bytes = format == TimelineFormat::kJson ? write_timelines_json(timelines)
                                                            : write_timelines_text(timelines);
  core::write_file_atomic(path, bytes);
}

}  // namespace stmc
