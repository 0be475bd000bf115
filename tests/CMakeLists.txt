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
stmc_add_test_binary(stmc_tests stmc_core 60 ${STMC_TEST_SOURCES})
# The render tests read their files back with the real decoders (cairo, giflib, libavformat).
target_link_libraries(stmc_tests PRIVATE PkgConfig::CAIRO GIF::GIF PkgConfig::FFMPEG)

# Tests of the libtorch part: a separate binary so the core tests build without torch.
if(STMC_WITH_TORCH)
  file(GLOB STMC_TORCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/torch/*_test.cpp)
  if(STMC_TORCH_TEST_SOURCES)
    stmc_add_test_binary(stmc_torch_tests stmc_torch 120 ${STMC_TORCH_TEST_SOURCES})
  endif()
endif()

# Scripted checks against real clients (Blender, numpy); each skips with a message when the
# client is not installed.
file(GLOB STMC_SCRIPT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*.sh)
foreach(script ${STMC_SCRIPT_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME script.${name} COMMAND bash ${script} $<TARGET_FILE:stmc> ${CMAKE_CURRENT_BINARY_DIR}/script_${name})
  set_tests_properties(script.${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()
