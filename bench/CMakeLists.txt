# Benchmarks (not tests): built with the libtorch part, run by hand (see docs/performance.md).
# Not part of the default build (set-up and CI do not need them): `cmake --build build --target
# benchmarks` builds them all.
add_custom_target(benchmarks)
file(GLOB STMC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${STMC_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} EXCLUDE_FROM_ALL ${src})
  add_dependencies(benchmarks ${name})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE stmc_torch)
endforeach()

# Diagnostics run by hand (docs/results.md): per-step crop predictions.
add_executable(compose_trace EXCLUDE_FROM_ALL compose_trace.cpp)
add_dependencies(benchmarks compose_trace)
target_include_directories(compose_trace PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(compose_trace PRIVATE stmc_torch)

# Diagnostic run by hand (docs/training.md): how much a model's x0 prediction uses the text.
add_executable(text_reliance EXCLUDE_FROM_ALL text_reliance.cpp)
add_dependencies(benchmarks text_reliance)
target_include_directories(text_reliance PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(text_reliance PRIVATE stmc_torch)
