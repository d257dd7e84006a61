# guff_server: the service (world on an Asio io_context, gRPC callback reactors, the publisher,
# logs through spdlog) and guffd's settings (config file and flags). Not installed: guffd is the product, not a library.
file(GLOB GUFF_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM GUFF_SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/guffd_main.cpp)
find_package(spdlog REQUIRED)
# OpenSSL: the viewer's https/wss (Boost.Beast over Asio's OpenSSL streams) and the token digests
# (auth.cpp, libcrypto); gRPC's TLS links it too (libssl-dev).
find_package(OpenSSL REQUIRED)
add_library(guff_server STATIC ${GUFF_SERVER_SOURCES})
target_include_directories(guff_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(guff_server PUBLIC guff::authoring guff::wire guff::grpc Boost::headers
  gRPC::grpc++ gRPC::grpc++_reflection spdlog::spdlog OpenSSL::SSL PRIVATE OpenSSL::Crypto guff_options)
target_compile_definitions(guff_server PRIVATE GUFF_VERSION="${PROJECT_VERSION}")

# guffd: the daemon.
find_package(CLI11 CONFIG REQUIRED)
add_executable(guffd ${CMAKE_CURRENT_SOURCE_DIR}/guffd_main.cpp)
target_link_libraries(guffd PRIVATE guff_server guff_options CLI11::CLI11)
install(TARGETS guffd RUNTIME DESTINATION bin)
# The generated CallbackService also declares the sync-API overload of each method; overriding the
# callback ones hides those on purpose (never called on a callback service), which GCC reports in
# the generated header, out of reach of a #pragma.
set_source_files_properties(${GUFF_SERVER_SOURCES} PROPERTIES COMPILE_OPTIONS -Wno-overloaded-virtual)
# Under ASan + UBSan, GCC 12 takes ~10 minutes (13 GB) to optimise the viewer's Boost.Beast server
# at -O1 or -O2 (instrumented template code; 3 minutes at -O0). It is compiled without optimisation
# in that build only; it stays fully instrumented.
if(GUFF_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/http_server.cpp APPEND PROPERTY COMPILE_OPTIONS -O0)
endif()
