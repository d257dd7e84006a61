# guff_tests: every *_test.cpp under tests/ (but fuzz/) in one GoogleTest binary.
include(GoogleTest)
file(GLOB_RECURSE GUFF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(guff_tests ${GUFF_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/support/synthetic.cpp ${CMAKE_CURRENT_SOURCE_DIR}/support/alloc_counter.cpp)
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
gtest_discover_tests(guff_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
# The JavaScript pose decoder (client/web/src/wire.js) against the golden vectors, with plain node.
find_program(GUFF_NODE node)
if(GUFF_NODE)
  add_test(NAME JsWire.GoldenVectors COMMAND ${GUFF_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/js/wire_golden_test.mjs)
else()
  add_test(NAME JsWire.GoldenVectors
           COMMAND sh -c "echo 'JsWire.GoldenVectors skipped: node not found (tools/install-deps.sh installs nodejs)'; exit 77")
  set_tests_properties(JsWire.GoldenVectors PROPERTIES SKIP_RETURN_CODE 77)
endif()
