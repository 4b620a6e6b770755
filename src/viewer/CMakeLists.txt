# lvi::viewer — writes a self-contained HTML page (map + trajectories) from the template that
# tools/viewer builds with Node.js (three.js inlined). Without Node.js the library still builds
# and writeViewerHtml() returns a FailedPrecondition that says how to get the template.
set(LVI_VIEWER_SOURCE_DIR ${PROJECT_SOURCE_DIR}/tools/viewer)
set(LVI_VIEWER_TEMPLATE_BUILD ${PROJECT_BINARY_DIR}/tools/viewer/lvi_viewer_template.html)
set(LVI_VIEWER_TEMPLATE_INSTALL
    ${CMAKE_INSTALL_FULL_DATADIR}/lvi_slam/viewer/lvi_viewer_template.html)
configure_file(viewer_paths.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/lvi_viewer_paths.hpp @ONLY)

lvi_add_library(NAME viewer SOURCES viewer_html.cpp PUBLIC_DEPS lvi::core)
target_include_directories(lvi_viewer PRIVATE ${CMAKE_CURRENT_BINARY_DIR})

option(LVI_BUILD_VIEWER_TEMPLATE "Build the viewer's page template with Node.js/npm (tools/viewer)" ON)
find_program(LVI_NODE_EXECUTABLE NAMES node nodejs)
find_program(LVI_NPM_EXECUTABLE NAMES npm)
if(LVI_BUILD_VIEWER_TEMPLATE AND LVI_NODE_EXECUTABLE AND LVI_NPM_EXECUTABLE)
  set(stamp ${PROJECT_BINARY_DIR}/tools/viewer/template.stamp)
  file(GLOB viewer_js_sources CONFIGURE_DEPENDS ${LVI_VIEWER_SOURCE_DIR}/src/*)
  # `npm ci` only when node_modules is missing or older than the lock file (no network after
  # that); a failure warns and leaves the template unbuilt instead of failing the whole build.
  add_custom_command(OUTPUT ${stamp}
    COMMAND ${CMAKE_COMMAND} -DNODE=${LVI_NODE_EXECUTABLE} -DNPM=${LVI_NPM_EXECUTABLE}
            -DSRC=${LVI_VIEWER_SOURCE_DIR} -DOUT=${LVI_VIEWER_TEMPLATE_BUILD} -DSTAMP=${stamp}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/build_template.cmake
    DEPENDS ${LVI_VIEWER_SOURCE_DIR}/build.mjs ${LVI_VIEWER_SOURCE_DIR}/package.json
            ${LVI_VIEWER_SOURCE_DIR}/package-lock.json ${viewer_js_sources}
            ${CMAKE_CURRENT_SOURCE_DIR}/build_template.cmake
    COMMENT "Building the viewer page template (tools/viewer, three.js)"
    VERBATIM)
  add_custom_target(lvi_viewer_template ALL DEPENDS ${stamp})
  add_dependencies(lvi_viewer lvi_viewer_template)
  install(FILES ${LVI_VIEWER_TEMPLATE_BUILD} DESTINATION ${CMAKE_INSTALL_DATADIR}/lvi_slam/viewer OPTIONAL)
  set(LVI_HAVE_VIEWER_TEMPLATE ON CACHE INTERNAL "the viewer template is built")
else()
  message(STATUS "lvi::viewer: Node.js/npm not found (or LVI_BUILD_VIEWER_TEMPLATE=OFF): the viewer "
                 "page template is not built; writeViewerHtml() will say so (docs/viewer.md)")
  set(LVI_HAVE_VIEWER_TEMPLATE OFF CACHE INTERNAL "the viewer template is built")
endif()
