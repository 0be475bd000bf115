// The MDM denoiser's float32 inference forward without per-operator dispatch (issue 25 item 2).
//
// The same network and packed layout as MdmDenoiserImpl::forward (mdm_denoiser.h): the valid
// tokens of all elements in one [M, D] matrix, elements in order, each element's tokens as
// [time, valid text tokens, registers, valid frames] with the sinusoidal PE of their padded
// positions, then the pre-norm encoder layers, attention per element on its own tokens. The
// weights are repacked once into one contiguous float buffer; the activations live in scratch
// buffers that are grown when a larger batch comes and reused across calls, so a steady-state
// forward allocates nothing but the caller's output. The products go to the process's BLAS
// sgemm (the one libtorch calls; see blas_sgemm), the elementwise work (layer norm, bias +
// exact GELU, softmax with the attention scale, SiLU, residual adds) runs in fused vectorised
// loops. No libtorch here: the torch side (mdm_denoiser.cpp) hands over raw float pointers.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

namespace stmc::model {

// The Fortran BLAS sgemm (column-major) that libtorch itself calls, looked up in the process
// (libtorch loads libblas.so.3: OpenBLAS here) rather than linked; null where there is none.
using SgemmFn = void (*)(const char* transa, const char* transb, const int* m, const int* n,
                         const int* k, const float* alpha, const float* a, const int* lda,
                         const float* b, const int* ldb, const float* beta, float* c,
                         const int* ldc);
SgemmFn blas_sgemm();

struct MdmFastDims {
  int64_t d = 0, ff = 0, heads = 0, layers = 0, nfeats = 0, tx_dim = 0, tx_hidden = 0,
          registers = 0, max_len = 0;
};

// One weight as the torch side hands it over: `n` contiguous float32 values (torch layout:
// a Linear's weight is [out, in] row-major).
struct FloatSpan {
  const float* data = nullptr;
  int64_t n = 0;
};

struct MdmFastLayerSource {
  FloatSpan norm1_w, norm1_b, in_w, in_b, out_w, out_b, norm2_w, norm2_b, lin1_w, lin1_b, lin2_w,
      lin2_b;
};

struct MdmFastSource {
  FloatSpan registers;                           // [R, D]
  FloatSpan tx0_w, tx0_b, tx2_w, tx2_b;          // text MLP: tx_dim -> tx_hidden (GELU) -> D
  FloatSpan txn_w, txn_b;                        // its layer norm
  FloatSpan skel_w, skel_b;                      // nfeats -> D
  FloatSpan time0_w, time0_b, time2_w, time2_b;  // D -> D (SiLU) -> D
  FloatSpan out_w, out_b;                        // to_skel_layer: D -> nfeats
  FloatSpan pe;                                  // [max_len, D]
  std::vector<MdmFastLayerSource> layers;
};

// One forward's input, contiguous, as MdmDenoiserImpl::forward takes it.
struct MdmFastInput {
  int64_t b = 0, l = 0, k = 0;
  const float* x = nullptr;       // [B, L, nfeats] normalized motion
  const bool* mask = nullptr;     // [B, L]
  const int64_t* t = nullptr;     // [B] in [0, max_len)
  const float* tx = nullptr;      // [B, K, tx_dim] normalized text tokens
  const bool* tx_mask = nullptr;  // [B, K]
  // Threads to split the elements over (core::ForkJoinPool): each thread runs the whole network
  // on a contiguous run of elements of about equal cost, with single-threaded BLAS; elements are
  // independent (attention is per element), so the output does not depend on the count.
  int threads = 1;
};

class MdmFast {
 public:
  // Copies the weights (throws stmc::Error on a size mismatch or without BLAS).
  MdmFast(const MdmFastDims& dims, const MdmFastSource& w);
  ~MdmFast();

  // out [B, L, nfeats]: the x0 prediction, zero at padded frames. Thread-safe: a second caller
  // while one runs uses its own scratch.
  void forward(const MdmFastInput& in, float* out);

  const MdmFastDims& dims() const { return dims_; }

  struct Scratch;

 private:
  struct Layer {
    const float *norm1_w, *norm1_b, *in_w, *in_b, *out_w, *out_b, *norm2_w, *norm2_b, *lin1_w,
        *lin1_b, *lin2_w, *lin2_b;
  };
  void run(const MdmFastInput& in, float* out, Scratch& s) const;
  void run_parallel(const MdmFastInput& in, float* out, int threads,
                    std::vector<std::unique_ptr<Scratch>>& scratch) const;

  MdmFastDims dims_;
  SgemmFn gemm_ = nullptr;
  std::vector<float> arena_;  // every weight, contiguous, 64-byte aligned offsets
  const float *registers_ = nullptr, *tx0_w_ = nullptr, *tx0_b_ = nullptr, *tx2_w_ = nullptr,
              *tx2_b_ = nullptr, *txn_w_ = nullptr, *txn_b_ = nullptr, *skel_w_ = nullptr,
              *skel_b_ = nullptr, *time0_w_ = nullptr, *time0_b_ = nullptr, *time2_w_ = nullptr,
              *time2_b_ = nullptr, *out_w_ = nullptr, *out_b_ = nullptr, *pe_ = nullptr;
  std::vector<Layer> layers_;
  std::mutex mu_;
  std::unique_ptr<Scratch> scratch_;
  std::vector<std::unique_ptr<Scratch>> worker_scratch_;  // run_parallel's, one per thread
};

}  // namespace stmc::model
