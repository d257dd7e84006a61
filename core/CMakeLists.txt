# guff_core: MD5 parsing, runtime rig data, jobs, tuning, playback, behaviour, world.
# Sources are collected per module folder (core/src/<module>/*.cpp).
file(GLOB_RECURSE GUFF_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(guff_core STATIC ${GUFF_CORE_SOURCES})
target_include_directories(guff_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(guff_core PUBLIC glm::glm Threads::Threads PRIVATE guff_options)
target_compile_definitions(guff_core PUBLIC GLM_FORCE_XYZW_ONLY GLM_FORCE_SIZE_T_LENGTH)
# The character configuration schema (guff.config.v1) is Protobuf; core reads and writes it.
target_link_libraries(guff_core PUBLIC guff_proto)
