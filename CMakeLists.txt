cmake_minimum_required(VERSION 3.20)
project(stmc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Default: optimized without debug info (-g made the libtorch files ~40% slower to compile and
# is most of the CI build's time); -O2 as before, so the numerics are the same.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
  set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "" FORCE)
endif()

option(STMC_BUILD_TESTS "Build the unit and conformance tests" ON)
option(STMC_WERROR "Treat warnings as errors" OFF)

add_compile_options(-Wall -Wextra)
if(STMC_WERROR)
  add_compile_options(-Werror)
endif()

find_package(nlohmann_json 3.10 REQUIRED)   # Debian: nlohmann-json3-dev
find_package(CLI11 REQUIRED)                # Debian: libcli11-dev
find_package(ZLIB REQUIRED)                 # Debian: zlib1g-dev (deflate, crc32)
# Debian: libzip-dev (npz files, PyTorch .pt/.ckpt zips). Its CMake config references the
# zipcmp/zipmerge tools (package zip-tools), so use pkg-config instead.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(Threads REQUIRED)
find_package(LibLZMA REQUIRED)             # Debian: liblzma-dev (the .xz GloVe word vectors)
# `stmc render` (src/render): antialiased drawing and PNG, animated GIF, MP4 video.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)             # Debian: libcairo2-dev
find_package(GIF 5 REQUIRED)                                         # Debian: libgif-dev
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
                                          # Debian: libavcodec-dev libavformat-dev libswscale-dev

# One static library per layer (docs/architecture.md), each from its module folders; sources are
# collected per folder so adding a file needs no CMake edit.
#   stmc_core    the torch-free modules
#   stmc_render  src/render: pictures and video; cairo, giflib and FFmpeg are its alone
#   stmc_torch   the libtorch modules: model, sampler, engine, training, the evaluator network
#   stmc_server  src/server: torch-free; it reaches the engine through include/stmc/engine.h only
# stmc_module_sources(VAR dir...): the .cpp files of src/<dir>/ for each dir, into VAR.
function(stmc_module_sources var)
  set(_all)
  foreach(dir ${ARGN})
    file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${dir}/*.cpp)
    list(APPEND _all ${_srcs})
  endforeach()
  set(${var} ${_all} PARENT_SCOPE)
endfunction()
stmc_module_sources(STMC_CORE_SOURCES core timeline generation motion io data text probe eval)
add_library(stmc_core STATIC ${STMC_CORE_SOURCES})
target_include_directories(stmc_core PUBLIC include PRIVATE src)
target_link_libraries(stmc_core PUBLIC nlohmann_json::nlohmann_json ZLIB::ZLIB PkgConfig::LIBZIP Threads::Threads LibLZMA::LibLZMA)
# src/text/clip_tokenizer.cpp: Unicode categories, lowercasing and case folding (CLIP's BPE).
pkg_check_modules(ICU REQUIRED IMPORTED_TARGET icu-uc)              # Debian: libicu-dev
target_link_libraries(stmc_core PRIVATE PkgConfig::ICU)
# src/data/scene_source.cpp: FBX and glTF animations of the mocap-extra sets (issue 26).
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)           # Debian: libassimp-dev
target_link_libraries(stmc_core PRIVATE PkgConfig::ASSIMP)

stmc_module_sources(STMC_RENDER_SOURCES render)
add_library(stmc_render STATIC ${STMC_RENDER_SOURCES})
target_include_directories(stmc_render PUBLIC include PRIVATE src)
target_link_libraries(stmc_render PUBLIC stmc_core PRIVATE PkgConfig::CAIRO GIF::GIF PkgConfig::FFMPEG)

# The libtorch part: its own library so that the core builds and tests fast without it. Only its
# folders may include <torch/torch.h> (scripts/check_includes.py).
option(STMC_WITH_TORCH "Build the libtorch model, sampler and engine" ON)
if(STMC_WITH_TORCH)
  find_package(Torch REQUIRED)              # Debian: libtorch-dev (1.13, CPU)
  stmc_module_sources(STMC_TORCH_SOURCES model sampler engine train evaluator dist)
  add_library(stmc_torch STATIC ${STMC_TORCH_SOURCES})
  target_include_directories(stmc_torch PUBLIC include PRIVATE src)
  target_link_libraries(stmc_torch PUBLIC stmc_core ${TORCH_LIBRARIES})
  # src/dist: libtorch's c10d (TCPStore, ProcessGroupGloo). Torch's CMake config defines
  # USE_C10D_GLOO; its Gloo header needs the Gloo headers and library it was built with.
  find_library(GLOO_LIBRARY gloo REQUIRED)       # Debian: libgloo-dev
  target_link_libraries(stmc_torch PUBLIC ${GLOO_LIBRARY})
  target_compile_definitions(stmc_torch PUBLIC STMC_WITH_TORCH=1)
  # libtorch's headers are most of a torch file's compile time (18 of 30 s for a test file on a
  # 2-core VM): parsed once per target into a precompiled header.
  option(STMC_PCH "Precompile <torch/torch.h> for the libtorch targets" ON)
  if(STMC_PCH)
    target_precompile_headers(stmc_torch PRIVATE <torch/torch.h>)
  endif()
endif()

# The HTTP API and its socket server are torch-free and compile without libtorch's headers. Its
# worker calls Engine::sample, so a program that links it links the engine after it (the link
# only: none of libtorch's include paths or flags reach the server).
stmc_module_sources(STMC_SERVER_SOURCES server)
add_library(stmc_server STATIC ${STMC_SERVER_SOURCES})
target_include_directories(stmc_server PUBLIC include PRIVATE src)
target_link_libraries(stmc_server PUBLIC stmc_core)
if(STMC_WITH_TORCH)
  target_link_libraries(stmc_server INTERFACE $<LINK_ONLY:stmc_torch>)
endif()

file(GLOB STMC_APP_SOURCES CONFIGURE_DEPENDS apps/stmc/*.cpp)
add_executable(stmc ${STMC_APP_SOURCES})
target_include_directories(stmc PRIVATE src)
target_link_libraries(stmc PRIVATE stmc_server stmc_render stmc_core CLI11::CLI11)
if(STMC_WITH_TORCH)
  target_link_libraries(stmc PRIVATE stmc_torch)
endif()

# The public API for a program that embeds stmc.cpp: include/ alone on its include path, and the
# libraries to link, without their usage requirements (no src/, no libtorch headers or flags).
# examples/generate_minimal (run by the tests) is the proof that the public headers are enough.
if(STMC_WITH_TORCH)
  add_library(stmc_public INTERFACE)
  target_include_directories(stmc_public INTERFACE include)
  target_link_libraries(stmc_public INTERFACE $<LINK_ONLY:stmc_torch>)
  add_executable(generate_minimal examples/generate_minimal.cpp)
  target_link_libraries(generate_minimal PRIVATE stmc_public)
endif()

option(STMC_BUILD_BENCH "Build the benchmarks (bench/, need libtorch)" ON)
if(STMC_BUILD_BENCH AND STMC_WITH_TORCH)
  add_subdirectory(bench)
endif()

if(STMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# libFuzzer harnesses of the readers (needs clang; scripts/fuzz.sh configures the build).
option(STMC_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang)" OFF)
if(STMC_FUZZ)
  # Coverage instrumentation for libFuzzer in the library itself (the harnesses link the
  # fuzzer runtime; other programs of this build get the sanitizers' weak coverage hooks).
  target_compile_options(stmc_core PRIVATE -fsanitize=fuzzer-no-link)
  # What the harnesses and the readers' sanitized unit tests (scripts/fuzz.sh --ci) link: the
  # core modules without data, probe and render, so the CI sanitizer pass compiles neither
  # those nor the stmc program under ASan.
  stmc_module_sources(STMC_READER_SOURCES core timeline generation motion io text eval)
  # The dataset folder's reader (src/data/clip_index.cpp), which eval's benchmarks use; not the
  # rest of src/data.
  list(APPEND STMC_READER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/data/clip_index.cpp)
  add_library(stmc_readers STATIC ${STMC_READER_SOURCES})
  target_include_directories(stmc_readers PUBLIC include PRIVATE src)
  target_link_libraries(stmc_readers PUBLIC nlohmann_json::nlohmann_json ZLIB::ZLIB
                        PkgConfig::LIBZIP Threads::Threads LibLZMA::LibLZMA PRIVATE PkgConfig::ICU)
  target_compile_options(stmc_readers PRIVATE -fsanitize=fuzzer-no-link)
  add_subdirectory(fuzz)
endif()
