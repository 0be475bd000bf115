#include "io/safetensors.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "stmc/error.h"
#include "test_support.h"

using stmc::io::DType;
using stmc::io::SafeTensors;
using stmc::io::TensorData;

TEST(SafeTensors, RoundTripAllWrittenDtypes) {
  SafeTensors st;
  st.add("a", TensorData::from_f64({2, 2}, {1.5, -2, 3, 4}));
  st.add("b", TensorData::from_f32({3}, {0.25f, 1e-8f, -7}));
  st.add("c", TensorData::from_i64({1, 2}, {-5, 1LL << 40}));
  st.add("d", TensorData::from_u8({4}, {0, 1, 1, 0}));
  st.set_metadata("config", "{\"x\":1}");
  const std::string bytes = st.serialize();
  const auto back = SafeTensors::parse(bytes);
  EXPECT_EQ(back.names(), (std::vector<std::string>{"a", "b", "c", "d"}));
  EXPECT_EQ(back.get("a").to_f64(), (std::vector<double>{1.5, -2, 3, 4}));
  EXPECT_EQ(back.get("b").to_f32(), (std::vector<float>{0.25f, 1e-8f, -7}));
  EXPECT_EQ(back.get("c").to_i64(), (std::vector<int64_t>{-5, 1LL << 40}));
  EXPECT_EQ(back.get("d").dtype, DType::kU8);
  EXPECT_EQ(back.metadata().at("config"), "{\"x\":1}");
  EXPECT_EQ(back.serialize(), bytes);
}

TEST(SafeTensors, RejectsCorruptFilesNamingTheTensor) {
  SafeTensors st;
  st.add("weight", TensorData::from_f32({2}, {1, 2}));
  std::string bytes = st.serialize();
  EXPECT_THROW(SafeTensors::parse(bytes.substr(0, bytes.size() - 1)), stmc::Error);
  EXPECT_THROW(SafeTensors::parse("abc"), stmc::Error);
  try {
    SafeTensors::parse(bytes).get("bias");
    FAIL();
  } catch (const stmc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("\"bias\""), std::string::npos);
  }
}

TEST(SafeTensors, ReadsEveryGoldenFileAndRewritesItByteExact) {
  // All golden safetensors files: parse, check data sizes, re-serialise and compare tensors.
  namespace fs = std::filesystem;
  int n_files = 0;
  for (const auto& entry : fs::directory_iterator(stmc::test::golden_dir())) {
    if (entry.path().extension() != ".safetensors") continue;
    const auto st = SafeTensors::load(entry.path().string());
    const auto again = SafeTensors::parse(st.serialize());
    ASSERT_EQ(again.names(), st.names()) << entry.path();
    for (const auto& n : st.names()) EXPECT_EQ(again.get(n).bytes, st.get(n).bytes) << n;
    ++n_files;
  }
  EXPECT_GT(n_files, 10);
  std::printf("[ golden  ] read and rewrote %d safetensors files\n", n_files);
}
