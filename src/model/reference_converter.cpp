#include "model/reference_converter.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "core/file_util.h"
#include "core/json_input.h"
#include "io/torch_checkpoint.h"
#include "model/clip_weights.h"
#include "stmc/error.h"
#include "text/clip_tokenizer.h"

namespace stmc::model {

namespace fs = std::filesystem;

namespace {

const nlohmann::json* at_path(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* cur = &j;
  for (const char* k : path) {
    if (!cur->is_object() || !cur->contains(k)) return nullptr;
    cur = &(*cur)[k];
  }
  return cur;
}

// The first string value anywhere in `j` that names a CLIP model ("ViT-B/32", "RN50", ...).
std::string find_clip_name(const nlohmann::json& j) {
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (s.rfind("ViT-", 0) == 0 || s.rfind("RN", 0) == 0) return s;
    return "";
  }
  if (j.is_object() || j.is_array())
    for (const auto& v : j) {
      std::string s = find_clip_name(v);
      if (!s.empty()) return s;
    }
  return "";
}

// "ViT-B/32" -> "clip-vit-b32"
std::string clip_embedding_id(const std::string& name) {
  std::string id = "clip-";
  for (char c : name)
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-')
      id += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return id;
}

nlohmann::json read_json_file(const std::string& path) {
  nlohmann::json j;
  if (const auto bad = core::parse_json_input(core::read_file(path, 16 << 20, "a JSON config"), j))
    throw_format(path + ": not valid JSON: " + core::describe(*bad));
  return j;
}

// Architecture from the tensor shapes alone (a bare state dict without a config). The head
// count is not recoverable from weights: it keeps the default and says so.
MdmConfig infer_architecture(const io::SafeTensors& sd, const std::string& label,
                             std::vector<std::string>& notes) {
  auto shape = [&](const std::string& n) -> const std::vector<int64_t>& {
    if (!sd.has(n))
      throw_format(label + ": missing tensor \"" + n +
                   "\" (is this an MDM-SMPL "
                   "state dict?)");
    return sd.get(n).shape;
  };
  MdmConfig c;
  const auto& reg = shape("denoiser.registers");
  if (reg.size() != 2) throw_format(label + ": denoiser.registers must be 2-D");
  c.nb_registers = static_cast<int>(reg[0]);
  c.latent_dim = static_cast<int>(reg[1]);
  c.nfeats = static_cast<int>(shape("denoiser.skel_embedding.weight").at(1));
  c.tx_dim = static_cast<int>(shape("denoiser.tx_embedding.0.weight").at(1));
  c.ff_size = static_cast<int>(shape("denoiser.seqTransEncoder.layers.0.linear1.weight").at(0));
  int layers = 0;
  while (sd.has("denoiser.seqTransEncoder.layers." + std::to_string(layers) + ".linear1.weight"))
    ++layers;
  c.num_layers = layers;
  // The head count is not stored in the weights. Only the released MDM-SMPL width (512, spec
  // §5: 8 heads) has a known count; for any other width a guess would build a silently wrong
  // model, so ask for the config instead.
  if (c.latent_dim != 512)
    throw_invalid(label + ": the head count cannot be read from the weights (latent_dim " +
                  std::to_string(c.latent_dim) +
                  " is not the released 512); pass --config with the run's config.json "
                  "(diffusion.denoiser.num_heads)");
  notes.push_back(
      "no config: architecture inferred from the tensor shapes; num_heads (not stored "
      "in weights) set to the released model's " +
      std::to_string(c.num_heads) + " for latent_dim 512 — pass --config if not");
  return c;
}

}  // namespace

void apply_reference_config(const nlohmann::json& j, const std::string& label, ModelFile& m,
                            std::vector<std::string>& notes) {
  if (!j.is_object()) throw_format(label + ": the config must be a JSON object");
  const nlohmann::json* den = at_path(j, {"diffusion", "denoiser"});
  if (!j.contains("diffusion")) {
    // Our own architecture JSON (MdmConfig fields), strict.
    m.architecture = MdmConfig::from_json(j, label);
  } else {
    if (!den || !den->is_object())
      throw_format(label + ": no diffusion.denoiser section: not an MDM-SMPL run config");
    nlohmann::json arch = nlohmann::json::object();
    for (const char* k : {"nfeats", "tx_dim", "latent_dim", "ff_size", "num_layers", "num_heads",
                          "nb_registers", "activation", "dropout"})
      if (den->contains(k)) arch[k] = (*den)[k];
    for (const char* k : {"latent_dim", "ff_size", "num_layers", "num_heads"})
      if (!den->contains(k))
        notes.push_back(std::string("config has no diffusion.denoiser.") + k +
                        ": the reference default is used");
    m.architecture = MdmConfig::from_json(arch, label + " diffusion.denoiser");
    if (const auto* t = at_path(j, {"diffusion", "timesteps"}); t && t->is_number_integer())
      m.diffusion.timesteps = t->get<int>();
    if (const auto* p = at_path(j, {"diffusion", "prediction"}); p && p->is_string())
      m.diffusion.prediction = p->get<std::string>();
    if (const auto* s = at_path(j, {"diffusion", "schedule"}); s && s->is_object()) {
      const std::string target = s->value("_target_", std::string());
      if (!target.empty() && target.find("Cosine") == std::string::npos)
        throw Error(ErrorCode::kUnsupported,
                    label + ": diffusion.schedule " + target + " is not supported (cosine)");
      if (s->contains("s") && (*s)["s"].is_number()) m.diffusion.cosine_s = (*s)["s"].get<double>();
    }
  }
  for (auto path : {at_path(j, {"data", "motion_loader", "fps"}),
                    at_path(j, {"motion_loader", "fps"}), at_path(j, {"fps"})})
    if (path && path->is_number()) {
      m.features.fps = path->get<double>();
      break;
    }
  m.features.nfeats = m.architecture.nfeats;
  const std::string clip = find_clip_name(j);
  if (!clip.empty()) m.text_encoder.embedding = clip_embedding_id(clip);
  m.text_encoder.dim = m.architecture.tx_dim;
  m.text_encoder.n_tokens = std::min(m.text_encoder.n_tokens, m.architecture.n_text_tokens);
}

std::string clip_merges_for_model_file(const text::ClipTokenizer& tok) {
  const std::string& all = tok.merges_text();
  size_t end = 0;
  for (int line = 0; line < text::ClipTokenizer::kNumMerges + 1 && end != std::string::npos;
       ++line) {
    end = all.find('\n', end);
    if (end != std::string::npos) ++end;
  }
  if (end == std::string::npos) return all;
  std::string used = all.substr(0, end);
  try {
    text::ClipTokenizer::from_merges_text(used, "the used merges");
  } catch (const Error&) {
    return all;  // this tokenizer needs the whole file
  }
  return used;
}

void attach_clip_text_encoder(ModelFile& m, const ConvertOptions& o,
                              std::vector<std::string>& notes) {
  std::optional<int> heads;
  if (o.clip_heads != 0) heads = o.clip_heads;
  ClipTextWeights w = read_clip_text_weights(o.clip, heads);
  const ClipTextConfig& c = w.config;
  if (c.embed_dim != m.architecture.tx_dim)
    throw_invalid(o.clip + ": the CLIP text tower's embed_dim " + std::to_string(c.embed_dim) +
                  " differs from the denoiser's tx_dim " + std::to_string(m.architecture.tx_dim) +
                  " (the model was trained on another text encoder)");
  std::string bpe = o.bpe;
  if (bpe.empty()) {
    // Beside the --clip file, then one folder up (e.g. clip/ holding formats/ViT-B-32.pt).
    const fs::path dir = fs::path(o.clip).parent_path();
    const fs::path up = (dir.empty() ? fs::path(".") : dir) / "..";
    for (const fs::path& p : {dir / kClipBpeFileName, up / kClipBpeFileName})
      if (fs::exists(p)) {
        bpe = p.lexically_normal().string();
        break;
      }
    if (bpe.empty())
      throw_invalid(std::string("--clip needs CLIP's BPE merges: pass --bpe ") + kClipBpeFileName +
                    " (from https://github.com/openai/CLIP, clip/" + kClipBpeFileName +
                    ", MIT licence), or put it beside " + o.clip + " or in its parent folder");
  }
  if (!fs::exists(bpe)) throw_invalid(bpe + ": no such file (--bpe)");
  const text::ClipTokenizer tok = text::ClipTokenizer::from_gz_file(bpe);
  if (tok.vocab_size() != c.vocab_size)
    throw_invalid(bpe + ": the BPE merges give " + std::to_string(tok.vocab_size()) +
                  " token ids but " + o.clip + "'s token_embedding has " +
                  std::to_string(c.vocab_size) + " rows");
  const int n16 = store_lossless_f16(w.tensors);
  int f16 = 0;
  for (const auto& n : w.tensors.names()) {
    f16 += w.tensors.get(n).dtype == io::DType::kF16;
    m.tensors.add(kClipPrefix + n, w.tensors.get(n));
  }
  const std::string merges = clip_merges_for_model_file(tok);
  m.tensors.add(kClipBpeTensor,
                io::TensorData::from_u8({static_cast<int64_t>(merges.size())},
                                        std::vector<uint8_t>(merges.begin(), merges.end())));
  m.clip = c;
  m.text_encoder.kind = kClipKind;
  m.text_encoder.n_tokens = 1;
  m.text_encoder.dim = c.embed_dim;
  m.text_encoder.embedding = c.is_vit_b32() ? "clip-vit-b32"
                                            : "clip-text-w" + std::to_string(c.width) + "-l" +
                                                  std::to_string(c.layers) + "-e" +
                                                  std::to_string(c.embed_dim);
  notes.push_back("CLIP text tower from " + o.clip + " (" + w.form + "): width " +
                  std::to_string(c.width) + ", " + std::to_string(c.heads) + " heads, " +
                  std::to_string(c.layers) + " layers, embed_dim " + std::to_string(c.embed_dim) +
                  "; " + std::to_string(f16) + " of " + std::to_string(w.tensors.names().size()) +
                  " tensors stored as F16" +
                  (n16 ? " (" + std::to_string(n16) + " F32 ones hold only fp16 values)" : ""));
  for (const auto& n : w.notes) notes.push_back(n);
  notes.push_back("BPE merges from " + bpe);
}

ConvertResult convert_reference(const ConvertOptions& o) {
  ConvertResult r;
  ModelFile& m = r.model;
  const fs::path in(o.input);
  if (!fs::exists(in)) throw_invalid(o.input + ": no such file or folder");
  std::string ckpt, config = o.config;
  fs::path stats_dir;
  if (fs::is_directory(in)) {
    ckpt = (in / "logs" / "checkpoints" / (o.ckpt + ".ckpt")).string();
    if (!fs::exists(ckpt))
      throw_invalid(o.input + ": run folder without " + ckpt +
                    " (expected the reference layout config.json, logs/checkpoints/" + o.ckpt +
                    ".ckpt, motion_stats/, text_stats/)");
    if (config.empty()) config = (in / "config.json").string();
    if (!fs::exists(config)) throw_invalid(o.input + ": run folder without " + config);
    stats_dir = in;
  } else {
    ckpt = o.input;
  }

  const std::string ext = core::file_extension(ckpt);
  io::SafeTensors sd =
      ext == "safetensors" ? io::SafeTensors::load(ckpt) : io::read_torch_state_dict(ckpt);
  if (!config.empty()) {
    apply_reference_config(read_json_file(config), config, m, r.notes);
  } else {
    m.architecture = infer_architecture(sd, ckpt, r.notes);
    m.features.nfeats = m.architecture.nfeats;
    m.text_encoder.dim = m.architecture.tx_dim;
  }

  // Normalizers: the checkpoint's buffers win, as the reference's strict load_state_dict
  // overwrites the statistics its Normalizer read from the stats folders.
  for (const char* which : {"motion", "text"}) {
    for (const char* stat : {"mean", "std"}) {
      const std::string name = std::string(which) + "_normalizer." + stat;
      const fs::path file =
          stats_dir / (std::string(which) + "_stats") / (std::string(stat) + ".pt");
      const bool have_file = !stats_dir.empty() && fs::exists(file);
      if (!sd.has(name)) {
        if (!have_file && !stats_dir.empty())
          throw_invalid(ckpt + ": no tensor \"" + name + "\" and no " + file.string());
        if (!have_file) {
          // A bare denoiser state dict (denoiser.* only): nothing says how it was normalized.
          const int64_t n =
              std::string(which) == "motion" ? m.architecture.nfeats : m.architecture.tx_dim;
          sd.add(name, io::TensorData::from_f32(
                           {n}, std::vector<float>(static_cast<size_t>(n),
                                                   std::string(stat) == "std" ? 1.0f : 0.0f)));
          if (std::string(stat) == "std")
            r.notes.push_back(std::string(which) + "_normalizer: not in " + ckpt +
                              " and no stats folder: identity (mean 0, std 1) used; convert "
                              "the run folder if the model was trained with its statistics");
          continue;
        }
        sd.add(name, io::read_torch_tensor(file.string()));
        r.notes.push_back(name + " taken from " + file.string());
      } else if (have_file) {
        const io::TensorData ft = io::read_torch_tensor(file.string());
        const auto a = ft.to_f64(), b = sd.get(name).to_f64();
        double diff = a.size() == b.size() ? 0.0 : INFINITY;
        for (size_t i = 0; i < a.size() && i < b.size(); ++i)
          diff = std::max(diff, std::abs(a[i] - b[i]));
        if (diff > 1e-6)
          r.notes.push_back(name + ": " + file.string() + " differs from the checkpoint (max " +
                            std::to_string(diff) +
                            "); the checkpoint's values are used, as the "
                            "reference does");
      }
    }
  }
  m.tensors = std::move(sd);
  if (!o.text_table.empty() && !o.clip.empty())
    throw_invalid("--text-table and --clip: give one (the CLIP tower encodes any text)");
  if (!o.text_table.empty()) {
    m.text_table = TextTable::load(o.text_table, o.text_table_texts);
  }
  if (!o.clip.empty()) attach_clip_text_encoder(m, o, r.notes);
  m.source = "converted by stmc convert from " + fs::path(o.input).filename().string();
  m.validate(ckpt);
  return r;
}

}  // namespace stmc::model
