# guff::client: the client library (SDK) a game or tool links: connection, and on top of it
# subscription, decoding and interpolation. Installed and exported with the layers.
file(GLOB_RECURSE GUFF_CLIENT_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/src/*.cpp)
add_library(guff_client STATIC ${GUFF_CLIENT_LIB_SOURCES})
add_library(guff::client ALIAS guff_client)
set_target_properties(guff_client PROPERTIES EXPORT_NAME client POSITION_INDEPENDENT_CODE ON)
target_include_directories(guff_client
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/lib/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/lib/src)
target_compile_features(guff_client PUBLIC cxx_std_20)
target_link_libraries(guff_client PUBLIC guff::wire guff::grpc PRIVATE $<BUILD_INTERFACE:guff_options>)
install(TARGETS guff_client EXPORT guffTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/lib/include/guff DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# guff: the command-line tool (offline subcommands on the layers, online ones on guff::client).
find_package(CLI11 CONFIG REQUIRED)
file(GLOB GUFF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(guff ${GUFF_CLI_SOURCES})
target_link_libraries(guff PRIVATE guff::authoring guff::client guff_options CLI11::CLI11)
install(TARGETS guff RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
