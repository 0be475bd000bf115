// Writes the seed corpora of the harnesses (scripts/fuzz.sh runs it) from the project's own
// files and writers: the timelines of bench/mtt/stmc_mtt.txt (the benchmark the tests read),
// the synthetic motions the exporter tests use in every format, small safetensors and
// torch.save files from the checkpoint writer, and requests like those the server tests send.
//   fuzz_make_seeds SOURCE_DIR OUT_DIR   ->  OUT_DIR/<harness>/seed_NNN
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/file_util.h"
#include "io/amass_npz.h"
#include "io/bvh_writer.h"
#include "io/motion_json.h"
#include "io/npy.h"
#include "io/safetensors.h"
#include "io/torch_checkpoint.h"
#include "motion/synthetic_motion.h"
#include "stmc/timeline.h"

namespace fs = std::filesystem;
using namespace stmc;

namespace {

std::string g_out;

void seed(const std::string& harness, const std::string& bytes) {
  const fs::path dir = fs::path(g_out) / harness;
  fs::create_directories(dir);
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
  char name[32];
  std::snprintf(name, sizeof name, "seed_%03zu", n);
  std::ofstream(dir / name, std::ios::binary) << bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuzz_make_seeds SOURCE_DIR OUT_DIR\n");
    return 2;
  }
  const std::string src = argv[1];
  g_out = argv[2];
  try {
    // Timelines: the benchmark's first 24, each alone, in both formats.
    const auto tls = read_timelines_file(src + "/bench/mtt/stmc_mtt.txt");
    for (size_t i = 0; i < tls.size() && i < 24; ++i) {
      seed("timeline_text", write_timelines_text({tls[i]}));
      seed("timeline_json", write_timelines_json({tls[i]}));
    }
    seed("timeline_json", write_timelines_json({tls[0], tls[1]}));
    seed("timeline_text",
         "walking forward # 0.0 # 7.0 # legs\nwave the right hand # 3.0 # 5.0 # right arm\n");
    seed(
        "timeline_json",
        R"({"name": "w", "overlap": 0.5, "tracks": [{"name": "legs", "intervals": [{"text": "walk", "start": 0, "end": 4, "bodyparts": ["legs"], "index": 0}]}]})");
    // Motions, short, in every format the readers take.
    for (const char* name : {"walk", "wave"}) {
      const Motion m = motion::make_synthetic_motion(name, 6);
      seed("bvh", io::write_bvh(m));
      seed("motion_json", io::write_motion_json(m));
      seed("npz", io::motion_to_amass_npz(m).serialize(false));
      seed("npz", io::motion_to_amass_npz(m).serialize(true));
    }
    seed("npz", io::npy_serialize(io::NpyArray::string("male")));
    seed("npz", io::npy_serialize(io::NpyArray::scalar_f64(20.0)));
    // Tensor files.
    io::SafeTensors st;
    st.add("w", io::TensorData::from_f32({2, 3}, {1, 2, 3, 4, 5, 6}));
    st.add("b", io::TensorData::from_f32({3}, {-1, 0.5f, 1e-30f}));
    st.add("i", io::TensorData::from_i64({1, 2}, {-7, 1LL << 50}));
    st.add("e", io::TensorData::from_f32({0, 4}, {}));
    st.set_metadata("format", "stmc-model");
    st.set_metadata("architecture", R"({"latent_dim": 32, "num_layers": 1})");
    seed("safetensors", st.serialize());
    for (const auto layout : {io::TorchLayout::kStateDict, io::TorchLayout::kLightning}) {
      for (const bool shared : {false, true}) {
        io::TorchWriteOptions o;
        o.layout = layout;
        o.shared_storage = shared;
        const std::string zip = io::serialize_torch_file(st, o);
        seed("pickle", zip);
        if (auto pkl = io::zip_read_entry(zip, "archive/data.pkl", "seed")) seed("pickle", *pkl);
      }
    }
    // Requests as the server tests and the web app send them.
    const std::string tl = write_timelines_json({tls[0]});
    const auto post = [](const std::string& path, const std::string& body) {
      return "POST " + path +
             " HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
             "Content-Length: " +
             std::to_string(body.size()) + "\r\n\r\n" + body;
    };
    seed("http_request", "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1:8080\r\nAccept: */*\r\n\r\n");
    seed("http_request", "GET /vendor/three/build/three.module.js?v=1&x=%20y HTTP/1.1\r\n\r\n");
    seed("http_request",
         "GET /api/jobs/0123abcd/result?format=glb HTTP/1.0\r\nConnection: keep-alive\r\n\r\n");
    seed("http_request", post("/api/plan", "{\"timeline\": " + tl + "}"));
    seed("http_request",
         post("/api/jobs", "{\"timeline\": " + tl + ", \"options\": {\"seed\": 3}}"));
    seed("http_request", post("/api/timeline/parse", R"({"text": "walk # 0 # 2 # legs\n"})"));
    seed("http_request",
         post("/api/plan", R"({"timeline": "walk # 0 # 2 # legs\nwave # 1 # 2 # left arm\n"})"));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
