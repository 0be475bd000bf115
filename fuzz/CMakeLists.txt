# libFuzzer harnesses (scripts/fuzz.sh, docs/reliability.md). Configure a separate, torch-free
# build with clang and the sanitizers, e.g.
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14 -DSTMC_WITH_TORCH=OFF -DSTMC_FUZZ=ON \
#     -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=all"
# The library is built with the sanitizers (CMAKE_CXX_FLAGS); the harnesses add libFuzzer.
set(STMC_FUZZ_HARNESSES timeline_text timeline_json bvh motion_json npz safetensors pickle
    http_request)
foreach(h ${STMC_FUZZ_HARNESSES})
  set(_srcs ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${h}.cpp)
  if(h STREQUAL "http_request")
    # The server's request side (torch-free), compiled here against the readers library.
    list(APPEND _srcs ${CMAKE_SOURCE_DIR}/src/server/http_request.cpp
         ${CMAKE_SOURCE_DIR}/src/server/request_validation.cpp)
  endif()
  add_executable(fuzz_${h} ${_srcs})
  target_include_directories(fuzz_${h} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${h} PRIVATE stmc_readers)
  target_compile_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_make_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(fuzz_make_seeds PRIVATE stmc_readers)
