#!/usr/bin/env bash
# Installs stmc.cpp's dependencies (Debian packages) and builds it into ./build.
#   scripts/setup.sh            # everything, Blender included (for the BVH import check)
#   STMC_NO_BLENDER=1 scripts/setup.sh   # skip Blender (its test then skips with a message)
set -euo pipefail
cd "$(dirname "$0")/.."

pkgs=(
  cmake g++ make pkg-config
  nlohmann-json3-dev   # JSON (timelines, plans, motion JSON, model metadata)
  libcli11-dev         # command-line parsing
  libgtest-dev         # unit and conformance tests
  zlib1g-dev           # deflate + crc32
  libzip-dev           # zip archives: .npz (numpy) files, PyTorch .pt/.ckpt checkpoints
  liblzma-dev          # .xz decompression: the GloVe word vectors (../shared/text/*.txt.xz)
  libicu-dev           # Unicode (ICU): the CLIP tokenizer's letter/number classes and lowercasing
  libtorch-dev         # the denoiser, sampler and trainer (libtorch 1.13, CPU)
  libgloo-dev          # headers of libtorch's c10d Gloo backend (`--distributed` training and evaluation)
  libassimp-dev        # FBX and glTF animation import for `stmc data build` (Open Asset Import Library)
  libcpp-httplib-dev   # the API tests' HTTP client (`stmc serve` has its own server)
  libopenblas0-pthread # fast BLAS for libtorch (without it libtorch uses reference BLAS, ~100x slower)
  python3-numpy        # the real npz client in the tests (not used at run time)
  libcairo2-dev        # `stmc render`: antialiased 2-D drawing and PNG output
  fonts-dejavu-core    # `stmc render`: the font of the timeline's texts (cairo via fontconfig)
  libgif-dev           # `stmc render`: animated GIF output (giflib)
  libavcodec-dev libavformat-dev libswscale-dev  # `stmc render`: MP4 (H.264 via libx264, else MPEG-4)
  chromium             # the browser of the web app's end-to-end test (headless, driven by playwright-core)
  clang-14 libfuzzer-14-dev  # scripts/fuzz.sh: the libFuzzer harnesses and the ASan/UBSan unit tests
  clang-format-14      # scripts/check_format.sh: the sources against .clang-format
)
if [ "${STMC_NO_BLENDER:-0}" != 1 ]; then
  pkgs+=(blender)      # the real BVH client in the tests (headless `blender -b`)
fi

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

# The Khronos glTF validator (npm package gltf-validator, pinned by tools/gltf/package-lock.json)
# for the GLB export test; without npm that test skips with a message.
# The web app's JavaScript packages (web/package-lock.json): three.js, served by `stmc serve` at
# /vendor/three/, and playwright-core for the browser test.
if command -v npm > /dev/null 2>&1; then
  npm ci --prefix tools/gltf --no-audit --no-fund --loglevel=error || \
    echo "setup: npm ci failed; the glTF validator test will skip"
  npm ci --prefix web --no-audit --no-fund --loglevel=error || \
    echo "setup: npm ci --prefix web failed; the web app has no three.js and its browser test will skip"
else
  echo "setup: npm not found (Debian: apt-get install npm); the glTF validator test will skip"
fi

# Warnings are errors (STMC_WERROR=OFF to build anyway), as in scripts/test.sh.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DSTMC_WERROR="${STMC_WERROR:-ON}"
cmake --build build -j"$(nproc)"
echo "setup: built ./build/stmc"
