// A tiny random generator model (latent 32, 1 layer, 10 diffusion steps) with an embedded text
// table of the given texts, saved once per process: what the engine and CLI tests generate
// with (no weights in the repository). Header-only: the test CMake globs *_test.cpp.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "model/mdm_denoiser.h"
#include "model/model_file.h"
#include "test_support.h"

namespace stmc::test {

// `max_len` 0 keeps MdmConfig's positional table; `timesteps` and `seed` as the random weights.
inline std::string make_tiny_model(const std::vector<std::string>& texts, const std::string& dir,
                                   int max_len = 0, int timesteps = 10, int seed = 3) {
  model::MdmConfig c;
  c.latent_dim = 32, c.num_layers = 1, c.num_heads = 4, c.ff_size = 48, c.n_text_tokens = 1;
  if (max_len > 0) c.max_len = max_len;
  auto m = model::MdmModel::random(c, seed);
  model::ModelFile f = m->to_model_file();
  f.diffusion.timesteps = timesteps;
  std::vector<float> emb;
  for (size_t i = 0; i < texts.size(); ++i) {
    for (int d = 0; d < c.tx_dim; ++d) emb.push_back(std::sin(0.1f * d + i));
  }
  f.text_table = model::TextTable(texts, emb, 1, c.tx_dim, {}, "tiny");
  const std::string p = test::temp_dir(dir) + "/tiny.stmc.safetensors";
  f.save(p);
  return p;
}

}  // namespace stmc::test
