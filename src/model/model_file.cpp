#include "model/model_file.h"

#include <cmath>
#include <cstdint>

#include "core/json_input.h"
#include "stmc/error.h"

namespace stmc::model {

namespace {

nlohmann::json meta_json(const io::SafeTensors& st, const std::string& key,
                         const std::string& label, bool required) {
  auto it = st.metadata().find(key);
  if (it == st.metadata().end()) {
    if (required)
      throw_format(label + ": not an stmc model file: metadata \"" + key +
                   "\" is missing (convert reference checkpoints with `stmc convert`)");
    return nlohmann::json();
  }
  nlohmann::json j;
  if (const auto bad = core::parse_json_input(it->second, j))
    throw_format(label + ": metadata \"" + key + "\" is not valid JSON: " +
                 (bad->path.empty() ? "" : bad->path + ": ") + bad->message);
  return j;
}

template <typename T>
void read_field(const nlohmann::json& j, const char* key, T& out, const std::string& where) {
  if (!j.contains(key)) return;
  try {
    out = j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw_format(where + ": field \"" + key + "\" has the wrong type");
  }
}

}  // namespace

void ModelFile::validate(const std::string& label) const {
  architecture.validate(label);
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw_format(label + ": " + what);
  };
  need(features.nfeats == architecture.nfeats,
       "features.nfeats (" + std::to_string(features.nfeats) +
           ") differs from architecture.nfeats (" + std::to_string(architecture.nfeats) + ")");
  need(features.fps > 0, "features.fps must be > 0");
  need(!features.layout.empty(), "features.layout is empty");
  need(diffusion.timesteps >= 1, "diffusion.timesteps must be >= 1");
  need(diffusion.timesteps <= architecture.max_len,
       "diffusion.timesteps exceeds the positional table (time tokens index it)");
  need(diffusion.schedule == "cosine",
       "diffusion.schedule \"" + diffusion.schedule + "\" is not supported (cosine)");
  need(diffusion.prediction == "x",
       "diffusion.prediction \"" + diffusion.prediction + "\" is not supported (x)");
  need(text_encoder.kind == "table" || text_encoder.kind == kGloveWordsKind ||
           text_encoder.kind == kClipKind,
       "text_encoder.kind \"" + text_encoder.kind + "\" is not supported (table, " +
           kGloveWordsKind + ", " + kClipKind + ")");
  // Before the module is built to list its tensors: the file must hold at least the weights
  // the architecture implies, so that a few bytes claiming latent_dim 1e6 cannot make us
  // allocate terabytes.
  double held = 0;
  for (const auto& n : tensors.names()) held += static_cast<double>(tensors.get(n).numel());
  const double needed = architecture.min_parameters();
  if (needed > held)
    throw_format(label + ": the architecture (latent_dim " +
                 std::to_string(architecture.latent_dim) + ", ff_size " +
                 std::to_string(architecture.ff_size) + ", " +
                 std::to_string(architecture.num_layers) + " layers) needs at least " +
                 std::to_string(static_cast<long long>(needed)) + " weights but the file holds " +
                 std::to_string(static_cast<long long>(held)) + " numbers in all");
  TensorShapes expected = mdm_state_dict_shapes(architecture);
  std::vector<std::string> ignored = {kTextTablePrefix, kTextVocabPrefix};
  if (text_encoder.kind == kClipKind) {
    need(clip.has_value(), "a \"clip\" text encoder needs the metadata \"clip\" (its sizes)");
    clip->validate(label + " metadata \"clip\"");
    need(clip->embed_dim == architecture.tx_dim,
         "the CLIP text tower's embed_dim (" + std::to_string(clip->embed_dim) +
             ") differs from architecture.tx_dim (" + std::to_string(architecture.tx_dim) + ")");
    need(text_encoder.n_tokens == 1,
         "a \"clip\" text encoder gives one token per text "
         "(text_encoder.n_tokens must be 1)");
    need(tensors.has(kClipBpeTensor) && tensors.get(kClipBpeTensor).dtype == io::DType::kU8 &&
             tensors.get(kClipBpeTensor).shape.size() == 1 &&
             !tensors.get(kClipBpeTensor).bytes.empty(),
         std::string("a \"clip\" text encoder needs the BPE merges as the U8 [n] tensor ") +
             kClipBpeTensor);
    for (auto& s : clip_text_shapes(*clip, kClipPrefix)) expected.push_back(std::move(s));
    ignored.push_back(kClipBpeTensor);
  } else {
    need(!clip.has_value(), "metadata \"clip\" without text_encoder.kind \"clip\"");
  }
  if (text_encoder.kind == kGloveWordsKind) {
    const std::string w = std::string(kTextVocabPrefix) + "words";
    const std::string v = std::string(kTextVocabPrefix) + "vectors";
    need(tensors.has(w) && tensors.has(v),
         "a " + std::string(kGloveWordsKind) + " model needs the tensors " + w + " and " + v);
    const auto& shape = tensors.get(v).shape;
    need(shape.size() == 2 && shape[1] == architecture.tx_dim,
         v + " must be [N, " + std::to_string(architecture.tx_dim) + "], not " +
             shape_string(shape));
  }
  if (sampling.guidance) {
    need(std::isfinite(*sampling.guidance) && *sampling.guidance >= 0 &&
             *sampling.guidance <= kMaxGuidance,
         "sampling.guidance must be a number in 0.." +
             std::to_string(static_cast<int>(kMaxGuidance)) + ", not " +
             std::to_string(*sampling.guidance));
  }
  if (sampling.sampler) {
    bool known = false;
    std::string names;
    for (const char* n : kSamplerNames) {
      known = known || *sampling.sampler == n;
      names += std::string(names.empty() ? "" : ", ") + n;
    }
    need(known, "sampling.sampler \"" + *sampling.sampler + "\" is not a sampler (" + names + ")");
  }
  if (sampling.context) {
    bool known = false;
    for (const char* n : kCropContextNames) known = known || *sampling.context == n;
    need(known,
         "sampling.context \"" + *sampling.context + "\" is not a crop context (shared, own)");
  }
  if (sampling.switch_t) {
    need(*sampling.switch_t >= 1 && *sampling.switch_t < diffusion.timesteps,
         "sampling.switch_t must be in 1.." + std::to_string(diffusion.timesteps - 1) + ", not " +
             std::to_string(*sampling.switch_t));
  }
  need(text_encoder.dim == architecture.tx_dim,
       "text_encoder.dim (" + std::to_string(text_encoder.dim) +
           ") differs from architecture.tx_dim (" + std::to_string(architecture.tx_dim) + ")");
  need(text_encoder.n_tokens >= 1 && text_encoder.n_tokens <= architecture.n_text_tokens,
       "text_encoder.n_tokens must be in 1..architecture.n_text_tokens");
  if (text_table) {
    need(text_table->dim() == architecture.tx_dim,
         "the embedded text table has width " + std::to_string(text_table->dim()) +
             " but the architecture needs " + std::to_string(architecture.tx_dim));
    need(text_table->n_tokens() <= architecture.n_text_tokens,
         "the embedded text table has more tokens per text than the architecture allows");
    need(text_table->contains(""),
         "the embedded text table lacks the empty text \"\" (the unconditional input)");
  }
  check_state_dict(expected, tensors, label, ignored);
}

ModelFile ModelFile::parse(const io::SafeTensors& st, const std::string& label) {
  auto fmt = st.metadata().find("format");
  if (fmt == st.metadata().end() || fmt->second != kModelFormat)
    throw_format(label + ": not an stmc model file (metadata \"format\" is not \"" +
                 std::string(kModelFormat) +
                 "\"); convert reference checkpoints with `stmc convert RUN_DIR -o FILE`");
  auto ver = st.metadata().find("format_version");
  if (ver == st.metadata().end() || ver->second != std::to_string(kModelFormatVersion))
    throw Error(ErrorCode::kUnsupported,
                label + ": model format version " +
                    (ver == st.metadata().end() ? std::string("?") : ver->second) +
                    " is not supported by this build (version " +
                    std::to_string(kModelFormatVersion) + ")");
  ModelFile m;
  try {
    m.architecture = MdmConfig::from_json(meta_json(st, "architecture", label, true),
                                          label + " metadata \"architecture\"");
  } catch (const Error& e) {
    throw_format(e.what());
  }
  const auto f = meta_json(st, "features", label, true);
  read_field(f, "layout", m.features.layout, label + " features");
  read_field(f, "nfeats", m.features.nfeats, label + " features");
  read_field(f, "fps", m.features.fps, label + " features");
  const auto d = meta_json(st, "diffusion", label, true);
  read_field(d, "timesteps", m.diffusion.timesteps, label + " diffusion");
  read_field(d, "schedule", m.diffusion.schedule, label + " diffusion");
  read_field(d, "cosine_s", m.diffusion.cosine_s, label + " diffusion");
  read_field(d, "prediction", m.diffusion.prediction, label + " diffusion");
  const auto t = meta_json(st, "text_encoder", label, true);
  read_field(t, "kind", m.text_encoder.kind, label + " text_encoder");
  read_field(t, "embedding", m.text_encoder.embedding, label + " text_encoder");
  read_field(t, "dim", m.text_encoder.dim, label + " text_encoder");
  read_field(t, "n_tokens", m.text_encoder.n_tokens, label + " text_encoder");
  if (auto s = st.metadata().find("source"); s != st.metadata().end()) m.source = s->second;
  const auto clip = meta_json(st, "clip", label, false);
  if (!clip.is_null()) m.clip = ClipTextConfig::from_json(clip, label + " metadata \"clip\"");
  const auto sampling = meta_json(st, "sampling", label, false);
  if (!sampling.is_null()) {
    if (!sampling.is_object())
      throw_format(label + ": metadata \"sampling\" must be a JSON object");
    for (const auto& [key, value] : sampling.items()) {
      if (key == "guidance") {
        if (!value.is_number())
          throw_format(label + ": sampling: field \"guidance\" must be a number");
        m.sampling.guidance = value.get<double>();
      } else if (key == "sampler") {
        if (!value.is_string())
          throw_format(label + ": sampling: field \"sampler\" must be a string");
        m.sampling.sampler = value.get<std::string>();
      } else if (key == "switch_t") {
        if (!value.is_number_integer() || value.get<int64_t>() < INT32_MIN ||
            value.get<int64_t>() > INT32_MAX)
          throw_format(label + ": sampling: field \"switch_t\" must be an integer");
        m.sampling.switch_t = static_cast<int>(value.get<int64_t>());
      } else if (key == "context") {
        if (!value.is_string())
          throw_format(label + ": sampling: field \"context\" must be a string");
        m.sampling.context = value.get<std::string>();
      } else {
        throw_format(label + ": metadata \"sampling\" has the unknown field \"" + key +
                     "\" (known: guidance, sampler, switch_t, context)");
      }
    }
  }
  const auto texts = meta_json(st, "text_table", label, false);
  if (!texts.is_null()) {
    std::vector<std::string> v;
    read_field(nlohmann::json{{"t", texts}}, "t", v, label + " text_table");
    m.text_table = TextTable::from_tensors(st, kTextTablePrefix, std::move(v), label);
  } else if (st.has(std::string(kTextTablePrefix) + "emb")) {
    throw_format(label + ": tensor \"text_table.emb\" without the metadata \"text_table\" texts");
  }
  m.tensors = st;
  m.validate(label);
  return m;
}

ModelFile ModelFile::load(const std::string& path) {
  return parse(io::SafeTensors::load(path), path);
}

io::SafeTensors ModelFile::to_safetensors() const {
  io::SafeTensors st;
  for (const auto& n : tensors.names())
    if (n.rfind(kTextTablePrefix, 0) != 0) {
      const io::TensorData& t = tensors.get(n);
      // Stored as float32, whatever the source precision; the CLIP tower keeps F16 (computed
      // in float32).
      const bool keep = t.dtype == io::DType::kF32 || n.rfind(kTextVocabPrefix, 0) == 0 ||
                        n.rfind(kClipPrefix, 0) == 0;
      st.add(n, keep ? t : io::TensorData::from_f32(t.shape, t.to_f32()));
    }
  st.set_metadata("format", kModelFormat);
  st.set_metadata("format_version", std::to_string(kModelFormatVersion));
  st.set_metadata("architecture", architecture.to_json().dump());
  st.set_metadata("features", nlohmann::json{{"layout", features.layout},
                                             {"nfeats", features.nfeats},
                                             {"fps", features.fps}}
                                  .dump());
  st.set_metadata("diffusion", nlohmann::json{{"timesteps", diffusion.timesteps},
                                              {"schedule", diffusion.schedule},
                                              {"cosine_s", diffusion.cosine_s},
                                              {"prediction", diffusion.prediction}}
                                   .dump());
  st.set_metadata("text_encoder", nlohmann::json{{"kind", text_encoder.kind},
                                                 {"embedding", text_encoder.embedding},
                                                 {"dim", text_encoder.dim},
                                                 {"n_tokens", text_encoder.n_tokens}}
                                      .dump());
  if (!source.empty()) st.set_metadata("source", source);
  if (clip) st.set_metadata("clip", clip->to_json().dump());
  nlohmann::json sj = nlohmann::json::object();
  if (sampling.guidance) sj["guidance"] = *sampling.guidance;
  if (sampling.sampler) sj["sampler"] = *sampling.sampler;
  if (sampling.switch_t) sj["switch_t"] = *sampling.switch_t;
  if (sampling.context) sj["context"] = *sampling.context;
  if (!sj.empty()) st.set_metadata("sampling", sj.dump());
  if (text_table) {
    text_table->add_to(st, kTextTablePrefix);
    st.set_metadata("text_table", nlohmann::json(text_table->texts()).dump());
  }
  return st;
}

void ModelFile::save(const std::string& path) const {
  validate(path);
  to_safetensors().save(path);
}

}  // namespace stmc::model
