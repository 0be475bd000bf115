// OpenAI CLIP's BPE tokenizer against ../shared/golden/clip/tokens.json (written by OpenAI's
// own Python code with the real vocabulary): every case of the file, `tokenize` (77 ids) and
// `encode` (raw BPE ids) exactly, plus the identity-shim results of the ftfy-sensitive texts,
// Python's html.unescape rules and the errors. Expected strings in the hand-written checks are
// what /usr/bin/python3 (3.11, `regex` 2022.10.31) prints.
#include "text/clip_tokenizer.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/file_util.h"
#include "test_support.h"

namespace stmc::text {
namespace {

using nlohmann::json;

std::string vocab_gz() {
  return test::golden_path("clip/bpe_simple_vocab_16e6.txt.gz");
}

const ClipTokenizer& tokenizer() {
  static const ClipTokenizer tok = ClipTokenizer::from_gz_file(vocab_gz());
  return tok;
}

const json& golden() {
  static const json j = json::parse(core::read_file(test::golden_path("clip/tokens.json")));
  return j;
}

std::string unhex(const std::string& hex) {
  std::string s;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) {
    s += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
  }
  return s;
}

std::string gzip_bytes(const std::string& data) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&zs, data.size()) + 64, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// The message of the stmc::Error that f throws, checking its code.
std::string error_message(ErrorCode want, const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), want) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return "";
}

TEST(ClipTokenizer, Vocabulary) {
  const ClipTokenizer& tok = tokenizer();
  EXPECT_EQ(tok.vocab_size(), 49408);
  EXPECT_EQ(tok.sot_token(), 49406);
  EXPECT_EQ(tok.eot_token(), 49407);
  EXPECT_EQ(tok.sot_token(), golden()["sot"].get<int>());
  EXPECT_EQ(tok.eot_token(), golden()["eot"].get<int>());
  EXPECT_EQ(tok.piece(0), "!");
  EXPECT_EQ(tok.piece(256), "!</w>");
  EXPECT_EQ(tok.piece(320), "a</w>");
  EXPECT_EQ(tok.piece(2374), "walk</w>");
  EXPECT_EQ(tok.piece(255), "\u0143");  // the 68th of the non-printable bytes (0xAD)
  EXPECT_EQ(tok.piece(49406), "<|startoftext|>");
  EXPECT_EQ(tok.piece(49407), "<|endoftext|>");
  EXPECT_EQ(test::error_code_of([&] { tok.piece(-1); }), ErrorCode::kInvalidInput);
  EXPECT_EQ(test::error_code_of([&] { tok.piece(49408); }), ErrorCode::kInvalidInput);
}

// Every case of tokens.json, whatever its category.
TEST(ClipTokenizer, GoldenCases) {
  const ClipTokenizer& tok = tokenizer();
  const json& cases = golden()["cases"];
  ASSERT_TRUE(cases.is_array());
  ASSERT_FALSE(cases.empty());
  const int context = golden()["context_length"].get<int>();
  std::map<std::string, int> per_category;
  int exact = 0;
  for (const json& c : cases) {
    const std::string text = unhex(c["text_utf8_hex"].get<std::string>());
    ASSERT_EQ(text, c["text"].get<std::string>());
    const std::string label = "case " + std::to_string(c["index"].get<int>()) + " (" +
                              c["category"].get<std::string>() + "): " + c["text"].dump();
    const auto want_bpe = c["bpe"].get<std::vector<int>>();
    const auto want_tokens = c["tokens"].get<std::vector<int64_t>>();
    const std::vector<int> bpe = tok.encode(text);
    const std::vector<int64_t> tokens = tok.tokenize(text, context);
    EXPECT_EQ(bpe, want_bpe) << label;
    EXPECT_EQ(tokens, want_tokens) << label;
    EXPECT_EQ(static_cast<int>(bpe.size()), c["n_bpe"].get<int>()) << label;
    EXPECT_EQ(clip_eot_index(tokens), c["eot_index"].get<int>()) << label;
    std::vector<std::string> pieces;
    for (int id : bpe) pieces.push_back(tok.piece(id));
    EXPECT_EQ(pieces, c["pieces"].get<std::vector<std::string>>()) << label;
    per_category[c["category"].get<std::string>()]++;
    if (bpe == want_bpe && tokens == want_tokens) ++exact;
  }
  EXPECT_EQ(exact, static_cast<int>(cases.size()));
  for (const auto& [category, n] : per_category) std::cout << "  " << category << ": " << n << "\n";
  std::cout << "  " << exact << " / " << cases.size() << " cases exact\n";
}

// ftfy is not available: the texts that real ftfy would change give the identity shim's ids
// (for all 8 they differ from real CLIP's: curly quotes, fullwidth, ligatures, NFD, mojibake,
// triple-escaped HTML, U+000B).
TEST(ClipTokenizer, FtfySensitiveIdentityShim) {
  const ClipTokenizer& tok = tokenizer();
  const json& cases = golden()["ftfy_sensitive"];
  ASSERT_FALSE(cases.empty());
  for (const json& c : cases) {
    const std::string text = unhex(c["text_utf8_hex"].get<std::string>());
    EXPECT_EQ(tok.encode(text), c["bpe_identity_shim"].get<std::vector<int>>()) << c["text"];
    EXPECT_EQ(tok.tokenize(text), c["tokens_identity_shim"].get<std::vector<int64_t>>())
        << c["text"];
  }
}

TEST(ClipTokenizer, TokenizeLayout) {
  const ClipTokenizer& tok = tokenizer();
  // x!=y: id 0 is a real token.
  EXPECT_EQ(tok.encode("x!=y"), (std::vector<int>{343, 0, 284, 344}));
  EXPECT_EQ(tok.tokenize("walk forwards", 5), (std::vector<int64_t>{49406, 2374, 38974, 49407, 0}));
  EXPECT_EQ(tok.tokenize("walk forwards", 4), (std::vector<int64_t>{49406, 2374, 38974, 49407}));
  EXPECT_EQ(tok.tokenize("walk forwards", 3), (std::vector<int64_t>{49406, 2374, 49407}));
  EXPECT_EQ(tok.tokenize("walk forwards", 1), (std::vector<int64_t>{49407}));
  EXPECT_EQ(tok.tokenize(""), tok.tokenize(" \t "));
  EXPECT_EQ(test::error_code_of([&] { tok.tokenize("walk", 0); }), ErrorCode::kInvalidInput);
  EXPECT_EQ(clip_eot_index({49406, 320, 49407, 49407, 0}), 2);
  EXPECT_EQ(clip_eot_index({5}), 0);
  EXPECT_EQ(test::error_code_of([] { clip_eot_index({}); }), ErrorCode::kInvalidInput);
}

TEST(ClipTokenizer, HtmlUnescapeAsPython) {
  const std::pair<const char*, const char*> cases[] = {
      {"&amp", "&"},
      {"&ampx", "&x"},
      {"&notit;", "\u00acit;"},  // legacy name without ';', longest prefix
      {"&notin;", "\u2209"},
      {"&#128;", "\u20ac"},  // Windows-1252
      {"&#x80;", "\u20ac"},
      {"&#x85;", "\u2026"},
      {"&#129;", "\u0081"},
      {"&#0;", "\ufffd"},
      {"&#13;", "\r"},
      {"&#xD800;", "\ufffd"},
      {"&#1114112;", "\ufffd"},
      {"&#99999999999999999999;", "\ufffd"},
      {"&#1;", ""},
      {"&#11;", ""},
      {"&#xfffe;", ""},
      {"&#9;", "\t"},
      {"&#65", "A"},
      {"&#x41x", "Ax"},
      {"&#X41;", "A"},
      {"&#0065;", "A"},
      {"&#x00000041;", "A"},
      {"&#x1F600;", "\U0001F600"},
      {"&#x;", "&#x;"},
      {"&#;", "&#;"},
      {"&;", "&;"},
      {"&", "&"},
      {"a&b c", "a&b c"},
      {"&Eacute", "\u00c9"},
      {"&eacutex", "\u00e9x"},
      {"&unknown;", "&unknown;"},
      {"&am", "&am"},
      {"&lt;&lt", "<<"},
      {"&ltlt", "<lt"},
      {"&AMP;", "&"},
      {"&nbsp;x", "\u00a0x"},
      {"&copy2023", "\u00a92023"},
      {"&abcdefghijklmnopqrstuvwxyz0123456789;", "&abcdefghijklmnopqrstuvwxyz0123456789;"},
      {"&amp;amp;amp;", "&amp;amp;"},
      {"&#38;amp;", "&amp;"},
      {"&lt\u00e9", "<\u00e9"},
      {"&\u00e9;", "&\u00e9;"},
      {"&\u00e9amp;", "&\u00e9amp;"},
      {"&lt\r;", "<\r;"},
      {"&NotNestedGreaterGreater;", "\u2aa2\u0338"},
      {"&acE;", "\u223e\u0333"},
  };
  for (const auto& [in, want] : cases) EXPECT_EQ(html_unescape(in), want) << in;
}

TEST(ClipTokenizer, CleanTextAsPython) {
  const std::pair<const char*, const char*> cases[] = {
      {"  Walk\u00a0\u3000 Forward\n", "walk forward"},
      {"\x1c walk \x1f", "walk"},  // str.strip() removes U+001C..U+001F
      {"a\x1c b", "a\x1c b"},      // but the regex's \s does not match them
      {"a\u200bb", "a\u200bb"},    // U+200B is no whitespace at all
      {"a\u2028\u2029\u0085b", "a b"},
      {"&amp;amp; &lt;x&gt;", "& <x>"},     // unescaped twice
      {"&amp;nbsp;a", "a"},                 // ... and stripped after that
      {"\u0130STANBUL", "i\u0307stanbul"},  // full lowercasing
      {"\u03a3\u039f\u03a6\u039f\u03a3 \u03a3",
       "\u03c3\u03bf\u03c6\u03bf\u03c2 \u03c3"},  // final sigma
      {"\u216b", "\u217b"},
  };
  for (const auto& [in, want] : cases) EXPECT_EQ(ClipTokenizer::clean_text(in), want) << in;
}

TEST(ClipTokenizer, PreTokenizeAsPython) {
  using V = std::vector<std::string>;
  EXPECT_EQ(ClipTokenizer::pre_tokenize("rock'n'roll it's we're i'd"),
            (V{"rock", "'", "n", "'", "roll", "it", "'s", "we", "'re", "i", "'d"}));
  EXPECT_EQ(ClipTokenizer::pre_tokenize("''s x!=y 180\u00bd"),
            (V{"''", "s", "x", "!=", "y", "1", "8", "0", "\u00bd"}));
  EXPECT_EQ(ClipTokenizer::pre_tokenize("!<|endoftext|> <|endoftext|>x"),
            (V{"!<|", "endoftext", "|>", "<|endoftext|>", "x"}));
  EXPECT_EQ(ClipTokenizer::pre_tokenize("cafe\u0301s na\u00efve"),
            (V{"cafe", "\u0301", "s", "na\u00efve"}));
  // IGNORECASE: U+017F (long s, which str.lower() keeps) folds to 's' ...
  EXPECT_EQ(ClipTokenizer::pre_tokenize("it'\u017f <|\u017ftartoftext|>"),
            (V{"it", "'\u017f", "<|\u017ftartoftext|>"}));
  // ... and U+0345 (Mn, whose case variants are letters) is in none of the classes.
  EXPECT_EQ(ClipTokenizer::pre_tokenize("a\u0345b"), (V{"a", "b"}));
  EXPECT_EQ(ClipTokenizer::pre_tokenize("x\x1cy"), (V{"x", "\x1c", "y"}));
}

TEST(ClipTokenizer, EncodeEdgeCasesAsPython) {
  const ClipTokenizer& tok = tokenizer();
  EXPECT_EQ(tok.encode("it'\u017f"), (std::vector<int>{585, 6, 129, 379}));
  // Matched by the special-token alternative but not the special token: BPE'd.
  EXPECT_EQ(tok.encode("<|\u017ftartoftext|>"),
            (std::vector<int>{27, 91, 129, 123, 2002, 6659, 18169, 91, 285}));
  EXPECT_EQ(tok.encode("a\u0345b"), (std::vector<int>{320, 321}));
  EXPECT_EQ(tok.encode("<|startoftext|>x"), (std::vector<int>{49406, 343}));
  EXPECT_EQ(tok.encode("IT'S"), (std::vector<int>{585, 568}));
  EXPECT_EQ(tok.encode("x\x1cy"), (std::vector<int>{343, 472, 344}));
}

TEST(ClipTokenizer, InvalidUtf8) {
  const ClipTokenizer& tok = tokenizer();
  const char* bad[] = {"walk \xff", "\x80",         "caf\xc3",
                       "\xc0\xaf",  "\xed\xa0\x80", "\xf4\x90\x80\x80"};
  for (const char* text : bad) {
    const std::string msg = error_message(ErrorCode::kInvalidInput, [&] { tok.encode(text); });
    EXPECT_NE(msg.find("UTF-8"), std::string::npos) << msg;
    EXPECT_EQ(test::error_code_of([&] { tok.tokenize(text); }), ErrorCode::kInvalidInput);
  }
  EXPECT_NE(
      error_message(ErrorCode::kInvalidInput, [&] { tok.encode("walk \xff"); }).find("walk \\xff"),
      std::string::npos);
  // A NUL is a character like any other.
  EXPECT_EQ(tok.encode(std::string("a\0b", 3)).size(), 3u);
}

TEST(ClipTokenizer, MergesTextRoundTrip) {
  const ClipTokenizer& tok = tokenizer();
  EXPECT_EQ(tok.merges_text().substr(0, 40), "\"bpe_simple_vocab_16e6.txt#version: 0.2\n");
  const ClipTokenizer copy = ClipTokenizer::from_merges_text(tok.merges_text(), "embedded");
  EXPECT_EQ(copy.merges_text(), tok.merges_text());
  for (const json& c : golden()["cases"]) {
    const std::string text = unhex(c["text_utf8_hex"].get<std::string>());
    EXPECT_EQ(copy.tokenize(text), tok.tokenize(text)) << c["text"];
  }
  // Only the first 48895 lines count.
  size_t pos = 0;
  for (int i = 0; i < 48895; ++i) pos = tok.merges_text().find('\n', pos) + 1;
  const ClipTokenizer cut =
      ClipTokenizer::from_merges_text(tok.merges_text().substr(0, pos), "cut");
  EXPECT_EQ(cut.encode("a person walks in a circle"), tok.encode("a person walks in a circle"));
}

TEST(ClipTokenizer, BadMergesFiles) {
  const std::string dir = test::temp_dir("clip_tokenizer");
  const std::string text = tokenizer().merges_text();

  // A missing input file is an input error (exit 2), as for every reader (issue 21).
  EXPECT_EQ(test::error_code_of([&] { ClipTokenizer::from_gz_file(dir + "/missing.txt.gz"); }),
            ErrorCode::kInvalidInput);

  write_bytes(dir + "/plain.txt.gz", text.substr(0, 1000));
  std::string msg = error_message(ErrorCode::kFormat,
                                  [&] { ClipTokenizer::from_gz_file(dir + "/plain.txt.gz"); });
  EXPECT_NE(msg.find("not a gzip file"), std::string::npos) << msg;
  EXPECT_NE(msg.find("plain.txt.gz"), std::string::npos) << msg;

  const std::string gz = gzip_bytes(text);
  write_bytes(dir + "/truncated.txt.gz", gz.substr(0, gz.size() / 2));
  msg = error_message(ErrorCode::kFormat,
                      [&] { ClipTokenizer::from_gz_file(dir + "/truncated.txt.gz"); });
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;

  std::string corrupt = gz;
  for (size_t i = 100; i < 400; ++i) corrupt[i] = static_cast<char>(corrupt[i] ^ 0x5A);
  write_bytes(dir + "/corrupt.txt.gz", corrupt);
  EXPECT_EQ(test::error_code_of([&] { ClipTokenizer::from_gz_file(dir + "/corrupt.txt.gz"); }),
            ErrorCode::kFormat);

  // The whole file, gzipped here, loads (and so does a second gzip member after it).
  write_bytes(dir + "/ok.txt.gz", gz + gzip_bytes("\n"));
  EXPECT_EQ(ClipTokenizer::from_gz_file(dir + "/ok.txt.gz").encode("walk"), std::vector<int>{2374});

  // Short: 1000 merges.
  size_t pos = 0;
  for (int i = 0; i < 1001; ++i) pos = text.find('\n', pos) + 1;
  msg = error_message(ErrorCode::kFormat,
                      [&] { ClipTokenizer::from_merges_text(text.substr(0, pos), "short.txt"); });
  EXPECT_NE(msg.find("short.txt: line 1002"), std::string::npos) << msg;
  EXPECT_EQ(test::error_code_of([] { ClipTokenizer::from_merges_text("", "empty"); }),
            ErrorCode::kFormat);

  // A line that is not "A B".
  std::string bad = text;
  pos = 0;
  for (int i = 0; i < 9; ++i) pos = bad.find('\n', pos) + 1;  // the start of line 10
  bad.insert(pos, "x ");
  msg = error_message(ErrorCode::kFormat, [&] { ClipTokenizer::from_merges_text(bad, "bad.txt"); });
  EXPECT_NE(msg.find("bad.txt: line 10"), std::string::npos) << msg;

  std::string not_utf8 = text;
  not_utf8[pos] = '\xff';
  msg = error_message(ErrorCode::kFormat,
                      [&] { ClipTokenizer::from_merges_text(not_utf8, "binary.txt"); });
  EXPECT_NE(msg.find("binary.txt: line 10"), std::string::npos) << msg;
}

TEST(ClipTokenizer, CacheAndThreads) {
  const ClipTokenizer& tok = tokenizer();
  std::vector<std::string> texts;
  std::vector<std::vector<int64_t>> want;
  for (const json& c : golden()["cases"]) {
    texts.push_back(unhex(c["text_utf8_hex"].get<std::string>()));
    want.push_back(c["tokens"].get<std::vector<int64_t>>());
  }
  tok.clear_cache();
  EXPECT_EQ(tok.cache_size(), 0u);
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 3; ++round) {
        for (size_t i = 0; i < texts.size(); ++i) {
          const size_t k = (i * 7 + static_cast<size_t>(t) * 31) % texts.size();
          if (tok.tokenize(texts[k]) != want[k]) ++mismatches[t];
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(mismatches[t], 0) << "thread " << t;
  EXPECT_GT(tok.cache_size(), 100u);
}

}  // namespace
}  // namespace stmc::text
