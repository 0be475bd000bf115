#include "model/clip_weights.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <regex>
#include <set>

#include "core/file_util.h"
#include "io/torch_checkpoint.h"
#include "stmc/error.h"

namespace stmc::model {

namespace fs = std::filesystem;
using io::DType;
using io::SafeTensors;
using io::TensorData;

namespace {

const char* const kFields[] = {"vocab_size", "context_length", "width",    "heads",
                               "layers",     "mlp_width",      "embed_dim"};

int* field(ClipTextConfig& c, const std::string& k) {
  if (k == "vocab_size") return &c.vocab_size;
  if (k == "context_length") return &c.context_length;
  if (k == "width") return &c.width;
  if (k == "heads") return &c.heads;
  if (k == "layers") return &c.layers;
  if (k == "mlp_width") return &c.mlp_width;
  if (k == "embed_dim") return &c.embed_dim;
  return nullptr;
}

bool starts_with(const std::string& s, const std::string& p) {
  return s.rfind(p, 0) == 0;
}

// The OpenAI text-side names (everything else of a CLIP checkpoint is skipped).
bool is_openai_text_key(const std::string& n) {
  return starts_with(n, "token_embedding.") || n == "positional_embedding" ||
         starts_with(n, "transformer.") || starts_with(n, "ln_final.") || n == "text_projection";
}

const std::vector<int64_t>& shape_of(const SafeTensors& t, const std::string& name, size_t rank,
                                     const std::string& label) {
  if (!t.has(name))
    throw_format(label + ": missing tensor \"" + name + "\" (is this a CLIP text tower?)");
  const auto& s = t.get(name).shape;
  if (s.size() != rank)
    throw_format(label + ": tensor \"" + name + "\" has shape " + shape_string(s) + ", not " +
                 std::to_string(rank) + "-D");
  return s;
}

int to_int(int64_t v, const std::string& what, const std::string& label) {
  if (v < 1 || v > (1 << 24))
    throw_format(label + ": " + what + " " + std::to_string(v) + " is out of range");
  return static_cast<int>(v);
}

std::optional<int> parse_heads(const std::string& s) {
  try {
    size_t used = 0;
    const int v = std::stoi(s, &used);
    if (used == s.size()) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

// Hugging Face: config.json beside the weights (CLIPModel: text_config.num_attention_heads;
// CLIPTextModel[WithProjection]: num_attention_heads at the top).
std::optional<int> hf_config_heads(const std::string& weights_path, std::string& where) {
  const fs::path cfg = fs::path(weights_path).parent_path() / "config.json";
  std::error_code ec;
  if (!fs::exists(cfg, ec)) return std::nullopt;
  try {
    const auto j = nlohmann::json::parse(core::read_file(cfg.string()));
    const nlohmann::json* h = nullptr;
    if (j.contains("text_config") && j["text_config"].is_object() &&
        j["text_config"].contains("num_attention_heads"))
      h = &j["text_config"]["num_attention_heads"];
    else if (j.contains("num_attention_heads"))
      h = &j["num_attention_heads"];
    if (h && h->is_number_integer()) {
      where = cfg.string() + " num_attention_heads";
      return h->get<int>();
    }
  } catch (const nlohmann::json::exception&) {
    throw_format(cfg.string() + ": not valid JSON (read for the CLIP head count)");
  }
  return std::nullopt;
}

// Row-major [r, c] -> [c, r] for any element size.
TensorData transposed(const TensorData& t) {
  const int64_t r = t.shape[0], c = t.shape[1];
  const size_t es = io::dtype_size(t.dtype);
  TensorData out;
  out.dtype = t.dtype;
  out.shape = {c, r};
  out.bytes.resize(t.bytes.size());
  for (int64_t i = 0; i < r; ++i)
    for (int64_t j = 0; j < c; ++j)
      std::memcpy(&out.bytes[(j * r + i) * es], &t.bytes[(i * c + j) * es], es);
  return out;
}

// Concatenation along dim 0 (q, k, v -> in_proj); all of one dtype.
TensorData concat_rows(const std::vector<const TensorData*>& parts, const std::string& what) {
  TensorData out;
  out.dtype = parts[0]->dtype;
  out.shape = parts[0]->shape;
  out.shape[0] = 0;
  for (const TensorData* p : parts) {
    if (p->dtype != out.dtype) throw_format(what + ": q, k and v have different dtypes");
    out.shape[0] += p->shape[0];
    out.bytes += p->bytes;
  }
  return out;
}

const char* const kHfPrefix = "text_model.";

bool is_hf(const SafeTensors& t) {
  return t.has("text_model.embeddings.token_embedding.weight");
}

// Hugging Face names -> OpenAI names, checked in Hugging Face names first.
SafeTensors from_hf(const SafeTensors& in, const std::string& label, std::optional<int> heads,
                    const std::string& heads_by, ClipTextWeights& w) {
  const std::string E = "text_model.embeddings.", L = "text_model.encoder.layers.";
  const auto& tok = shape_of(in, E + "token_embedding.weight", 2, label);
  const auto& pos = shape_of(in, E + "position_embedding.weight", 2, label);
  if (!in.has("text_projection.weight"))
    throw_format(label +
                 ": missing tensor \"text_projection.weight\" (a CLIPTextModel without "
                 "the projection; use the CLIPModel or CLIPTextModelWithProjection "
                 "weights)");
  const auto& proj = shape_of(in, "text_projection.weight", 2, label);
  const auto& fc1 = shape_of(in, L + "0.mlp.fc1.weight", 2, label);
  ClipTextConfig c;
  c.vocab_size = to_int(tok[0], "vocab size", label);
  c.width = to_int(tok[1], "width", label);
  c.context_length = to_int(pos[0], "context length", label);
  c.embed_dim = to_int(proj[0], "embed_dim", label);
  c.mlp_width = to_int(fc1[0], "MLP width", label);
  c.layers = 0;
  while (in.has(L + std::to_string(c.layers) + ".mlp.fc1.weight")) ++c.layers;
  std::string why;
  c.heads = resolve_clip_heads(c.width, heads, heads_by, label, why);
  w.notes.push_back(why);
  c.validate(label);
  // The expected Hugging Face tensors, checked by name.
  const int64_t W = c.width, M = c.mlp_width;
  TensorShapes want = {{E + "token_embedding.weight", {c.vocab_size, W}},
                       {E + "position_embedding.weight", {c.context_length, W}}};
  for (int i = 0; i < c.layers; ++i) {
    const std::string p = L + std::to_string(i) + ".";
    for (const char* q : {"q_proj", "k_proj", "v_proj", "out_proj"}) {
      want.push_back({p + "self_attn." + q + ".weight", {W, W}});
      want.push_back({p + "self_attn." + q + ".bias", {W}});
    }
    for (const char* n : {"layer_norm1", "layer_norm2"}) {
      want.push_back({p + n + ".weight", {W}});
      want.push_back({p + n + ".bias", {W}});
    }
    want.push_back({p + "mlp.fc1.weight", {M, W}});
    want.push_back({p + "mlp.fc1.bias", {M}});
    want.push_back({p + "mlp.fc2.weight", {W, M}});
    want.push_back({p + "mlp.fc2.bias", {W}});
  }
  want.push_back({"text_model.final_layer_norm.weight", {W}});
  want.push_back({"text_model.final_layer_norm.bias", {W}});
  want.push_back({"text_projection.weight", {c.embed_dim, W}});
  SafeTensors text;
  int skipped = 0;
  for (const auto& n : in.names()) {
    if (n == E + "position_ids") continue;  // a buffer (arange), not a weight
    if (starts_with(n, kHfPrefix) || n == "text_projection.weight")
      text.add(n, in.get(n));
    else
      ++skipped;
  }
  check_state_dict(want, text, label);
  if (skipped) w.notes.push_back(std::to_string(skipped) + " non-text tensors skipped");
  auto g = [&](const std::string& n) -> const TensorData& { return text.get(n); };
  SafeTensors out;
  out.add("token_embedding.weight", g(E + "token_embedding.weight"));
  out.add("positional_embedding", g(E + "position_embedding.weight"));
  for (int i = 0; i < c.layers; ++i) {
    const std::string p = L + std::to_string(i) + ".",
                      o = "transformer.resblocks." + std::to_string(i) + ".";
    const std::string a = p + "self_attn.";
    out.add(o + "attn.in_proj_weight",
            concat_rows({&g(a + "q_proj.weight"), &g(a + "k_proj.weight"), &g(a + "v_proj.weight")},
                        label + ": " + a + "{q,k,v}_proj.weight"));
    out.add(o + "attn.in_proj_bias",
            concat_rows({&g(a + "q_proj.bias"), &g(a + "k_proj.bias"), &g(a + "v_proj.bias")},
                        label + ": " + a + "{q,k,v}_proj.bias"));
    out.add(o + "attn.out_proj.weight", g(a + "out_proj.weight"));
    out.add(o + "attn.out_proj.bias", g(a + "out_proj.bias"));
    out.add(o + "ln_1.weight", g(p + "layer_norm1.weight"));
    out.add(o + "ln_1.bias", g(p + "layer_norm1.bias"));
    out.add(o + "mlp.c_fc.weight", g(p + "mlp.fc1.weight"));
    out.add(o + "mlp.c_fc.bias", g(p + "mlp.fc1.bias"));
    out.add(o + "mlp.c_proj.weight", g(p + "mlp.fc2.weight"));
    out.add(o + "mlp.c_proj.bias", g(p + "mlp.fc2.bias"));
    out.add(o + "ln_2.weight", g(p + "layer_norm2.weight"));
    out.add(o + "ln_2.bias", g(p + "layer_norm2.bias"));
  }
  out.add("ln_final.weight", g("text_model.final_layer_norm.weight"));
  out.add("ln_final.bias", g("text_model.final_layer_norm.bias"));
  // HF's Linear(bias=False) computes x @ W^T; OpenAI's parameter is x @ P, so P = W^T.
  out.add("text_projection", transposed(g("text_projection.weight")));
  w.config = c;
  return out;
}

// TorchScript module tree: every object of a __torch__.* class has its attributes as BUILD
// state (a dict); tensors become "prefix.name", submodules recurse.
void walk_module(const io::TorchFile& f, const io::PickleValue& obj, const std::string& prefix,
                 SafeTensors& out, int depth) {
  using Kind = io::PickleValue::Kind;
  if (depth > 64) throw_format(f.label + ": the module tree is nested too deeply");
  if (!obj.state || obj.state->kind != Kind::kDict) return;
  for (const auto& [k, v] : obj.state->dict) {
    if (k->kind != Kind::kString || !v) continue;
    const std::string name = prefix + k->s;
    if (io::torch_value_is_tensor(*v)) {
      if (!out.has(name)) out.add(name, io::torch_value_to_tensor(f, *v, name));
    } else if (v->kind == Kind::kObject && v->callable && v->callable->kind == Kind::kGlobal &&
               starts_with(v->callable->s, "__torch__.")) {
      walk_module(f, *v, name + ".", out, depth + 1);
    }
  }
}

// A submodule of a TorchScript module object (an attribute holding a __torch__ object).
const io::PickleValue* ts_child(const io::PickleValue* obj, const std::string& name) {
  using Kind = io::PickleValue::Kind;
  if (!obj || !obj->state || obj->state->kind != Kind::kDict) return nullptr;
  const io::PickleRef v = obj->state->find(name);
  if (!v || v->kind != Kind::kObject || !v->callable || v->callable->kind != Kind::kGlobal ||
      !starts_with(v->callable->s, "__torch__."))
    return nullptr;
  return v.get();
}

// The head count a traced TorchScript archive states in its code: the text tower's
// MultiheadAttention forward has `head_dim = torch.div(embed_dim, CONSTANTS.cN, ...)`, and
// constants.pkl's item N is the count (a 0-dim int64 tensor). The code is read as text, never run.
// nullopt when the module tree, the code line or the constant is not there (OpenAI's scripted
// archive keeps num_heads in code we do not parse); then the caller falls back to width / 64.
std::optional<int> torchscript_text_heads(const std::string& bytes, const io::TorchFile& f,
                                          const std::string& label, std::string& where) {
  using Kind = io::PickleValue::Kind;
  const io::PickleValue* blocks = ts_child(ts_child(f.root.get(), "transformer"), "resblocks");
  if (!blocks || !blocks->state || blocks->state->kind != Kind::kDict) return std::nullopt;
  std::set<std::string>
      classes;  // e.g. __torch__.torch.nn.modules.activation.___torch_mangle_42.MultiheadAttention
  for (const auto& [k, v] : blocks->state->dict) {
    if (k->kind != Kind::kString) continue;
    const io::PickleValue* block = ts_child(blocks, k->s);
    if (!block) continue;  // an attribute such as `training`
    const io::PickleValue* attn = ts_child(block, "attn");
    if (!attn) return std::nullopt;
    classes.insert(attn->callable->s);
  }
  if (classes.empty()) return std::nullopt;
  std::string root;
  for (const auto& n : io::zip_entry_names(bytes, label)) {
    const size_t slash = n.find('/');
    if (slash != std::string::npos && n.compare(slash, std::string::npos, "/data.pkl") == 0) {
      root = n.substr(0, slash + 1);
      break;
    }
  }
  static const std::regex kHeadDim(
      R"(head_dim\s*=\s*torch\.div\(\s*embed_dim\s*,\s*CONSTANTS\.c([0-9]+)\b)");
  std::set<int64_t> indices;
  std::string files;
  for (const auto& cls : classes) {
    const size_t dot = cls.rfind('.');
    std::string file = cls.substr(0, dot);
    for (char& c : file)
      if (c == '.') c = '/';
    file = root + "code/" + file + ".py";
    const auto code = io::zip_read_entry(bytes, file, label);
    if (!code) return std::nullopt;
    bool found = false;
    for (std::sregex_iterator it(code->begin(), code->end(), kHeadDim), end; it != end; ++it) {
      indices.insert(std::stoll((*it)[1].str()));
      found = true;
    }
    if (!found) return std::nullopt;
    files += (files.empty() ? "" : ", ") + file;
  }
  const io::TorchFile consts = io::parse_torch_pickle(bytes, label, "constants.pkl", "constants");
  if (consts.root->kind != Kind::kTuple) return std::nullopt;
  std::set<int64_t> values;
  std::string which;
  for (const int64_t i : indices) {
    if (i >= static_cast<int64_t>(consts.root->items.size())) return std::nullopt;
    const io::PickleRef& c = consts.root->items[static_cast<size_t>(i)];
    int64_t value = 0;
    if (c->kind == Kind::kInt) {
      value = c->i;
    } else if (io::torch_value_is_tensor(*c)) {
      const TensorData t = io::torch_value_to_tensor(consts, *c, "c" + std::to_string(i));
      if (t.numel() != 1) return std::nullopt;
      if (t.dtype == DType::kI64) {
        std::memcpy(&value, t.bytes.data(), 8);
      } else if (t.dtype == DType::kI32) {
        int32_t v32;
        std::memcpy(&v32, t.bytes.data(), 4);
        value = v32;
      } else {
        return std::nullopt;
      }
    } else {
      return std::nullopt;
    }
    values.insert(value);
    which += (which.empty() ? "" : ", ") + ("CONSTANTS.c" + std::to_string(i)) + " = " +
             std::to_string(value);
  }
  if (values.size() != 1)
    throw_invalid(label +
                  ": the TorchScript archive's text-tower attention code disagrees on "
                  "the head count (" +
                  which + " in " + files + "); pass --clip-heads N");
  const int64_t heads = *values.begin();
  if (heads < 1 || heads > (1 << 20)) return std::nullopt;
  where = label + " TorchScript code (head_dim = embed_dim / " + which + " in " + files +
          ", constants.pkl)";
  return static_cast<int>(heads);
}

// Half of an exactly representable float (the caller checks the round trip).
uint16_t float_to_half_exact(float x) {
  uint32_t u;
  std::memcpy(&u, &x, 4);
  const uint16_t sign = static_cast<uint16_t>((u >> 16) & 0x8000);
  const int exp = static_cast<int>((u >> 23) & 0xff);
  const uint32_t mant = u & 0x7fffff;
  if (exp == 0xff) return static_cast<uint16_t>(sign | 0x7c00 | (mant ? 0x200 : 0));
  if (exp == 0 && mant == 0) return sign;
  const int e = exp - 127;
  if (e > 15) return static_cast<uint16_t>(sign | 0x7c00);
  if (e >= -14) return static_cast<uint16_t>(sign | ((e + 15) << 10) | (mant >> 13));
  if (e < -25) return sign;
  // Subnormal half: value = m * 2^-24.
  const uint32_t full = mant | 0x800000;
  return static_cast<uint16_t>(sign | (full >> (-e - 14 + 13)));
}

}  // namespace

nlohmann::json ClipTextConfig::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  ClipTextConfig copy = *this;
  for (const char* k : kFields) j[k] = *field(copy, k);
  return j;
}

ClipTextConfig ClipTextConfig::from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw_format(where + ": must be a JSON object");
  ClipTextConfig c;
  for (const auto& [k, v] : j.items()) {
    int* f = field(c, k);
    if (!f) throw_format(where + ": unknown field \"" + k + "\"");
    if (!v.is_number_integer()) throw_format(where + ": field \"" + k + "\" must be an integer");
    *f = v.get<int>();
  }
  for (const char* k : kFields)
    if (!j.contains(k)) throw_format(where + ": field \"" + std::string(k) + "\" is missing");
  c.validate(where);
  return c;
}

void ClipTextConfig::validate(const std::string& where) const {
  ClipTextConfig copy = *this;
  for (const char* k : kFields)
    if (*field(copy, k) < 1)
      throw_format(where + ": CLIP " + std::string(k) + " must be >= 1, not " +
                   std::to_string(*field(copy, k)));
  if (width % heads != 0)
    throw_format(where + ": CLIP width " + std::to_string(width) + " is not divisible by " +
                 std::to_string(heads) + " heads");
  if (context_length < 2) throw_format(where + ": CLIP context_length must be >= 2");
}

bool ClipTextConfig::is_vit_b32() const {
  return vocab_size == 49408 && context_length == 77 && width == 512 && heads == 8 &&
         layers == 12 && mlp_width == 2048 && embed_dim == 512;
}

TensorShapes clip_text_shapes(const ClipTextConfig& c, const std::string& prefix) {
  const int64_t W = c.width, M = c.mlp_width;
  TensorShapes s = {{prefix + "positional_embedding", {c.context_length, W}},
                    {prefix + "text_projection", {W, c.embed_dim}},
                    {prefix + "token_embedding.weight", {c.vocab_size, W}}};
  for (int i = 0; i < c.layers; ++i) {
    const std::string p = prefix + "transformer.resblocks." + std::to_string(i) + ".";
    s.push_back({p + "attn.in_proj_weight", {3 * W, W}});
    s.push_back({p + "attn.in_proj_bias", {3 * W}});
    s.push_back({p + "attn.out_proj.weight", {W, W}});
    s.push_back({p + "attn.out_proj.bias", {W}});
    s.push_back({p + "ln_1.weight", {W}});
    s.push_back({p + "ln_1.bias", {W}});
    s.push_back({p + "mlp.c_fc.weight", {M, W}});
    s.push_back({p + "mlp.c_fc.bias", {M}});
    s.push_back({p + "mlp.c_proj.weight", {W, M}});
    s.push_back({p + "mlp.c_proj.bias", {W}});
    s.push_back({p + "ln_2.weight", {W}});
    s.push_back({p + "ln_2.bias", {W}});
  }
  s.push_back({prefix + "ln_final.weight", {W}});
  s.push_back({prefix + "ln_final.bias", {W}});
  return s;
}

int resolve_clip_heads(int width, std::optional<int> given, const std::string& given_by,
                       const std::string& label, std::string& why) {
  if (given) {
    if (*given < 1 || width % *given != 0)
      throw_invalid(label + ": " + given_by + " gives " + std::to_string(*given) +
                    " attention heads, which do not divide the CLIP text width " +
                    std::to_string(width));
    why = "CLIP text tower: " + std::to_string(*given) + " heads from " + given_by;
    return *given;
  }
  if (width % 64 == 0) {
    why = "CLIP text tower: " + std::to_string(width / 64) + " heads = width " +
          std::to_string(width) + " / 64 (OpenAI's build_model rule; --clip-heads overrides)";
    return width / 64;
  }
  throw_invalid(label +
                ": the CLIP text tower's attention head count is not stored in its "
                "weights, and its width " +
                std::to_string(width) +
                " is not a multiple of 64 (OpenAI's rule heads = width / 64 does not apply); "
                "pass --clip-heads N");
}

ClipTextConfig infer_clip_text_config(const SafeTensors& t, const std::string& prefix,
                                      std::optional<int> heads, const std::string& heads_by,
                                      const std::string& label, std::string& heads_why) {
  const auto& tok = shape_of(t, prefix + "token_embedding.weight", 2, label);
  const auto& pos = shape_of(t, prefix + "positional_embedding", 2, label);
  const auto& proj = shape_of(t, prefix + "text_projection", 2, label);
  const auto& fc = shape_of(t, prefix + "transformer.resblocks.0.mlp.c_fc.weight", 2, label);
  ClipTextConfig c;
  c.vocab_size = to_int(tok[0], "vocab size", label);
  c.width = to_int(tok[1], "width", label);
  c.context_length = to_int(pos[0], "context length", label);
  c.embed_dim = to_int(proj[1], "embed_dim", label);
  c.mlp_width = to_int(fc[0], "MLP width", label);
  c.layers = 0;
  while (t.has(prefix + "transformer.resblocks." + std::to_string(c.layers) + ".mlp.c_fc.weight"))
    ++c.layers;
  c.heads = resolve_clip_heads(c.width, heads, heads_by, label, heads_why);
  c.validate(label);
  return c;
}

namespace {
ClipTextWeights clip_text_weights_by(const SafeTensors& in, const std::string& label,
                                     std::optional<int> heads, std::string heads_by);
}  // namespace

ClipTextWeights clip_text_weights_from(const SafeTensors& in, const std::string& label,
                                       std::optional<int> heads) {
  return clip_text_weights_by(in, label, heads, "--clip-heads");
}

namespace {
ClipTextWeights clip_text_weights_by(const SafeTensors& in, const std::string& label,
                                     std::optional<int> heads, std::string heads_by) {
  ClipTextWeights w;
  if (!heads) {
    // Our golden towers (and any safetensors written from a CLIP config) carry the count.
    auto it = in.metadata().find("transformer_heads");
    if (it != in.metadata().end()) {
      heads = parse_heads(it->second);
      if (!heads)
        throw_format(label + ": metadata \"transformer_heads\" is not an integer: " + it->second);
      heads_by = label + " metadata transformer_heads";
    }
  }
  if (is_hf(in)) {
    w.form = "safetensors-hf";
    w.tensors = from_hf(in, label, heads, heads_by, w);
    return w;
  }
  std::string why;
  w.config = infer_clip_text_config(in, "", heads, heads_by, label, why);
  w.notes.push_back(why);
  int skipped = 0;
  for (const auto& n : in.names()) {
    if (!is_openai_text_key(n)) {
      ++skipped;
      continue;
    }
    // A causal-mask buffer (not a weight) that some exports keep on the resblocks.
    if (n.size() > 10 && n.compare(n.size() - 10, 10, ".attn_mask") == 0) continue;
    w.tensors.add(n, in.get(n));
  }
  check_state_dict(clip_text_shapes(w.config), w.tensors, label);
  if (skipped) w.notes.push_back(std::to_string(skipped) + " non-text tensors skipped");
  return w;
}
}  // namespace

ClipTextWeights read_clip_text_weights(const std::string& path, std::optional<int> heads) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw_invalid(path + ": no such file (--clip)");
  const std::string bytes = core::read_file(path);
  if (bytes.size() >= 2 && bytes.compare(0, 2, "PK") == 0) {
    const io::TorchFile f = io::parse_torch_file(bytes, path);
    using Kind = io::PickleValue::Kind;
    SafeTensors sd;
    std::string form;
    if (f.root->kind == Kind::kObject && f.root->callable &&
        f.root->callable->kind == Kind::kGlobal && starts_with(f.root->callable->s, "__torch__.")) {
      walk_module(f, *f.root, "", sd, 0);  // TorchScript archive (OpenAI's ViT-B-32.pt)
      form = "torchscript";
      if (sd.names().empty())
        throw_format(path + ": the TorchScript archive's module holds no tensors");
    } else {
      sd = io::torch_state_dict(f);
      form = "state-dict";
    }
    std::string heads_by = "--clip-heads";
    if (!heads && form == "torchscript") heads = torchscript_text_heads(bytes, f, path, heads_by);
    ClipTextWeights w = clip_text_weights_by(sd, path, heads, heads_by);
    w.form = form;
    return w;
  }
  const SafeTensors st = SafeTensors::parse(bytes, path);
  std::string where;
  if (!heads && is_hf(st)) {
    if (auto h = hf_config_heads(path, where)) {
      ClipTextWeights w;
      w.tensors = from_hf(st, path, h, where, w);
      w.form = "safetensors-hf";
      return w;
    }
  }
  ClipTextWeights w = clip_text_weights_from(st, path, heads);
  if (w.form.empty()) w.form = "safetensors-openai";
  return w;
}

int store_lossless_f16(SafeTensors& tensors) {
  int converted = 0;
  for (const auto& n : tensors.names()) {
    const TensorData& t = tensors.get(n);
    if (t.dtype != DType::kF32) continue;
    const int64_t count = t.numel();
    TensorData h;
    h.dtype = DType::kF16;
    h.shape = t.shape;
    h.bytes.resize(static_cast<size_t>(count) * 2);
    bool exact = true;
    for (int64_t i = 0; i < count && exact; ++i) {
      float x;
      std::memcpy(&x, t.bytes.data() + 4 * i, 4);
      const uint16_t v = float_to_half_exact(x);
      std::memcpy(h.bytes.data() + 2 * i, &v, 2);
      exact = std::isfinite(x) || std::isinf(x);
    }
    if (!exact) continue;
    // Exact iff the half decodes back to the same float.
    const std::vector<float> back = h.to_f32();
    for (int64_t i = 0; i < count && exact; ++i) {
      float x;
      std::memcpy(&x, t.bytes.data() + 4 * i, 4);
      exact = back[static_cast<size_t>(i)] == x;
    }
    if (!exact) continue;
    tensors.add(n, std::move(h));
    ++converted;
  }
  return converted;
}

}  // namespace stmc::model
