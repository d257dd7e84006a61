# guff_net: the pose wire formats (encoders and decoders), shared by guffd, the guff client and tests.
add_library(guff_net STATIC ${CMAKE_CURRENT_SOURCE_DIR}/wire.cpp)
target_include_directories(guff_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(guff_net PUBLIC guff_core guff_proto PRIVATE guff_options)

# guff_server: the service (world on an Asio io_context, gRPC callback reactors) and guffd's
# settings (config file and flags).
add_library(guff_server STATIC ${CMAKE_CURRENT_SOURCE_DIR}/guff_server.cpp ${CMAKE_CURRENT_SOURCE_DIR}/guffd_config.cpp)
target_include_directories(guff_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(guff_server PUBLIC guff_core guff_proto guff_net Boost::headers
  gRPC::grpc++ gRPC::grpc++_reflection PRIVATE guff_options)

# guffd: the daemon.
add_executable(guffd ${CMAKE_CURRENT_SOURCE_DIR}/guffd_main.cpp ${CMAKE_SOURCE_DIR}/client/args.cpp)
target_include_directories(guffd PRIVATE ${CMAKE_SOURCE_DIR}/client)
target_link_libraries(guffd PRIVATE guff_server guff_options)
# The generated CallbackService also declares the sync-API overload of each method; overriding the
# callback ones hides those on purpose (never called on a callback service), which GCC reports in
# the generated header, out of reach of a #pragma.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/guff_server.cpp PROPERTIES COMPILE_OPTIONS -Wno-overloaded-virtual)
