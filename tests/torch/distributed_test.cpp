// Data-parallel training on c10d (docs/distributed.md), through the `stmc` command as users run
// it: ranks are separate processes on 127.0.0.1 (a TCPStore on a free port, Gloo), launched with
// the torchrun environment. Two ranks must end with the weights of one process with the same
// global batch; a checkpoint must resume with another world size; a rank that dies must make the
// other fail with a message, not hang; bad launch environments and mismatched ranks are refused.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>

#include "core/file_util.h"
#include "eval_fixture.h"
#include "io/safetensors.h"
#include "motion/smplrifke.h"
#include "motion/synthetic_motion.h"
#include "test_support.h"
#include "text/word_vectors.h"

using namespace stmc;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// A free TCP port on the loopback (bound, read back, released).
int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t n = sizeof a;
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) != 0) {
    if (fd >= 0) close(fd);
    return 0;
  }
  close(fd);
  return ntohs(a.sin_port);
}

// A `stmc data build`-shaped folder: 10 train and 3 val clips of synthetic motions with
// captions over a small vocabulary of 8-d word vectors.
void write_dataset(const std::string& dir) {
  fs::create_directories(dir);
  const std::vector<std::string> words = {"a", "person", "walks", "waves", "jumps", "forward"};
  std::mt19937_64 rng(7);
  std::normal_distribution<float> nd(0.f, 1.f);
  std::vector<float> vec;
  for (size_t i = 0; i < words.size() * 8; ++i) vec.push_back(nd(rng));
  io::SafeTensors vs;
  text::WordVectors(words, vec, 8).add_to(&vs, "text");
  vs.save(dir + "/vocab.safetensors");
  const std::vector<std::string>& names = motion::synthetic_motion_names();
  const char* texts[] = {"a person walks forward", "a person waves", "a person jumps"};
  std::vector<float> feats;
  json clips = json::array();
  int64_t offset = 0;
  for (int i = 0; i < 13; ++i) {
    const int n = 30 + 7 * (i % 5);
    const std::vector<double> f = motion::smplrifke::encode(
        motion::make_synthetic_motion(names[static_cast<size_t>(i) % names.size()], n));
    feats.insert(feats.end(), f.begin(), f.end());
    clips.push_back({{"id", "c" + std::to_string(i)},
                     {"split", i < 10 ? "train" : "val"},
                     {"mirrored", false},
                     {"offset", offset},
                     {"n_frames", n},
                     {"actions", json::array({"walk"})},
                     {"captions", json::array({{{"text", texts[i % 3]}, {"parts", {"legs"}}}})}});
    offset += n;
  }
  io::SafeTensors fst;
  fst.add("features", io::TensorData::from_f32({offset, 205}, feats));
  fst.save(dir + "/features.safetensors");
  // Per-feature mean and std of the frames, so the normalized features are O(1).
  std::vector<double> mean(205, 0.0), sd(205, 0.0);
  for (int64_t r = 0; r < offset; ++r)
    for (int k = 0; k < 205; ++k) mean[k] += feats[r * 205 + k] / static_cast<double>(offset);
  for (int64_t r = 0; r < offset; ++r)
    for (int k = 0; k < 205; ++k) {
      const double d = feats[r * 205 + k] - mean[k];
      sd[k] += d * d / static_cast<double>(offset);
    }
  for (double& v : sd) v = std::sqrt(v) + 1e-3;
  io::SafeTensors st;
  st.add("mean", io::TensorData::from_f64({205}, mean));
  st.add("std", io::TensorData::from_f64({205}, sd));
  st.save(dir + "/stats.safetensors");
  core::write_file_atomic(dir + "/index.json",
                          json({{"clips", clips}, {"n_frames", offset}}).dump());
}

// The tiny model without dropout (so one process and several draw the same step), micro-batches
// on, a validation and checkpoint every 3 steps.
std::string write_config(const std::string& dir, int max_steps, const std::string& extra = "") {
  const std::string path = dir + "/config.json";
  core::write_file_atomic(path, std::string(R"({
  "model": {"latent_dim": 32, "ff_size": 64, "num_layers": 2, "num_heads": 2, "tx_dim": 8,
            "n_text_tokens": 6, "max_len": 256, "dropout": 0.0},
  "optim": {"lr": 1e-3, "weight_decay": 0.01)") +
                                    extra + R"(},
  "train": {"batch_size": 8, "micro_batches": 2, "max_steps": )" +
                                    std::to_string(max_steps) + R"(, "seed": 3, "ema_decay": 0.9,
            "val_every": 3, "checkpoint_every": 3, "log_every": 1},
  "data": {"crop_min_s": 0.5, "crop_max_s": 2.0, "trans_min_s": 0.25, "trans_max_s": 1.0},
  "val": {"crops": 6, "timesteps": 2}
})");
  return path;
}

struct Fixture {
  std::string dir, data;
};
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.dir = test::temp_dir("distributed");
    x.data = x.dir + "/data";
    write_dataset(x.data);
    return x;
  }();
  return f;
}

std::string q(const std::string& s) {
  return "'" + s + "'";
}

// Runs `script` with bash from a file beside `stem` (no quoting of the script itself).
int run_script(const std::string& script, const std::string& stem) {
  core::write_file_atomic(stem + ".sh", script + "\n");
  return std::system(("bash " + q(stem + ".sh")).c_str());
}

// torchrun's environment for rank `rank` of `world` on the loopback, as an `env` prefix.
std::string launch_env(int rank, int world, int port) {
  return "env RANK=" + std::to_string(rank) + " WORLD_SIZE=" + std::to_string(world) +
         " MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " ";
}

// Runs `world` commands at once (command_of(rank), each under `timeout 300`), logs in
// LOG.<rank>; their exit codes in rank order.
std::vector<int> run_together(int world, const std::function<std::string(int)>& command_of,
                              const std::string& log) {
  std::string script = "pids=''; ";
  for (int r = 0; r < world; ++r)
    script += "timeout 300 " + command_of(r) + " > " + q(log + "." + std::to_string(r)) +
              " 2>&1 & pids=\"$pids $!\"; ";
  script += "for p in $pids; do wait $p; echo $?; done > " + q(log + ".rc");
  EXPECT_EQ(run_script(script, log), 0);
  std::vector<int> rc;
  std::FILE* f = std::fopen((log + ".rc").c_str(), "r");
  int v = 0;
  while (f && std::fscanf(f, "%d", &v) == 1) rc.push_back(v);
  if (f) std::fclose(f);
  return rc;
}

// `stmc train` as rank `rank` of `world` (world 0: a plain process without --distributed).
std::string train_cmd(int rank, int world, int port, const std::string& config,
                      const std::string& out, const std::string& more = "", int timeout_s = 60) {
  std::string env;
  if (world > 0) env = launch_env(rank, world, port);
  return env + q(test::stmc_binary()) + " train --data " + q(fixture().data) + " --config " +
         q(config) + " --out " + q(out) + " --threads 1" +
         (world > 0 ? " --distributed --dist-timeout " + std::to_string(timeout_s) : "") + more;
}

// Runs `world` ranks at once (each under `timeout 300`), logs in LOG.<rank>; their exit codes.
std::vector<int> run_ranks(int world, const std::string& config, const std::string& out,
                           const std::string& log, const std::string& more = "") {
  const int port = free_port();
  return run_together(
      world,
      [&](int r) {
        return train_cmd(r, world, port, config, r == 0 ? out : out + ".rank" + std::to_string(r),
                         more);
      },
      log);
}

int run_plain(const std::string& config, const std::string& out, const std::string& log,
              const std::string& more = "") {
  const int rc =
      std::system((train_cmd(0, 0, 0, config, out, more) + " > " + q(log) + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The largest |a − b| over the tensors of two checkpoints whose names start with `prefix`, and
// the largest |a| (the scale).
double max_diff(const std::string& ca, const std::string& cb, const std::string& prefix,
                double* scale, int* n_tensors) {
  const io::SafeTensors a = io::SafeTensors::load(ca), b = io::SafeTensors::load(cb);
  double d = 0;
  *scale = 0;
  *n_tensors = 0;
  for (const std::string& name : a.names()) {
    if (name.rfind(prefix, 0) != 0) continue;
    const std::vector<float> x = a.get(name).to_f32(), y = b.get(name).to_f32();
    EXPECT_EQ(x.size(), y.size()) << name;
    for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
      d = std::max(d, static_cast<double>(std::abs(x[i] - y[i])));
      *scale = std::max(*scale, static_cast<double>(std::abs(x[i])));
    }
    ++*n_tensors;
  }
  return d;
}

json checkpoint_meta(const std::string& path) {
  return json::parse(io::SafeTensors::load(path).metadata().at("stmc_checkpoint"));
}

}  // namespace

// Two ranks with the global batch split between them end with one process's weights: equal to
// float rounding (the all-reduced sums add the same terms in another order), checked on the
// trained weights, the EMA and the AdamW moments after 6 steps, and on the logged losses.
TEST(Distributed, TwoRanksTrainLikeOneProcess) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const Fixture& f = fixture();
  const std::string dir = test::temp_dir("dist_two");
  const std::string cfg = write_config(dir, 6);
  ASSERT_EQ(run_plain(cfg, dir + "/single", dir + "/single.log"), 0)
      << core::read_file(dir + "/single.log");
  const std::vector<int> rc = run_ranks(2, cfg, dir + "/dist", dir + "/dist.log");
  ASSERT_EQ(rc, (std::vector<int>{0, 0}))
      << core::read_file(dir + "/dist.log.0") << core::read_file(dir + "/dist.log.1");
  const std::string log0 = core::read_file(dir + "/dist.log.0");
  EXPECT_NE(log0.find("data-parallel over 2 ranks (gloo)"), std::string::npos) << log0;
  EXPECT_NE(log0.find("MB of gradients all-reduced per step"), std::string::npos) << log0;
  // Rank 1 trains but writes nothing.
  EXPECT_FALSE(fs::exists(dir + "/dist.rank1"));
  const std::string a = dir + "/single/checkpoint.safetensors";
  const std::string b = dir + "/dist/checkpoint.safetensors";
  ASSERT_TRUE(fs::exists(b));
  EXPECT_TRUE(fs::exists(dir + "/dist/model.safetensors"));
  EXPECT_EQ(checkpoint_meta(a)["step"], 6);
  EXPECT_EQ(checkpoint_meta(b)["step"], 6);
  // The loader and the random streams are one process's.
  EXPECT_EQ(checkpoint_meta(a)["loader"], checkpoint_meta(b)["loader"]);
  EXPECT_EQ(checkpoint_meta(a)["rng"], checkpoint_meta(b)["rng"]);
  for (const char* prefix : {"model.", "ema.", "adam_m."}) {
    double scale = 0;
    int n = 0;
    const double d = max_diff(a, b, prefix, &scale, &n);
    std::printf("[ dist    ] 2 ranks vs 1 process after 6 steps, %s*: max |diff| %.2e of %.2e\n",
                prefix, d, scale);
    EXPECT_GT(n, 10) << prefix;
    EXPECT_GT(scale, 1e-3) << prefix;
    EXPECT_LT(d, 1e-4 * scale) << prefix;
  }
  // The loss and validation history agree.
  const json ha = checkpoint_meta(a)["history"], hb = checkpoint_meta(b)["history"];
  ASSERT_EQ(ha.size(), hb.size());
  for (size_t i = 0; i < ha.size(); ++i)
    for (int k : {2, 3, 4})  // loss, val, val(ema)
      EXPECT_NEAR(ha[i][k].get<double>(), hb[i][k].get<double>(),
                  1e-5 * std::abs(ha[i][k].get<double>()))
          << "history " << i << " field " << k;
  (void)f;
}

// The checkpoint does not depend on the world size: two ranks to step 3, then three ranks to
// step 6, end where one process going straight to 6 ends.
TEST(Distributed, ACheckpointResumesWithAnotherWorldSize) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("dist_resume");
  const std::string cfg = write_config(dir, 6);
  ASSERT_EQ(run_plain(cfg, dir + "/single", dir + "/single.log"), 0)
      << core::read_file(dir + "/single.log");
  std::vector<int> rc = run_ranks(2, cfg, dir + "/dist", dir + "/a.log", " --max-steps 3");
  ASSERT_EQ(rc, (std::vector<int>{0, 0})) << core::read_file(dir + "/a.log.0");
  EXPECT_EQ(checkpoint_meta(dir + "/dist/checkpoint.safetensors")["step"], 3);
  rc = run_ranks(3, cfg, dir + "/dist", dir + "/b.log", " --resume");
  ASSERT_EQ(rc, (std::vector<int>{0, 0, 0}))
      << core::read_file(dir + "/b.log.0") << core::read_file(dir + "/b.log.1");
  EXPECT_NE(core::read_file(dir + "/b.log.0").find("from step 3 to 6"), std::string::npos);
  double scale = 0;
  int n = 0;
  const double d = max_diff(dir + "/single/checkpoint.safetensors",
                            dir + "/dist/checkpoint.safetensors", "model.", &scale, &n);
  std::printf("[ dist    ] 2 ranks to 3, 3 ranks to 6 vs 1 process: max |diff| %.2e of %.2e\n", d,
              scale);
  EXPECT_GT(n, 10);
  EXPECT_LT(d, 1e-4 * scale);
}

// A rank that is killed mid-run makes the other fail within seconds, naming itself and what it
// was doing, instead of waiting forever.
TEST(Distributed, ADeadRankMakesTheOthersFailNotHang) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("dist_dead");
  const std::string cfg = write_config(dir, 100000);
  const int port = free_port();
  const std::string log0 = dir + "/r0.log", log1 = dir + "/r1.log";
  // Rank 0 under `timeout 120` (124 would mean it hung); rank 1 is killed once rank 0 has
  // logged its second step.
  const std::string script =
      "timeout 120 " + train_cmd(0, 2, port, cfg, dir + "/out") + " > " + q(log0) +
      " 2>&1 & p0=$!; " + train_cmd(1, 2, port, cfg, dir + "/out1") + " > " + q(log1) +
      " 2>&1 & p1=$!; for i in $(seq 600); do grep -q 'step 2/' " + q(log0) +
      " 2>/dev/null && break; sleep 0.1; done; kill -9 $p1; wait $p0; echo $? > " + q(dir + "/rc");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_script(script, dir + "/dead"), 0);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string log = core::read_file(log0);
  ASSERT_NE(log.find("step 2/"), std::string::npos) << log;
  const int rc = std::stoi(core::read_file(dir + "/rc"));
  EXPECT_NE(rc, 0) << log;
  EXPECT_NE(rc, 124) << "rank 0 hung until `timeout` killed it\n" << log;
  EXPECT_NE(log.find("distributed (rank 0 of 2)"), std::string::npos) << log;
  EXPECT_NE(log.find("failed"), std::string::npos) << log;
  std::printf("[ dist    ] rank 0 stopped %.1f s after the start (rank 1 killed), exit %d\n", secs,
              rc);

  // A rank that stops answering (SIGSTOP: its sockets stay open) is given up on after the
  // timeout (5 s here).
  const int port2 = free_port();
  const std::string stop_script =
      "timeout 120 " + train_cmd(0, 2, port2, cfg, dir + "/out2", "", 5) + " > " + q(log0) +
      " 2>&1 & p0=$!; " + train_cmd(1, 2, port2, cfg, dir + "/out3", "", 5) + " > " + q(log1) +
      " 2>&1 & p1=$!; for i in $(seq 600); do grep -q 'step 2/' " + q(log0) +
      " 2>/dev/null && break; sleep 0.1; done; kill -STOP $p1; wait $p0; echo $? > " +
      q(dir + "/rc") + "; kill -9 $p1";
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_script(stop_script, dir + "/stopped"), 0);
  const double secs2 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  const std::string log2 = core::read_file(log0);
  const int rc2 = std::stoi(core::read_file(dir + "/rc"));
  EXPECT_NE(rc2, 0) << log2;
  EXPECT_NE(rc2, 124) << "rank 0 hung until `timeout` killed it\n" << log2;
  EXPECT_NE(log2.find("distributed (rank 0 of 2)"), std::string::npos) << log2;
  EXPECT_NE(log2.find("timeout of 5 s"), std::string::npos) << log2;
  std::printf("[ dist    ] rank 0 stopped %.1f s after the start (rank 1 stopped), exit %d\n",
              secs2, rc2);
}

// Launch mistakes are refused with the variable named, before any connection is tried; ranks
// started with different configs refuse to train together.
TEST(Distributed, BadLaunchesAreRefusedWithTheReason) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("dist_bad");
  const std::string cfg = write_config(dir, 2);
  const std::string base = q(test::stmc_binary()) + " train --data " + q(fixture().data) +
                           " --config " + q(cfg) + " --threads 1 --distributed --out ";
  struct Case {
    std::string env, expect;
  };
  const Case cases[] = {
      {"env -u WORLD_SIZE -u RANK -u SLURM_PROCID -u SLURM_NTASKS", "WORLD_SIZE is not set"},
      {"env RANK=2 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=1234", "RANK is \"2\""},
      {"env RANK=0 WORLD_SIZE=x MASTER_ADDR=127.0.0.1 MASTER_PORT=1234", "WORLD_SIZE is \"x\""},
      {"env -u MASTER_PORT RANK=0 WORLD_SIZE=1 MASTER_ADDR=127.0.0.1", "MASTER_PORT is not set"},
      {"env RANK=0 WORLD_SIZE=1 MASTER_ADDR=127.0.0.1 MASTER_PORT=99999", "MASTER_PORT is"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const std::string err = dir + "/err" + std::to_string(k);
    const int rc = std::system(
        (c.env + " " + base + q(dir + "/o" + std::to_string(k++)) + " > /dev/null 2> " + q(err))
            .c_str());
    EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) != 0) << c.env;
    EXPECT_NE(core::read_file(err).find(c.expect), std::string::npos)
        << c.env << ": " << core::read_file(err);
  }
  // Rank 1 with another learning rate: both ranks refuse.
  const std::string other = dir + "/other";
  fs::create_directories(other);
  const std::string cfg1 = write_config(other, 2, ", \"warmup_steps\": 1");
  const int port = free_port();
  const std::string script = "timeout 120 " + train_cmd(0, 2, port, cfg, dir + "/m") + " > " +
                             q(dir + "/m0") + " 2>&1 & p0=$!; timeout 120 " +
                             train_cmd(1, 2, port, cfg1, dir + "/m1") + " > " + q(dir + "/m1") +
                             " 2>&1 & p1=$!; wait $p0; echo $? > " + q(dir + "/mrc") +
                             "; wait $p1; echo $? >> " + q(dir + "/mrc");
  ASSERT_EQ(run_script(script, dir + "/mismatch"), 0);
  const std::string rcs = core::read_file(dir + "/mrc");
  int r0 = -1, r1 = -1;
  ASSERT_EQ(std::sscanf(rcs.c_str(), "%d %d", &r0, &r1), 2);
  EXPECT_NE(r0, 0);
  EXPECT_NE(r1, 0);
  EXPECT_NE(r0, 124);
  EXPECT_NE(core::read_file(dir + "/m0").find("the training config differs between the ranks"),
            std::string::npos)
      << core::read_file(dir + "/m0");
  EXPECT_FALSE(fs::exists(dir + "/m/checkpoint.safetensors"));
}

namespace {

// `stmc eval run` on the tiny benchmark into OUT: one process (world 0) or `world` ranks.
std::vector<int> run_eval(int world, const std::string& out, const std::string& log) {
  const test::EvalFixture& f = test::eval_fixture();
  const std::string cmd = q(test::stmc_binary()) + " eval run --benchmark " + q(f.manifest) +
                          " --data " + q(f.data) + " --model " + q(f.model) + " --evaluator " +
                          q(f.evaluator) + " --out " + q(out) +
                          " --methods stmc,sinc,onetext,singletrack --threads 1";
  if (world == 0)
    return run_together(
        1, [&](int) { return cmd; }, log);
  const int port = free_port();
  return run_together(
      world,
      [&](int r) { return launch_env(r, world, port) + cmd + " --distributed --dist-timeout 60"; },
      log);
}

}  // namespace

// Sharded evaluation: two ranks share the (timeline, method) generations through the store's
// counter and the common cache, rank 0 scores; the table is one process's, every metric equal
// (the generation time per timeline aside, which is measured).
TEST(Distributed, ShardedEvaluationGivesTheOneProcessTable) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("dist_eval");
  ASSERT_EQ(run_eval(0, dir + "/single", dir + "/single.log"), std::vector<int>{0})
      << core::read_file(dir + "/single.log.0");
  const std::vector<int> rc = run_eval(2, dir + "/dist", dir + "/dist.log");
  ASSERT_EQ(rc, (std::vector<int>{0, 0}))
      << core::read_file(dir + "/dist.log.0") << core::read_file(dir + "/dist.log.1");
  const json a = json::parse(core::read_file(dir + "/single/results.json"));
  const json b = json::parse(core::read_file(dir + "/dist/results.json"));
  ASSERT_EQ(a.at("rows").size(), 5u);
  ASSERT_EQ(b.at("rows").size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    json ra = a["rows"][i], rb = b["rows"][i];
    ra.erase("seconds_per_timeline");
    rb.erase("seconds_per_timeline");
    EXPECT_EQ(ra, rb) << "row " << i;
  }
  EXPECT_EQ(b["rows"][1]["generated"], 2) << "the ranks' generations are counted";
  // Both ranks generated (8 jobs; a rank takes the next as soon as it is free).
  const std::string l0 = core::read_file(dir + "/dist.log.0"),
                    l1 = core::read_file(dir + "/dist.log.1");
  EXPECT_NE(l1.find("rank 1 of 2 done"), std::string::npos) << l1;
  EXPECT_FALSE(fs::exists(dir + "/dist.rank1"));
  // The cached motions are the same files' contents.
  const io::SafeTensors ma = io::SafeTensors::load(dir + "/single/stmc/0001.safetensors");
  const io::SafeTensors mb = io::SafeTensors::load(dir + "/dist/stmc/0001.safetensors");
  EXPECT_EQ(ma.get("joints").to_f64(), mb.get("joints").to_f64());
  (void)l0;
}

// `generate --batch`: every line checked before any work (errors name the line and field); the
// jobs of one process and of two ranks give the same files, each job's seed its own.
TEST(Distributed, BatchGenerationSharesTheJobs) {
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const test::EvalFixture& f = test::eval_fixture();
  const std::string dir = test::temp_dir("dist_batch");
  core::write_file_atomic(dir + "/t.txt", test::kTimelines);
  const auto write_jobs = [&](const std::string& sub) {
    fs::create_directories(dir + "/" + sub);
    std::string jobs = "# four jobs\n";
    for (int k = 0; k < 4; ++k)
      jobs += "{\"timeline\": \"t.txt\", \"index\": " + std::to_string(k % 2) + ", \"output\": \"" +
              sub + "/m" + std::to_string(k) + ".json\"" + (k == 3 ? ", \"seed\": 77" : "") + "}\n";
    core::write_file_atomic(dir + "/" + sub + ".jsonl", jobs);
    return dir + "/" + sub + ".jsonl";
  };
  const std::string gen = q(test::stmc_binary()) + " generate --model " + q(f.model) +
                          " --threads 1 --seed 10 --batch ";
  const std::string one = write_jobs("one");
  ASSERT_EQ(std::system((gen + q(one) + " > " + q(dir + "/one.log") + " 2>&1").c_str()), 0)
      << core::read_file(dir + "/one.log");
  EXPECT_NE(core::read_file(dir + "/one.log").find("batch: 4 of 4 jobs done"), std::string::npos);
  const std::string two = write_jobs("two");
  const int port = free_port();
  const std::vector<int> rc = run_together(
      2,
      [&](int r) {
        return launch_env(r, 2, port) + gen + q(two) + " --distributed --dist-timeout 60";
      },
      dir + "/two.log");
  ASSERT_EQ(rc, (std::vector<int>{0, 0}))
      << core::read_file(dir + "/two.log.0") << core::read_file(dir + "/two.log.1");
  EXPECT_NE(core::read_file(dir + "/two.log.0").find("batch: 4 of 4 jobs done by 2 ranks"),
            std::string::npos)
      << core::read_file(dir + "/two.log.0");
  std::vector<json> motions;
  for (int k = 0; k < 4; ++k) {
    const json a = json::parse(core::read_file(dir + "/one/m" + std::to_string(k) + ".json"));
    const json b = json::parse(core::read_file(dir + "/two/m" + std::to_string(k) + ".json"));
    EXPECT_EQ(a, b) << "job " << k;
    motions.push_back(a);
  }
  // Jobs 0 and 2 are the same timeline with seeds 10 and 12: different motions.
  EXPECT_NE(motions[0], motions[2]);

  // Bad lines: refused before any job runs, naming the line and the field.
  struct Case {
    std::string line, expect;
  };
  const Case cases[] = {
      {"{\"timeline\": \"t.txt\"}", "line 2: give one of the fields \"output\""},
      {"{\"timeline\": \"t.txt\", \"output\": \"x.bvh\", \"speed\": 1}",
       "line 2: unknown field \"speed\""},
      {"not json", "line 2: not a JSON object"},
      {"{\"timeline\": \"t.txt\", \"output\": \"ok.json\"}", "written by an earlier line"},
      {"{\"timeline\": \"missing.txt\", \"output\": \"y.json\"}", "missing.txt"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const std::string file = dir + "/bad" + std::to_string(k++) + ".jsonl";
    core::write_file_atomic(
        file, "{\"timeline\": \"t.txt\", \"output\": \"ok.json\", \"index\": 0}\n" + c.line + "\n");
    const std::string err = file + ".err";
    const int rc = std::system((gen + q(file) + " > /dev/null 2> " + q(err)).c_str());
    EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) != 0) << c.line;
    EXPECT_NE(core::read_file(err).find(c.expect), std::string::npos)
        << c.line << ": " << core::read_file(err);
    EXPECT_FALSE(fs::exists(dir + "/ok.json")) << "nothing is generated before every line is read";
  }
}
