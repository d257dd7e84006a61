# Examples of the guff::client SDK, built with the project (GUFF_BUILD_EXAMPLES) and run by the test
# suite against a real guffd (tests/client/example_test.cpp). Each is one file a reader can copy.
add_executable(joint_at_render_time joint_at_render_time.cpp)
target_link_libraries(joint_at_render_time PRIVATE guff::client guff_options)
