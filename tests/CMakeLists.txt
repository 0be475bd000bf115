find_package(GTest REQUIRED)   # Debian: libgtest-dev
include(GoogleTest)

# Conformance tests read the reference's golden files from STMC_GOLDEN_DIR
# (default ../shared/golden beside the checkout).
get_filename_component(STMC_DEFAULT_GOLDEN "${CMAKE_SOURCE_DIR}/../shared/golden" ABSOLUTE)

# One GoogleTest binary over SOURCES, linked to LIB, each test discovered as its own CTest case.
function(stmc_add_test_binary name lib timeout)
  add_executable(${name} ${ARGN} test_support.cpp)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    STMC_DEFAULT_GOLDEN_DIR="${STMC_DEFAULT_GOLDEN}"
    STMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    STMC_BINARY_PATH="$<TARGET_FILE:stmc>")
  add_dependencies(${name} stmc)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT ${timeout})
endfunction()

file(GLOB STMC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
stmc_add_test_binary(stmc_tests "stmc_render;stmc_core" 60 ${STMC_TEST_SOURCES})
# The render tests read their files back with the real decoders (cairo, giflib, libavformat).
target_link_libraries(stmc_tests PRIVATE PkgConfig::CAIRO GIF::GIF PkgConfig::FFMPEG)

# Tests of the libtorch part: a separate binary so the core tests build without torch.
if(STMC_WITH_TORCH)
  file(GLOB STMC_TORCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/torch/*_test.cpp)
  if(STMC_TORCH_TEST_SOURCES)
    stmc_add_test_binary(stmc_torch_tests "stmc_server;stmc_torch" 120 ${STMC_TORCH_TEST_SOURCES})
    # Debian: libcpp-httplib-dev, the API tests' HTTP client (`stmc serve` has its own server).
    # Debian builds it as a shared library with OpenSSL/zlib/brotli; its pkg-config file
    # carries the matching defines.
    pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
    target_link_libraries(stmc_torch_tests PRIVATE PkgConfig::HTTPLIB)
    if(STMC_PCH)  # its own: the tests' definitions differ from the library's
      target_precompile_headers(stmc_torch_tests PRIVATE <torch/torch.h>)
    endif()
  endif()
  # The example program (examples/generate_minimal.cpp) with the shipped model.
  add_test(NAME example.generate_minimal
           COMMAND generate_minimal ${CMAKE_CURRENT_BINARY_DIR}/example_minimal.bvh
                   ${CMAKE_SOURCE_DIR}/models/stmc-small.safetensors)
  set_tests_properties(example.generate_minimal PROPERTIES TIMEOUT 300)
endif()

# The include directions of docs/architecture.md (the script reads its table).
add_test(NAME check.include_directions
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/check_includes.py ${CMAKE_SOURCE_DIR})

# Scripted checks against real clients (Blender, numpy); each skips with a message when the
# client is not installed.
file(GLOB STMC_SCRIPT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*.sh)
foreach(script ${STMC_SCRIPT_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME script.${name} COMMAND bash ${script} $<TARGET_FILE:stmc> ${CMAKE_CURRENT_BINARY_DIR}/script_${name})
  # COST: ctest starts the costliest tests first. A clean clone has no measured costs yet, and
  # without this the browser test (~130-160 s), declared last, started last and ran alone at
  # the end (CI's ctest: 309 s wall for 490 s of tests on 2 cores).
  set_tests_properties(script.${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 COST 100)
endforeach()
if(TEST script.web_e2e)
  set_tests_properties(script.web_e2e PROPERTIES COST 1000)
endif()

# The sanitizer build (STMC_FUZZ, scripts/fuzz.sh): the readers' unit tests once more in a binary
# of their own, small enough to build and run under ASan + UBSan in CI (scripts/fuzz.sh --ci).
# It links stmc_readers (no data, probe, render) and has no stmc program to run: the CLI parts
# of its tests skip (STMC_SKIP_WITHOUT_STMC_BINARY), and run in stmc_tests above.
# `scripts/fuzz.sh --unit-tests` runs every torch-free test (stmc_tests, with the CLI) instead.
if(STMC_FUZZ)
  set(STMC_READER_TEST_SOURCES)
  foreach(t hardening npz safetensors torch_checkpoint bvh_reader motion_json timeline_json
          timeline_text plan_edge plan_long_text export_cli py_text cleanup)
    list(APPEND STMC_READER_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${t}_test.cpp)
  endforeach()
  add_executable(stmc_reader_tests ${STMC_READER_TEST_SOURCES} test_support.cpp)
  target_include_directories(stmc_reader_tests PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(stmc_reader_tests PRIVATE stmc_readers GTest::gtest GTest::gtest_main)
  target_compile_definitions(stmc_reader_tests PRIVATE
    STMC_DEFAULT_GOLDEN_DIR="${STMC_DEFAULT_GOLDEN}"
    STMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    STMC_BINARY_PATH="")
  gtest_discover_tests(stmc_reader_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "sanitized.")
endif()
