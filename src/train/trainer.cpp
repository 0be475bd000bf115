#include "train/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <mutex>
#include <numeric>

#include "dist/gradient_reducer.h"
#include "dist/group.h"
#include "model/mdm_denoiser.h"
#include "sampler/noise_schedule.h"
#include "stmc/error.h"
#include "train/adamw.h"
#include "train/crop_sampler.h"
#include "train/training_batch.h"

namespace stmc::train {

namespace {

constexpr const char* kCheckpointKey = "stmc_checkpoint";
constexpr const char* kCheckpointFormat = "stmc-train-checkpoint";
constexpr int kCheckpointVersion = 1;
// Seeds derived from config.seed for the independent streams.
constexpr uint64_t kTorchStream = 0x5EEDull, kValStream = 0xFA11ull;
// Dropout masks of a distributed rank: one stream per (step, rank), seeded from these.
constexpr uint64_t kDropoutStream = 0xD809ull;

io::TensorData to_data(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  std::vector<float> v(static_cast<size_t>(c.numel()));
  std::memcpy(v.data(), c.data_ptr<float>(), v.size() * sizeof(float));
  return io::TensorData::from_f32(std::vector<int64_t>(c.sizes().begin(), c.sizes().end()), v);
}

void copy_into(torch::Tensor& dst, const io::TensorData& td, const std::string& where) {
  const std::vector<int64_t> shape(dst.sizes().begin(), dst.sizes().end());
  if (td.shape != shape)
    throw_format(where + ": shape " + model::shape_string(td.shape) + ", expected " +
                 model::shape_string(shape));
  std::vector<float> v = td.to_f32();
  torch::NoGradGuard no_grad;
  dst.copy_(torch::from_blob(v.data(), td.shape, torch::kFloat32));
}

torch::Tensor from_f64(const std::vector<double>& v) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(v.size())});
  for (size_t i = 0; i < v.size(); ++i) t[static_cast<int64_t>(i)] = static_cast<float>(v[i]);
  return t;
}

nlohmann::json history_json(const std::vector<HistoryEntry>& h) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& e : h)
    a.push_back({e.step, e.seconds, e.loss, e.val, e.val_ema, e.val_ema_by_t});
  return a;
}

}  // namespace

struct Trainer::State {
  State(const TrainConfig& c, const TrainingSet& d)
      : cfg(c),
        data(d),
        net(model::MdmModel::random(c.model, c.seed)),
        ema(model::MdmModel::random(c.model, c.seed)),
        schedule(sampler::NoiseSchedule::cosine(c.timesteps)),
        crops(c),
        slots(epoch_slots(d.train, c.balance_min_clips, c.balance_max_repeat)),
        order(static_cast<int>(slots.size()), c.seed),
        rng(c.seed) {}

  TrainConfig cfg;
  const TrainingSet& data;
  std::unique_ptr<model::MdmModel> net, ema;
  std::vector<std::string> names;
  std::vector<torch::Tensor> params, ema_params;
  std::unique_ptr<AdamW> adam;
  sampler::NoiseSchedule schedule;
  TextStats text;
  CropSampler crops;
  std::vector<int> slots;  // epoch_slots: the clip of each position of an epoch
  ClipOrder order;
  Rng rng;
  int64_t step = 0;
  double seconds = 0;
  std::vector<HistoryEntry> history;
  std::vector<TrainBatch> val_batches;
  std::vector<int64_t> val_t;
  LossOptions loss;
  dist::Group* group = nullptr;
  std::unique_ptr<dist::GradientReducer> reducer;
};

Trainer::Trainer(const TrainConfig& config, const TrainingSet& data) {
  config.validate("training config");
  if (data.vocab.dim() != config.model.tx_dim)
    throw_invalid("training config: field \"model.tx_dim\" is " +
                  std::to_string(config.model.tx_dim) + " but the word vectors of " + data.label +
                  " have " + std::to_string(data.vocab.dim()) + " dimensions");
  if (data.train.empty() || data.val.empty())
    throw_invalid(data.label + ": the training set needs train and val clips");
  s_ = std::make_unique<State>(config, data);
  State& s = *s_;
  s.crops.prepare_donors(data.train);
  auto& m = s.net->module();
  m->train();
  for (const auto& p : m->named_parameters(true)) {
    s.names.push_back(p.key());
    p.value().set_requires_grad(true);
    s.params.push_back(p.value());
  }
  for (const auto& p : s.ema->module()->named_parameters(true)) s.ema_params.push_back(p.value());
  {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < s.params.size(); ++i) s.ema_params[i].copy_(s.params[i]);
  }
  s.adam = std::make_unique<AdamW>(
      s.params, AdamWOptions{config.weight_decay, config.beta1, config.beta2, config.adam_eps});
  s.text = text_stats(data);
  s.loss.min_snr_gamma = config.min_snr_gamma;
  s.loss.root_weight = config.root_weight;
  s.loss.foot_velocity_weight = config.foot_velocity_weight;
  s.loss.foot_contact_weight = config.foot_contact_weight;
  s.loss.mean = torch::tensor(data.mean, torch::kFloat64).to(torch::kFloat32);
  s.loss.std = torch::tensor(data.std, torch::kFloat64).to(torch::kFloat32);
  torch::manual_seed(config.seed ^ kTorchStream);

  // The fixed validation set: val_crops conditioned crops (caption 0) over the val clips.
  Rng vrng(config.seed ^ kValStream);
  std::vector<CropSpec> specs;
  for (int i = 0; i < config.val_crops; ++i) {
    specs.push_back(s.crops.sample_conditioned(
        vrng, data.val, i % static_cast<int>(data.val.size()), /*random_caption=*/false));
    if (static_cast<int>(specs.size()) == config.batch_size || i + 1 == config.val_crops) {
      s.val_batches.push_back(
          make_batch(data, data.val, specs, s.text, config.model.n_text_tokens));
      specs.clear();
    }
  }
  for (int j = 0; j < config.val_timesteps; ++j)
    s.val_t.push_back(
        static_cast<int64_t>((2 * j + 1) * config.timesteps / (2 * config.val_timesteps)));
}

Trainer::~Trainer() = default;

int64_t Trainer::steps_done() const {
  return s_->step;
}
const TrainConfig& Trainer::config() const {
  return s_->cfg;
}
int64_t Trainer::n_parameters() const {
  return s_->net->n_parameters();
}
double& Trainer::seconds() {
  return s_->seconds;
}
std::vector<HistoryEntry>& Trainer::history() {
  return s_->history;
}

namespace {

// Rows of `specs` sorted by length (stable): the micro-batch and the shard order.
std::vector<int> rows_by_length(const std::vector<CropSpec>& specs) {
  std::vector<int> order(specs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int c) {
    return specs[static_cast<size_t>(a)].length < specs[static_cast<size_t>(c)].length;
  });
  return order;
}

// The loss sum of `rows` (sorted by length) of the batch, cut into k consecutive chunks, each
// padded only to its own longest crop, each divided by `n` and backpropagated; `before_last` runs
// before the last chunk's backward. Returns the sum of the chunks' losses.
double chunked_backward(model::MdmDenoiserImpl& net, const TrainingSet& data,
                        const std::vector<CropSpec>& specs, const std::vector<int>& rows, int k,
                        const torch::Tensor& t, const torch::Tensor& noise, double n,
                        const TextStats& text, int n_tokens, const sampler::NoiseSchedule& sched,
                        const LossOptions& lo, const std::function<void()>& before_last) {
  const int n_rows = static_cast<int>(rows.size());
  k = std::max(1, std::min(k, n_rows));
  double value = 0;
  for (int q = 0; q < k; ++q) {
    const int lo_i = q * n_rows / k, hi_i = (q + 1) * n_rows / k;
    if (hi_i <= lo_i) continue;
    std::vector<CropSpec> part;
    std::vector<int64_t> idx;
    for (int i = lo_i; i < hi_i; ++i) {
      part.push_back(specs[static_cast<size_t>(rows[static_cast<size_t>(i)])]);
      idx.push_back(rows[static_cast<size_t>(i)]);
    }
    const TrainBatch c = make_batch(data, data.train, part, text, n_tokens);
    const torch::Tensor ti = torch::tensor(idx, torch::kInt64);
    const torch::Tensor nc = noise.index_select(0, ti).narrow(1, 0, c.x0.size(1)).contiguous();
    torch::Tensor loss = diffusion_loss_sum(net, c, t.index_select(0, ti), nc, sched, lo) / n;
    if (q == k - 1 && before_last) before_last();
    loss.backward();
    value += loss.item<double>();
  }
  return value;
}

}  // namespace

double Trainer::step() {
  State& s = *s_;
  std::vector<CropSpec> specs;
  for (int i = 0; i < s.cfg.batch_size; ++i) {
    const int clip = s.slots[static_cast<size_t>(s.order.next())];
    specs.push_back(s.crops.sample(s.rng, s.data.train, clip));
  }
  auto& m = s.net->module();
  m->zero_grad();
  double loss_value = 0;
  if (!s.group && s.cfg.micro_batches <= 1) {
    // One padded batch. t and noise are drawn for the whole batch in sampling order whatever
    // micro_batches and the world size are, so the random streams (and, without dropout, the
    // step) do not depend on them.
    const TrainBatch b = make_batch(s.data, s.data.train, specs, s.text, s.cfg.model.n_text_tokens);
    const torch::Tensor t = torch::randint(0, s.cfg.timesteps, {s.cfg.batch_size}, torch::kInt64);
    const torch::Tensor noise = torch::randn_like(b.x0);
    torch::Tensor loss = diffusion_loss(*m, b, t, noise, s.schedule, s.loss);
    loss.backward();
    loss_value = loss.item<double>();
  } else {
    // Examples sorted by length (stable) and, distributed, dealt round robin to the ranks; each
    // rank's rows cut into micro_batches chunks of nearly equal size, each padded only to its own
    // longest crop. Each chunk's loss sum is divided by the whole global batch's valid entries,
    // so the accumulated (and all-reduced) gradient is the one-batch gradient. t and noise
    // ([B, longest crop, 205], what randn_like of the padded batch draws) are the whole batch's.
    int64_t n_l = 1, frames = 0;
    for (const CropSpec& c : specs) {
      n_l = std::max<int64_t>(n_l, c.length);
      frames += c.length;
    }
    const torch::Tensor t = torch::randint(0, s.cfg.timesteps, {s.cfg.batch_size}, torch::kInt64);
    const torch::Tensor noise = torch::randn({s.cfg.batch_size, n_l, kNumFeatures});
    const double n = static_cast<double>(std::max<int64_t>(1, frames * kNumFeatures));
    const std::vector<int> sorted = rows_by_length(specs);
    if (!s.group) {
      loss_value = chunked_backward(*m, s.data, specs, sorted, s.cfg.micro_batches, t, noise, n,
                                    s.text, s.cfg.model.n_text_tokens, s.schedule, s.loss, nullptr);
    } else {
      const int world = s.group->world(), rank = s.group->rank();
      std::vector<int> mine;
      for (size_t i = static_cast<size_t>(rank); i < sorted.size(); i += static_cast<size_t>(world))
        mine.push_back(sorted[i]);
      // Dropout from this rank's own stream; the shared one continues where the draws above left
      // it.
      at::Generator gen = at::detail::getDefaultCPUGenerator();
      torch::Tensor shared_state;
      {
        std::lock_guard<std::mutex> lock(gen.mutex());
        shared_state = gen.get_state();
        gen.set_current_seed(s.cfg.seed ^ kDropoutStream ^ (static_cast<uint64_t>(s.step) << 20) ^
                             static_cast<uint64_t>(rank));
      }
      loss_value = chunked_backward(*m, s.data, specs, mine, s.cfg.micro_batches, t, noise, n,
                                    s.text, s.cfg.model.n_text_tokens, s.schedule, s.loss,
                                    [&] { s.reducer->prepare(); });
      s.reducer->finish("the all-reduce of step " + std::to_string(s.step + 1) + "'s gradients");
      {
        std::lock_guard<std::mutex> lock(gen.mutex());
        gen.set_state(shared_state);
      }
      std::vector<double> lv = {loss_value};
      s.group->allreduce_sum(lv, "the loss of step " + std::to_string(s.step + 1));
      loss_value = lv[0];
    }
  }
  if (s.cfg.grad_clip > 0) torch::nn::utils::clip_grad_norm_(s.params, s.cfg.grad_clip);
  s.adam->step(s.cfg.lr_at(s.step));
  ema_update(s.ema_params, s.params, ema_decay_at(s.cfg.ema_decay, s.step));
  ++s.step;
  return loss_value;
}

void Trainer::set_distributed(dist::Group* group) {
  State& s = *s_;
  s.reducer.reset();
  s.group = group;
  if (!group) return;
  if (s.cfg.batch_size < group->world())
    throw_invalid("train --distributed: field \"train.batch_size\" (" +
                  std::to_string(s.cfg.batch_size) + ") is smaller than the world size (" +
                  std::to_string(group->world()) + "): every rank needs a row");
  group->check_same(s.cfg.to_json().dump(), "the training config");
  group->check_same(s.data.fingerprint(), "the training data (" + s.data.fingerprint() + ")");
  s.reducer = std::make_unique<dist::GradientReducer>(*group, s.params);
}

int64_t Trainer::bytes_all_reduced_per_step() const {
  return s_->reducer ? s_->reducer->bytes_per_step() : 0;
}

ValLoss Trainer::validate() {
  State& s = *s_;
  torch::NoGradGuard no_grad;
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(s.cfg.seed ^ kValStream);
  // Distributed: batch q is this rank's when q % world == rank (every rank draws every batch's
  // noise, so the stream is one process's); the sums are then added over the ranks.
  const size_t world = s.group ? static_cast<size_t>(s.group->world()) : 1;
  const size_t rank = s.group ? static_cast<size_t>(s.group->rank()) : 0;
  const size_t n_t_values = s.val_t.size();
  // [se_model, se_ema, n, se_ema(t) per t, n(t) per t]
  std::vector<double> sums(3 + 2 * n_t_values, 0.0);
  for (size_t j = 0; j < n_t_values; ++j) {
    const int64_t tv = s.val_t[j];
    for (size_t q = 0; q < s.val_batches.size(); ++q) {
      const TrainBatch& b = s.val_batches[q];
      const torch::Tensor noise = torch::randn(b.x0.sizes(), gen, torch::kFloat32);
      if (q % world != rank) continue;
      const torch::Tensor t = torch::full({b.x0.size(0)}, tv, torch::kInt64);
      const torch::Tensor xt = q_sample(b, t, noise, s.schedule);
      sums[0] += masked_sq_error_sum(s.net->module()->forward(xt, b.mask, t, b.tx, b.tx_mask), b)
                     .item<double>();
      const double se =
          masked_sq_error_sum(s.ema->module()->forward(xt, b.mask, t, b.tx, b.tx_mask), b)
              .item<double>();
      const double n = static_cast<double>(valid_entries(b));
      sums[1] += se;
      sums[2] += n;
      sums[3 + j] += se;
      sums[3 + n_t_values + j] += n;
    }
  }
  if (s.group)
    s.group->allreduce_sum(sums, "the validation losses of step " + std::to_string(s.step));
  ValLoss out;
  for (size_t j = 0; j < n_t_values; ++j) {
    out.ema_by_t.push_back(sums[3 + j] / sums[3 + n_t_values + j]);
    out.t.push_back(s.val_t[j]);
  }
  out.model = sums[0] / sums[2];
  out.ema = sums[1] / sums[2];
  return out;
}

io::SafeTensors Trainer::checkpoint_tensors() const {
  const State& s = *s_;
  io::SafeTensors st;
  for (size_t i = 0; i < s.params.size(); ++i) {
    st.add("model." + s.names[i], to_data(s.params[i]));
    st.add("ema." + s.names[i], to_data(s.ema_params[i]));
    st.add("adam_m." + s.names[i], to_data(s.adam->exp_avg()[i]));
    st.add("adam_v." + s.names[i], to_data(s.adam->exp_avg_sq()[i]));
  }
  st.add("text_normalizer.mean", to_data(s.text.mean));
  st.add("text_normalizer.std", to_data(s.text.std));
  st.add("motion_normalizer.mean", to_data(from_f64(s.data.mean)));
  st.add("motion_normalizer.std", to_data(from_f64(s.data.std)));
  {
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    const torch::Tensor g = gen.get_state().contiguous();
    const auto* p = g.data_ptr<uint8_t>();
    st.add("rng.torch",
           io::TensorData::from_u8({g.numel()}, std::vector<uint8_t>(p, p + g.numel())));
  }
  const nlohmann::json meta = {
      {"format", kCheckpointFormat},
      {"version", kCheckpointVersion},
      {"config", s.cfg.to_json()},
      {"step", s.step},
      {"adam_steps", s.adam->steps()},
      {"rng", rng_state(s.rng)},
      {"loader", {{"epoch", s.order.epoch()}, {"position", s.order.position()}}},
      {"data", s.data.fingerprint()},
      {"seconds", s.seconds},
      {"history", history_json(s.history)}};
  st.set_metadata(kCheckpointKey, meta.dump());
  return st;
}

void Trainer::save_checkpoint(const std::string& path) const {
  checkpoint_tensors().save(path);  // temp file + rename: a kill leaves the previous one intact
}

std::string Trainer::checkpoint_bytes() const {
  return checkpoint_tensors().serialize();
}

namespace {
nlohmann::json checkpoint_meta(const io::SafeTensors& st, const std::string& path) {
  auto it = st.metadata().find(kCheckpointKey);
  if (it == st.metadata().end())
    throw_format(path + ": not an stmc training checkpoint (metadata \"" +
                 std::string(kCheckpointKey) + "\" is missing)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(it->second);
  } catch (const nlohmann::json::exception& e) {
    throw_format(path + ": checkpoint metadata is not valid JSON: " + e.what());
  }
  if (j.value("format", "") != kCheckpointFormat || j.value("version", 0) != kCheckpointVersion)
    throw_format(path + ": unsupported checkpoint format or version");
  return j;
}
}  // namespace

TrainConfig checkpoint_config(const std::string& path) {
  const io::SafeTensors st = io::SafeTensors::load(path);
  return TrainConfig::from_json(checkpoint_meta(st, path).at("config"), path + " (config)");
}

void Trainer::load_checkpoint(const std::string& path, bool fine_tune) {
  load_checkpoint_tensors(io::SafeTensors::load(path), path, fine_tune);
}

void Trainer::load_checkpoint_bytes(const std::string& bytes, const std::string& label,
                                    bool fine_tune) {
  load_checkpoint_tensors(io::SafeTensors::parse(bytes, label), label, fine_tune);
}

void Trainer::load_checkpoint_tensors(const io::SafeTensors& st, const std::string& path,
                                      bool fine_tune) {
  State& s = *s_;
  const nlohmann::json j = checkpoint_meta(st, path);
  try {
    const TrainConfig saved = TrainConfig::from_json(j.at("config"), path + " (config)");
    if (!(saved.model == s.cfg.model))
      throw_invalid(path + ": field \"model\" differs from the config: the checkpoint has " +
                    saved.model.to_json().dump() + ", the config " + s.cfg.model.to_json().dump());
    const std::string fp = j.at("data").get<std::string>();
    if (!fine_tune && fp != s.data.fingerprint())
      throw_invalid(path + ": trained on other data (" + fp + "), not " + s.data.label + " (" +
                    s.data.fingerprint() + ")");
    for (size_t i = 0; i < s.params.size(); ++i) {
      const std::string& n = s.names[i];
      copy_into(s.params[i], st.get("model." + n), path + " model." + n);
      copy_into(s.ema_params[i], st.get("ema." + n), path + " ema." + n);
      copy_into(s.adam->exp_avg()[i], st.get("adam_m." + n), path + " adam_m." + n);
      copy_into(s.adam->exp_avg_sq()[i], st.get("adam_v." + n), path + " adam_v." + n);
    }
    copy_into(s.text.mean, st.get("text_normalizer.mean"), path + " text_normalizer.mean");
    copy_into(s.text.std, st.get("text_normalizer.std"), path + " text_normalizer.std");
    if (!fine_tune && st.has("motion_normalizer.mean")) {  // checkpoints since the fine-tunes
      const auto mean = st.get("motion_normalizer.mean").to_f64();
      const auto sd = st.get("motion_normalizer.std").to_f64();
      for (size_t k = 0; k < mean.size() && k < s.data.mean.size(); ++k)
        if (std::abs(mean[k] - s.data.mean[k]) > 1e-6 * (1 + std::abs(mean[k])) ||
            std::abs(sd[k] - s.data.std[k]) > 1e-6 * (1 + std::abs(sd[k])))
          throw_invalid(path + ": tensor \"motion_normalizer\" (feature " + std::to_string(k) +
                        ") differs from the statistics of " + s.data.label +
                        ": resume with the --stats the run started with");
    }
    s.step = j.at("step").get<int64_t>();
    s.adam->set_steps(j.at("adam_steps").get<int64_t>());
    if (!fine_tune) {
      set_rng_state(s.rng, j.at("rng").get<std::string>(), path);
      s.order.restore(j.at("loader").at("epoch").get<int64_t>(),
                      j.at("loader").at("position").get<int64_t>());
    }
    s.seconds = j.at("seconds").get<double>();
    s.history.clear();
    for (const auto& e : j.at("history")) {
      HistoryEntry h{e.at(0).get<int64_t>(), e.at(1).get<double>(), e.at(2).get<double>(),
                     e.at(3).get<double>(),  e.at(4).get<double>(), {}};
      if (e.size() > 5) h.val_ema_by_t = e.at(5).get<std::vector<double>>();
      s.history.push_back(std::move(h));
    }
    if (fine_tune) return;
    const io::TensorData& g = st.get("rng.torch");
    torch::Tensor gt = torch::empty({static_cast<int64_t>(g.bytes.size())}, torch::kUInt8);
    std::memcpy(gt.data_ptr<uint8_t>(), g.bytes.data(), g.bytes.size());
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(gt);
  } catch (const nlohmann::json::exception& e) {
    throw_format(path + ": checkpoint metadata: " + e.what());
  } catch (const c10::Error& e) {
    throw_format(path + ": checkpoint random state: " + e.what_without_backtrace());
  }
}

io::SafeTensors Trainer::weights(bool ema) const {
  const State& s = *s_;
  io::SafeTensors st;
  for (size_t i = 0; i < s.params.size(); ++i)
    st.add("denoiser." + s.names[i], to_data(ema ? s.ema_params[i] : s.params[i]));
  return st;
}

io::SafeTensors Trainer::gradients() const {
  const State& s = *s_;
  io::SafeTensors st;
  for (size_t i = 0; i < s.params.size(); ++i) {
    const torch::Tensor g = s.params[i].grad();
    st.add("denoiser." + s.names[i], to_data(g.defined() ? g : torch::zeros_like(s.params[i])));
  }
  return st;
}

model::ModelFile Trainer::export_model(bool ema) const {
  const State& s = *s_;
  // ModelFile::validate may build a module (random init from the default generator): keep the
  // training stream untouched, or a run that exports would differ from one that resumes.
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  const torch::Tensor saved_rng = gen.get_state();
  struct Restore {
    at::Generator& g;
    const torch::Tensor& st;
    ~Restore() { g.set_state(st); }
  } restore{gen, saved_rng};
  model::ModelFile f;
  f.architecture = s.cfg.model;
  f.features.fps = s.cfg.fps;
  f.diffusion.timesteps = s.cfg.timesteps;
  f.text_encoder.kind = model::kGloveWordsKind;
  f.text_encoder.embedding = "glove.6B.100d";
  f.text_encoder.dim = s.cfg.model.tx_dim;
  f.text_encoder.n_tokens = s.cfg.model.n_text_tokens;
  if (s.cfg.sampling_guidance > 0) f.sampling.guidance = s.cfg.sampling_guidance;
  if (!s.cfg.sampling_sampler.empty()) f.sampling.sampler = s.cfg.sampling_sampler;
  if (s.cfg.sampling_switch_t > 0) f.sampling.switch_t = s.cfg.sampling_switch_t;
  if (!s.cfg.sampling_context.empty()) f.sampling.context = s.cfg.sampling_context;
  f.source = std::string("stmc train: ") + (ema ? "EMA" : "raw") + " weights at step " +
             std::to_string(s.step) + " on " + s.data.label + " (" + s.data.fingerprint() + ")";
  f.tensors = weights(ema);
  f.tensors.add("motion_normalizer.mean", to_data(from_f64(s.data.mean)));
  f.tensors.add("motion_normalizer.std", to_data(from_f64(s.data.std)));
  f.tensors.add("text_normalizer.mean", to_data(s.text.mean));
  f.tensors.add("text_normalizer.std", to_data(s.text.std));
  s.data.vocab.add_to(&f.tensors, "text_vocab");
  f.validate("exported model");
  return f;
}

}  // namespace stmc::train
