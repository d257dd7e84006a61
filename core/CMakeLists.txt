# The libraries, one folder and one target per layer; a layer links only those below it
# (docs/design.md has the diagram; tools/check-layers.sh enforces the includes):
#
#   guff::base       math, Result/Error, JSON reader and writer, thread pool, GUFF_ASSERT, CRC-32C, atomic files
#   guff::md5        tokenizer, md5mesh/md5anim parsers, writer                     -> base
#   guff::runtime    rig, jobs, playback, behaviour, world (no Protobuf, no gRPC)   -> md5
#   guff::authoring  configuration schema <-> runtime types, tuning, sample soldier -> runtime, proto_config
#   guff::wire       pose codecs, recording format (no gRPC)                        -> runtime, proto
#
# guff_add_layer(NAME DIR [PUBLIC deps...] [PRIVATE deps...]): sources are DIR/src/**.cpp,
# public headers DIR/include/guff/**.h, private headers DIR/src.
function(guff_add_layer name dir)
  cmake_parse_arguments(A "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/src/*.cpp)
  add_library(guff_${name} STATIC ${sources})
  add_library(guff::${name} ALIAS guff_${name})
  set_target_properties(guff_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(guff_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${dir}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/src)
  # The headers are C++20 (span, designated initialisers): say so to every consumer, installed too.
  target_compile_features(guff_${name} PUBLIC cxx_std_20)
  target_link_libraries(guff_${name} PUBLIC ${A_PUBLIC} PRIVATE ${A_PRIVATE} $<BUILD_INTERFACE:guff_options>)
  install(TARGETS guff_${name} EXPORT guffTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/include/guff DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

guff_add_layer(base base PUBLIC glm::glm Threads::Threads)
target_compile_definitions(guff_base PUBLIC GLM_FORCE_XYZW_ONLY GLM_FORCE_SIZE_T_LENGTH)
if(GUFF_SANITIZE)
  # Libraries built with the sanitizers need them at link time: an installed asan build says so.
  target_link_options(guff_base INTERFACE $<INSTALL_INTERFACE:-fsanitize=address,undefined>)
endif()
guff_add_layer(md5 md5 PUBLIC guff::base)
guff_add_layer(runtime runtime PUBLIC guff::md5)
guff_add_layer(authoring authoring PUBLIC guff::runtime guff::proto_config)
guff_add_layer(wire wire PUBLIC guff::runtime guff::proto)
# The golden vectors (tests/data/wire) are exact float32 results: no fused multiply-add contraction.
target_compile_options(guff_wire PRIVATE -ffp-contract=off)
