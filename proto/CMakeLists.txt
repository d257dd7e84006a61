# guff_proto: generated Protobuf + gRPC code for proto/guff/**.proto.
file(GLOB_RECURSE GUFF_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/guff/*.proto)
add_library(guff_proto STATIC ${GUFF_PROTOS})
target_link_libraries(guff_proto PUBLIC protobuf::libprotobuf gRPC::grpc++ PRIVATE guff_options_generated)
set(GUFF_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GUFF_PROTO_OUT})
target_include_directories(guff_proto PUBLIC ${GUFF_PROTO_OUT})
protobuf_generate(TARGET guff_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GUFF_PROTO_OUT})
protobuf_generate(TARGET guff_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GUFF_PROTO_OUT})
