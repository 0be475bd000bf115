find_package(GTest REQUIRED)   # Debian: libgtest-dev
include(GoogleTest)

# Conformance tests read the reference's golden files from STMC_GOLDEN_DIR
# (default ../shared/golden beside the checkout).
get_filename_component(STMC_DEFAULT_GOLDEN "${CMAKE_SOURCE_DIR}/../shared/golden" ABSOLUTE)

file(GLOB STMC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(stmc_tests ${STMC_TEST_SOURCES} test_support.cpp)
target_include_directories(stmc_tests PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stmc_tests PRIVATE stmc_core GTest::gtest GTest::gtest_main)
target_compile_definitions(stmc_tests PRIVATE
  STMC_DEFAULT_GOLDEN_DIR="${STMC_DEFAULT_GOLDEN}"
  STMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  STMC_BINARY_PATH="$<TARGET_FILE:stmc>")
add_dependencies(stmc_tests stmc)
gtest_discover_tests(stmc_tests DISCOVERY_TIMEOUT 60)

# Tests of the libtorch part: a separate binary so the core tests build without torch.
if(STMC_WITH_TORCH)
  file(GLOB STMC_TORCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/torch/*_test.cpp)
  if(STMC_TORCH_TEST_SOURCES)
    add_executable(stmc_torch_tests ${STMC_TORCH_TEST_SOURCES} test_support.cpp)
    target_include_directories(stmc_torch_tests PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(stmc_torch_tests PRIVATE stmc_torch GTest::gtest GTest::gtest_main)
    target_compile_definitions(stmc_torch_tests PRIVATE
      STMC_DEFAULT_GOLDEN_DIR="${STMC_DEFAULT_GOLDEN}"
      STMC_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      STMC_BINARY_PATH="$<TARGET_FILE:stmc>")
    add_dependencies(stmc_torch_tests stmc)
    gtest_discover_tests(stmc_torch_tests DISCOVERY_TIMEOUT 120)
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
