#include "model/mdm_fast.h"

#include <dlfcn.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/thread_pool.h"
#include "stmc/error.h"

// The elementwise kernels use GCC/Clang vector extensions (16 floats, one AVX-512 register) and
// are compiled for AVX-512, AVX2 and the baseline, chosen at load time (target_clones, GCC on
// x86-64); elsewhere the same code is compiled once for the target.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define STMC_FAST_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#pragma GCC diagnostic ignored "-Wpsabi"  // 64-byte vectors in inlined helpers, never an ABI
#else
#define STMC_FAST_CLONES
#endif
#define STMC_FAST_INLINE inline __attribute__((always_inline))

namespace stmc::model {

SgemmFn blas_sgemm() {
  static const SgemmFn fn = reinterpret_cast<SgemmFn>(dlsym(RTLD_DEFAULT, "sgemm_"));
  return fn;
}

namespace {

// OpenBLAS's own thread count (pthreads build): run_parallel's threads each call a
// single-threaded sgemm, so the count is 1 while they run and restored after. Absent (another
// BLAS), nothing is changed.
using BlasThreadsGet = int (*)();
using BlasThreadsSet = void (*)(int);

class SingleThreadedBlas {
 public:
  SingleThreadedBlas() {
    static const BlasThreadsGet get =
        reinterpret_cast<BlasThreadsGet>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    static const BlasThreadsSet set =
        reinterpret_cast<BlasThreadsSet>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    if (get == nullptr || set == nullptr) return;
    before_ = get();
    if (before_ != 1) {
      set_ = set;
      set(1);
    }
  }
  ~SingleThreadedBlas() {
    if (set_ != nullptr) set_(before_);
  }
  SingleThreadedBlas(const SingleThreadedBlas&) = delete;
  SingleThreadedBlas& operator=(const SingleThreadedBlas&) = delete;

 private:
  BlasThreadsSet set_ = nullptr;
  int before_ = 1;
};

constexpr int kW = 16;
typedef float vf __attribute__((vector_size(kW * sizeof(float))));
typedef int32_t vi __attribute__((vector_size(kW * sizeof(int32_t))));

constexpr float kLayerNormEps = 1e-5f;
// Rows per feed-forward block: [256, ff] hidden floats (512 KiB at ff 512) stay in L2.
constexpr int64_t kFfBlock = 256;

STMC_FAST_INLINE vf splat(float v) {
  return vf{} + v;
}
STMC_FAST_INLINE vf load(const float* p) {
  vf v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
STMC_FAST_INLINE void store(float* p, const vf& v) {
  std::memcpy(p, &v, sizeof v);
}
STMC_FAST_INLINE vf select(const vi& m, const vf& a,
                           const vf& b) {  // m ? a : b, m lanes all-ones or zero
  return reinterpret_cast<vf>((reinterpret_cast<vi>(a) & m) | (reinterpret_cast<vi>(b) & ~m));
}
STMC_FAST_INLINE vf vmax(const vf& a, const vf& b) {
  return select(a > b, a, b);
}
STMC_FAST_INLINE float hsum(const vf& v) {  // pairwise, depth 4
  float a[kW];
  std::memcpy(a, &v, sizeof a);
  for (int w = kW / 2; w >= 1; w /= 2)
    for (int i = 0; i < w; ++i) a[i] += a[i + w];
  return a[0];
}
STMC_FAST_INLINE float hmax(const vf& v) {
  float a[kW];
  std::memcpy(a, &v, sizeof a);
  for (int w = kW / 2; w >= 1; w /= 2)
    for (int i = 0; i < w; ++i) a[i] = a[i + w] > a[i] ? a[i + w] : a[i];
  return a[0];
}

// e^x, Cephes' single-precision polynomial (~1 ulp) with x clamped to [-87.3, 88.3]: below it
// gives ~1e-38 instead of a denormal or 0 (softmax and GELU terms of that size vanish anyway).
STMC_FAST_INLINE vf vexp(const vf& x_in) {
  vf x = vmax(x_in, splat(-87.3f));
  x = select(x < splat(88.3f), x, splat(88.3f));
  const vf magic = splat(12582912.0f);  // 1.5·2^23: adding it rounds to an integer
  const vf n = (x * splat(1.44269504088896341f) + magic) - magic;
  vf r = x - n * splat(0.693359375f);
  r = r - n * splat(-2.12194440e-4f);
  vf p = splat(1.9875691500e-4f);
  p = p * r + splat(1.3981999507e-3f);
  p = p * r + splat(8.3334519073e-3f);
  p = p * r + splat(4.1665795894e-2f);
  p = p * r + splat(1.6666665459e-1f);
  p = p * r + splat(5.0000001201e-1f);
  p = p * r * r + r + splat(1.0f);
  const vi e = (__builtin_convertvector(n, vi) + 127) << 23;
  return p * reinterpret_cast<vf>(e);
}

// erf(x): Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7), the formula of libtorch's vectorised
// erf, which its exact GELU uses.
STMC_FAST_INLINE vf verf(const vf& x) {
  const vi sign_mask = vi{} + INT32_MIN;  // (splat(-0.0f) would be +0: 0 + -0)
  const vi sign = reinterpret_cast<vi>(x) & sign_mask;
  const vf ax = reinterpret_cast<vf>(reinterpret_cast<vi>(x) & ~sign_mask);
  const vf t = splat(1.0f) / (splat(0.3275911f) * ax + splat(1.0f));
  vf r = splat(1.061405429f) * t + splat(-1.453152027f);
  r = r * t + splat(1.421413741f);
  r = r * t + splat(-0.284496736f);
  r = r * t + splat(0.254829592f);
  const vf e = vexp(-(x * x));
  const vf y = splat(1.0f) - e * t * r;
  return reinterpret_cast<vf>(reinterpret_cast<vi>(y) ^ sign);
}

STMC_FAST_INLINE vf vgelu(const vf& x) {  // exact GELU: x/2 · (1 + erf(x/√2))
  return x * splat(0.5f) * (splat(1.0f) + verf(x * splat(0.70710678118654752f)));
}

STMC_FAST_INLINE vf vsilu(const vf& x) {  // x · sigmoid(x)
  return x / (splat(1.0f) + vexp(-x));
}

// The kernels below run on n floats: whole vectors, then the tail through a padded block.
#define STMC_FAST_MAP(p, n, EXPR)                                       \
  do {                                                                  \
    int64_t i_ = 0;                                                     \
    for (; i_ + kW <= (n); i_ += kW) {                                  \
      const vf x = load((p) + i_);                                      \
      store((p) + i_, (EXPR));                                          \
    }                                                                   \
    if (i_ < (n)) {                                                     \
      float tmp_[kW] = {};                                              \
      const size_t rest_ = static_cast<size_t>((n)-i_) * sizeof(float); \
      std::memcpy(tmp_, (p) + i_, rest_);                               \
      const vf x = load(tmp_);                                          \
      store(tmp_, (EXPR));                                              \
      std::memcpy((p) + i_, tmp_, rest_);                               \
    }                                                                   \
  } while (0)

STMC_FAST_CLONES void gelu_inplace(float* p, int64_t n) {
  STMC_FAST_MAP(p, n, vgelu(x));
}

STMC_FAST_CLONES void silu_inplace(float* p, int64_t n) {
  STMC_FAST_MAP(p, n, vsilu(x));
}

// Each of `rows` rows of n floats: the softmax's numerator exp(x − max) in place, and
// 1 / (its sum) in inv[row]; the caller scales the product P·V by it (n times fewer multiplies
// than scaling P when the head width is under n).
STMC_FAST_CLONES void softmax_exp_rows(float* s, int64_t rows, int64_t n, float* inv) {
  const int64_t nv = n / kW * kW;
  for (int64_t r = 0; r < rows; ++r) {
    float* p = s + r * n;
    float mx = -INFINITY;
    if (nv > 0) {
      vf m = load(p);
      for (int64_t i = kW; i < nv; i += kW) m = vmax(m, load(p + i));
      mx = hmax(m);
    }
    for (int64_t i = nv; i < n; ++i) mx = p[i] > mx ? p[i] : mx;
    const vf vm = splat(mx);
    vf acc = splat(0.0f);
    for (int64_t i = 0; i < nv; i += kW) {
      const vf e = vexp(load(p + i) - vm);
      store(p + i, e);
      acc += e;
    }
    float sum = hsum(acc);
    if (nv < n) {
      float tmp[kW] = {};
      std::memcpy(tmp, p + nv, static_cast<size_t>(n - nv) * sizeof(float));
      store(tmp, vexp(load(tmp) - vm));
      for (int64_t i = nv; i < n; ++i) {
        p[i] = tmp[i - nv];
        sum += p[i];
      }
    }
    inv[r] = 1.0f / sum;
  }
}

// Row r of the [rows, cols] block at c (leading dimension ld) times inv[r].
STMC_FAST_CLONES void scale_rows(float* c, int64_t ld, int64_t rows, int64_t cols,
                                 const float* inv) {
  const int64_t cv = cols / kW * kW;
  for (int64_t r = 0; r < rows; ++r) {
    float* cr = c + r * ld;
    const vf v = splat(inv[r]);
    for (int64_t i = 0; i < cv; i += kW) store(cr + i, load(cr + i) * v);
    for (int64_t i = cv; i < cols; ++i) cr[i] *= inv[r];
  }
}

// For each of m rows of d floats: x += bias (when given, written back), then y = LN(x)·g + b.
STMC_FAST_CLONES void bias_layer_norm(float* x, const float* bias, int64_t m, int64_t d,
                                      const float* g, const float* b, float* y) {
  const int64_t dv = d / kW * kW;
  for (int64_t r = 0; r < m; ++r) {
    float* xr = x + r * d;
    float* yr = y + r * d;
    vf acc = splat(0.0f);
    for (int64_t i = 0; i < dv; i += kW) {
      vf v = load(xr + i);
      if (bias) {
        v += load(bias + i);
        store(xr + i, v);
      }
      acc += v;
    }
    float sum = hsum(acc);
    for (int64_t i = dv; i < d; ++i) {
      if (bias) xr[i] += bias[i];
      sum += xr[i];
    }
    const float mean = sum / static_cast<float>(d);
    const vf vmean = splat(mean);
    vf acc2 = splat(0.0f);
    for (int64_t i = 0; i < dv; i += kW) {
      const vf c = load(xr + i) - vmean;
      acc2 += c * c;
    }
    float var = hsum(acc2);
    for (int64_t i = dv; i < d; ++i) var += (xr[i] - mean) * (xr[i] - mean);
    var /= static_cast<float>(d);
    const float rstd = 1.0f / std::sqrt(var + kLayerNormEps);
    const vf vr = splat(rstd);
    for (int64_t i = 0; i < dv; i += kW)
      store(yr + i, (load(xr + i) - vmean) * vr * load(g + i) + load(b + i));
    for (int64_t i = dv; i < d; ++i) yr[i] = (xr[i] - mean) * rstd * g[i] + b[i];
  }
}

// x[m, d] += bias[d] per row.
STMC_FAST_CLONES void add_bias_rows(float* x, const float* bias, int64_t m, int64_t d) {
  const int64_t dv = d / kW * kW;
  for (int64_t r = 0; r < m; ++r) {
    float* xr = x + r * d;
    for (int64_t i = 0; i < dv; i += kW) store(xr + i, load(xr + i) + load(bias + i));
    for (int64_t i = dv; i < d; ++i) xr[i] += bias[i];
  }
}

// y[d] = a[d] + b[d].
void add_rows(float* y, const float* a, const float* b, int64_t d) {
  for (int64_t i = 0; i < d; ++i) y[i] = a[i] + b[i];
}

// Fills each of m rows of c (n floats) with bias.
void fill_rows(float* c, const float* bias, int64_t m, int64_t n) {
  for (int64_t r = 0; r < m; ++r) std::memcpy(c + r * n, bias, static_cast<size_t>(n) * 4);
}

template <typename T>
T* grow(std::vector<T>& v, int64_t n) {
  if (static_cast<int64_t>(v.size()) < n) v.resize(static_cast<size_t>(n));
  return v.data();
}

int as_int(int64_t v, const char* what) {
  if (v >= (int64_t{1} << 31))
    throw_invalid(std::string("denoiser input: too large (") + what + ")");
  return static_cast<int>(v);
}

}  // namespace

struct MdmFast::Scratch {
  std::vector<float> h, a, qkv, ctx, f, s, te, tx_in, tx_h, tx_out, x_in, x_emb, y;
  std::vector<int64_t> off, kt, lf;
};

MdmFast::~MdmFast() = default;

MdmFast::MdmFast(const MdmFastDims& dims, const MdmFastSource& w)
    : dims_(dims), gemm_(blas_sgemm()), scratch_(std::make_unique<Scratch>()) {
  if (!gemm_) throw_internal("MdmFast: no BLAS sgemm in the process");
  const MdmFastDims& c = dims_;
  if (static_cast<int64_t>(w.layers.size()) != c.layers || c.heads <= 0 || c.d % c.heads != 0)
    throw_internal("MdmFast: layer count or heads do not match the weights");
  // Two passes: sizes and offsets (64-byte aligned), then the copies.
  std::vector<std::pair<const FloatSpan*, int64_t>> items;  // span, expected size
  std::vector<const float**> slots;
  auto add = [&](const FloatSpan& s, int64_t n, const float** slot) {
    if (s.n != n || (n > 0 && s.data == nullptr))
      throw_internal("MdmFast: a weight has " + std::to_string(s.n) + " values, expected " +
                     std::to_string(n));
    items.emplace_back(&s, n);
    slots.push_back(slot);
  };
  const int64_t d = c.d;
  add(w.registers, c.registers * d, &registers_);
  add(w.tx0_w, c.tx_hidden * c.tx_dim, &tx0_w_);
  add(w.tx0_b, c.tx_hidden, &tx0_b_);
  add(w.tx2_w, d * c.tx_hidden, &tx2_w_);
  add(w.tx2_b, d, &tx2_b_);
  add(w.txn_w, d, &txn_w_);
  add(w.txn_b, d, &txn_b_);
  add(w.skel_w, d * c.nfeats, &skel_w_);
  add(w.skel_b, d, &skel_b_);
  add(w.time0_w, d * d, &time0_w_);
  add(w.time0_b, d, &time0_b_);
  add(w.time2_w, d * d, &time2_w_);
  add(w.time2_b, d, &time2_b_);
  add(w.out_w, c.nfeats * d, &out_w_);
  add(w.out_b, c.nfeats, &out_b_);
  add(w.pe, c.max_len * d, &pe_);
  layers_.resize(static_cast<size_t>(c.layers));
  for (int64_t i = 0; i < c.layers; ++i) {
    const MdmFastLayerSource& s = w.layers[static_cast<size_t>(i)];
    Layer& l = layers_[static_cast<size_t>(i)];
    add(s.norm1_w, d, &l.norm1_w);
    add(s.norm1_b, d, &l.norm1_b);
    add(s.in_w, 3 * d * d, &l.in_w);
    add(s.in_b, 3 * d, &l.in_b);
    add(s.out_w, d * d, &l.out_w);
    add(s.out_b, d, &l.out_b);
    add(s.norm2_w, d, &l.norm2_w);
    add(s.norm2_b, d, &l.norm2_b);
    add(s.lin1_w, c.ff * d, &l.lin1_w);
    add(s.lin1_b, c.ff, &l.lin1_b);
    add(s.lin2_w, d * c.ff, &l.lin2_w);
    add(s.lin2_b, d, &l.lin2_b);
  }
  std::vector<int64_t> offsets;
  int64_t total = 0;
  for (const auto& it : items) {
    offsets.push_back(total);
    total += (it.second + 15) / 16 * 16;
  }
  arena_.assign(static_cast<size_t>(total), 0.0f);
  for (size_t i = 0; i < items.size(); ++i) {
    float* dst = arena_.data() + offsets[i];
    if (items[i].second > 0)
      std::memcpy(dst, items[i].first->data, static_cast<size_t>(items[i].second) * sizeof(float));
    *slots[i] = dst;
  }
}

void MdmFast::forward(const MdmFastInput& in, float* out) {
  const int threads =
      static_cast<int>(std::clamp<int64_t>(in.threads, 1, std::max<int64_t>(in.b, 1)));
  std::unique_lock<std::mutex> lock(mu_, std::try_to_lock);
  // Where another thread is in forward, this call allocates its own buffers.
  if (threads > 1) {
    std::vector<std::unique_ptr<Scratch>> own;
    run_parallel(in, out, threads, lock.owns_lock() ? worker_scratch_ : own);
    return;
  }
  if (lock.owns_lock()) {
    run(in, out, *scratch_);
    return;
  }
  Scratch own;
  run(in, out, own);
}

void MdmFast::run_parallel(const MdmFastInput& in, float* out, int threads,
                           std::vector<std::unique_ptr<Scratch>>& scratch) const {
  const MdmFastDims& c = dims_;
  const int64_t n_b = in.b, n_l = in.l, n_k = in.k, d = c.d;
  // Cost per element, in multiply-adds: the projections and feed-forward per token, and the
  // attention's two n x n x D products.
  std::vector<double> prefix(static_cast<size_t>(n_b) + 1, 0.0);
  for (int64_t e = 0; e < n_b; ++e) {
    int64_t n = 1 + c.registers;
    for (int64_t k = 0; k < n_k; ++k) n += in.tx_mask[e * n_k + k] ? 1 : 0;
    for (int64_t l = 0; l < n_l; ++l) n += in.mask[e * n_l + l] ? 1 : 0;
    const double nd = static_cast<double>(n);
    const double cost = nd * static_cast<double>(4 * d * d + 2 * d * c.ff) + 2.0 * nd * nd * d;
    prefix[static_cast<size_t>(e) + 1] = prefix[static_cast<size_t>(e)] + cost;
  }
  // Contiguous runs of elements cut where the running cost crosses w / threads of the total.
  std::vector<int64_t> cut(static_cast<size_t>(threads) + 1, n_b);
  cut[0] = 0;
  for (int w = 1; w < threads; ++w) {
    const double goal = prefix.back() * w / threads;
    const auto it = std::lower_bound(prefix.begin(), prefix.end(), goal);
    int64_t e = static_cast<int64_t>(it - prefix.begin());
    if (e > 0 && goal - prefix[static_cast<size_t>(e) - 1] < prefix[static_cast<size_t>(e)] - goal)
      --e;
    cut[static_cast<size_t>(w)] = std::clamp(e, cut[static_cast<size_t>(w) - 1], n_b);
  }
  while (static_cast<int>(scratch.size()) < threads) scratch.push_back(std::make_unique<Scratch>());
  const SingleThreadedBlas single;
  core::ForkJoinPool::shared().run(threads, [&](int w) {
    const int64_t e0 = cut[static_cast<size_t>(w)], e1 = cut[static_cast<size_t>(w) + 1];
    if (e1 <= e0) return;
    MdmFastInput part = in;
    part.b = e1 - e0;
    part.x = in.x + e0 * n_l * c.nfeats;
    part.mask = in.mask + e0 * n_l;
    part.t = in.t + e0;
    part.tx = in.tx + e0 * n_k * c.tx_dim;
    part.tx_mask = in.tx_mask + e0 * n_k;
    part.threads = 1;
    run(part, out + e0 * n_l * c.nfeats, *scratch[static_cast<size_t>(w)]);
  });
}

void MdmFast::run(const MdmFastInput& in, float* out, Scratch& s) const {
  const MdmFastDims& c = dims_;
  const int64_t n_b = in.b, n_l = in.l, n_k = in.k, n_r = c.registers, d = c.d, ff = c.ff;
  const int64_t nf = c.nfeats, txd = c.tx_dim, txh = c.tx_hidden, dh = d / c.heads;
  const SgemmFn gemm = gemm_;
  const float one = 1.0f, zero = 0.0f, scale = static_cast<float>(1.0 / std::sqrt(double(dh)));
  std::memset(out, 0, static_cast<size_t>(n_b * n_l * nf) * sizeof(float));
  if (n_b == 0) return;

  // Per element: valid text tokens, valid frames, packed offset.
  int64_t* off = grow(s.off, n_b + 1);
  int64_t* kt = grow(s.kt, n_b);
  int64_t* lf = grow(s.lf, n_b);
  int64_t m = 0, m_t = 0, m_f = 0;
  for (int64_t e = 0; e < n_b; ++e) {
    if (in.t[e] < 0 || in.t[e] >= c.max_len)
      throw_invalid("denoiser input: diffusion step t out of range");
    kt[e] = 0;
    for (int64_t k = 0; k < n_k; ++k) kt[e] += in.tx_mask[e * n_k + k] ? 1 : 0;
    lf[e] = 0;
    for (int64_t l = 0; l < n_l; ++l) lf[e] += in.mask[e * n_l + l] ? 1 : 0;
    off[e] = m;
    m += 1 + kt[e] + n_r + lf[e];
    m_t += kt[e];
    m_f += lf[e];
  }
  off[n_b] = m;
  as_int(std::max(m * 3 * d, m * ff), "tokens");
  const int id = static_cast<int>(d), imm = static_cast<int>(m);
  float* h = grow(s.h, m * d);
  float* a = grow(s.a, m * d);

  // Time tokens: time_embed(pe[t]) = Linear(SiLU(Linear(pe[t]))).
  {
    float* tin = grow(s.te, 3 * n_b * d);
    float* th = tin + n_b * d;
    float* tout = th + n_b * d;
    for (int64_t e = 0; e < n_b; ++e)
      std::memcpy(tin + e * d, pe_ + in.t[e] * d, static_cast<size_t>(d) * sizeof(float));
    const int ib = static_cast<int>(n_b);
    fill_rows(th, time0_b_, n_b, d);
    gemm("T", "N", &id, &ib, &id, &one, time0_w_, &id, tin, &id, &one, th, &id);
    silu_inplace(th, n_b * d);
    fill_rows(tout, time2_b_, n_b, d);
    gemm("T", "N", &id, &ib, &id, &one, time2_w_, &id, th, &id, &one, tout, &id);
    for (int64_t e = 0; e < n_b; ++e) add_rows(h + off[e] * d, tout + e * d, pe_, d);
  }
  // Text tokens (valid ones): LN(Linear(GELU(Linear(tx)))) + pe[1 + k].
  if (m_t > 0) {
    float* xin = grow(s.tx_in, m_t * txd);
    float* hid = grow(s.tx_h, m_t * txh);
    float* emb = grow(s.tx_out, m_t * d);
    int64_t r = 0;
    for (int64_t e = 0; e < n_b; ++e)
      for (int64_t k = 0; k < n_k; ++k)
        if (in.tx_mask[e * n_k + k])
          std::memcpy(xin + (r++) * txd, in.tx + (e * n_k + k) * txd,
                      static_cast<size_t>(txd) * sizeof(float));
    as_int(m_t * std::max(txd, txh), "text tokens");
    const int imt = static_cast<int>(m_t), itd = static_cast<int>(txd), ith = static_cast<int>(txh);
    fill_rows(hid, tx0_b_, m_t, txh);
    gemm("T", "N", &ith, &imt, &itd, &one, tx0_w_, &itd, xin, &itd, &one, hid, &ith);
    gelu_inplace(hid, m_t * txh);
    fill_rows(emb, tx2_b_, m_t, d);
    gemm("T", "N", &id, &imt, &ith, &one, tx2_w_, &ith, hid, &ith, &one, emb, &id);
    float* normed = a;  // [m_t, D] fits in a (m_t < m); a is written again before its use
    bias_layer_norm(emb, nullptr, m_t, d, txn_w_, txn_b_, normed);
    r = 0;
    for (int64_t e = 0; e < n_b; ++e) {
      int64_t j = 0;
      for (int64_t k = 0; k < n_k; ++k)
        if (in.tx_mask[e * n_k + k])
          add_rows(h + (off[e] + 1 + j++) * d, normed + (r++) * d, pe_ + (1 + k) * d, d);
    }
  }
  // Registers + pe[1 + K + r].
  for (int64_t e = 0; e < n_b; ++e)
    for (int64_t q = 0; q < n_r; ++q)
      add_rows(h + (off[e] + 1 + kt[e] + q) * d, registers_ + q * d, pe_ + (1 + n_k + q) * d, d);
  // Frames (valid ones): skel_embedding(x) + pe[1 + K + R + l].
  if (m_f > 0) {
    float* xin = grow(s.x_in, m_f * nf);
    float* emb = grow(s.x_emb, m_f * d);
    int64_t r = 0;
    for (int64_t e = 0; e < n_b; ++e)
      for (int64_t l = 0; l < n_l; ++l)
        if (in.mask[e * n_l + l])
          std::memcpy(xin + (r++) * nf, in.x + (e * n_l + l) * nf,
                      static_cast<size_t>(nf) * sizeof(float));
    as_int(m_f * std::max(nf, d), "frames");
    const int imf_rows = static_cast<int>(m_f), inf = static_cast<int>(nf);
    fill_rows(emb, skel_b_, m_f, d);
    gemm("T", "N", &id, &imf_rows, &inf, &one, skel_w_, &inf, xin, &inf, &one, emb, &id);
    r = 0;
    for (int64_t e = 0; e < n_b; ++e) {
      int64_t j = 0;
      const int64_t base = off[e] + 1 + kt[e] + n_r;
      for (int64_t l = 0; l < n_l; ++l)
        if (in.mask[e * n_l + l])
          add_rows(h + (base + j++) * d, emb + (r++) * d, pe_ + (1 + n_k + n_r + l) * d, d);
    }
  }

  // Encoder layers on the packed rows.
  float* qkv = grow(s.qkv, m * 3 * d);
  float* ctx = grow(s.ctx, m * d);
  float* f = grow(s.f, std::min(m, kFfBlock) * ff);
  int64_t n_max = 0;
  for (int64_t e = 0; e < n_b; ++e) n_max = std::max(n_max, off[e + 1] - off[e]);
  float* sc = grow(s.s, n_max * n_max + n_max);
  float* inv = sc + n_max * n_max;
  const int i3d = static_cast<int>(3 * d), iff = static_cast<int>(ff), idh = static_cast<int>(dh);
  bias_layer_norm(h, nullptr, m, d, layers_[0].norm1_w, layers_[0].norm1_b, a);
  for (size_t li = 0; li < layers_.size(); ++li) {
    const Layer& ly = layers_[li];
    fill_rows(qkv, ly.in_b, m, 3 * d);
    gemm("T", "N", &i3d, &imm, &id, &one, ly.in_w, &id, a, &id, &one, qkv, &i3d);
    for (int64_t e = 0; e < n_b; ++e) {
      const int64_t n = off[e + 1] - off[e];
      const int in_ = static_cast<int>(n);
      for (int64_t hd = 0; hd < c.heads; ++hd) {
        const float* q = qkv + off[e] * 3 * d + hd * dh;
        // Row-major S (n×n) is column-major Sᵀ = K Qᵀ = Kcᵀ · Qc, with Kc = Kᵀ (dh×n, ld 3D).
        gemm("T", "N", &in_, &in_, &idh, &scale, q + d, &i3d, q, &i3d, &zero, sc, &in_);
        softmax_exp_rows(sc, n, n, inv);
        // Oᵀ (dh×n, ld D) = Vc · Eᵀ with Vc = Vᵀ (dh×n, ld 3D), Eᵀ = row-major E read col-major;
        // then O's rows times 1/sum: O = softmax(S)·V.
        float* o = ctx + off[e] * d + hd * dh;
        gemm("N", "N", &idh, &in_, &in_, &one, q + 2 * d, &i3d, sc, &in_, &zero, o, &id);
        scale_rows(o, d, n, dh, inv);
      }
    }
    gemm("T", "N", &id, &imm, &id, &one, ly.out_w, &id, ctx, &id, &one, h, &id);  // h += SA
    bias_layer_norm(h, ly.out_b, m, d, ly.norm2_w, ly.norm2_b, a);
    // h += FF, in blocks of rows whose hidden activations stay in cache.
    for (int64_t r0 = 0; r0 < m; r0 += kFfBlock) {
      const int64_t rows = std::min(kFfBlock, m - r0);
      const int ir = static_cast<int>(rows);
      fill_rows(f, ly.lin1_b, rows, ff);
      gemm("T", "N", &iff, &ir, &id, &one, ly.lin1_w, &id, a + r0 * d, &id, &one, f, &iff);
      gelu_inplace(f, rows * ff);
      gemm("T", "N", &id, &ir, &iff, &one, ly.lin2_w, &iff, f, &iff, &one, h + r0 * d, &id);
    }
    if (li + 1 < layers_.size())
      bias_layer_norm(h, ly.lin2_b, m, d, layers_[li + 1].norm1_w, layers_[li + 1].norm1_b, a);
    else
      add_bias_rows(h, ly.lin2_b, m, d);
  }

  // Output layer on the valid frames, scattered into out.
  if (m_f > 0) {
    float* g = grow(s.x_emb, m_f * d);
    float* y = grow(s.y, m_f * nf);
    int64_t r = 0;
    for (int64_t e = 0; e < n_b; ++e) {
      const int64_t base = off[e] + 1 + kt[e] + n_r;
      std::memcpy(g + r * d, h + base * d, static_cast<size_t>(lf[e] * d) * sizeof(float));
      r += lf[e];
    }
    const int imf = static_cast<int>(m_f), inf = static_cast<int>(nf);
    fill_rows(y, out_b_, m_f, nf);
    gemm("T", "N", &inf, &imf, &id, &one, out_w_, &id, g, &id, &one, y, &inf);
    r = 0;
    for (int64_t e = 0; e < n_b; ++e)
      for (int64_t l = 0; l < n_l; ++l)
        if (in.mask[e * n_l + l])
          std::memcpy(out + (e * n_l + l) * nf, y + (r++) * nf, static_cast<size_t>(nf) * 4);
  }
}

}  // namespace stmc::model
