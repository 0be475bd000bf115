#include "data/clip_index.h"

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "core/json_input.h"
#include "io/safetensors.h"
#include "stmc/error.h"
#include "stmc/timeline.h"

namespace stmc::data {
namespace {

template <typename T>
T field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw_format(where + ": field \"" + key + "\" is missing");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw_format(where + ": field \"" + key + "\" has the wrong type");
  }
}

}  // namespace

std::string swap_left_right(const std::string& s) {
  std::string out;
  size_t i = 0;
  while (i < s.size()) {
    if (s.compare(i, 4, "left") == 0) {
      out += "right";
      i += 4;
    } else if (s.compare(i, 5, "right") == 0) {
      out += "left";
      i += 5;
    } else {
      out += s[i++];
    }
  }
  return out;
}

ClipIndex ClipIndex::load(const std::string& dir) {
  const std::string path = dir + "/index.json";
  nlohmann::json doc;
  if (const auto bad = core::parse_json_input(core::read_file(path), doc))
    throw Error(ErrorCode::kFormat, path + ": not valid JSON: " + core::describe(*bad));
  ClipIndex ix;
  ix.dir = dir;
  ix.n_rows = doc.value("n_frames", int64_t{0});
  const auto clips = field<nlohmann::json>(doc, "clips", path);
  if (!clips.is_array()) throw_format(path + ": field \"clips\" must be an array");
  int i = 0;
  for (const auto& jc : clips) {
    const std::string where = path + ": clips[" + std::to_string(i++) + "]";
    IndexedClip c;
    c.id = field<std::string>(jc, "id", where);
    c.split = field<std::string>(jc, "split", where);
    c.mirrored = jc.value("mirrored", false);
    c.reversed = jc.value("reversed", false);
    c.multi_action = jc.value("multi_action", false);
    c.stylized = jc.value("stylized", false);
    if (jc.contains("weight")) {
      const auto& w = jc["weight"];
      if (!w.is_number() || !std::isfinite(w.get<double>()) || w.get<double>() < 0)
        throw_format(where + " (" + c.id + "): \"weight\" must be a number >= 0");
      c.weight = w.get<double>();
    }
    c.offset = field<int64_t>(jc, "offset", where);
    c.n_frames = field<int>(jc, "n_frames", where);
    if (c.offset < 0 || c.n_frames < 1 || (ix.n_rows > 0 && c.offset + c.n_frames > ix.n_rows))
      throw_format(where + " (" + c.id + "): rows [offset, offset + n_frames) outside the " +
                   std::to_string(ix.n_rows) + " feature rows");
    for (const auto& a : jc.value("actions", nlohmann::json::array())) {
      if (!c.action_key.empty()) c.action_key += '+';
      c.action_key += a.get<std::string>();
    }
    if (c.mirrored) c.action_key = swap_left_right(c.action_key);
    for (const auto& jcap : field<nlohmann::json>(jc, "captions", where)) {
      ClipCaption cap;
      cap.text = field<std::string>(jcap, "text", where + ".captions");
      for (const auto& p : jcap.value("parts", nlohmann::json::array())) {
        const auto bp = body_part_from_name(p.get<std::string>());
        if (!bp) throw_format(where + ": unknown body part \"" + p.get<std::string>() + "\"");
        cap.parts |= body_part_bit(*bp);
      }
      c.captions.push_back(std::move(cap));
    }
    ix.clips.push_back(std::move(c));
  }
  return ix;
}

int ClipIndex::find(const std::string& id) const {
  for (size_t i = 0; i < clips.size(); ++i)
    if (clips[i].id == id) return static_cast<int>(i);
  return -1;
}

void check_clip_rows(const IndexedClip& c, int64_t n_rows, const std::string& dir) {
  if (c.offset < 0 || c.offset + c.n_frames > n_rows)
    throw_format(dir + "/index.json: clip " + c.id +
                 ": rows [offset, offset + n_frames) outside the " + std::to_string(n_rows) +
                 " rows of " + dir + "/features.safetensors");
}

void check_clip_rows(const ClipIndex& index, const FeatureStore& store, const std::string& dir) {
  for (const IndexedClip& c : index.clips) check_clip_rows(c, store.n_rows(), dir);
}

FeatureStore FeatureStore::load(const std::string& dir, const std::string& stats_path) {
  FeatureStore fs;
  {
    const std::string p = stats_path.empty() ? dir + "/stats.safetensors" : stats_path;
    const io::SafeTensors st = io::SafeTensors::load(p);
    fs.mean = st.get("mean").to_f64();
    fs.std = st.get("std").to_f64();
    if (fs.mean.size() != kNumFeats || fs.std.size() != kNumFeats)
      throw_format(p + ": \"mean\" and \"std\" must have " + std::to_string(kNumFeats) + " values");
  }
  const std::string p = dir + "/features.safetensors";
  const io::SafeTensors st = io::SafeTensors::load(p);
  const io::TensorData& td = st.get("features");
  if (td.dtype != io::DType::kF32 || td.shape.size() != 2 || td.shape[1] != kNumFeats)
    throw_format(p + ": tensor \"features\" must be F32 [N, " + std::to_string(kNumFeats) + "]");
  fs.features.resize(static_cast<size_t>(td.numel()));
  std::memcpy(fs.features.data(), td.bytes.data(), td.bytes.size());
  return fs;
}

}  // namespace stmc::data
