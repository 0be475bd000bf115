// The native PyTorch checkpoint reader against the reference's torch.save files (golden §4), and
// the writer through the reader (state dict, Lightning .ckpt, single tensor, shared storages).
#include "io/torch_checkpoint.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "stmc/error.h"
#include "test_support.h"

using stmc::io::DType;
using stmc::io::SafeTensors;
using stmc::io::TensorData;
using stmc::io::TorchLayout;
using stmc::io::TorchWriteOptions;

namespace {

nlohmann::json denoiser_cases() {
  return nlohmann::json::parse(
      stmc::core::read_file(stmc::test::golden_path("denoiser_cases.json")))["configs"];
}

std::string file_of(const nlohmann::json& c, const std::string& ext) {
  for (const auto& f : c["files"]) {
    const std::string s = f.get<std::string>();
    if (s.size() > ext.size() && s.compare(s.size() - ext.size(), ext.size(), ext) == 0 &&
        s.find("_io") == std::string::npos)
      return stmc::test::golden_path(s);
  }
  ADD_FAILURE() << "case " << c["name"] << " lists no " << ext << " file";
  return "";
}

void expect_same(const SafeTensors& a, const SafeTensors& b) {
  ASSERT_EQ(a.names(), b.names());
  for (const auto& n : a.names()) {
    SCOPED_TRACE(n);
    EXPECT_EQ(a.get(n).dtype, b.get(n).dtype);
    EXPECT_EQ(a.get(n).shape, b.get(n).shape);
    EXPECT_TRUE(a.get(n).bytes == b.get(n).bytes);
  }
}

SafeTensors small_set() {
  SafeTensors st;
  st.add("w", TensorData::from_f32({2, 3}, {1, 2, 3, 4, 5, 6}));
  st.add("b", TensorData::from_f32({3}, {-1, 0.5f, 1e-30f}));
  st.add("d", TensorData::from_f64({2}, {3.25, -1e300}));
  st.add("i", TensorData::from_i64({1, 2}, {-7, 1LL << 50}));
  st.add("empty", TensorData::from_f32({0, 4}, {}));
  st.add("scalar", TensorData::from_f32({}, {42}));
  return st;
}

}  // namespace

TEST(TorchCheckpoint, GoldenPtEqualsSafetensors) {
  int n = 0;
  for (const auto& c : denoiser_cases()) {
    SCOPED_TRACE(c["name"].get<std::string>());
    const SafeTensors pt = stmc::io::read_torch_state_dict(file_of(c, ".pt"));
    const SafeTensors st = SafeTensors::load(file_of(c, ".safetensors"));
    expect_same(pt, st);
    EXPECT_EQ(static_cast<int>(pt.names().size()), c["n_state_dict_keys"].get<int>());
    ++n;
  }
  EXPECT_GT(n, 0) << "denoiser_cases.json lists no config (denoiser_X.pt and "
                     "denoiser_X.safetensors would hold one)";
  std::printf("[ golden  ] %d torch.save checkpoints read natively, equal to their safetensors\n",
              n);
}

TEST(TorchCheckpoint, WriterRoundTripsEveryLayout) {
  const SafeTensors st = small_set();
  for (bool shared : {false, true}) {
    TorchWriteOptions o;
    o.shared_storage = shared;
    o.layout = TorchLayout::kStateDict;
    expect_same(stmc::io::torch_state_dict(
                    stmc::io::parse_torch_file(stmc::io::serialize_torch_file(st, o), "sd")),
                st);
    o.layout = TorchLayout::kLightning;
    o.root = "last";
    const auto ckpt = stmc::io::parse_torch_file(stmc::io::serialize_torch_file(st, o), "ckpt");
    expect_same(stmc::io::torch_state_dict(ckpt), st);
    // The other Lightning entries are readable values too.
    ASSERT_TRUE(ckpt.root->find("epoch"));
    EXPECT_EQ(ckpt.root->find("epoch")->i, 9999);
    EXPECT_EQ(ckpt.root->find("pytorch-lightning_version")->s, "2.0.9");
    const auto opt = ckpt.root->find("optimizer_states");
    ASSERT_TRUE(opt && opt->items.size() == 1);
    const auto group = opt->items[0]->find("param_groups")->items.at(0);
    EXPECT_DOUBLE_EQ(group->find("lr")->f, 1e-4);
    EXPECT_EQ(group->find("params")->items.at(2)->i, 1LL << 40);
    EXPECT_EQ(group->find("params")->items.at(3)->i, -3);
    EXPECT_TRUE(ckpt.root->find("state_dict")->state);  // the BUILD state (_metadata)
  }
  SafeTensors one;
  one.add("mean", TensorData::from_f32({3}, {1, 2, 3}));
  TorchWriteOptions o;
  o.layout = TorchLayout::kTensor;
  const auto dir = stmc::test::temp_dir("torch_tensor");
  stmc::io::write_torch_file(dir + "/mean.pt", one, o);
  EXPECT_EQ(stmc::io::read_torch_tensor(dir + "/mean.pt").to_f32(), (std::vector<float>{1, 2, 3}));
  EXPECT_THROW(stmc::io::read_torch_state_dict(dir + "/mean.pt"), stmc::Error);
}

TEST(TorchCheckpoint, GoldenStateDictAsLightningCheckpoint) {
  for (const auto& c : denoiser_cases()) {
    const SafeTensors st = SafeTensors::load(file_of(c, ".safetensors"));
    TorchWriteOptions o;
    o.layout = TorchLayout::kLightning;
    const auto dir = stmc::test::temp_dir("ckpt");
    stmc::io::write_torch_file(dir + "/last.ckpt", st, o);
    expect_same(stmc::io::read_torch_state_dict(dir + "/last.ckpt"), st);
  }
}

TEST(TorchCheckpoint, RejectsBrokenFilesWithReasons) {
  auto msg = [](const std::string& bytes) {
    try {
      stmc::io::parse_torch_file(bytes, "x.pt");
    } catch (const stmc::Error& e) {
      EXPECT_EQ(e.code(), stmc::ErrorCode::kFormat);
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  EXPECT_NE(msg("\x80\x02}q\x00.").find("legacy"), std::string::npos);
  EXPECT_NE(msg("hello").find("not a PyTorch checkpoint"), std::string::npos);
  const std::string good = stmc::io::serialize_torch_file(small_set(), {});
  EXPECT_NE(msg(good.substr(0, good.size() / 2)).find("x.pt"), std::string::npos);
  // A storage missing from the archive, and a pickle cut short.
  std::string no_storage = good;
  for (size_t p = 0; (p = no_storage.find("archive/data/0", p)) != std::string::npos; ++p)
    no_storage[p + 13] = '9';  // storage "0" renamed to "9" in both zip directories
  EXPECT_THROW(stmc::io::torch_state_dict(stmc::io::parse_torch_file(no_storage, "x.pt")),
               stmc::Error);
  EXPECT_THROW(stmc::io::unpickle("\x80\x02}(X\x01\x00\x00\x00a", nullptr, "p"), stmc::Error);
  EXPECT_THROW(stmc::io::unpickle("\x80\x02h\x05.", nullptr, "p"), stmc::Error);  // bad memo
}

TEST(TorchCheckpoint, PickleProtocolFourOpcodes) {
  // {'a': [1, -2, 3.5, True, None, 'xy', b'z', (70000,)]} as CPython's protocol 4 writes it:
  // FRAME, MEMOIZE, SHORT_BINUNICODE, APPENDS, BININT, BINFLOAT, SHORT_BINBYTES, TUPLE1
  // (bytes from CPython 3.11 pickle.dumps(..., protocol=4)).
  const std::string p(
      "\x80\x04\x95\x2e\x00\x00\x00\x00\x00\x00\x00\x7d\x94\x8c\x01\x61\x94\x5d\x94\x28\x4b"
      "\x01\x4a\xfe\xff\xff\xff\x47\x40\x0c\x00\x00\x00\x00\x00\x00\x88\x4e\x8c\x02\x78\x79"
      "\x94\x43\x01\x7a\x94\x4a\x70\x11\x01\x00\x85\x94\x65\x73\x2e",
      57);
  const auto v = stmc::io::unpickle(p, nullptr, "p4");
  const auto a = v->find("a");
  ASSERT_TRUE(a);
  ASSERT_EQ(a->items.size(), 8u);
  EXPECT_EQ(a->items[0]->i, 1);
  EXPECT_EQ(a->items[1]->i, -2);
  EXPECT_DOUBLE_EQ(a->items[2]->f, 3.5);
  EXPECT_TRUE(a->items[3]->b);
  EXPECT_EQ(a->items[4]->kind, stmc::io::PickleValue::Kind::kNone);
  EXPECT_EQ(a->items[5]->s, "xy");
  EXPECT_EQ(a->items[6]->s, "z");
  EXPECT_EQ(a->items[7]->items.at(0)->i, 70000);
}

TEST(TorchCheckpoint, HonoursStorageOffsetAndStrides) {
  // _rebuild_tensor_v2(storage [0..5], offset 1, size (2, 2), stride (1, 2)): a transposed view.
  using Kind = stmc::io::PickleValue::Kind;
  stmc::io::TorchFile f;
  f.label = "view.pt";
  f.storages.push_back(TensorData::from_f32({6}, {0, 1, 2, 3, 4, 5}));
  auto make = [](Kind k) {
    auto v = std::make_shared<stmc::io::PickleValue>();
    v->kind = k;
    return v;
  };
  auto ints = [&](std::vector<int64_t> xs) {
    auto t = make(Kind::kTuple);
    for (auto x : xs) t->items.push_back(stmc::io::pickle_int(x));
    return t;
  };
  auto tensor = [&](int64_t offset, std::vector<int64_t> size, std::vector<int64_t> stride) {
    auto obj = make(Kind::kObject);
    obj->callable = make(Kind::kGlobal);
    obj->callable->s = "torch._utils._rebuild_tensor_v2";
    auto st = make(Kind::kOpaque);
    st->i = 0;
    obj->items = {st, stmc::io::pickle_int(offset), ints(size), ints(stride)};
    return obj;
  };
  EXPECT_EQ(stmc::io::torch_value_to_tensor(f, *tensor(1, {2, 2}, {1, 2}), "v").to_f32(),
            (std::vector<float>{1, 3, 2, 4}));
  EXPECT_EQ(stmc::io::torch_value_to_tensor(f, *tensor(2, {3}, {1}), "v").to_f32(),
            (std::vector<float>{2, 3, 4}));
  EXPECT_EQ(stmc::io::torch_value_to_tensor(f, *tensor(0, {2}, {0}), "v").to_f32(),
            (std::vector<float>{0, 0}));  // expanded (stride 0)
  try {
    stmc::io::torch_value_to_tensor(f, *tensor(3, {2, 2}, {2, 1}), "w");
    FAIL();
  } catch (const stmc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("exceed its storage"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("\"w\""), std::string::npos) << e.what();
  }
}
