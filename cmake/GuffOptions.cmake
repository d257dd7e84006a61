# guff_options: the compile options every Guff target links (warnings, sanitizers).
add_library(guff_options INTERFACE)
target_compile_features(guff_options INTERFACE cxx_std_20)
target_compile_options(guff_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  -Wformat=2 -Wimplicit-fallthrough)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # (-Wnull-dereference is left out: at -O3 GCC reports inlined paths inside Boost.Asio's scheduler.)
# GCC 12 reports false -Wrestrict overlaps inside std::string at -O3 (GCC bug 105329).
  target_compile_options(guff_options INTERFACE -Wno-restrict)
endif()
if(GUFF_WERROR)
  target_compile_options(guff_options INTERFACE -Werror)
endif()
if(GUFF_SANITIZE)
  target_compile_options(guff_options INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(guff_options INTERFACE -fsanitize=address,undefined)
endif()
# Generated code (protobuf) links this instead: same sanitizers, no warnings policy.
add_library(guff_options_generated INTERFACE)
if(GUFF_SANITIZE)
  target_compile_options(guff_options_generated INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(guff_options_generated INTERFACE -fsanitize=address,undefined)
endif()
