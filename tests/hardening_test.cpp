// Regression tests of issue 21's bad-input audit: each malformed input is made here, and each
// test failed (crash, silent out-of-bounds read, memory blow-up, uncaught exception, exit 0 with
// an unreadable output) before its fix. Also the readers' resource limits
// (docs/reliability.md).
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zip.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/file_util.h"
#include "core/json_input.h"
#include "data/clip_index.h"
#include "eval/benchmark.h"
#include "io/bvh_reader.h"
#include "io/motion_json.h"
#include "io/npz.h"
#include "io/pickle.h"
#include "io/safetensors.h"
#include "io/torch_checkpoint.h"
#include "motion/synthetic_motion.h"
#include "stmc/error.h"
#include "stmc/motion_files.h"
#include "stmc/timeline.h"
#include "test_support.h"

namespace {

using namespace stmc;
namespace fs = std::filesystem;

// ---- fixtures: files made by hand ------------------------------------------------------------

// A zip of stored members (libzip), as torch.save and numpy.savez write them.
std::string make_zip(const std::vector<std::pair<std::string, std::string>>& members) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* src = zip_source_buffer_create(nullptr, 0, 0, &err);
  zip_source_keep(src);
  zip_t* za = zip_open_from_source(src, ZIP_TRUNCATE, &err);
  for (const auto& [name, data] : members) {
    zip_source_t* m = zip_source_buffer(za, data.data(), data.size(), 0);
    const zip_int64_t i = zip_file_add(za, name.c_str(), m, 0);
    zip_set_file_compression(za, static_cast<zip_uint64_t>(i), ZIP_CM_STORE, 0);
  }
  zip_close(za);
  zip_source_open(src);
  zip_source_seek(src, 0, SEEK_END);
  const zip_int64_t size = zip_source_tell(src);
  zip_source_seek(src, 0, SEEK_SET);
  std::string out(static_cast<size_t>(size), '\0');
  zip_source_read(src, out.data(), static_cast<zip_uint64_t>(size));
  zip_source_close(src);
  zip_source_free(src);
  return out;
}

void put_le(std::string& s, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s += static_cast<char>((v >> (8 * i)) & 0xff);
}

// A one-member zip written by hand: `deflated` is the raw deflate stream, `declared_size` what
// the headers claim the member inflates to (a zip may lie).
std::string hand_zip(const std::string& name, const std::string& deflated, uint32_t crc,
                     uint32_t declared_size) {
  std::string local = "PK\x03\x04";
  put_le(local, 20, 2);  // version needed
  put_le(local, 0, 2);   // flags
  put_le(local, 8, 2);   // deflate
  put_le(local, 0, 4);   // time, date
  put_le(local, crc, 4);
  put_le(local, deflated.size(), 4);
  put_le(local, declared_size, 4);
  put_le(local, name.size(), 2);
  put_le(local, 0, 2);
  local += name;
  std::string central = "PK\x01\x02";
  put_le(central, 20, 2);
  put_le(central, 20, 2);
  put_le(central, 0, 2);
  put_le(central, 8, 2);
  put_le(central, 0, 4);
  put_le(central, crc, 4);
  put_le(central, deflated.size(), 4);
  put_le(central, declared_size, 4);
  put_le(central, name.size(), 2);
  put_le(central, 0, 2);
  put_le(central, 0, 2);
  put_le(central, 0, 2);
  put_le(central, 0, 2);
  put_le(central, 0, 4);
  put_le(central, 0, 4);  // local header offset
  central += name;
  const size_t cd_offset = local.size() + deflated.size();
  std::string eocd = "PK\x05\x06";
  put_le(eocd, 0, 4);
  put_le(eocd, 1, 2);
  put_le(eocd, 1, 2);
  put_le(eocd, central.size(), 4);
  put_le(eocd, cd_offset, 4);
  put_le(eocd, 0, 2);
  return local + deflated + central + eocd;
}

// Raw deflate of `total` zero bytes, and their CRC, without holding them in memory.
std::string deflate_zeros(size_t total, uint32_t* crc) {
  z_stream z = {};
  deflateInit2(&z, 9, Z_DEFLATED, -15, 9, Z_DEFAULT_STRATEGY);
  const std::vector<unsigned char> zeros(1 << 20, 0);
  std::string out;
  std::vector<unsigned char> buf(1 << 16);
  uLong c = crc32(0, nullptr, 0);
  for (size_t done = 0; done < total;) {
    const size_t n = std::min(zeros.size(), total - done);
    c = crc32(c, zeros.data(), static_cast<uInt>(n));
    done += n;
    z.next_in = const_cast<unsigned char*>(zeros.data());
    z.avail_in = static_cast<uInt>(n);
    const int flush = done == total ? Z_FINISH : Z_NO_FLUSH;
    do {
      z.next_out = buf.data();
      z.avail_out = static_cast<uInt>(buf.size());
      deflate(&z, flush);
      out.append(reinterpret_cast<char*>(buf.data()), buf.size() - z.avail_out);
    } while (z.avail_out == 0);
  }
  deflateEnd(&z);
  *crc = static_cast<uint32_t>(c);
  return out;
}

long max_rss_mb() {
  rusage ru = {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024;
}

// Pickle opcodes for the checkpoint fixtures (protocol 2, as torch.save writes).
std::string pk_str(const std::string& s) {
  std::string o = "X";
  put_le(o, s.size(), 4);
  return o + s;
}
std::string pk_int(int64_t v) {  // LONG1 with 8 bytes: any int64
  std::string o = "\x8a\x08";
  put_le(o, static_cast<uint64_t>(v), 8);
  return o;
}
// `'name': _rebuild_tensor_v2(storage 0 of 4 floats, offset, size, stride, False, {})`
std::string pk_tensor_entry(const std::string& name, int64_t offset, std::vector<int64_t> size,
                            std::vector<int64_t> stride) {
  std::string o = pk_str(name);
  o += "ctorch._utils\n_rebuild_tensor_v2\n(";
  o += "(" + pk_str("storage") + "ctorch\nFloatStorage\n" + pk_str("0") + pk_str("cpu") +
       pk_int(4) + "tQ";
  o += pk_int(offset) + "(";
  for (auto s : size) o += pk_int(s);
  o += "t(";
  for (auto s : stride) o += pk_int(s);
  o += "t\x89"
       "ccollections\nOrderedDict\n)R"
       "tR";
  return o;
}
std::string torch_zip(const std::string& pickle_body) {
  const std::string pkl = std::string("\x80\x02}(") + pickle_body + "u.";
  std::string storage;
  for (float f : {1.0f, 2.0f, 3.0f, 4.0f}) storage.append(reinterpret_cast<const char*>(&f), 4);
  return make_zip({{"archive/data.pkl", pkl},
                   {"archive/byteorder", "little"},
                   {"archive/data/0", storage},
                   {"archive/version", "3\n"}});
}

std::string npy_header(const std::string& descr, const std::string& shape) {
  std::string h = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
  while ((10 + h.size() + 1) % 64) h += ' ';
  h += '\n';
  std::string out = "\x93NUMPY\x01";
  out += '\0';
  put_le(out, h.size(), 2);
  return out + h;
}

std::string write_temp(const std::string& dir, const std::string& name, const std::string& data) {
  const std::string p = dir + "/" + name;
  std::ofstream(p, std::ios::binary) << data;
  return p;
}

// stderr of `stmc ARGS` and its exit status.
std::pair<int, std::string> stmc_stderr(const std::string& args, const std::string& dir) {
  const std::string err = dir + "/stderr.txt";
  const std::string cmd = test::stmc_binary() + " " + args + " > /dev/null 2> " + err;
  const int rc = std::system(cmd.c_str());
  std::ifstream in(err, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, text};
}

// ---- 1: deep pickles -------------------------------------------------------------------------

TEST(Hardening, Defect01DeepTuplesAndListsAreRejectedNotAStackOverflow) {
  // 1e6 nested tuples (EMPTY_TUPLE, then TUPLE1 a million times) and lists (MARK x 1e6, then
  // LIST x 1e6): before, freeing the values recursed a million levels deep (SIGSEGV).
  const int n = 1000000;
  const std::string tuples = "\x80\x02)" + std::string(n, '\x85') + ".";
  const std::string lists = "\x80\x02" + std::string(n, '(') + std::string(n, 'l') + ".";
  for (const auto& p : {tuples, lists}) {
    const std::string msg = test::error_message_of([&] { io::unpickle(p, nullptr, "deep.pkl"); });
    EXPECT_NE(msg.find("deep.pkl"), std::string::npos) << msg;
    EXPECT_NE(msg.find("nested deeper than 1000"), std::string::npos) << msg;
  }
  // The same inside a checkpoint, through the file reader.
  const std::string ckpt = make_zip({{"archive/data.pkl", tuples}, {"archive/version", "3\n"}});
  EXPECT_EQ(test::error_code_of([&] { io::parse_torch_file(ckpt, "c07.pt"); }), ErrorCode::kFormat);
  // At the bound itself it still reads (torch checkpoints nest a few levels).
  const std::string ok = "\x80\x02)" + std::string(io::kMaxPickleDepth - 1, '\x85') + ".";
  EXPECT_EQ(io::unpickle(ok, nullptr, "ok.pkl")->depth, io::kMaxPickleDepth);
}

TEST(Hardening, PickleCyclesAndChangesAfterNestingAreRejected) {
  // l = []; l.append(l): EMPTY_LIST, MEMOIZE, BINGET 0, APPEND.
  const std::string self(
      "\x80\x04]\x94h\x00"
      "a.",
      8);
  EXPECT_NE(
      test::error_message_of([&] { io::unpickle(self, nullptr, "c.pkl"); }).find("inside itself"),
      std::string::npos);
  // a = []; b = [a]; a.append(b): a is inside b before it changes.
  const std::string loop(
      "\x80\x04]\x94]\x94h\x00"
      "ah\x00h\x01"
      "a.",
      14);
  EXPECT_NE(
      test::error_message_of([&] { io::unpickle(loop, nullptr, "c.pkl"); }).find("already inside"),
      std::string::npos);
}

TEST(Hardening, PickleDictWithManyKeysIsLinear) {
  // 200k string keys in one SETITEMS: the replace-equal-key rule was a linear search per key.
  std::string p = "\x80\x02}(";
  for (int i = 0; i < 200000; ++i) p += pk_str("k" + std::to_string(i)) + "K\x01";
  p += "u.";
  const auto t0 = std::chrono::steady_clock::now();
  const auto v = io::unpickle(p, nullptr, "keys.pkl");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(v->dict.size(), 200000u);
  EXPECT_LT(s, 5.0);
}

TEST(Hardening, PickleLargerThanTheLimitIsRejected) {
  const std::string big(io::kMaxPickleBytes + 1, 'N');
  EXPECT_NE(test::error_message_of([&] { io::unpickle(big, nullptr, "big.pkl"); }).find("allowed"),
            std::string::npos);
}

// ---- 2, 3, 15: tensor views and code in checkpoints -------------------------------------------

TEST(Hardening, Defect02StrideTimesSizeOverflowIsRejected) {
  // size (5,), stride (2^61 + 1,): stride * (size - 1) wraps around int64 to a small number.
  const auto f = io::parse_torch_file(
      torch_zip(pk_tensor_entry("w", 0, {5}, {2305843009213693953LL})), "c10.pt");
  const std::string msg = test::error_message_of([&] { io::torch_state_dict(f); });
  EXPECT_NE(msg.find("exceed its storage"), std::string::npos) << msg;
}

TEST(Hardening, Defect03HugeStorageOffsetIsRejectedNotReadOutOfBounds) {
  // offset 2^63 - 2 with size (2, 2): offset + extent overflows; before, the copy read bytes
  // from outside the storage and the file converted (exit 0).
  const auto f = io::parse_torch_file(
      torch_zip(pk_tensor_entry("w", 9223372036854775806LL, {2, 2}, {2, 1})), "c23.pt");
  EXPECT_EQ(test::error_code_of([&] { io::torch_state_dict(f); }), ErrorCode::kFormat);
  // Negative offsets and a size of -1 as well; a good view still reads.
  const auto neg = io::parse_torch_file(torch_zip(pk_tensor_entry("w", -1, {2}, {1})), "n.pt");
  EXPECT_EQ(test::error_code_of([&] { io::torch_state_dict(neg); }), ErrorCode::kFormat);
  const auto good = io::parse_torch_file(torch_zip(pk_tensor_entry("w", 1, {2}, {2})), "g.pt");
  EXPECT_EQ(io::torch_state_dict(good).get("w").to_f32(), (std::vector<float>{2, 4}));
}

TEST(Hardening, StrideZeroViewBeyondTheLimitIsRejected) {
  const auto f =
      io::parse_torch_file(torch_zip(pk_tensor_entry("w", 0, {int64_t(1) << 40}, {0})), "bcast.pt");
  EXPECT_NE(test::error_message_of([&] { io::torch_state_dict(f); }).find("repeats"),
            std::string::npos);
}

TEST(Hardening, Defect15CodeInAStateDictIsRefusedNamingIt) {
  // An otherwise valid state dict with 'evil': posix.system('touch ...'): skipped silently
  // before; refused now, naming the entry and the callable (never run either way).
  const std::string body = pk_tensor_entry("w", 0, {4}, {1}) + pk_str("evil") +
                           "cposix\nsystem\n(" + pk_str("touch /tmp/PWNED") + "tR";
  const auto f = io::parse_torch_file(torch_zip(body), "c15.pt");
  const std::string msg = test::error_message_of([&] { io::torch_state_dict(f); });
  EXPECT_NE(msg.find("\"evil\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("posix.system"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists("/tmp/PWNED"));
}

// ---- 4: npz ----------------------------------------------------------------------------------

TEST(Hardening, Defect04NpzZipBombStopsAtTheLimit) {
  // 300 MiB of zeros in a 300 kB member: rejected by the bound on what an .npz may inflate to
  // (before: the whole member was inflated, 3.2 GB for the audit's file, exit 0).
  uint32_t crc = 0;
  const size_t n = size_t(300) << 20;
  const std::string zip =
      hand_zip("poses.npy", deflate_zeros(n, &crc), crc, static_cast<uint32_t>(n));
  EXPECT_LT(zip.size(), 2u << 20);
  const long before = max_rss_mb();
  const std::string msg = test::error_message_of([&] { io::Npz::parse(zip, "n02.npz"); });
  EXPECT_NE(msg.find("n02.npz: member 'poses.npy'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("inflates to more than the 256 MiB allowed"), std::string::npos) << msg;
  EXPECT_LT(max_rss_mb() - before, 600);
}

TEST(Hardening, Defect04NpzMemberThatLiesAboutItsSizeAllocatesNothing) {
  // A 1 kB member whose headers claim 4 GiB: before, 4 GiB were allocated up front.
  uint32_t crc = 0;
  const std::string zip = hand_zip("a.npy", deflate_zeros(1024, &crc), crc, 0xFFFFFF00u);
  const long before = max_rss_mb();
  const std::string msg = test::error_message_of([&] { io::Npz::parse(zip, "n03.npz"); });
  EXPECT_NE(msg.find("allowed"), std::string::npos) << msg;
  EXPECT_LT(max_rss_mb() - before, 100);
  // Claiming less than it holds: rejected too, without reading on.
  const std::string small = hand_zip("a.npy", deflate_zeros(1 << 20, &crc), crc, 100);
  EXPECT_NE(test::error_message_of([&] {
              io::Npz::parse(small, "n03b.npz");
            }).find("corrupt or truncated"),
            std::string::npos);
}

TEST(Hardening, Defect04NpyTextArrayOfZeroWidthIsBounded) {
  // '<U0' with 2^40 elements: 247 bytes; before, 2^40 empty strings (2.2 GB, then bad_alloc).
  const std::string npy = npy_header("<U0", "(1099511627776,)");
  const std::string zip = make_zip({{"gender.npy", npy}});
  EXPECT_LT(zip.size(), 400u);
  EXPECT_EQ(test::error_code_of([&] { io::Npz::parse(zip, "n04.npz"); }), ErrorCode::kFormat);
  // A text array within the bound still reads.
  const std::string ok =
      make_zip({{"g.npy", npy_header("<U1", "(2,)") + std::string("a\0\0\0b\0\0\0", 8)}});
  EXPECT_EQ(io::Npz::parse(ok, "ok.npz").get("g").text, (std::vector<std::string>{"a", "b"}));
}

TEST(Hardening, NpzWithTooManyMembersIsRejected) {
  std::vector<std::pair<std::string, std::string>> m;
  for (size_t i = 0; i <= io::kMaxNpzMembers; ++i)
    m.emplace_back("a" + std::to_string(i) + ".npy", npy_header("<f8", "(0,)"));
  EXPECT_NE(test::error_message_of([&] {
              io::Npz::parse(make_zip(m), "many.npz");
            }).find("more than the 1000 allowed"),
            std::string::npos);
}

// ---- 5: BVH ----------------------------------------------------------------------------------

std::string bvh_without_channels(const std::string& frames) {
  return "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 0\n  JOINT Spine\n  {\n"
         "    OFFSET 0 1 0\n    CHANNELS 0\n    End Site\n    {\n      OFFSET 0 1 0\n    }\n"
         "  }\n}\nMOTION\nFrames: " +
         frames + "\nFrame Time: 0.05\n";
}

TEST(Hardening, Defect05BvhWithoutChannelsAndHugeFrameCountIsRejectedWithItsLine) {
  // Before: parsed (no values needed), then bad_alloc building 1e8 poses, exit 1, no location.
  const std::string msg =
      test::error_message_of([&] { io::parse_bvh(bvh_without_channels("100000000"), "m06.bvh"); });
  EXPECT_EQ(msg.rfind("m06.bvh:17: BVH: frame count", 0), 0u) << msg;
  EXPECT_NE(test::error_message_of([&] {
              io::parse_bvh(bvh_without_channels("5000"), "z.bvh");
            }).find("no channels"),
            std::string::npos);
  // The CLI: exit 2 naming the file and line.
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("h_bvh");
  const std::string in = write_temp(dir, "m06.bvh", bvh_without_channels("100000000"));
  const auto [rc, err] = stmc_stderr("export " + in + " -o " + dir + "/o.json", dir);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(err.find("m06.bvh:17:"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir + "/o.json"));
}

TEST(Hardening, BvhJointLimitsAreEnforced) {
  std::string deep = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
  for (int i = 0; i < io::kMaxBvhDepth + 1; ++i)
    deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  EXPECT_NE(test::error_message_of([&] {
              io::parse_bvh(deep, "deep.bvh");
            }).find("nested deeper than 256"),
            std::string::npos);
  std::string wide = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
  for (int i = 0; i < io::kMaxBvhNodes + 1; ++i)
    wide += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\n";
  EXPECT_NE(test::error_message_of([&] {
              io::parse_bvh(wide, "wide.bvh");
            }).find("more than 1000 joints"),
            std::string::npos);
  const std::string big_frames =
      "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1000001\n"
      "Frame Time: 0.01\n";
  EXPECT_NE(test::error_message_of([&] {
              io::parse_bvh(big_frames, "f.bvh");
            }).find("more than the 1000000 allowed"),
            std::string::npos);
}

// ---- 6, 16: JSON -----------------------------------------------------------------------------

TEST(Hardening, Defect06NumberOverflowInJsonIsAnErrorNamingTheFile) {
  // 1e400 does not fit a double: nlohmann throws out_of_range (not parse_error), which escaped
  // every reader (exit 1, no file name; HTTP 500 on /api/plan).
  const std::string tl =
      R"({"tracks": [{"intervals": [{"text": "walk", "start": 0, "end": 1e400}]}]})";
  const std::string msg = test::error_message_of([&] { parse_timelines(tl, "j17.json"); });
  EXPECT_EQ(msg.rfind("j17.json:1:", 0), 0u) << msg;
  EXPECT_NE(msg.find("number overflow"), std::string::npos) << msg;
  EXPECT_EQ(test::error_code_of([&] { parse_timelines(tl, "j17.json"); }),
            ErrorCode::kInvalidInput);
  // A safetensors header with 1e400.
  std::string header = R"({"w": {"dtype": "F32", "shape": [1], "data_offsets": [0, 1e400]}})";
  while (header.size() % 8) header += ' ';
  std::string st;
  put_le(st, header.size(), 8);
  st += header + std::string(4, '\0');
  EXPECT_NE(test::error_message_of([&] {
              io::SafeTensors::parse(st, "h.safetensors");
            }).find("h.safetensors: safetensors header is not valid JSON"),
            std::string::npos);
  // Motion JSON.
  EXPECT_EQ(test::error_code_of([&] { io::parse_motion_json("{\"fps\": -1e999}", "m.json"); }),
            ErrorCode::kFormat);
}

TEST(Hardening, Defect06BenchmarkAndClipIndexFilesUseTheStrictReader) {
  // The evaluation inputs caught parse_error only: 1e400 (out_of_range) escaped as an internal
  // error (exit 1).
  const std::string dir = test::temp_dir("h_eval_json");
  const std::string bench =
      write_temp(dir, "b.json", R"({"format": "stmc-benchmark", "fps": 1e400})");
  const std::string msg = test::error_message_of([&] { eval::Benchmark::load(bench); });
  EXPECT_NE(msg.find("b.json: not valid JSON: byte"), std::string::npos) << msg;
  EXPECT_EQ(test::error_code_of([&] { eval::Benchmark::load(bench); }), ErrorCode::kFormat);
  write_temp(dir, "index.json", R"({"clips": [], "clips": []})");
  EXPECT_NE(test::error_message_of([&] { data::ClipIndex::load(dir); }).find("duplicate key"),
            std::string::npos);
}

TEST(Hardening, Defect16DuplicateJsonKeysAreRejectedWithTheirPath) {
  const std::string tl =
      R"({"tracks": [{"intervals": [{"text": "walk", "start": 0, "end": 1, "end": 5}]}]})";
  const std::string msg = test::error_message_of([&] { parse_timelines(tl, "dup.json"); });
  EXPECT_EQ(msg,
            "dup.json: tracks[0].intervals[0]: duplicate key \"end\" (each key may appear "
            "once)");
  nlohmann::json j;
  const auto e = core::parse_json_input(R"({"a": {"b": 1, "b": 2}})", j);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->path, "a");
  // Not a duplicate: the same key in two objects.
  EXPECT_FALSE(core::parse_json_input(R"([{"a": 1}, {"a": 2}])", j));
}

TEST(Hardening, JsonNestingIsBounded) {
  nlohmann::json j;
  const std::string deep = std::string(1000, '[') + std::string(1000, ']');
  const auto e = core::parse_json_input(deep, j);
  ASSERT_TRUE(e);
  EXPECT_NE(e->message.find("nesting deeper than 64"), std::string::npos);
  EXPECT_EQ(test::error_code_of([&] { parse_timelines(deep, "deep.json"); }),
            ErrorCode::kInvalidInput);
  const std::string ok = std::string(64, '[') + std::string(64, ']');
  EXPECT_FALSE(core::parse_json_input(ok, j));
}

TEST(Hardening, Defect16OverlappingSafetensorsOffsetsAreRejected) {
  std::string header = R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]},)"
                       R"( "b": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]}})";
  while (header.size() % 8) header += ' ';
  std::string st;
  put_le(st, header.size(), 8);
  st += header + std::string(12, '\0');
  const std::string msg = test::error_message_of([&] { io::SafeTensors::parse(st, "o.st"); });
  EXPECT_NE(msg.find("overlap"), std::string::npos) << msg;
  // Wrong JSON types in an entry: a format error, not a JSON library exception.
  std::string h2 = R"({"a": {"dtype": 7, "shape": [2], "data_offsets": [0, 8]}})";
  while (h2.size() % 8) h2 += ' ';
  std::string st2;
  put_le(st2, h2.size(), 8);
  st2 += h2 + std::string(8, '\0');
  EXPECT_EQ(test::error_code_of([&] { io::SafeTensors::parse(st2, "t.st"); }), ErrorCode::kFormat);
}

// ---- 8, 12: timelines ------------------------------------------------------------------------

TEST(Hardening, Defect08HundredThousandLineTimelineParsesInLinearTime) {
  std::string text;
  for (int i = 0; i < 100000; ++i) text += "a # 0 # 1 # legs\n";
  const auto t0 = std::chrono::steady_clock::now();
  const auto tls = parse_timelines(text, "t20.txt");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, 3.0) << "13.7 s before (quadratic track assignment)";
  ASSERT_EQ(tls.size(), 1u);
  EXPECT_NE(test::error_message_of([&] {
              validate_timeline(tls[0]);
            }).find("100000 intervals; at most 64"),
            std::string::npos);
}

TEST(Hardening, Defect12MessagesQuoteBoundedExcerpts) {
  // A 10 MB line with a bad time: the message quoted the field (20 MB on stderr).
  const std::string line = "walk # 0 # " + std::string(10 << 20, 'x') + " # legs\n";
  const std::string msg = test::error_message_of([&] { parse_timelines(line, "long.txt"); });
  EXPECT_LT(msg.size(), 400u);
  EXPECT_NE(msg.find("(10485760 bytes)"), std::string::npos) << msg;
  // An unknown body part of 1 MB; an unknown JSON key of 1 MB.
  const std::string bp = "walk # 0 # 1 # " + std::string(1 << 20, 'q') + "\n";
  EXPECT_LT(test::error_message_of([&] { parse_timelines(bp, "bp.txt"); }).size(), 600u);
  const std::string key = "{\"" + std::string(1 << 20, 'k') + "\": 1, \"tracks\": []}";
  EXPECT_LT(test::error_message_of([&] { parse_timelines(key, "k.json"); }).size(), 600u);
  // Whatever the message, the CLI prints at most ~4 kB.
  EXPECT_LE(core::bounded_message(std::string(1 << 20, 'm')).size(), 4200u);
  STMC_SKIP_WITHOUT_STMC_BINARY();
  const std::string dir = test::temp_dir("h_msg");
  const std::string in = write_temp(dir, "long.txt", line);
  const auto [rc, err] = stmc_stderr("plan " + in, dir);
  EXPECT_EQ(rc, 2);
  EXPECT_LT(err.size(), 1000u) << err.substr(0, 200);
}

TEST(Hardening, TimelineFileLargerThanTheLimitIsRejected) {
  const std::string dir = test::temp_dir("h_tlsize");
  const std::string p = dir + "/big.txt";
  {
    std::ofstream out(p, std::ios::binary);
    out.seekp(static_cast<std::streamoff>(kMaxTimelineFileBytes));
    out.put('\n');  // sparse: 64 MiB + 1 without writing them
  }
  const std::string msg = test::error_message_of([&] { read_timelines_file(p); });
  EXPECT_NE(msg.find("more than the 64 MiB allowed for a timeline file"), std::string::npos) << msg;
}

// ---- 11: motion bounds -----------------------------------------------------------------------

TEST(Hardening, Defect11MotionWithHugeValuesIsNotWrittenAsNull) {
  Motion m = motion::make_synthetic_motion("walk", 10);
  m.joints[5] = 1e308;  // round6(1e308) was inf: written as null, then unreadable
  EXPECT_EQ(test::error_code_of([&] { io::write_motion_json(m); }), ErrorCode::kInvalidInput);
  Motion f = motion::make_synthetic_motion("walk", 10);
  f.fps = 1e308;  // was written and read back
  EXPECT_EQ(test::error_code_of([&] { io::write_motion_json(f); }), ErrorCode::kInvalidInput);
  // What is written reads back: the largest allowed coordinate.
  Motion ok = motion::make_synthetic_motion("walk", 10);
  ok.trans[0] = kMaxMotionCoordinate;
  ok.joints[0] = kMaxMotionCoordinate;
  EXPECT_EQ(io::parse_motion_json(io::write_motion_json(ok), "ok.json").joints[0],
            kMaxMotionCoordinate);
  // Reading a file with 1e308: rejected naming the file and array.
  nlohmann::json j = nlohmann::json::parse(io::write_motion_json(ok));
  j["joints"][0][0][0] = 1e308;
  const std::string msg =
      test::error_message_of([&] { io::parse_motion_json(j.dump(), "k12.json"); });
  EXPECT_EQ(msg.rfind("k12.json: motion: array 'joints'", 0), 0u) << msg;
  j = nlohmann::json::parse(io::write_motion_json(ok));
  j["fps"] = 1e308;
  EXPECT_NE(test::error_message_of([&] {
              io::parse_motion_json(j.dump(), "k07.json");
            }).find("k07.json: fps"),
            std::string::npos);
}

// ---- 13, 14: outputs -------------------------------------------------------------------------

TEST(Hardening, Defect13PlantedSymlinkAtTheTemporaryNameIsNotFollowed) {
  const std::string dir = test::temp_dir("h_symlink");
  const std::string victim = write_temp(dir, "victim.txt", "precious\n");
  const std::string out = dir + "/out.json";
  // The old temporary name, and the target itself, as symlinks to the victim.
  fs::create_symlink(victim, out + ".tmp." + std::to_string(::getpid()));
  core::write_file_atomic(out, std::string("{}\n"));
  EXPECT_EQ(core::read_file(victim), "precious\n");
  EXPECT_FALSE(fs::is_symlink(out));
  EXPECT_EQ(core::read_file(out), "{}\n");
  fs::remove(out);
  fs::create_symlink(victim, out);
  core::write_file_atomic(out, std::string("[]\n"));
  EXPECT_EQ(core::read_file(victim), "precious\n");
  EXPECT_FALSE(fs::is_symlink(out));
  // Nothing else is left in the folder but the planted link.
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string()[0] == '.';
  EXPECT_EQ(n, 0u);
}

TEST(Hardening, Defect14KilledWhileWritingOutputsLeavesNoFiles) {
  // The child writes four outputs and is killed (SIGXFSZ: a file-size limit between the sizes
  // of the outputs) while writing the largest, the last: before, the first ones were in place
  // and `<out>.tmp.<pid>` was left.
  const Motion m = motion::make_synthetic_motion("walk", 200);
  const std::string dir = test::temp_dir("h_kill");
  std::vector<std::pair<size_t, std::string>> outs;
  for (const char* ext : {"bvh", "npz", "glb", "json"})
    outs.emplace_back(serialize_motion(m, ext, "m", nullptr).size(),
                      dir + "/m." + std::string(ext));
  std::sort(outs.begin(), outs.end());
  ASSERT_LT(outs[2].first, outs[3].first);
  const rlim_t limit = (outs[2].first + outs[3].first) / 2;
  std::vector<std::string> paths;
  for (const auto& o : outs) paths.push_back(o.second);
  const pid_t pid = fork();
  if (pid == 0) {
    rlimit rl = {limit, limit};
    setrlimit(RLIMIT_FSIZE, &rl);
    try {
      save_motion_files(m, paths);
    } catch (...) {
      _exit(3);
    }
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child was meant to die writing the largest file";
  EXPECT_EQ(WTERMSIG(status), SIGXFSZ);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
  EXPECT_TRUE(left.empty()) << left.size() << " files left, e.g. " << left[0];
  // Unkilled, all four are written.
  save_motion_files(m, paths);
  for (const auto& p : paths) EXPECT_TRUE(fs::is_regular_file(p)) << p;
}

// ---- 16: inputs that are not files -----------------------------------------------------------

TEST(Hardening, Defect16MissingInputExitsTwoEverywhereAndAFolderIsNamedAsOne) {
  const std::string dir = test::temp_dir("h_missing");
  EXPECT_EQ(test::error_code_of([&] { core::read_file(dir); }), ErrorCode::kInvalidInput);
  STMC_SKIP_WITHOUT_STMC_BINARY();
  // (generate and convert, torch commands: tests/torch/hardening_server_test.cpp)
  for (const std::string& cmd :
       {"plan " + dir + "/none.txt", "export " + dir + "/none.json -o " + dir + "/o.json"}) {
    const auto [rc, err] = stmc_stderr(cmd, dir);
    EXPECT_EQ(rc, 2) << cmd << ": " << err;
    EXPECT_NE(err.find("none."), std::string::npos) << cmd << ": " << err;
  }
  const auto [rc, err] = stmc_stderr("plan " + dir, dir);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(err.find("is a folder, not a file"), std::string::npos) << err;
}

TEST(Hardening, ReadFileLimitIsEnforced) {
  const std::string dir = test::temp_dir("h_read");
  const std::string p = write_temp(dir, "f.bin", std::string(1000, 'x'));
  EXPECT_EQ(core::read_file(p, 1000).size(), 1000u);
  EXPECT_NE(test::error_message_of([&] {
              core::read_file(p, 999, "a test file");
            }).find("more than the 999 bytes allowed for a test file"),
            std::string::npos);
}

TEST(Hardening, SafetensorsEntryAndRankLimitsAreEnforced) {
  std::string header =
      R"({"a": {"dtype": "F32", "shape": [1,1,1,1,1,1,1,1,1], "data_offsets": [0, 4]}})";
  while (header.size() % 8) header += ' ';
  std::string st;
  put_le(st, header.size(), 8);
  st += header + std::string(4, '\0');
  EXPECT_NE(
      test::error_message_of([&] { io::SafeTensors::parse(st, "r.st"); }).find("at most 8 sizes"),
      std::string::npos);
  std::string many = "{";
  for (size_t i = 0; i <= io::kMaxSafetensorsEntries; ++i)
    many += (i ? "," : "") + std::string("\"t") + std::to_string(i) +
            R"(": {"dtype": "F32", "shape": [0], "data_offsets": [0, 0]})";
  many += "}";
  while (many.size() % 8) many += ' ';
  std::string st2;
  put_le(st2, many.size(), 8);
  st2 += many;
  EXPECT_NE(test::error_message_of([&] {
              io::SafeTensors::parse(st2, "m.st");
            }).find("more than the 100000 allowed"),
            std::string::npos);
}

}  // namespace
