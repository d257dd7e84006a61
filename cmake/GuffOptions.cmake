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

# GUFF_ASSERT's policy (guff/base/assert.h, docs/design.md "Errors"): abort | throw | off. One
# policy for the whole build tree, applied to every Guff target through guff_options, so the
# libraries the test binary links check their contracts the way the tests expect. Empty (the
# default) picks "throw" when the tests are built (they check that broken contracts are caught)
# and "abort" otherwise (the product: a broken contract stops the process where it broke).
set(GUFF_ASSERT_POLICY "" CACHE STRING "GUFF_ASSERT on a broken contract: abort, throw or off (empty: throw with GUFF_BUILD_TESTS, else abort)")
set_property(CACHE GUFF_ASSERT_POLICY PROPERTY STRINGS "" abort throw off)
if(GUFF_ASSERT_POLICY STREQUAL "")
  if(GUFF_BUILD_TESTS)
    set(GUFF_ASSERT_POLICY_EFFECTIVE throw)
  else()
    set(GUFF_ASSERT_POLICY_EFFECTIVE abort)
  endif()
else()
  set(GUFF_ASSERT_POLICY_EFFECTIVE ${GUFF_ASSERT_POLICY})
endif()
if(NOT GUFF_ASSERT_POLICY_EFFECTIVE MATCHES "^(abort|throw|off)$")
  message(FATAL_ERROR "GUFF_ASSERT_POLICY must be abort, throw or off (got \"${GUFF_ASSERT_POLICY}\")")
endif()
message(STATUS "GUFF_ASSERT policy: ${GUFF_ASSERT_POLICY_EFFECTIVE}")
target_compile_definitions(guff_options INTERFACE GUFF_ASSERT_POLICY=${GUFF_ASSERT_POLICY_EFFECTIVE})
