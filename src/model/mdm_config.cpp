#include "model/mdm_config.h"

#include <map>
#include <tuple>

#include "stmc/error.h"

namespace stmc::model {

namespace {
// Maximum problems listed in one error message (the rest are counted).
constexpr size_t kMaxListed = 12;

bool is_float(io::DType d) {
  return d == io::DType::kF32 || d == io::DType::kF64 || d == io::DType::kF16 ||
         d == io::DType::kBF16;
}
}  // namespace

std::string shape_string(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

void MdmConfig::validate(const std::string& where) const {
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw_invalid(where + ": invalid denoiser architecture: " + what);
  };
  for (const auto& [name, value, lo, hi] : field_bounds()) {
    need(value >= lo && value <= hi, std::string(name) + " " + std::to_string(value) +
                                         " is not in " + std::to_string(lo) + ".." +
                                         std::to_string(hi));
  }
  need(latent_dim % 2 == 0, "latent_dim must be even and >= 2");
  need(latent_dim % num_heads == 0,
       "num_heads must divide latent_dim (" + std::to_string(latent_dim) + ")");
  need(max_len >= n_info_tokens() + 1, "max_len must leave room for motion frames");
  need(activation == "gelu", "activation \"" + activation + "\" is not supported (only gelu)");
  need(dropout >= 0 && dropout < 1, "dropout must be in [0, 1)");
}

std::vector<std::tuple<const char*, int, int, int>> MdmConfig::field_bounds() const {
  // Each field's range: generous for the MDMs we know (the released model has 27 M
  // parameters, the shipped one 0.94 M), small enough that no single field can ask for an
  // absurd module; min_parameters() then ties the whole to the file's size.
  return {{"nfeats", nfeats, 1, 4096},
          {"tx_dim", tx_dim, 1, 8192},
          {"latent_dim", latent_dim, 2, 8192},
          {"ff_size", ff_size, 1, 65536},
          {"num_layers", num_layers, 0, 256},
          {"num_heads", num_heads, 1, 256},
          {"nb_registers", nb_registers, 0, 1024},
          {"n_text_tokens", n_text_tokens, 1, 1024},
          {"max_len", max_len, 1, 1000000}};
}

double MdmConfig::min_parameters() const {
  const double l = latent_dim;
  // Per layer: attention in/out projections (4 l^2) and the two feed-forward matrices (2 l ff);
  // then the motion input and output projections and the text projection.
  return num_layers * (4.0 * l * l + 2.0 * l * ff_size) + 2.0 * nfeats * l + tx_dim * l;
}

nlohmann::json MdmConfig::to_json() const {
  return {{"nfeats", nfeats},
          {"tx_dim", tx_dim},
          {"latent_dim", latent_dim},
          {"ff_size", ff_size},
          {"num_layers", num_layers},
          {"num_heads", num_heads},
          {"nb_registers", nb_registers},
          {"n_text_tokens", n_text_tokens},
          {"max_len", max_len},
          {"activation", activation},
          {"dropout", dropout}};
}

MdmConfig MdmConfig::from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw_invalid(where + ": the denoiser architecture must be a JSON object");
  MdmConfig c;
  const std::map<std::string, int*> ints = {{"nfeats", &c.nfeats},
                                            {"tx_dim", &c.tx_dim},
                                            {"latent_dim", &c.latent_dim},
                                            {"ff_size", &c.ff_size},
                                            {"num_layers", &c.num_layers},
                                            {"num_heads", &c.num_heads},
                                            {"nb_registers", &c.nb_registers},
                                            {"n_text_tokens", &c.n_text_tokens},
                                            {"max_len", &c.max_len}};
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (auto f = ints.find(k); f != ints.end()) {
      if (!it->is_number_integer() || it->get<int64_t>() < -(int64_t(1) << 30) ||
          it->get<int64_t>() > (int64_t(1) << 30))
        throw_invalid(where + ": architecture field \"" + k + "\" must be an integer" +
                      (it->is_number_integer() ? " of at most 2^30" : ""));
      *f->second = it->get<int>();
    } else if (k == "activation") {
      if (!it->is_string()) throw_invalid(where + ": \"activation\" must be a string");
      c.activation = it->get<std::string>();
    } else if (k == "dropout") {
      if (!it->is_number()) throw_invalid(where + ": \"dropout\" must be a number");
      c.dropout = it->get<double>();
    } else {
      throw_invalid(where + ": unknown architecture field \"" + k + "\"");
    }
  }
  c.validate(where);
  return c;
}

void check_state_dict(const TensorShapes& expected, const io::SafeTensors& tensors,
                      const std::string& label, const std::vector<std::string>& ignored_prefixes) {
  std::vector<std::string> problems;
  std::map<std::string, const std::vector<int64_t>*> want;
  for (const auto& [name, shape] : expected) {
    want[name] = &shape;
    if (!tensors.has(name)) {
      problems.push_back("missing tensor \"" + name + "\" " + shape_string(shape));
      continue;
    }
    const auto& t = tensors.get(name);
    if (t.shape != shape)
      problems.push_back("tensor \"" + name + "\" has shape " + shape_string(t.shape) +
                         " but the architecture needs " + shape_string(shape));
    else if (!is_float(t.dtype))
      problems.push_back("tensor \"" + name + "\" has dtype " + io::dtype_name(t.dtype) +
                         " (a float dtype is needed)");
  }
  for (const auto& name : tensors.names()) {
    bool ignored = false;
    for (const auto& p : ignored_prefixes) ignored |= name.rfind(p, 0) == 0;
    if (!ignored && !want.count(name))
      problems.push_back("unexpected tensor \"" + name + "\" " +
                         shape_string(tensors.get(name).shape));
  }
  if (problems.empty()) return;
  std::string msg = label + ": the weights do not fit the architecture (" +
                    std::to_string(problems.size()) + " problem" +
                    (problems.size() > 1 ? "s" : "") + "):";
  for (size_t i = 0; i < problems.size() && i < kMaxListed; ++i) msg += "\n  " + problems[i];
  if (problems.size() > kMaxListed)
    msg += "\n  ... and " + std::to_string(problems.size() - kMaxListed) + " more";
  throw_format(msg);
}

}  // namespace stmc::model
