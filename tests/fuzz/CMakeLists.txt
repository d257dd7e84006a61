# libFuzzer targets (preset `fuzz`, clang only): the MD5 parsers, guffd's config file and the
# character configuration (both on the strict JSON reader), the recording reader, the world
# snapshot loader and every pose decoder. Included by the top-level CMakeLists.txt after core/,
# server/ and client/ when GUFF_BUILD_FUZZ is ON. Each has a seed corpus in corpus/<name> (and
# md5.dict or json.dict); .ci/run runs each for a bounded time on a copy of its corpus.
#
#   cmake --preset fuzz && cmake --build --preset fuzz
#   build/fuzz/bin/fuzz_md5mesh -dict=tests/fuzz/md5.dict -max_total_time=60 <copy of corpus/md5mesh>
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GUFF_BUILD_FUZZ needs clang++ (libFuzzer); use the `fuzz` preset")
endif()

set(GUFF_FUZZ_SANITIZERS address,undefined)
# UB must stop the run, not print and carry on, or the fuzzer never reports it.
set(GUFF_FUZZ_COMMON -fno-sanitize-recover=all -fno-omit-frame-pointer)

# The code under test lives in the core layers, so those carry coverage and sanitizer
# instrumentation in this build. Every binary that links them (server, client, ...) then
# needs the sanitizer runtimes, which the INTERFACE link option provides; the runtimes also
# supply the coverage callbacks, so non-fuzzer binaries still link.
foreach(layer guff_base guff_md5 guff_runtime guff_authoring guff_wire)
  target_compile_options(${layer} PRIVATE
    -fsanitize=fuzzer-no-link,${GUFF_FUZZ_SANITIZERS} ${GUFF_FUZZ_COMMON})
  target_link_options(${layer} INTERFACE -fsanitize=${GUFF_FUZZ_SANITIZERS})
endforeach()

# guff_fuzz_target(NAME SOURCES... LINK libs...): one libFuzzer binary.
function(guff_fuzz_target name)
  cmake_parse_arguments(A "" "" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LINK} guff_options)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,${GUFF_FUZZ_SANITIZERS} ${GUFF_FUZZ_COMMON})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,${GUFF_FUZZ_SANITIZERS})
endfunction()

guff_fuzz_target(fuzz_md5mesh LINK guff::md5)
guff_fuzz_target(fuzz_md5anim LINK guff::md5)
# guffd's config parser is server code without gRPC: its one source is compiled in, instrumented.
guff_fuzz_target(fuzz_guffd_config SOURCES ${CMAKE_SOURCE_DIR}/server/guffd_config.cpp LINK guff::base)
target_include_directories(fuzz_guffd_config PRIVATE ${CMAKE_SOURCE_DIR}/server)
guff_fuzz_target(fuzz_character_config LINK guff::authoring)
guff_fuzz_target(fuzz_recording LINK guff::wire)
guff_fuzz_target(fuzz_snapshot LINK guff::authoring)
guff_fuzz_target(fuzz_pose LINK guff::wire)
# `cmake --build --preset fuzz` builds these alone (the preset's target), not guffd and the CLI.
add_custom_target(guff_fuzzers DEPENDS fuzz_md5mesh fuzz_md5anim fuzz_guffd_config fuzz_character_config
  fuzz_recording fuzz_snapshot fuzz_pose)
