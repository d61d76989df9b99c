# Tests: unit, regression and bad-input tests, run by ctest.
# Test programs link the static library so that they can also reach the
# internal helpers they check; they include src/ for sba_internal.h.
function(sba_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE sba_static m)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src
                                             ${PROJECT_SOURCE_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300)
endfunction()

# Where the shared real data sets live (../shared/data beside the checkout).
set(SBA_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the shared real data sets")

# ---- library tests ----

# ---- demo tests ----
