// Where the models that ship in the repository's models/ folder are found, so that
// `stmc generate`, `stmc serve`, `stmc probe` and `stmc bodyparts` work with no --model flag.
#pragma once

#include <string>

namespace stmc {

// Repository-relative names of the shipped files.
inline constexpr const char* kShippedGeneratorModel = "models/stmc-small.safetensors";
inline constexpr const char* kShippedBodyPartModel = "models/bodyparts.safetensors";

// Resolves a shipped model: the environment variable `env_var` (when set and non-empty, it
// must name a readable file), else `relative` under the working folder, else under the
// folders above the executable (build/stmc -> <checkout>/models/...). Throws
// Error(kInvalidInput) naming everything it tried and `hint`.
std::string find_shipped_model(const std::string& relative, const std::string& env_var,
                               const std::string& hint);

// The default generator (env STMC_MODEL) and body-part predictor (env STMC_BODYPARTS_MODEL).
std::string default_generator_model();
std::string default_body_part_model();

}  // namespace stmc
