# guff_bench: Google Benchmark, one file per operation. Run from a Release build.
file(GLOB GUFF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(guff_bench ${GUFF_BENCH_SOURCES})
# guff_server: the publisher's benchmark (bench_publish.cpp).
target_link_libraries(guff_bench PRIVATE guff::authoring guff::wire guff_server benchmark::benchmark guff_options)
get_filename_component(GUFF_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
target_compile_definitions(guff_bench PRIVATE GUFF_SHARED_DIR="${GUFF_SHARED_DIR}")
