// .npy / .npz round trips, hand-made .npy bytes (big-endian, v2 header, byte strings), errors,
// and the AMASS-style motion npz.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <unistd.h>

#include "io/amass_npz.h"
#include "io/npy.h"
#include "io/npz.h"
#include "motion/synthetic_motion.h"
#include "stmc/error.h"
#include "test_support.h"

using namespace stmc;

namespace {

std::string npy_bytes(const std::string& header_dict, const std::string& data, int version = 1) {
  std::string h = header_dict;
  const size_t prefix = version == 1 ? 10 : 12;
  while ((prefix + h.size() + 1) % 64 != 0) h += ' ';
  h += '\n';
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(version);
  out += '\0';
  const size_t n = h.size();
  out += static_cast<char>(n & 0xFF);
  out += static_cast<char>((n >> 8) & 0xFF);
  if (version != 1) out += std::string(2, '\0');
  return out + h + data;
}

}  // namespace

TEST(Npy, RoundTripsEveryWrittenDtype) {
  const std::vector<io::TensorData> arrays = {
      io::TensorData::from_f64({2, 3}, {1.5, -2, 3, 4e300, -0.0, 6}),
      io::TensorData::from_f32({3}, {1.25f, -7.5f, 3.0f}),
      io::TensorData::from_i64({2, 1, 2}, {-1, 2, int64_t(1) << 40, 4}),
      io::TensorData::from_u8({4}, {0, 1, 200, 255}),
      io::TensorData::from_f64({}, {42.0}),
      io::TensorData::from_f64({0, 3}, {}),
  };
  for (const auto& t : arrays) {
    const std::string bytes = io::npy_serialize(io::NpyArray::numeric(t));
    // The data starts on a 64-byte boundary (numpy's own writer does the same).
    const size_t hl =
        static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    EXPECT_EQ((10 + hl) % 64, 0u);
    const auto back = io::npy_parse(bytes, "x.npy");
    EXPECT_FALSE(back.is_text);
    EXPECT_EQ(back.tensor.dtype, t.dtype);
    EXPECT_EQ(back.tensor.shape, t.shape);
    EXPECT_EQ(back.tensor.bytes, t.bytes);
  }
  const auto s = io::npy_parse(io::npy_serialize(io::NpyArray::string("neutral")), "g.npy");
  ASSERT_TRUE(s.is_text);
  ASSERT_EQ(s.text.size(), 1u);
  EXPECT_EQ(s.text[0], "neutral");
  EXPECT_NE(io::npy_serialize(io::NpyArray::string("neutral")).find("'descr': '<U7'"),
            std::string::npos);
}

TEST(Npy, ReadsWhatNumpyWrites) {
  // Big-endian f8, a version-2 header, a byte string, bool, and 'shape': (3,) spacing variants.
  std::string be(8, '\0');
  const double v = 2.5;
  uint64_t u;
  std::memcpy(&u, &v, 8);
  for (int i = 0; i < 8; ++i) be[i] = static_cast<char>((u >> (8 * (7 - i))) & 0xFF);
  auto a = io::npy_parse(npy_bytes("{'descr': '>f8', 'fortran_order': False, 'shape': (1,), }", be),
                         "be");
  EXPECT_EQ(a.tensor.to_f64(), std::vector<double>{2.5});
  a = io::npy_parse(npy_bytes("{'descr': '|b1', 'fortran_order': False, 'shape': (2, ), }",
                              std::string("\1\0", 2), 2),
                    "v2");
  EXPECT_EQ(a.tensor.dtype, io::DType::kBool);
  EXPECT_EQ(a.tensor.shape, std::vector<int64_t>{2});
  a = io::npy_parse(npy_bytes("{'descr': '|S6', 'fortran_order': False, 'shape': (), }", "female"),
                    "s");
  ASSERT_TRUE(a.is_text);
  EXPECT_EQ(a.text[0], "female");
  std::string i4(8, '\0');
  i4[0] = 7, i4[4] = static_cast<char>(0xFF), i4[5] = i4[6] = i4[7] = static_cast<char>(0xFF);
  a = io::npy_parse(npy_bytes("{'descr': '<i4', 'fortran_order': False, 'shape': (2,), }", i4),
                    "i4");
  EXPECT_EQ(a.tensor.to_i64(), (std::vector<int64_t>{7, -1}));
}

TEST(Npy, RejectsBadInput) {
  auto code_of = [](const std::string& bytes) {
    try {
      io::npy_parse(bytes, "bad.npy");
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.npy"), std::string::npos) << e.what();
      return e.code();
    }
    ADD_FAILURE() << "accepted";
    return ErrorCode::kInternal;
  };
  EXPECT_EQ(code_of("not numpy"), ErrorCode::kFormat);
  EXPECT_EQ(code_of(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }",
                              std::string(8, '\0'))),
            ErrorCode::kFormat);  // data too short
  EXPECT_EQ(code_of(npy_bytes("{'descr': '<f8', 'fortran_order': True, 'shape': (1,), }",
                              std::string(8, '\0'))),
            ErrorCode::kUnsupported);
  EXPECT_EQ(code_of(npy_bytes("{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }",
                              std::string(16, '\0'))),
            ErrorCode::kUnsupported);
  EXPECT_EQ(code_of(npy_bytes("{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (1,), }",
                              std::string(8, '\0'))),
            ErrorCode::kFormat);
  EXPECT_EQ(code_of(npy_bytes("{'descr': '<f8', 'shape': (1,), }", std::string(8, '\0'))),
            ErrorCode::kFormat);
}

TEST(Npz, RoundTripStoredAndDeflated) {
  for (bool deflate : {false, true}) {
    io::Npz z;
    z.add("a", io::NpyArray::numeric(io::TensorData::from_f64({2, 2}, {1, 2, 3, 4})));
    z.add("b", io::NpyArray::numeric(io::TensorData::from_i64({3}, {5, 6, 7})));
    z.add("name", io::NpyArray::string("hello"));
    const auto back = io::Npz::parse(z.serialize(deflate), "x.npz");
    EXPECT_EQ(back.names(), (std::vector<std::string>{"a", "b", "name"}));
    EXPECT_EQ(back.get("a").tensor.to_f64(), (std::vector<double>{1, 2, 3, 4}));
    EXPECT_EQ(back.get("b").tensor.to_i64(), (std::vector<int64_t>{5, 6, 7}));
    EXPECT_EQ(back.get("name").text[0], "hello");
    EXPECT_THROW(back.get("missing"), Error);
  }
  // Deflate shrinks a compressible array.
  io::Npz z;
  z.add("zeros",
        io::NpyArray::numeric(io::TensorData::from_f64({1000}, std::vector<double>(1000, 0.0))));
  EXPECT_LT(z.serialize(true).size(), z.serialize(false).size() / 4);
}

TEST(Npz, RejectsBrokenArchives) {
  io::Npz z;
  z.add("a", io::NpyArray::numeric(io::TensorData::from_f64({100}, std::vector<double>(100, 1.0))));
  const std::string good = z.serialize(false);
  EXPECT_THROW(io::Npz::parse("PK but not a zip", "x.npz"), Error);
  EXPECT_THROW(io::Npz::parse(good.substr(0, good.size() / 2), "x.npz"), Error);
  try {
    io::Npz::parse("garbage", "x.npz");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(e.what()).find("x.npz"), std::string::npos);
  }
}

TEST(AmassNpz, MotionRoundTrip) {
  const Motion m = motion::make_synthetic_motion("walk", 30);
  const io::Npz z = io::motion_to_amass_npz(m);
  EXPECT_EQ(z.names(), (std::vector<std::string>{"poses", "trans", "mocap_framerate", "joints",
                                                 "betas", "gender"}));
  EXPECT_EQ(z.get("poses").tensor.shape, (std::vector<int64_t>{30, 72}));
  EXPECT_EQ(z.get("joints").tensor.shape, (std::vector<int64_t>{30, 24, 3}));
  EXPECT_EQ(z.get("mocap_framerate").tensor.shape, std::vector<int64_t>{});
  const auto poses = z.get("poses").tensor.to_f64();
  for (int t = 0; t < 30; ++t)
    for (int k = 66; k < 72; ++k) EXPECT_EQ(poses[t * 72 + k], 0.0);
  const Motion back =
      io::motion_from_amass_npz(io::Npz::parse(z.serialize(true), "m.npz"), "m.npz");
  EXPECT_EQ(back.n_frames, m.n_frames);
  EXPECT_EQ(back.fps, m.fps);
  EXPECT_EQ(back.poses, m.poses);
  EXPECT_EQ(back.trans, m.trans);
  EXPECT_EQ(back.joints, m.joints);
}

TEST(AmassNpz, RejectsIncompleteMotions) {
  const Motion m = motion::make_synthetic_motion("wave", 5);
  auto message = [](const io::Npz& z) {
    try {
      io::motion_from_amass_npz(z, "in.npz");
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kFormat);
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  io::Npz z = io::motion_to_amass_npz(m);
  io::Npz no_joints;
  for (const auto& n : z.names())
    if (n != "joints") no_joints.add(n, z.get(n));
  EXPECT_NE(message(no_joints).find("no array 'joints'"), std::string::npos);
  io::Npz bad = z;
  bad.add("trans",
          io::NpyArray::numeric(io::TensorData::from_f64({4, 3}, std::vector<double>(12, 0.0))));
  EXPECT_NE(message(bad).find("'trans' has shape (4, 3)"), std::string::npos);
  bad = z;
  std::vector<double> j = m.joints;
  j[7] = std::nan("");
  bad.add("joints", io::NpyArray::numeric(io::TensorData::from_f64({5, 24, 3}, j)));
  EXPECT_NE(message(bad).find("non-finite"), std::string::npos);
}

// The same arrays give byte-identical archives (fixed member times), so a seeded generation is
// reproducible down to the file, whenever it runs.
TEST(Npz, SameArraysGiveSameBytes) {
  auto make = [] {
    io::Npz npz;
    npz.add("x", io::NpyArray::numeric(io::TensorData::from_f64({2}, {1.0, 2.0})));
    npz.add("rate", io::NpyArray::scalar_f64(20.0));
    return npz;
  };
  const std::string a = make().serialize();
  ::sleep(2);  // zip times have a 2 s resolution: a wall-clock time would differ now
  const std::string b = make().serialize();
  EXPECT_EQ(a, b);
  EXPECT_EQ(make().serialize(false), make().serialize(false));
}
