# guffd arrives with the networked-service issue; the server library starts here so the gRPC and
# Boost.Asio toolchain is built and linked from the first commit.
add_library(guff_server STATIC ${CMAKE_CURRENT_SOURCE_DIR}/server_info.cpp)
target_include_directories(guff_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(guff_server PUBLIC guff_core guff_proto Boost::headers PRIVATE guff_options)
