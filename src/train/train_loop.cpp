#include "train/train_loop.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <ostream>

#include "core/file_util.h"
#include "dist/group.h"
#include "stmc/error.h"

namespace stmc::train {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string duration_text(double s) {
  char buf[32];
  const long m = static_cast<long>(s / 60.0 + 0.5);
  if (m >= 60)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", m / 60, m % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm%02lds", static_cast<long>(s) / 60,
                  static_cast<long>(s) % 60);
  return buf;
}

void write_outputs(Trainer& tr, const std::string& out) {
  tr.save_checkpoint(checkpoint_path(out));
  tr.export_model().save(out + "/model.safetensors");
  nlohmann::json h = nlohmann::json::array();
  for (const auto& e : tr.history())
    h.push_back({{"step", e.step},
                 {"seconds", e.seconds},
                 {"loss", e.loss},
                 {"val", e.val},
                 {"val_ema", e.val_ema},
                 {"val_ema_by_t", e.val_ema_by_t}});
  core::write_file_atomic(out + "/history.json", h.dump(1) + "\n");
}

}  // namespace

std::string checkpoint_path(const std::string& out_dir) {
  return out_dir + "/checkpoint.safetensors";
}

namespace {

// The out folder's checks (rank 0's disk); an empty string when they pass. *io: the problem is
// a folder that cannot be created (Error kIo), not the options.
std::string check_out_dir(const RunOptions& opt, const std::string& ckpt, bool* io) {
  *io = false;
  namespace fs = std::filesystem;
  if (opt.out_dir.empty()) return "train: --out is required";
  if (opt.resume && !fs::exists(ckpt))
    return "train --resume: " + ckpt + " does not exist (start without --resume)";
  if (!opt.resume && fs::exists(ckpt))
    return "train: " + ckpt + " exists; pass --resume to continue it or choose another --out";
  if (!opt.init_from.empty() && opt.resume)
    return "train: --init-from starts a new run; --resume continues one (not both)";
  if (!opt.init_from.empty() && !fs::exists(opt.init_from))
    return "train --init-from: " + opt.init_from + " does not exist";
  std::error_code ec;
  fs::create_directories(opt.out_dir, ec);
  if (ec) {
    *io = true;
    return opt.out_dir + ": cannot create the folder: " + ec.message();
  }
  return "";
}

}  // namespace

RunResult run_training(const TrainConfig& config, const TrainingSet& data, const RunOptions& opt) {
  dist::Group* group = opt.group;
  const bool root = !group || group->is_root();
  const std::string ckpt = checkpoint_path(opt.out_dir);
  bool io = false;
  // The problem's first byte says its kind ('i': a folder, 'o': the options) on its way to the
  // other ranks.
  std::string problem = root ? check_out_dir(opt, ckpt, &io) : "";
  if (!problem.empty()) problem.insert(0, 1, io ? 'i' : 'o');
  if (group) group->broadcast_bytes(problem, 0, "rank 0's check of --out");
  if (!problem.empty())
    throw Error(problem[0] == 'i' ? ErrorCode::kIo : ErrorCode::kInvalidInput, problem.substr(1));

  Trainer tr(config, data);
  if (group) tr.set_distributed(group);
  if (root && opt.resume) tr.load_checkpoint(ckpt);
  if (root && !opt.init_from.empty()) {
    tr.load_checkpoint(opt.init_from, /*fine_tune=*/true);
    if (opt.log)
      *opt.log << "train: fine-tuning from " << opt.init_from << " (step " << tr.steps_done()
               << ") on " << data.label << std::endl;
  }
  if (group) {
    // Every rank starts from rank 0's whole state (weights, EMA, AdamW, streams, loader), so a
    // resume needs the checkpoint on rank 0's disk only.
    std::string state = root ? tr.checkpoint_bytes() : std::string();
    group->broadcast_bytes(state, 0, "sending rank 0's training state");
    if (!root) tr.load_checkpoint_bytes(state, "rank 0's training state");
  }
  if (root) core::write_file_atomic(opt.out_dir + "/config.json", config.to_json().dump(2) + "\n");
  const int64_t target = opt.max_steps > 0 ? opt.max_steps : config.max_steps;
  auto log = [&](const std::string& line) {
    if (opt.log) *opt.log << line << std::endl;
  };
  if (opt.log) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "train: %lld parameters, %zu train / %zu val clips, batch %d, from step %lld "
                  "to %lld",
                  static_cast<long long>(tr.n_parameters()), data.train.size(), data.val.size(),
                  config.batch_size, static_cast<long long>(tr.steps_done()),
                  static_cast<long long>(target));
    log(buf);
    if (group) {
      std::snprintf(buf, sizeof buf,
                    "train: data-parallel over %d ranks (%s), %.2f MB of gradients all-reduced "
                    "per step",
                    group->world(), group->backend().c_str(),
                    static_cast<double>(tr.bytes_all_reduced_per_step()) / 1e6);
      log(buf);
    }
  }
  // The time budget: rank 0's clock decides for every rank.
  auto out_of_time = [&](double seconds) {
    if (!(opt.max_minutes > 0)) return false;
    std::vector<double> spent = {root && seconds >= opt.max_minutes * 60.0 ? 1.0 : 0.0};
    if (group) group->allreduce_max(spent, "the time budget");
    return spent[0] > 0;
  };

  const int64_t first_step = tr.steps_done();
  const Clock::time_point run_start = Clock::now();
  Clock::time_point window_start = run_start;
  double loss_sum = 0, window_loss = 0;
  int64_t loss_n = 0, window_n = 0;
  double last_rate = 0;
  ValLoss val;
  bool validated_now = false;
  while (tr.steps_done() < target) {
    if (out_of_time(since(run_start))) {
      log("train: the time budget of " + std::to_string(opt.max_minutes) + " min is spent");
      break;
    }
    const Clock::time_point t0 = Clock::now();
    const double loss = tr.step();
    tr.seconds() += since(t0);
    loss_sum += loss;
    window_loss += loss;
    ++loss_n;
    ++window_n;
    validated_now = false;
    const int64_t k = tr.steps_done();
    if (k % config.log_every == 0 || k == target) {
      last_rate = static_cast<double>(window_n) / std::max(1e-9, since(window_start));
      char buf[256];
      std::snprintf(
          buf, sizeof buf, "step %lld/%lld  loss %.4f  lr %.3g  %.2f it/s  ETA %s",
          static_cast<long long>(k), static_cast<long long>(target),
          window_loss / static_cast<double>(window_n), config.lr_at(k - 1), last_rate,
          duration_text(static_cast<double>(target - k) / std::max(1e-9, last_rate)).c_str());
      log(buf);
      window_start = Clock::now();
      window_loss = 0;
      window_n = 0;
    }
    if (k % config.val_every == 0 || k == target) {
      const Clock::time_point v0 = Clock::now();
      val = tr.validate();
      tr.history().push_back({k, tr.seconds(), loss_sum / static_cast<double>(loss_n), val.model,
                              val.ema, val.ema_by_t});
      loss_sum = 0;
      loss_n = 0;
      validated_now = true;
      char buf[256];
      std::snprintf(buf, sizeof buf, "step %lld  val %.4f  val(ema) %.4f  (%.1f s, train time %s)",
                    static_cast<long long>(k), val.model, val.ema, since(v0),
                    duration_text(tr.seconds()).c_str());
      std::string by_t = buf;
      by_t += "  ema by t:";
      for (size_t q = 0; q < val.t.size(); ++q) {
        std::snprintf(buf, sizeof buf, " %lld:%.4f", static_cast<long long>(val.t[q]),
                      val.ema_by_t[q]);
        by_t += buf;
      }
      log(by_t);
    }
    if (root && k % config.checkpoint_every == 0) write_outputs(tr, opt.out_dir);
  }
  if (!validated_now && loss_n > 0) {
    val = tr.validate();
    tr.history().push_back({tr.steps_done(), tr.seconds(), loss_sum / static_cast<double>(loss_n),
                            val.model, val.ema, val.ema_by_t});
  }
  if (root) write_outputs(tr, opt.out_dir);
  log("train: checkpoint " + ckpt + ", model " + opt.out_dir + "/model.safetensors");
  return {tr.steps_done(), tr.steps_done() - first_step, val, tr.seconds()};
}

}  // namespace stmc::train
