// The MDM-SMPL denoiser architecture (spec §5, reference `TransformerDenoiser`) and the strict
// state-dict check shared by the loaders. Torch-free, so the CLI and converters can use it.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "io/safetensors.h"
#include "motion/smplrifke.h"

namespace stmc::model {

struct MdmConfig {
  int nfeats = motion::smplrifke::kNumFeats;  // motion features per frame
  int tx_dim = 512;      // text embedding width (CLIP ViT-B/32 sentence embedding)
  int latent_dim = 512;  // transformer width D
  int ff_size = 2048;    // feed-forward hidden width
  int num_layers = 8;
  int num_heads = 8;  // head dim = latent_dim / num_heads
  int nb_registers = 2;
  int n_text_tokens = 1;            // text tokens per condition the encoder produces (CLIP: 1)
  int max_len = 5000;               // positional-encoding table length: max tokens per sequence
  std::string activation = "gelu";  // exact (erf) GELU; the only one the reference model uses
  double dropout = 0.1;             // training only; inference runs in eval mode (no dropout)

  // Hidden width of the text projection MLP: the reference uses Linear(tx_dim, 2·D).
  int tx_hidden() const { return 2 * latent_dim; }
  int n_info_tokens() const { return 1 + n_text_tokens + nb_registers; }

  // Throws Error(kInvalidInput) naming the field; `where` names the source (file, option).
  void validate(const std::string& where) const;
  // A lower bound of the number of weights the architecture has (its transformer layers and
  // input/output projections), computed without building it: a model file must hold at least
  // that many numbers, which bounds what loading it can allocate (docs/reliability.md).
  double min_parameters() const;
  // (name, value, min, max) of the integer fields, as validate() checks them.
  std::vector<std::tuple<const char*, int, int, int>> field_bounds() const;
  nlohmann::json to_json() const;
  // Missing keys keep the defaults above (spec §5); unknown keys are rejected.
  static MdmConfig from_json(const nlohmann::json& j, const std::string& where);
  bool operator==(const MdmConfig& o) const { return to_json() == o.to_json(); }
};

using TensorShapes = std::vector<std::pair<std::string, std::vector<int64_t>>>;

// The state-dict names and shapes the architecture needs, in the reference's state_dict() order:
// `denoiser.*` (from the libtorch module itself, so it cannot drift), then the normalizer buffers
// motion_normalizer.{mean,std} [nfeats] and text_normalizer.{mean,std} [tx_dim].
// Implemented in mdm_denoiser.cpp (builds the module).
TensorShapes mdm_state_dict_shapes(const MdmConfig& config);

// Rejects a state dict that does not fit `config`: every missing, unexpected or mis-shaped
// tensor is named with both shapes (all problems listed, up to a limit), non-float dtypes too.
// Names starting with one of `ignored_prefixes` are not checked (e.g. "text_table.").
void check_state_dict(const TensorShapes& expected, const io::SafeTensors& tensors,
                      const std::string& label,
                      const std::vector<std::string>& ignored_prefixes = {});

std::string shape_string(const std::vector<int64_t>& shape);

}  // namespace stmc::model
