# A project outside the Guff tree that uses an installed Guff the way a game or tool does:
#   cmake -S tests/consumer -B <dir> -DCMAKE_PREFIX_PATH=<guff install prefix>
# It sets no C++ standard, include path or GLM definition of its own: the imported targets must
# carry them. ctest's sdk_consumer test (run_consumer.cmake) installs the build tree and runs this.
cmake_minimum_required(VERSION 3.25)
project(guff_consumer LANGUAGES CXX)

find_package(guff 0.1 CONFIG REQUIRED)

add_executable(guff_consumer main.cpp)
target_compile_options(guff_consumer PRIVATE -Wall -Wextra -Werror)
target_link_libraries(guff_consumer PRIVATE guff::runtime guff::authoring guff::client)
