#include "train/train_config.h"

#include <cmath>
#include <functional>
#include <map>

#include "core/file_util.h"
#include "model/model_file.h"
#include "motion/smplrifke.h"
#include "stmc/engine.h"
#include "stmc/error.h"

namespace stmc::train {

namespace {

// One settable field of a section: reads a JSON value (type-checked) into the config.
using Setter = std::function<void(const nlohmann::json&, const std::string& field)>;

template <typename T>
Setter number(T* out) {
  return [out](const nlohmann::json& v, const std::string& field) {
    if constexpr (std::is_integral_v<T>) {
      if (!v.is_number_integer()) throw_invalid(field + " must be an integer");
    } else {
      if (!v.is_number()) throw_invalid(field + " must be a number");
    }
    *out = v.get<T>();
  };
}

Setter strings(std::vector<std::string>* out) {
  return [out](const nlohmann::json& v, const std::string& field) {
    if (!v.is_array()) throw_invalid(field + " must be a list of strings");
    out->clear();
    for (const auto& e : v) {
      if (!e.is_string()) throw_invalid(field + " must be a list of strings");
      out->push_back(e.get<std::string>());
    }
  };
}

Setter text(std::string* out) {
  return [out](const nlohmann::json& v, const std::string& field) {
    if (!v.is_string()) throw_invalid(field + " must be a string");
    *out = v.get<std::string>();
  };
}

Setter boolean(bool* out) {
  return [out](const nlohmann::json& v, const std::string& field) {
    if (!v.is_boolean()) throw_invalid(field + " must be true or false");
    *out = v.get<bool>();
  };
}

void read_section(const nlohmann::json& j, const char* name,
                  const std::map<std::string, Setter>& fields, const std::string& where) {
  if (!j.contains(name)) return;
  const nlohmann::json& s = j.at(name);
  const std::string sec = where + ": \"" + name + "\"";
  if (!s.is_object()) throw_invalid(sec + " must be a JSON object");
  for (auto it = s.begin(); it != s.end(); ++it) {
    auto f = fields.find(it.key());
    if (f == fields.end()) {
      std::string known;
      for (const auto& [k, _] : fields) known += (known.empty() ? "" : ", ") + k;
      throw_invalid(sec + ": unknown field \"" + it.key() + "\" (known: " + known + ")");
    }
    f->second(*it, where + ": field \"" + std::string(name) + "." + it.key() + "\"");
  }
}

}  // namespace

model::MdmConfig TrainConfig::default_model() {
  model::MdmConfig m;
  m.tx_dim = 100;  // GloVe 6B 100-d word vectors
  m.n_text_tokens = 24;
  m.latent_dim = 256;
  m.ff_size = 1024;
  m.num_layers = 6;
  m.num_heads = 4;
  m.max_len = 1024;  // time + text + registers + up to 10 s of frames, with room to spare
  return m;
}

int TrainConfig::frames(double seconds) const {
  return static_cast<int>(std::lround(seconds * fps));
}

double TrainConfig::lr_at(int64_t step) const {
  double r = lr;
  if (warmup_steps > 0) r *= std::min(1.0, static_cast<double>(step + 1) / warmup_steps);
  if (lr_decay_steps > 0 && step > lr_decay_start) {
    const double u = std::min(1.0, static_cast<double>(step - lr_decay_start) / lr_decay_steps);
    const double k = 0.5 * (1.0 + std::cos(M_PI * u));  // 1 → 0
    r = lr_final + (r - lr_final) * k;
  }
  return r;
}

void TrainConfig::validate(const std::string& where) const {
  model.validate(where + ": \"model\"");
  auto need = [&](bool ok, const std::string& field, const std::string& what) {
    if (!ok) throw_invalid(where + ": field \"" + field + "\" " + what);
  };
  need(model.nfeats == motion::smplrifke::kNumFeats, "model.nfeats",
       "must be " + std::to_string(motion::smplrifke::kNumFeats) + " (smplrifke features)");
  need(lr > 0 && std::isfinite(lr), "optim.lr", "must be > 0");
  need(weight_decay >= 0, "optim.weight_decay", "must be >= 0");
  need(beta1 >= 0 && beta1 < 1, "optim.beta1", "must be in [0, 1)");
  need(beta2 >= 0 && beta2 < 1, "optim.beta2", "must be in [0, 1)");
  need(adam_eps > 0, "optim.eps", "must be > 0");
  need(warmup_steps >= 0, "optim.warmup_steps", "must be >= 0");
  need(lr_decay_start >= 0, "optim.lr_decay_start", "must be >= 0");
  need(lr_decay_steps >= 0, "optim.lr_decay_steps", "must be >= 0 (0 = constant lr)");
  need(lr_final >= 0 && lr_final <= lr, "optim.lr_final", "must be in [0, optim.lr]");
  need(grad_clip >= 0, "optim.grad_clip", "must be >= 0 (0 = off)");
  need(min_snr_gamma >= 0 && std::isfinite(min_snr_gamma), "optim.min_snr_gamma",
       "must be >= 0 (0 = uniform weighting)");
  need(root_weight > 0 && std::isfinite(root_weight), "optim.root_weight", "must be > 0");
  need(foot_velocity_weight >= 0 && std::isfinite(foot_velocity_weight),
       "optim.foot_velocity_weight", "must be >= 0 (0 = off)");
  need(foot_contact_weight >= 0 && std::isfinite(foot_contact_weight), "optim.foot_contact_weight",
       "must be >= 0 (0 = off)");
  need(batch_size >= 1, "train.batch_size", "must be >= 1");
  need(micro_batches >= 1 && micro_batches <= batch_size, "train.micro_batches",
       "must be in 1..train.batch_size");
  need(max_steps >= 1, "train.max_steps", "must be >= 1");
  need(ema_decay >= 0 && ema_decay < 1, "train.ema_decay", "must be in [0, 1)");
  need(val_every >= 1, "train.val_every", "must be >= 1");
  need(checkpoint_every >= 1, "train.checkpoint_every", "must be >= 1");
  need(log_every >= 1, "train.log_every", "must be >= 1");
  need(fps > 0, "data.fps", "must be > 0");
  need(frames(crop_min_s) >= 1, "data.crop_min_s", "must be at least one frame");
  need(crop_max_s >= crop_min_s, "data.crop_max_s", "must be >= data.crop_min_s");
  need(frames(trans_min_s) >= 1, "data.trans_min_s", "must be at least one frame");
  need(trans_max_s >= trans_min_s, "data.trans_max_s", "must be >= data.trans_min_s");
  need(drop_cond >= 0 && drop_cond <= 1, "data.drop_cond", "must be in [0, 1]");
  need(drop_trans >= 0 && drop_trans <= 1, "data.drop_trans", "must be in [0, 1]");
  need(mix_parts >= 0 && mix_parts <= 1, "data.mix_parts", "must be in [0, 1]");
  need(mix_donor_share >= 0 && mix_donor_share <= 1, "data.mix_donor_share", "must be in [0, 1]");
  need(mix_donor_share == 0 || !mix_donor_actions.empty(), "data.mix_donor_share",
       "needs data.mix_donor_actions (the actions to draw the donors from)");
  for (const std::string& a : mix_donor_actions)
    need(!a.empty(), "data.mix_donor_actions", "must not hold an empty action name");
  need(balance_min_clips >= 0, "data.balance_min_clips", "must be >= 0 (0 = off)");
  need(balance_max_repeat >= 1 && balance_max_repeat <= 1000, "data.balance_max_repeat",
       "must be in 1..1000");
  need(val_crops >= 1, "val.crops", "must be >= 1");
  need(sampling_guidance >= 0 && sampling_guidance <= kMaxGuidance, "sampling.guidance",
       "must be in 0.." + std::to_string(static_cast<int>(kMaxGuidance)) +
           " (0 = none: generation uses the reference's 2.5)");
  if (!sampling_sampler.empty()) {
    bool known = false;
    std::string names;
    for (const char* n : model::kSamplerNames) {
      known = known || sampling_sampler == n;
      names += std::string(names.empty() ? "" : ", ") + n;
    }
    need(known, "sampling.sampler", "\"" + sampling_sampler + "\" is not one of " + names);
  }
  if (!sampling_context.empty()) {
    bool known = false;
    for (const char* n : model::kCropContextNames) known = known || sampling_context == n;
    need(known, "sampling.context", "\"" + sampling_context + "\" is not one of shared, own");
  }
  need(sampling_switch_t >= 0 && sampling_switch_t < timesteps, "sampling.switch_t",
       "must be in 1..diffusion steps - 1 (0 = none: T / 2)");
  need(val_timesteps >= 1 && val_timesteps <= timesteps, "val.timesteps",
       "must be in 1..diffusion steps");
  need(timesteps >= 1 && timesteps <= model.max_len, "train.timesteps",
       "must be in 1..model.max_len");
  const int max_tokens = model.n_info_tokens() + frames(std::max(crop_max_s, trans_max_s));
  need(max_tokens <= model.max_len, "model.max_len",
       "must hold " + std::to_string(max_tokens) + " tokens (info tokens + the longest crop)");
}

nlohmann::json TrainConfig::to_json() const {
  nlohmann::json j = {{"model", model.to_json()},
                      {"optim",
                       {{"lr", lr},
                        {"weight_decay", weight_decay},
                        {"beta1", beta1},
                        {"beta2", beta2},
                        {"eps", adam_eps},
                        {"warmup_steps", warmup_steps},
                        {"grad_clip", grad_clip},
                        {"min_snr_gamma", min_snr_gamma},
                        {"root_weight", root_weight},
                        {"foot_velocity_weight", foot_velocity_weight},
                        {"foot_contact_weight", foot_contact_weight},
                        {"lr_decay_start", lr_decay_start},
                        {"lr_decay_steps", lr_decay_steps},
                        {"lr_final", lr_final}}},
                      {"train",
                       {{"batch_size", batch_size},
                        {"micro_batches", micro_batches},
                        {"max_steps", max_steps},
                        {"seed", seed},
                        {"ema_decay", ema_decay},
                        {"val_every", val_every},
                        {"checkpoint_every", checkpoint_every},
                        {"log_every", log_every},
                        {"timesteps", timesteps}}},
                      {"data",
                       {{"fps", fps},
                        {"crop_min_s", crop_min_s},
                        {"crop_max_s", crop_max_s},
                        {"trans_min_s", trans_min_s},
                        {"trans_max_s", trans_max_s},
                        {"drop_cond", drop_cond},
                        {"drop_trans", drop_trans},
                        {"whole_multi_action", whole_multi_action},
                        {"mix_parts", mix_parts},
                        {"balance_min_clips", balance_min_clips},
                        {"balance_max_repeat", balance_max_repeat}}},
                      {"val", {{"crops", val_crops}, {"timesteps", val_timesteps}}},
                      {"sampling", {{"guidance", sampling_guidance}}}};
  // Written only when used, so the configs of runs made before these fields read back the same.
  if (!mix_donor_actions.empty() || mix_donor_share != 0) {
    j["data"]["mix_donor_actions"] = mix_donor_actions;
    j["data"]["mix_donor_share"] = mix_donor_share;
  }
  if (!sampling_sampler.empty()) j["sampling"]["sampler"] = sampling_sampler;
  if (sampling_switch_t != 0) j["sampling"]["switch_t"] = sampling_switch_t;
  if (!sampling_context.empty()) j["sampling"]["context"] = sampling_context;
  return j;
}

TrainConfig TrainConfig::from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw_invalid(where + ": the training config must be a JSON object");
  TrainConfig c;
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const char* kSections[] = {"model", "optim", "train", "data", "val", "sampling"};
    bool known = false;
    for (const char* s : kSections) known = known || it.key() == s;
    if (!known)
      throw_invalid(where + ": unknown section \"" + it.key() +
                    "\" (known: model, optim, train, data, val, sampling)");
  }
  if (j.contains("model")) {
    // Unset architecture fields keep the trainer's defaults (GloVe tokens), not the reference's.
    nlohmann::json m = default_model().to_json();
    if (!j.at("model").is_object()) throw_invalid(where + ": \"model\" must be a JSON object");
    for (auto it = j.at("model").begin(); it != j.at("model").end(); ++it) {
      if (!m.contains(it.key()))
        throw_invalid(where + ": \"model\": unknown field \"" + it.key() + "\"");
      m[it.key()] = *it;
    }
    c.model = model::MdmConfig::from_json(m, where + ": \"model\"");
  }
  read_section(j, "optim",
               {{"lr", number(&c.lr)},
                {"weight_decay", number(&c.weight_decay)},
                {"beta1", number(&c.beta1)},
                {"beta2", number(&c.beta2)},
                {"eps", number(&c.adam_eps)},
                {"warmup_steps", number(&c.warmup_steps)},
                {"grad_clip", number(&c.grad_clip)},
                {"min_snr_gamma", number(&c.min_snr_gamma)},
                {"root_weight", number(&c.root_weight)},
                {"foot_velocity_weight", number(&c.foot_velocity_weight)},
                {"foot_contact_weight", number(&c.foot_contact_weight)},
                {"lr_decay_start", number(&c.lr_decay_start)},
                {"lr_decay_steps", number(&c.lr_decay_steps)},
                {"lr_final", number(&c.lr_final)}},
               where);
  read_section(j, "train",
               {{"batch_size", number(&c.batch_size)},
                {"micro_batches", number(&c.micro_batches)},
                {"max_steps", number(&c.max_steps)},
                {"seed", number(&c.seed)},
                {"ema_decay", number(&c.ema_decay)},
                {"val_every", number(&c.val_every)},
                {"checkpoint_every", number(&c.checkpoint_every)},
                {"log_every", number(&c.log_every)},
                {"timesteps", number(&c.timesteps)}},
               where);
  read_section(j, "data",
               {{"fps", number(&c.fps)},
                {"crop_min_s", number(&c.crop_min_s)},
                {"crop_max_s", number(&c.crop_max_s)},
                {"trans_min_s", number(&c.trans_min_s)},
                {"trans_max_s", number(&c.trans_max_s)},
                {"drop_cond", number(&c.drop_cond)},
                {"drop_trans", number(&c.drop_trans)},
                {"whole_multi_action", boolean(&c.whole_multi_action)},
                {"mix_parts", number(&c.mix_parts)},
                {"mix_donor_actions", strings(&c.mix_donor_actions)},
                {"mix_donor_share", number(&c.mix_donor_share)},
                {"balance_min_clips", number(&c.balance_min_clips)},
                {"balance_max_repeat", number(&c.balance_max_repeat)}},
               where);
  read_section(j, "val", {{"crops", number(&c.val_crops)}, {"timesteps", number(&c.val_timesteps)}},
               where);
  read_section(j, "sampling",
               {{"guidance", number(&c.sampling_guidance)},
                {"sampler", text(&c.sampling_sampler)},
                {"switch_t", number(&c.sampling_switch_t)},
                {"context", text(&c.sampling_context)}},
               where);
  c.validate(where);
  return c;
}

TrainConfig TrainConfig::load(const std::string& path) {
  const std::string text = core::read_file(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(ErrorCode::kFormat, path + ": not valid JSON: " + e.what());
  }
  return from_json(j, path);
}

}  // namespace stmc::train
