# guff: the command-line client (offline subcommands on core; online ones over gRPC later).
file(GLOB GUFF_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(guff ${GUFF_CLIENT_SOURCES})
target_link_libraries(guff PRIVATE guff_core guff_proto guff_net gRPC::grpc++ guff_options)
