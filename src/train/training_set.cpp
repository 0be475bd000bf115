#include "train/training_set.h"

#include <cstring>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "stmc/error.h"
#include "text/tokenizer.h"

namespace stmc::train {

namespace {
constexpr double kNormalizerEps = 1e-12;  // reference Normalizer eps (spec §4)

nlohmann::json read_json(const std::string& path) {
  try {
    return nlohmann::json::parse(core::read_file(path));
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(ErrorCode::kFormat, path + ": not valid JSON: " + e.what());
  }
}

template <typename T>
T field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw_format(where + ": field \"" + key + "\" is missing");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw_format(where + ": field \"" + key + "\" has the wrong type");
  }
}
}  // namespace

TrainCaption TrainingSet::make_caption(const std::string& text, int max_tokens) const {
  TrainCaption c;
  c.text = text;
  c.ids = text::encode_text(vocab, text, max_tokens).ids;
  return c;
}

void TrainingSet::normalize_features() {
  const int64_t n = n_frames();
  for (int64_t r = 0; r < n; ++r) {
    float* f = features.data() + r * kNumFeatures;
    for (int k = 0; k < kNumFeatures; ++k)
      f[k] = static_cast<float>((f[k] - mean[k]) / (std[k] + kNormalizerEps));
  }
}

std::string TrainingSet::fingerprint() const {
  int64_t train_frames = 0, val_frames = 0;
  for (const auto& c : train) train_frames += c.n_frames;
  for (const auto& c : val) val_frames += c.n_frames;
  return "train " + std::to_string(train.size()) + " clips / " + std::to_string(train_frames) +
         " frames, val " + std::to_string(val.size()) + " clips / " + std::to_string(val_frames) +
         " frames, vocab " + std::to_string(vocab.size()) + " words";
}

TrainingSet TrainingSet::load_dir(const std::string& dir, int max_tokens, int min_frames) {
  TrainingSet ts;
  ts.label = dir;
  const std::string feat_path = dir + "/features.safetensors";
  const std::string stats_path = dir + "/stats.safetensors";
  const std::string index_path = dir + "/index.json";
  const std::string vocab_path = dir + "/vocab.safetensors";
  {
    const io::SafeTensors stats = io::SafeTensors::load(stats_path);
    ts.mean = stats.get("mean").to_f64();
    ts.std = stats.get("std").to_f64();
    if (ts.mean.size() != kNumFeatures || ts.std.size() != kNumFeatures)
      throw_format(stats_path + ": \"mean\" and \"std\" must have 205 values");
  }
  {
    const io::SafeTensors vs = io::SafeTensors::load(vocab_path);
    ts.vocab = text::WordVectors::from(vs, "text");
  }
  {
    io::SafeTensors fs = io::SafeTensors::load(feat_path);
    const io::TensorData& td = fs.get("features");
    if (td.dtype != io::DType::kF32 || td.shape.size() != 2 || td.shape[1] != kNumFeatures)
      throw_format(feat_path + ": tensor \"features\" must be F32 [N, 205]");
    ts.features.resize(static_cast<size_t>(td.numel()));
    std::memcpy(ts.features.data(), td.bytes.data(), td.bytes.size());
  }
  ts.normalize_features();

  const nlohmann::json index = read_json(index_path);
  if (!index.contains("clips") || !index.at("clips").is_array())
    throw_format(index_path + ": field \"clips\" (an array) is missing");
  const int64_t n_rows = ts.n_frames();
  int i = 0;
  for (const auto& jc : index.at("clips")) {
    const std::string where = index_path + ": clips[" + std::to_string(i++) + "]";
    const auto split = field<std::string>(jc, "split", where);
    if (split != "train" && split != "val") continue;
    TrainClip c;
    c.id = field<std::string>(jc, "id", where);
    c.offset = field<int64_t>(jc, "offset", where);
    c.n_frames = field<int>(jc, "n_frames", where);
    c.multi_action = jc.value("multi_action", false);
    if (c.offset < 0 || c.n_frames < 1 || c.offset + c.n_frames > n_rows)
      throw_format(where + " (" + c.id + "): rows [offset, offset + n_frames) outside the " +
                   std::to_string(n_rows) + " rows of " + feat_path);
    if (c.n_frames < min_frames) continue;
    for (const auto& cap : field<nlohmann::json>(jc, "captions", where)) {
      c.captions.push_back(ts.make_caption(field<std::string>(cap, "text", where), max_tokens));
      if (!cap.contains("parts")) continue;  // all parts
      BodyPartSet parts = 0;
      for (const auto& name : cap.at("parts")) {
        bool known = false;
        for (int b = 0; b < kNumBodyParts; ++b)
          if (name.is_string() && name.get<std::string>() == kBodyPartNames[b]) {
            parts |= static_cast<BodyPartSet>(1u << b);
            known = true;
          }
        if (!known) throw_format(where + " (" + c.id + "): unknown body part " + name.dump());
      }
      c.captions.back().parts = parts == 0 ? kAllBodyParts : parts;
    }
    if (c.captions.empty()) continue;
    (split == "train" ? ts.train : ts.val).push_back(std::move(c));
  }
  if (ts.train.empty()) throw_format(index_path + ": no training clips");
  if (ts.val.empty()) throw_format(index_path + ": no validation clips");
  return ts;
}

}  // namespace stmc::train
