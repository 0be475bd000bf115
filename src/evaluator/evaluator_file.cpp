#include "evaluator/evaluator_file.h"

#include <cstring>

#include "evaluator/evaluator.h"
#include "io/safetensors.h"
#include "motion/smplrifke.h"
#include "stmc/error.h"

namespace stmc::evaluator {

using motion::smplrifke::kNumFeats;

void save_evaluator(const std::string& path, const EvaluatorFile& f) {
  io::SafeTensors st;
  st.set_metadata("stmc.kind", kEvaluatorKind);
  st.set_metadata("stmc.evaluator.config", f.config.to_json());
  for (const auto& kv : f.net->named_parameters()) {
    const torch::Tensor t = kv.value().detach().to(torch::kFloat32).contiguous();
    std::vector<float> v(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    st.add(kv.key(), io::TensorData::from_f32(t.sizes().vec(), v));
  }
  std::vector<float> mean(f.mean.begin(), f.mean.end()), std(f.std.begin(), f.std.end());
  st.add("motion_normalizer.mean", io::TensorData::from_f32({kNumFeats}, mean));
  st.add("motion_normalizer.std", io::TensorData::from_f32({kNumFeats}, std));
  f.vocab.add_to(&st, "text_vocab");
  st.save(path);
}

EvaluatorFile load_evaluator(const std::string& path) {
  const io::SafeTensors st = io::SafeTensors::load(path);
  const auto& md = st.metadata();
  const auto kind = md.find("stmc.kind");
  if (kind == md.end() || kind->second != kEvaluatorKind)
    throw_invalid(path + ": not an evaluator model file (metadata stmc.kind must be \"" +
                  std::string(kEvaluatorKind) + "\"; train one with `stmc eval train`)");
  const auto cfg = md.find("stmc.evaluator.config");
  if (cfg == md.end()) throw_format(path + ": metadata \"stmc.evaluator.config\" is missing");
  EvaluatorFile f;
  f.config = EvaluatorConfig::from_json(cfg->second, path);
  f.net = EvaluatorNet(f.config);
  torch::NoGradGuard no_grad;
  for (auto& kv : f.net->named_parameters()) {
    if (!st.has(kv.key())) throw_format(path + ": tensor \"" + kv.key() + "\" is missing");
    const io::TensorData& td = st.get(kv.key());
    if (td.shape != kv.value().sizes().vec())
      throw_format(path + ": tensor \"" + kv.key() + "\" has the wrong shape");
    const std::vector<float> v = td.to_f32();
    kv.value().copy_(
        torch::from_blob(const_cast<float*>(v.data()), kv.value().sizes(), torch::kFloat32));
  }
  const std::vector<double> mean = st.get("motion_normalizer.mean").to_f64();
  const std::vector<double> std = st.get("motion_normalizer.std").to_f64();
  if (mean.size() != kNumFeats || std.size() != kNumFeats)
    throw_format(path + ": motion_normalizer.mean/std must have " + std::to_string(kNumFeats) +
                 " values");
  f.mean = mean;
  f.std = std;
  f.vocab = text::WordVectors::from(st, "text_vocab");
  if (f.vocab.dim() != f.config.word_dim)
    throw_format(path + ": text_vocab vectors have " + std::to_string(f.vocab.dim()) +
                 " values, the config says " + std::to_string(f.config.word_dim));
  f.net->eval();
  return f;
}

}  // namespace stmc::evaluator
