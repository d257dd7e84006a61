# guff: the command-line client (offline subcommands on core; online ones over gRPC later).
file(GLOB GUFF_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# guff_recording: the recording file format (writer, reader, pose decoding), also linked by the tests.
list(REMOVE_ITEM GUFF_CLIENT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/recording.cpp)
add_library(guff_recording STATIC ${CMAKE_CURRENT_SOURCE_DIR}/recording.cpp)
target_include_directories(guff_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(guff_recording PUBLIC guff_core guff_proto guff_net PRIVATE guff_options)
add_executable(guff ${GUFF_CLIENT_SOURCES})
target_link_libraries(guff PRIVATE guff_core guff_proto guff_net guff_recording gRPC::grpc++ guff_options)
