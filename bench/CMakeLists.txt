# Benchmarks (not tests): built with the libtorch part, run by hand (see docs/performance.md).
file(GLOB STMC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${STMC_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE stmc_torch)
endforeach()

# Diagnostics run by hand (docs/results.md): per-step crop predictions.
add_executable(compose_trace compose_trace.cpp)
target_include_directories(compose_trace PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(compose_trace PRIVATE stmc_torch)
