# lvi::viewer: the page writer's unit tests, and the browser test of a generated page
# (tools/viewer/test/browser_test.mjs: headless Chromium via playwright-core; skipped with a
# message, CTest SKIP_RETURN_CODE 77, when Chromium or playwright-core is absent).
if(NOT TARGET lvi::viewer)
  return()
endif()
lvi_add_test(NAME test_viewer SOURCES test_viewer_html.cpp DEPS lvi::viewer LABELS viewer)
target_compile_definitions(test_viewer PRIVATE
  LVI_HAVE_VIEWER_TEMPLATE=$<BOOL:${LVI_HAVE_VIEWER_TEMPLATE}>)

# A synthetic scene's page, then the browser test on it.
add_executable(viewer_sample_page viewer_sample_page.cpp)
target_link_libraries(viewer_sample_page PRIVATE lvi::viewer)
lvi_set_warnings(viewer_sample_page PRIVATE)
if(NOT LVI_HAVE_VIEWER_TEMPLATE)
  message(STATUS "viewer browser test not registered: the viewer template is not built (Node.js/npm not found)")
  return()
endif()
set(viewer_artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
file(MAKE_DIRECTORY ${viewer_artifacts})
add_test(NAME viewer_sample_page
  COMMAND viewer_sample_page ${viewer_artifacts}/sample_viewer.html)
set_tests_properties(viewer_sample_page PROPERTIES FIXTURES_SETUP viewer_page LABELS viewer)
add_test(NAME viewer_browser
  COMMAND ${LVI_NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/viewer/test/browser_test.mjs
          ${viewer_artifacts}/sample_viewer.html ${viewer_artifacts}/sample_viewer.png
          ${viewer_artifacts}/sample_viewer_browser.json
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tools/viewer)
set_tests_properties(viewer_browser PROPERTIES FIXTURES_REQUIRED viewer_page LABELS viewer
  SKIP_RETURN_CODE 77 TIMEOUT 300)
