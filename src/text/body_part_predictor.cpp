#include "text/body_part_predictor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "io/safetensors.h"
#include "stmc/error.h"
#include "text/tokenizer.h"

namespace stmc::text {
namespace {

constexpr int kArmOut = 0, kLegsOut = 1, kHeadOut = 2, kSpineOut = 3;

// IEEE binary16, round to nearest even (the vectors are stored as F16 to keep the file small).
uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint32_t sign = (x >> 16) & 0x8000u;
  const int exp = static_cast<int>((x >> 23) & 0xff) - 127 + 15;
  uint32_t mant = x & 0x7fffffu;
  if (((x >> 23) & 0xff) == 0xff)
    return static_cast<uint16_t>(sign | 0x7c00u | (mant ? 0x200u : 0));
  if (exp >= 31) return static_cast<uint16_t>(sign | 0x7c00u);  // overflow -> inf
  if (exp <= 0) {                                               // subnormal or zero
    if (exp < -10) return static_cast<uint16_t>(sign);
    mant |= 0x800000u;
    const int shift = 14 - exp;
    uint32_t h = mant >> shift;
    const uint32_t rem = mant & ((1u << shift) - 1), half = 1u << (shift - 1);
    if (rem > half || (rem == half && (h & 1))) ++h;
    return static_cast<uint16_t>(sign | h);
  }
  uint32_t h = (static_cast<uint32_t>(exp) << 10) | (mant >> 13);
  const uint32_t rem = mant & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (h & 1))) ++h;  // may carry into the exponent: fine
  return static_cast<uint16_t>(sign | h);
}

float sigmoid(double z) {
  return static_cast<float>(1.0 / (1.0 + std::exp(-z)));
}

// The vectors as they will be after an F16 round trip, so training sees what prediction sees.
WordVectors quantized(const WordVectors& wv) {
  io::TensorData t;
  t.dtype = io::DType::kF16;
  t.shape = {wv.size(), wv.dim()};
  t.bytes.resize(static_cast<size_t>(wv.size()) * wv.dim() * 2);
  for (int64_t i = 0; i < static_cast<int64_t>(wv.size()) * wv.dim(); ++i) {
    const uint16_t h = float_to_half(wv.vector(0)[i]);
    t.bytes[2 * i] = static_cast<char>(h & 0xff);
    t.bytes[2 * i + 1] = static_cast<char>(h >> 8);
  }
  return WordVectors(wv.words(), t.to_f32(), wv.dim());
}

std::string join_words(const std::vector<std::string>& words) {
  std::string s;
  for (size_t i = 0; i < words.size(); ++i) {
    if (i) s += '\n';
    s += words[i];
  }
  return s;
}

}  // namespace

std::array<float, BodyPartPredictor::kOutputs> body_part_targets(BodyPartSet parts) {
  const bool arm =
      has_body_part(parts, BodyPart::kLeftArm) || has_body_part(parts, BodyPart::kRightArm);
  return {arm ? 1.f : 0.f, has_body_part(parts, BodyPart::kLegs) ? 1.f : 0.f,
          has_body_part(parts, BodyPart::kHead) ? 1.f : 0.f,
          has_body_part(parts, BodyPart::kSpine) ? 1.f : 0.f};
}

std::vector<float> BodyPartPredictor::features(const std::vector<std::string>& tokens,
                                               std::vector<std::string>* unknown) const {
  const int d = vocab_.dim();
  std::vector<float> x(static_cast<size_t>(2 * d), 0.f);
  std::vector<float> mx(static_cast<size_t>(d), -std::numeric_limits<float>::infinity());
  int n = 0;
  for (const auto& t : tokens) {
    if (is_side_word(t)) continue;
    const int id = vocab_.lookup(t);
    if (id == kUnknownToken) {
      if (unknown) unknown->push_back(t);
      continue;
    }
    const float* v = vocab_.vector(id);
    for (int k = 0; k < d; ++k) {
      x[k] += v[k];
      mx[k] = std::max(mx[k], v[k]);
    }
    ++n;
  }
  if (n == 0) return x;  // no known word: all zeros (the biases decide)
  for (int k = 0; k < d; ++k) {
    x[k] /= static_cast<float>(n);
    x[d + k] = mx[k];
  }
  return x;
}

BodyPartPredictor BodyPartPredictor::train(const std::vector<LabelledText>& data,
                                           const WordVectors& glove,
                                           const BodyPartTrainOptions& opt,
                                           BodyPartTrainReport* report) {
  if (data.empty()) throw_invalid("bodyparts train: no labelled texts");
  if (opt.epochs < 1 || !(opt.learning_rate > 0) || opt.l2 < 0)
    throw_invalid("bodyparts train: epochs must be >= 1, learning rate > 0, l2 >= 0");
  std::vector<std::string> texts;
  for (const auto& e : data) {
    if (e.parts == 0 || (e.parts & ~kAllBodyParts) != 0)
      throw_invalid("bodyparts train: the text '" + e.text + "' has no valid body part");
    texts.push_back(e.text);
  }
  BodyPartPredictor m;
  std::vector<std::string> missing;
  m.vocab_ = quantized(build_vocabulary(glove, texts, opt.vocab_top, {}, &missing));
  const int d = m.vocab_.dim(), f = 2 * d;
  const size_t n = data.size();

  // Features and targets, computed once.
  std::vector<float> xs(n * f), ys(n * kOutputs);
  for (size_t i = 0; i < n; ++i) {
    const auto x = m.features(tokenize(data[i].text), nullptr);
    std::copy(x.begin(), x.end(), xs.begin() + static_cast<std::ptrdiff_t>(i * f));
    const auto y = body_part_targets(data[i].parts);
    std::copy(y.begin(), y.end(), ys.begin() + static_cast<std::ptrdiff_t>(i * kOutputs));
  }

  // Full-batch Adam on mean BCE + l2/2 |W|^2, from zero weights.
  const size_t np = static_cast<size_t>(kOutputs) * (f + 1);  // W then b
  std::vector<double> w(np, 0.0), g(np), m1(np, 0.0), m2(np, 0.0);
  const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  double loss = 0;
  for (int ep = 1; ep <= opt.epochs; ++ep) {
    std::fill(g.begin(), g.end(), 0.0);
    loss = 0;
    for (size_t i = 0; i < n; ++i) {
      const float* x = &xs[i * f];
      for (int o = 0; o < kOutputs; ++o) {
        const double* wo = &w[static_cast<size_t>(o) * f];
        double z = w[static_cast<size_t>(kOutputs) * f + o];
        for (int k = 0; k < f; ++k) z += wo[k] * x[k];
        const double p = 1.0 / (1.0 + std::exp(-z)), y = ys[i * kOutputs + o];
        loss -= y * std::log(std::max(p, 1e-12)) + (1 - y) * std::log(std::max(1 - p, 1e-12));
        const double e = (p - y) / static_cast<double>(n);
        double* go = &g[static_cast<size_t>(o) * f];
        for (int k = 0; k < f; ++k) go[k] += e * x[k];
        g[static_cast<size_t>(kOutputs) * f + o] += e;
      }
    }
    loss /= static_cast<double>(n * kOutputs);
    for (size_t k = 0; k < static_cast<size_t>(kOutputs) * f; ++k) g[k] += opt.l2 * w[k];
    const double c1 = 1 - std::pow(b1, ep), c2 = 1 - std::pow(b2, ep);
    for (size_t k = 0; k < np; ++k) {
      m1[k] = b1 * m1[k] + (1 - b1) * g[k];
      m2[k] = b2 * m2[k] + (1 - b2) * g[k] * g[k];
      w[k] -= opt.learning_rate * (m1[k] / c1) / (std::sqrt(m2[k] / c2) + eps);
    }
  }
  m.weight_.assign(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(kOutputs * f));
  m.bias_.assign(w.begin() + static_cast<std::ptrdiff_t>(kOutputs * f), w.end());

  if (report) {
    report->examples = static_cast<int>(n);
    report->vocabulary = m.vocab_.size();
    report->final_loss = loss;
    report->oov_tokens = missing;
    int exact = 0;
    for (const auto& e : data) exact += m.predict(e.text).parts == e.parts;
    report->train_exact = static_cast<double>(exact) / static_cast<double>(n);
  }
  return m;
}

BodyPartPrediction BodyPartPredictor::predict(const std::string& text) const {
  if (empty()) throw_internal("BodyPartPredictor::predict on an untrained predictor");
  BodyPartPrediction r;
  const auto tokens = tokenize(text);
  const auto x = features(tokens, &r.unknown);
  const int f = 2 * vocab_.dim();
  std::array<float, kOutputs> p{};
  for (int o = 0; o < kOutputs; ++o) {
    double z = bias_[o];
    for (int k = 0; k < f; ++k)
      z += static_cast<double>(weight_[static_cast<size_t>(o) * f + k]) * x[k];
    p[o] = sigmoid(z);
  }
  r.p_arm = p[kArmOut];
  r.side = arm_side_of(tokens);
  const BodyPartSet arms = arm_bits(r.side);
  r.prob[static_cast<int>(BodyPart::kLeftArm)] =
      has_body_part(arms, BodyPart::kLeftArm) ? p[kArmOut] : 0.f;
  r.prob[static_cast<int>(BodyPart::kRightArm)] =
      has_body_part(arms, BodyPart::kRightArm) ? p[kArmOut] : 0.f;
  r.prob[static_cast<int>(BodyPart::kLegs)] = p[kLegsOut];
  r.prob[static_cast<int>(BodyPart::kHead)] = p[kHeadOut];
  r.prob[static_cast<int>(BodyPart::kSpine)] = p[kSpineOut];
  int best = 0;
  for (int i = 0; i < kNumBodyParts; ++i) {
    if (r.prob[i] >= 0.5f) r.parts |= body_part_bit(static_cast<BodyPart>(i));
    if (r.prob[i] > r.prob[best]) best = i;
  }
  if (r.parts == 0) {
    // Nothing sure: the most probable part; an arm brings the side's arm(s) with it.
    r.parts = best <= static_cast<int>(BodyPart::kRightArm)
                  ? arms
                  : body_part_bit(static_cast<BodyPart>(best));
  }
  return r;
}

void BodyPartPredictor::add_to(io::SafeTensors* st, const std::string& prefix) const {
  if (empty()) throw_internal("BodyPartPredictor::add_to on an untrained predictor");
  const int64_t d = vocab_.dim();
  st->add(prefix + ".weight", io::TensorData::from_f32({kOutputs, 2 * d}, weight_));
  st->add(prefix + ".bias", io::TensorData::from_f32({kOutputs}, bias_));
  const std::string words = join_words(vocab_.words());
  st->add(prefix + ".words",
          io::TensorData::from_u8({static_cast<int64_t>(words.size())},
                                  std::vector<uint8_t>(words.begin(), words.end())));
  io::TensorData v;
  v.dtype = io::DType::kF16;
  v.shape = {vocab_.size(), d};
  v.bytes.resize(static_cast<size_t>(vocab_.size() * d) * 2);
  for (int64_t i = 0; i < vocab_.size() * d; ++i) {
    const uint16_t h = float_to_half(vocab_.vector(0)[i]);
    v.bytes[2 * i] = static_cast<char>(h & 0xff);
    v.bytes[2 * i + 1] = static_cast<char>(h >> 8);
  }
  st->add(prefix + ".vectors", std::move(v));
  st->set_metadata(prefix + ".format", "stmc-bodyparts-1");
}

bool BodyPartPredictor::present(const io::SafeTensors& st, const std::string& prefix) {
  return st.has(prefix + ".weight");
}

BodyPartPredictor BodyPartPredictor::from(const io::SafeTensors& st, const std::string& prefix) {
  const auto& vt = st.get(prefix + ".vectors");
  const auto& wt = st.get(prefix + ".weight");
  const auto& bt = st.get(prefix + ".bias");
  const auto& words_t = st.get(prefix + ".words");
  if (vt.shape.size() != 2 || vt.shape[1] < 1)
    throw_format("body-part model: tensor '" + prefix + ".vectors' must be [N, dim]");
  const int64_t d = vt.shape[1];
  if (wt.shape != std::vector<int64_t>{kOutputs, 2 * d})
    throw_format("body-part model: tensor '" + prefix + ".weight' must be [4, " +
                 std::to_string(2 * d) + "] (twice the word-vector size)");
  if (bt.shape != std::vector<int64_t>{kOutputs})
    throw_format("body-part model: tensor '" + prefix + ".bias' must be [4]");
  std::vector<std::string> words;
  std::string cur;
  for (char c : words_t.bytes) {
    if (c == '\n') {
      words.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!words_t.bytes.empty()) words.push_back(cur);
  if (static_cast<int64_t>(words.size()) != vt.shape[0])
    throw_format("body-part model: '" + prefix + ".words' has " + std::to_string(words.size()) +
                 " words but '" + prefix + ".vectors' has " + std::to_string(vt.shape[0]) +
                 " rows");
  BodyPartPredictor m;
  m.vocab_ = WordVectors(std::move(words), vt.to_f32(), static_cast<int>(d));
  m.weight_ = wt.to_f32();
  m.bias_ = bt.to_f32();
  return m;
}

void BodyPartPredictor::save(const std::string& path) const {
  io::SafeTensors st;
  add_to(&st);
  st.save(path);
}

BodyPartPredictor BodyPartPredictor::load(const std::string& path) {
  return from(io::SafeTensors::load(path));
}

}  // namespace stmc::text
