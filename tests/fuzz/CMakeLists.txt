# libFuzzer targets for the MD5 parsers (preset `fuzz`, clang only). Included by the top-level
# CMakeLists.txt after core/ when GUFF_BUILD_FUZZ is ON.
#
#   cmake --preset fuzz && cmake --build --preset fuzz
#   build/fuzz/bin/fuzz_md5mesh -dict=tests/fuzz/md5.dict -max_total_time=60 <copy of corpus/mesh>
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GUFF_BUILD_FUZZ needs clang++ (libFuzzer); use the `fuzz` preset")
endif()

set(GUFF_FUZZ_SANITIZERS address,undefined)
# UB must stop the run, not print and carry on, or the fuzzer never reports it.
set(GUFF_FUZZ_COMMON -fno-sanitize-recover=all -fno-omit-frame-pointer)

# The code under test lives in guff::md5 (and guff::base below it), so those carry coverage and
# sanitizer instrumentation in this build. Every binary that links them (server, client, ...) then
# needs the sanitizer runtimes, which the INTERFACE link option provides; the runtimes also
# supply the coverage callbacks, so non-fuzzer binaries still link.
foreach(layer guff_base guff_md5)
  target_compile_options(${layer} PRIVATE
    -fsanitize=fuzzer-no-link,${GUFF_FUZZ_SANITIZERS} ${GUFF_FUZZ_COMMON})
  target_link_options(${layer} INTERFACE -fsanitize=${GUFF_FUZZ_SANITIZERS})
endforeach()

foreach(target fuzz_md5mesh fuzz_md5anim)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp)
  target_link_libraries(${target} PRIVATE guff::md5 guff_options)
  target_compile_options(${target} PRIVATE
    -fsanitize=fuzzer,${GUFF_FUZZ_SANITIZERS} ${GUFF_FUZZ_COMMON})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,${GUFF_FUZZ_SANITIZERS})
endforeach()
