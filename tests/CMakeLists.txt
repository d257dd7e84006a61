# guff_tests: every *_test.cpp under tests/ (but fuzz/) in one GoogleTest binary.
include(GoogleTest)
file(GLOB_RECURSE GUFF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(guff_tests ${GUFF_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/support/synthetic.cpp ${CMAKE_CURRENT_SOURCE_DIR}/support/alloc_counter.cpp)
target_sources(guff_tests PRIVATE ${CMAKE_SOURCE_DIR}/client/progress.cpp  # the CLI's progress line (tests/client)
  ${CMAKE_SOURCE_DIR}/client/load_count.cpp)  # guff load --count-only's frame scan (tests/client)
# Private headers of a layer are reached as "<layer>/src/...", so a test says when it looks inside.
target_include_directories(guff_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/core)
target_link_libraries(guff_tests PRIVATE guff::authoring guff::wire guff::client guff_server GTest::gtest GTest::gtest_main guff_options)
# Real MD5 files live beside the repository (CI lays ../shared next to the clone).
get_filename_component(GUFF_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
target_compile_definitions(guff_tests PRIVATE
  GUFF_SHARED_DIR="${GUFF_SHARED_DIR}"
  GUFF_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GUFF_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(guff_tests guff)
# Under the sanitizers the tests' own code is compiled without optimisation (3x faster to build,
# e.g. net/tls_test.cpp 89 s -> 34 s): what they check, the libraries, keeps the preset's -O2.
if(GUFF_SANITIZE)
  target_compile_options(guff_tests PRIVATE -O0)
endif()
# ctest runs every test in its own process. A position-independent guff_tests has 4.3 million
# relative relocations under ASan, which copy-on-write most of its 117 MB .data at every start:
# 0.9-1.0 s per process against 0.35-0.4 s linked -no-pie (measured), i.e. ~5 CPU-minutes of a
# 558-test ASan run. The libraries stay PIC; only the test executable is fixed-address.
set_target_properties(guff_tests PROPERTIES POSITION_INDEPENDENT_CODE OFF)
target_link_options(guff_tests PRIVATE -no-pie)
gtest_discover_tests(guff_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
# The headers most test files parse: GoogleTest, gRPC and the generated service, the standard
# library. Precompiled once, they take 2-6 s of front-end work off each of ~150 test files (a
# net test 11.6 s -> 5.2 s in Release, measured); the CI run must stay under its hour. Files that
# set macros before their first include keep parsing their own.
target_precompile_headers(guff_tests PRIVATE
  <gtest/gtest.h> <grpcpp/grpcpp.h> <guff/v1/guff.grpc.pb.h>
  <algorithm> <chrono> <cmath> <cstdint> <cstring> <filesystem> <fstream> <map> <memory> <set> <string>
  <thread> <vector>)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/base/assert_abort_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/base/assert_off_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/support/alloc_counter.cpp
  PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
# With the standard headers precompiled, GCC 12 at -O3 reports its known false positives inside
# std::string's inlined copies (GCC bugs 105329, 105651) against the tests' string concatenations.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(guff_tests PRIVATE -Wno-array-bounds -Wno-stringop-overflow)
endif()

# sdk_consumer: an installed Guff works for a project outside the tree (tests/consumer). Installs
# this build tree into build/<preset>/sdk-consumer/prefix, builds tests/consumer against it with
# the same compiler, generator and build type (and, under GUFF_SANITIZE, the same sanitizer flags:
# the libraries need them at link time and the consumer's own code is checked too), runs it.
set(GUFF_CONSUMER_FLAGS "")
if(GUFF_SANITIZE)
  set(GUFF_CONSUMER_FLAGS "-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer")
endif()
set(GUFF_CONSUMER_LAUNCHER "${CMAKE_CXX_COMPILER_LAUNCHER}")
if(NOT GUFF_CONSUMER_LAUNCHER AND DEFINED ENV{CMAKE_CXX_COMPILER_LAUNCHER})
  set(GUFF_CONSUMER_LAUNCHER "$ENV{CMAKE_CXX_COMPILER_LAUNCHER}")
endif()
add_test(NAME sdk_consumer COMMAND ${CMAKE_COMMAND}
  -DGUFF_BUILD_DIR=${CMAKE_BINARY_DIR}
  -DWORK_DIR=${CMAKE_BINARY_DIR}/sdk-consumer
  -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
  -DGENERATOR=${CMAKE_GENERATOR}
  -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
  -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
  -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
  -DCONFIG=$<CONFIG>
  "-DCXX_FLAGS=${GUFF_CONSUMER_FLAGS}"
  "-DLAUNCHER=${GUFF_CONSUMER_LAUNCHER}"
  -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
# Compiling against gRPC's headers takes a while on a shared 2-core machine, more under asan.
set_tests_properties(sdk_consumer PROPERTIES TIMEOUT 900 LABELS sdk)

# check_layers: no layer includes a header of a layer above it (tools/check-layers.sh prints each
# violation as file:line); check_layers_selftest: the checker fails on planted violations.
add_test(NAME check_layers COMMAND bash ${CMAKE_SOURCE_DIR}/tools/check-layers.sh ${CMAKE_SOURCE_DIR})
add_test(NAME check_layers_selftest
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_layers_test.sh ${CMAKE_SOURCE_DIR}/tools/check-layers.sh)
set_tests_properties(check_layers check_layers_selftest PROPERTIES TIMEOUT 300 LABELS layers)

# A shaped link (tools/shaped-links.sh --check): guffd in a network namespace of its own behind a
# veth pair shaped with tc tbf to 2 Mbit/s each way, one guff load client watching 50 soldiers at
# 30 fps: delta keeps >= 28 fps, quantized (4.2 Mbit/s of demand) falls to <= 22. Needs root
# (ip netns, tc); skipped otherwise. Alone (RUN_SERIAL): it measures frame rates.
add_test(NAME ShapedLinks.DeltaFitsTwoMegabits
  COMMAND bash ${CMAKE_SOURCE_DIR}/tools/shaped-links.sh ${CMAKE_BINARY_DIR}/bin --check --seconds 3)
set_tests_properties(ShapedLinks.DeltaFitsTwoMegabits PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE
  LABELS shaped)
# Behind tools/delay-relay.py: 50 +- 10 ms each way and a 300 ms stall every 2 s, on 0.5 Mbit/s.
add_test(NAME ShapedLinks.ABudgetHoldsBehindDelayJitterAndStalls
  COMMAND bash ${CMAKE_SOURCE_DIR}/tools/shaped-links.sh ${CMAKE_BINARY_DIR}/bin --check --seconds 4
          --delay-ms 50 --jitter-ms 10 --stall-every 2 --stall-ms 300)
set_tests_properties(ShapedLinks.ABudgetHoldsBehindDelayJitterAndStalls PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
  RUN_SERIAL TRUE LABELS shaped)

# Header self-containment (cmake/GuffHeaderCheck.cmake): built with the tests, one OBJECT library
# per layer; each public header compiles alone with its own layer's link interface.
include(${CMAKE_SOURCE_DIR}/cmake/GuffHeaderCheck.cmake)
guff_add_header_check(base guff::base ${CMAKE_SOURCE_DIR}/core/base/include)
guff_add_header_check(md5 guff::md5 ${CMAKE_SOURCE_DIR}/core/md5/include)
guff_add_header_check(runtime guff::runtime ${CMAKE_SOURCE_DIR}/core/runtime/include)
guff_add_header_check(authoring guff::authoring ${CMAKE_SOURCE_DIR}/core/authoring/include)
guff_add_header_check(wire guff::wire ${CMAKE_SOURCE_DIR}/core/wire/include)
guff_add_header_check(client guff::client ${CMAKE_SOURCE_DIR}/client/lib/include)

# The JavaScript pose decoder (client/web/src/wire.js) against the golden vectors, with plain node.
find_program(GUFF_NODE node)
if(GUFF_NODE)
  add_test(NAME JsWire.GoldenVectors COMMAND ${GUFF_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/js/wire_golden_test.mjs)
else()
  add_test(NAME JsWire.GoldenVectors
           COMMAND sh -c "echo 'JsWire.GoldenVectors skipped: node not found (tools/install-deps.sh installs nodejs)'; exit 77")
  set_tests_properties(JsWire.GoldenVectors PROPERTIES SKIP_RETURN_CODE 77)
endif()

# The viewer (client/web, docs/viewer.md): its protobuf field table against guff.proto and its
# joint math against matrix products (plain node), and the page in Debian's headless Chromium (puppeteer-core from the build's npm ci)
# against the real guffd. The browser test exits 77, a skip, when Chromium, the npm modules or
# the bundle are missing, saying which. GUFF_VIEWER_FIGURES=DIR rewrites the README's pictures.
if(GUFF_NODE)
  add_test(NAME JsViewer.ProtoSchema COMMAND ${GUFF_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/js/proto_schema_test.mjs)
  add_test(NAME JsViewer.Math COMMAND ${GUFF_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/js/viewer_math_test.mjs)
  add_test(NAME JsViewer.Browser
           COMMAND ${GUFF_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/js/viewer_test.mjs --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                   --node-modules ${GUFF_WEB_NODE_DIR}/node_modules)
  set_tests_properties(JsViewer.Browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS browser)
else()
  foreach(t JsViewer.ProtoSchema JsViewer.Math JsViewer.Browser)
    add_test(NAME ${t} COMMAND sh -c "echo '${t} skipped: node not found (tools/install-deps.sh installs nodejs)'; exit 77")
    set_tests_properties(${t} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()

# GCC 12 reports false -Wmaybe-uninitialized warnings when ASan + UBSan are on: inside libstdc++'s
# <regex> (std::function in its NFA states; the log tests match log lines with std::regex) and inside
# Boost.Beast's HTTP response parser (a boost::optional<size_t> it returns; the web and TLS tests read
# guffd's HTTP replies with Beast, tests/net/web_support.h).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/server/log_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/net/tls_test.cpp
                              ${CMAKE_CURRENT_SOURCE_DIR}/net/web_test.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
