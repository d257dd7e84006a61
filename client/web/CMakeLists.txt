# The browser viewer (docs/viewer.md): three.js from npm at the versions of package-lock.json,
# bundled by esbuild into ${CMAKE_BINARY_DIR}/share/guff/web at build time. guffd finds it at
# <dir of guffd>/../share/guff/web, which is the same place in the build tree and in an install.
# npm ci (into the build tree, never the source tree) reaches the npm registry on the first build;
# without node and npm the rest of the build works and the viewer's tests say they are skipped.
option(GUFF_BUILD_VIEWER "Bundle the browser viewer (needs node and npm)" ON)
find_program(GUFF_NODE node)
find_program(GUFF_NPM npm)
set(GUFF_WEB_OUT ${CMAKE_BINARY_DIR}/share/guff/web)
set(GUFF_WEB_NODE_DIR ${CMAKE_BINARY_DIR}/web-node CACHE INTERNAL "the viewer's npm packages (node_modules)")
if(NOT GUFF_BUILD_VIEWER OR NOT GUFF_NODE OR NOT GUFF_NPM)
  message(STATUS "viewer: not bundled (GUFF_BUILD_VIEWER=${GUFF_BUILD_VIEWER}, node: ${GUFF_NODE}, npm: ${GUFF_NPM}); "
                 "tools/install-deps.sh installs nodejs and npm")
  return()
endif()

set(web_src ${CMAKE_CURRENT_SOURCE_DIR})
set(modules_stamp ${GUFF_WEB_NODE_DIR}/node_modules/.package-lock.json)
add_custom_command(
  OUTPUT ${modules_stamp}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GUFF_WEB_NODE_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy ${web_src}/package.json ${web_src}/package-lock.json ${GUFF_WEB_NODE_DIR}
  # Exactly the lock file's packages; no install scripts run (esbuild's binary is its own package).
  COMMAND ${GUFF_NPM} ci --no-audit --no-fund --ignore-scripts --loglevel=error
  WORKING_DIRECTORY ${GUFF_WEB_NODE_DIR}
  DEPENDS ${web_src}/package.json ${web_src}/package-lock.json
  COMMENT "viewer: npm ci (three.js, esbuild, puppeteer-core from package-lock.json)"
  VERBATIM)

file(GLOB web_sources CONFIGURE_DEPENDS ${web_src}/src/*.js)
add_custom_command(
  OUTPUT ${GUFF_WEB_OUT}/viewer.js ${GUFF_WEB_OUT}/index.html
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GUFF_WEB_OUT}
  # NODE_PATH: the sources import 'three' from the build tree's node_modules.
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${GUFF_WEB_NODE_DIR}/node_modules
          ${GUFF_NODE} ${GUFF_WEB_NODE_DIR}/node_modules/esbuild/bin/esbuild ${web_src}/src/main.js
          --bundle --minify --sourcemap --format=esm --target=es2020 --log-level=warning
          --outfile=${GUFF_WEB_OUT}/viewer.js
  COMMAND ${CMAKE_COMMAND} -E copy ${web_src}/index.html ${GUFF_WEB_OUT}/index.html
  DEPENDS ${web_sources} ${web_src}/index.html ${modules_stamp}
  COMMENT "viewer: esbuild bundle -> share/guff/web"
  VERBATIM)
add_custom_target(guff_viewer ALL DEPENDS ${GUFF_WEB_OUT}/viewer.js ${GUFF_WEB_OUT}/index.html)
install(DIRECTORY ${GUFF_WEB_OUT}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/guff/web)
