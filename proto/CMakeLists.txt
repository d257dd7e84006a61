# Generated Protobuf code, split so that each layer links only what it needs:
#   guff_proto_config  guff.config.v1 (the character configuration schema): Protobuf only
#   guff_proto         guff.v1 messages (wire frames, recordings): Protobuf only
#   guff_grpc          guff.v1 service stubs: gRPC (guffd and guff::client only)
set(GUFF_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GUFF_PROTO_OUT})

function(guff_proto_library name)
  cmake_parse_arguments(A "" "" "PROTOS;LINK" ${ARGN})
  add_library(${name} STATIC ${A_PROTOS})
  string(REGEX REPLACE "^guff_" "" short ${name})
  add_library(guff::${short} ALIAS ${name})
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${short} POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(${name} PUBLIC ${A_LINK} PRIVATE $<BUILD_INTERFACE:guff_options_generated>)
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${GUFF_PROTO_OUT}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
endfunction()

set(GUFF_CONFIG_PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/guff/config/v1/character.proto)
set(GUFF_V1_PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/guff/v1/guff.proto)

guff_proto_library(guff_proto_config PROTOS ${GUFF_CONFIG_PROTOS} LINK protobuf::libprotobuf)
protobuf_generate(TARGET guff_proto_config LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GUFF_PROTO_OUT})

guff_proto_library(guff_proto PROTOS ${GUFF_V1_PROTOS} LINK protobuf::libprotobuf)
protobuf_generate(TARGET guff_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GUFF_PROTO_OUT})

guff_proto_library(guff_grpc LINK guff_proto gRPC::grpc++)
protobuf_generate(TARGET guff_grpc LANGUAGE grpc PROTOS ${GUFF_V1_PROTOS}
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GUFF_PROTO_OUT})

install(TARGETS guff_proto_config guff_proto guff_grpc EXPORT guffTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${GUFF_PROTO_OUT}/guff DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.pb.h")
install(FILES ${GUFF_CONFIG_PROTOS} DESTINATION ${CMAKE_INSTALL_DATADIR}/guff/proto/guff/config/v1)
install(FILES ${GUFF_V1_PROTOS} DESTINATION ${CMAKE_INSTALL_DATADIR}/guff/proto/guff/v1)
