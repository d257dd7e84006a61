# ctest sdk_consumer: install the build tree into a fresh prefix, configure tests/consumer against
# it (same compiler, generator, build type and sanitizer flags), build it and run it.
#   cmake -DGUFF_BUILD_DIR=... -DWORK_DIR=... -DCONSUMER_SOURCE_DIR=... -DGENERATOR=...
#         -DMAKE_PROGRAM=... -DCXX_COMPILER=... -DBUILD_TYPE=... -DCONFIG=... [-DCXX_FLAGS=...]
#         [-DLAUNCHER=...] -P run_consumer.cmake
# Runs under ctest, after the build: it installs what is built and never builds the main tree.
cmake_minimum_required(VERSION 3.25)

foreach(var GUFF_BUILD_DIR WORK_DIR CONSUMER_SOURCE_DIR GENERATOR CXX_COMPILER)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "run_consumer.cmake: -D${var}=... is required")
  endif()
endforeach()

set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})

function(run step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "sdk_consumer: ${step} failed (${rc}):\n  ${ARGN}\n${out}")
  endif()
  message(STATUS "sdk_consumer: ${step}: ok")
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

set(config_args)
if(CONFIG)
  set(config_args --config ${CONFIG})
endif()
run("install" ${CMAKE_COMMAND} --install ${GUFF_BUILD_DIR} --prefix ${prefix} ${config_args})
foreach(f lib/cmake/guff/guffConfig.cmake lib/cmake/guff/guffConfigVersion.cmake lib/cmake/guff/guffTargets.cmake
          include/guff/world/world.h include/guff/v1/guff.pb.h bin/guff bin/guffd)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "sdk_consumer: the install did not write ${f}")
  endif()
endforeach()

set(configure_args -S ${CONSUMER_SOURCE_DIR} -B ${build} -G ${GENERATOR}
  -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
  -DCMAKE_PREFIX_PATH=${prefix}
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
  "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}")
if(MAKE_PROGRAM)
  list(APPEND configure_args -DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM})
endif()
if(BUILD_TYPE)
  list(APPEND configure_args -DCMAKE_BUILD_TYPE=${BUILD_TYPE})
endif()
if(LAUNCHER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
run("configure" ${CMAKE_COMMAND} ${configure_args})

# The package found must be the one just installed, not another Guff on the system.
file(STRINGS ${build}/CMakeCache.txt found REGEX "^guff_DIR:")
if(NOT found STREQUAL "guff_DIR:PATH=${prefix}/lib/cmake/guff")
  message(FATAL_ERROR "sdk_consumer: find_package(guff) found '${found}', not ${prefix}/lib/cmake/guff")
endif()

run("build" ${CMAKE_COMMAND} --build ${build} ${config_args})
set(exe ${build}/guff_consumer)
if(NOT EXISTS ${exe} AND CONFIG)
  set(exe ${build}/${CONFIG}/guff_consumer)  # multi-config generators
endif()
if(NOT EXISTS ${exe})
  message(FATAL_ERROR "sdk_consumer: no guff_consumer under ${build}")
endif()
run("run" ${exe})
message(STATUS "${last_output}")
