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
# The public header compiles as C++ and declares every function with the
# sba 1.6 types (the test takes the address of each through a typed pointer).
include(CheckLanguage)
check_language(CXX)
if(CMAKE_CXX_COMPILER)
  enable_language(CXX)
  add_executable(test_header_cxx test_header_cxx.cpp)
  target_link_libraries(test_header_cxx PRIVATE sba_models sba m)
  add_test(NAME test_header_cxx COMMAND test_header_cxx)
endif()
# libsba.so exports the public sba_* functions and nothing else.
add_test(NAME test_exports
  COMMAND ${CMAKE_COMMAND} -DLIB=$<TARGET_FILE:sba>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_exports.cmake)
# and libsba_models.so those of sba_models.h (the text-file helpers hidden)
add_test(NAME test_exports_models
  COMMAND ${CMAKE_COMMAND} -DMODELS=1 -DLIB=$<TARGET_FILE:sba_models>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_exports.cmake)
# The installed package as outside programs meet it (tests/install/run.sh:
# a fresh build, cmake --install into a temporary prefix, then a C program
# with find_package(sba CONFIG) and a C++ one with pkg-config, shared and
# static); skipped (77) without pkg-config.
add_test(NAME install_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh
          ${CMAKE_CURRENT_BINARY_DIR}/install-test)
set_tests_properties(install_package PROPERTIES LABELS install
  SKIP_RETURN_CODE 77 TIMEOUT 600)
# Every relative link of README.md, docs/*.md, data/ and tests/ names an
# existing file and heading (the install test checks the installed copies).
add_test(NAME doc_links
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_links.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(doc_links PROPERTIES LABELS docs)
# docs/api.md's section "Declarations" is the headers' structs verbatim
# (refresh: sh tests/api_declarations.sh).
add_test(NAME api_declarations
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/api_declarations.sh --check
          ${PROJECT_SOURCE_DIR})
set_tests_properties(api_declarations PROPERTIES LABELS docs)
sba_add_test(test_linsolve test_linsolve.c)
sba_add_test(test_crsm test_crsm.c)
# Messages: the sba_options.message callback, the default stderr text, the
# stop reasons' texts, one wording per shared check.  The TODO part (the LM
# loop's verbose lines through the callback) runs with --todo-verbose once
# lm.c writes them with sbai_say.
sba_add_test(test_messages test_messages.c)
# The envelope Cholesky and the reduced camera system (schur.c) against
# LAPACK and the dense augmented normal equations.
sba_add_test(test_envchol test_envchol.c)
if(SBA_CHOLMOD_LIBRARIES) # the CHOLMOD solver is tested too
  target_compile_definitions(test_envchol PRIVATE SBA_HAVE_CHOLMOD)
endif()
# The compatible drivers' info[7..9] counted as sba 1.6 counts them.
sba_add_test(test_counts test_counts.c synth_scene.c)
# sba_report: snprintf's contract and the result's figures in the text.
sba_add_test(test_report test_report.c)
# The automatic thread count's decisions (tuner.c) on made-up timings.
sba_add_test(test_tuner test_tuner.c)
# The reverse Cuthill-McKee ordering of the free cameras (ordering.c): the
# envelope of S under it on banded, grid and disconnected camera graphs
# numbered at random; with the allocator wrapped (not under the
# sanitizers), each of its allocations failed in turn.
sba_add_test(test_ordering test_ordering.c)
if(NOT SBA_SANITIZE)
  target_compile_definitions(test_ordering PRIVATE TEST_ORDERING_WRAP)
  target_link_options(test_ordering PRIVATE
    "-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free")
endif()
# The example program of README.md, so that the README's code compiles and runs.
sba_add_test(example_readme example_readme.c)
# The models' example of README.md, against eucsbademo --bal; and README.md
# shows that file as it is.
add_test(NAME example_models_in_readme
  COMMAND sh -c [=[
sed -n '/^## Adjusting a BAL problem/,/^## Documentation/p' "$1/README.md" |
  sed -n '/^```c$/,/^```$/p' | sed '1d;$d' | diff - "$1/tests/example_models.c"
]=] sh ${PROJECT_SOURCE_DIR})
set_tests_properties(example_models_in_readme PROPERTIES LABELS docs)
add_executable(example_models example_models.c)
target_link_libraries(example_models PRIVATE sba_models)
if(TARGET eucsbademo)
  add_test(NAME example_models
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/example_models.sh
            $<TARGET_FILE:example_models> $<TARGET_FILE:eucsbademo>
            $<TARGET_FILE:gen_city> ${CMAKE_CURRENT_BINARY_DIR}/example_models.d)
  set_tests_properties(example_models PROPERTIES TIMEOUT 120)
endif()

# Library tests on synthetic scenes (shared helpers in synth_scene.c, an own
# camera model with analytic Jacobians checked by finite differences).
sba_add_test(test_drivers_converge test_drivers_converge.c synth_scene.c)
sba_add_test(test_ext test_ext.c synth_scene.c)
# The default stagnation stop: degenerate, slow but steady, well posed.
sba_add_test(test_stagnation test_stagnation.c synth_scene.c)
sba_add_test(test_backtrack test_backtrack.c synth_scene.c)
sba_add_test(test_solvers test_solvers.c synth_scene.c)
sba_add_test(test_shared test_shared.c shared_scene.c synth_scene.c)
# Results independent of the camera numbering, and CHOLMOD out of memory
# an error, never a rejected step.
sba_add_test(test_solver_order test_solver_order.c synth_scene.c)
if(SBA_CHOLMOD_LIBRARIES)
  target_compile_definitions(test_solver_order PRIVATE SBA_HAVE_CHOLMOD)
  target_include_directories(test_solver_order PRIVATE ${CHOLMOD_INCLUDE_DIR})
endif()
# sba_rcs_pattern: S's pattern against a brute-force scan of the camera
# pairs, L's against a dense symbolic Cholesky, the solver against
# sba_ext_levmar's, bad input.
sba_add_test(test_rcs_pattern test_rcs_pattern.c synth_scene.c)
if(SBA_CHOLMOD_LIBRARIES)
  target_compile_definitions(test_rcs_pattern PRIVATE SBA_HAVE_CHOLMOD)
endif()
sba_add_test(test_lm_step_dense test_lm_step_dense.c synth_scene.c)
sba_add_test(test_covariance test_covariance.c synth_scene.c)
sba_add_test(test_covariance_shared test_covariance_shared.c shared_scene.c
             synth_scene.c)
sba_add_test(test_covariance_mc test_covariance_mc.c synth_scene.c)
sba_add_test(test_bad_input test_bad_input.c synth_scene.c)
sba_add_test(test_fdjac_chkjac test_fdjac_chkjac.c synth_scene.c)
find_package(Threads REQUIRED)
sba_add_test(test_threads test_threads.c synth_scene.c)
# One thread: no OpenMP parallel region at all (GOMP_parallel wrapped and
# counted; GCC's OpenMP only).
if(SBA_OPENMP AND OpenMP_C_FOUND AND CMAKE_C_COMPILER_ID STREQUAL "GNU")
  sba_add_test(test_one_thread test_one_thread.c synth_scene.c)
  target_link_libraries(test_one_thread PRIVATE OpenMP::OpenMP_C)
  target_link_options(test_one_thread PRIVATE
    "-Wl,--wrap=GOMP_parallel,--wrap=GOMP_parallel_loop_nonmonotonic_dynamic")
endif()
target_link_libraries(test_threads PRIVATE Threads::Threads)
# Allocation failures injected by wrapping malloc & co. in the static link
# (the references of libsba.a and the test; with the sanitizers the
# wrapped calls reach their allocator, so leaks and bad frees are caught
# twice).
sba_add_test(test_alloc_fail test_alloc_fail.c alloc_wrap.c synth_scene.c)
target_link_options(test_alloc_fail PRIVATE
  "-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free")

# ---- demo tests ----
# File readers/writers: hand-made and malformed files, round trips; and the
# sba demo files from SBA_SHARED_DATA (skipped, code 77, when absent).
sba_add_test(test_euc_io test_euc_io.c)
target_link_libraries(test_euc_io PRIVATE sba_models_internal)
add_test(NAME test_euc_io_real COMMAND test_euc_io --real ${SBA_SHARED_DATA})
set_tests_properties(test_euc_io_real PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
sba_add_test(test_euc_jacobians test_euc_jacobians.c)
target_link_libraries(test_euc_jacobians PRIVATE sba_models_internal)
# Regression against real sequences: sba 1.6's six demo runs, and the
# Oxford Model House converted by vgg2sba (a fixture), adjusted as is and
# from a deterministic perturbation.  Skipped (77) without the data.
add_executable(test_regression test_regression.c)
target_link_libraries(test_regression PRIVATE sba_models_internal m)
add_test(NAME test_regression_sba_demo
         COMMAND test_regression --sba-demo ${SBA_SHARED_DATA}/sba-demo)
set_tests_properties(test_regression_sba_demo PROPERTIES SKIP_RETURN_CODE 77
                     TIMEOUT 300)
if(EXISTS ${SBA_SHARED_DATA}/vgg-model-house/2D/house.nview-corners)
  add_test(NAME vgg2sba_glued_star
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vgg2sba_glued.sh
                   $<TARGET_FILE:vgg2sba> ${SBA_SHARED_DATA}/vgg-model-house
                   ${CMAKE_CURRENT_BINARY_DIR}/vgg2sba-glued)
  set_tests_properties(vgg2sba_glued_star PROPERTIES SKIP_RETURN_CODE 77)
  add_test(NAME vgg2sba_model_house
           COMMAND vgg2sba ${SBA_SHARED_DATA}/vgg-model-house
                   ${CMAKE_CURRENT_BINARY_DIR}/house)
  set_tests_properties(vgg2sba_model_house PROPERTIES
                       FIXTURES_SETUP model_house)
  add_test(NAME test_regression_model_house
           COMMAND test_regression --house ${CMAKE_CURRENT_BINARY_DIR}/house)
  set_tests_properties(test_regression_model_house PROPERTIES
                       FIXTURES_REQUIRED model_house SKIP_RETURN_CODE 77)
else()
  add_test(NAME test_regression_model_house
           COMMAND test_regression --house ${CMAKE_CURRENT_BINARY_DIR}/absent)
  set_tests_properties(test_regression_model_house PROPERTIES
                       SKIP_RETURN_CODE 77)
endif()
# BAL problems: reader/writer (malformed files, round trips), the BAL camera
# model (Jacobians vs finite differences), the Ladybug adjustment with the
# compatible and the extended driver (skipped, code 77, without the file).
sba_add_test(test_bal_io test_bal_io.c)
target_link_libraries(test_bal_io PRIVATE sba_models_internal)
add_test(NAME test_bal_io_real COMMAND test_bal_io --real
         ${SBA_SHARED_DATA}/bal/problem-49-7776-pre.txt)
set_tests_properties(test_bal_io_real PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
sba_add_test(test_bal test_bal.c)
target_link_libraries(test_bal PRIVATE sba_models_internal)
foreach(mode ladybug ladybug-ext ladybug-robust)
  string(REPLACE "-" "_" tname "test_bal_${mode}")
  add_test(NAME ${tname} COMMAND test_bal --${mode}
           ${SBA_SHARED_DATA}/bal/problem-49-7776-pre.txt)
  set_tests_properties(${tname} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

# permute_bal (data/): the cameras of a gen_city problem and of Ladybug
# (when the shared data is there) renumbered at random; eucsbademo --bal
# reaches the same final error on both orders.  Bad input: FILE:LINE.
if(TARGET eucsbademo)
  add_test(NAME permute_bal_same_optimum
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/permute_bal_check.sh
            $<TARGET_FILE:gen_city> $<TARGET_FILE:permute_bal>
            $<TARGET_FILE:eucsbademo> ${CMAKE_CURRENT_BINARY_DIR}/permute_bal
            ${SBA_SHARED_DATA}/bal/problem-49-7776-pre.txt)
  set_tests_properties(permute_bal_same_optimum PROPERTIES TIMEOUT 300)
endif()

# The automatic thread count switching teams between iterations: the same
# bytes as one thread, every solver (needs OpenMP to switch at all).
if(TARGET eucsbademo AND SBA_OPENMP AND OpenMP_C_FOUND)
  add_test(NAME threads_switch
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/threads_switch.sh
            $<TARGET_FILE:eucsbademo> $<TARGET_FILE:gen_city>
            ${CMAKE_CURRENT_BINARY_DIR}/threads_switch)
  set_tests_properties(threads_switch PROPERTIES TIMEOUT 300)
endif()

# eucsbademo's --version, -v/-vv, --trace, partial --opts, the BAL hint
if(TARGET eucsbademo)
  add_test(NAME demo_flags
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/demo_flags.sh
            $<TARGET_FILE:eucsbademo> $<TARGET_FILE:gen_city>
            ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/demo_flags)
  # --covariance, --outliers, --variance-factor
  add_test(NAME demo_covariance
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/demo_covariance.sh
            $<TARGET_FILE:eucsbademo> $<TARGET_FILE:gen_city>
            ${PROJECT_SOURCE_DIR}/data
            ${CMAKE_CURRENT_BINARY_DIR}/demo_covariance)
endif()

# eucsbademo --shared-intrinsics and --intrinsics-groups on sba's 7camsvarK
# (the K written for every camera of a group, refusals); skipped without
# the shared data
if(TARGET eucsbademo)
  add_test(NAME shared_demo
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/shared_demo.sh
            $<TARGET_FILE:eucsbademo> ${SBA_SHARED_DATA}/sba-demo
            ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/shared_demo)
  set_tests_properties(shared_demo PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# eucsbademo --sparsity: a well-formed SVG of S's pattern, on sba 1.6's
# 7-camera sequence (motion and structure, motion only), 54 cameras with
# CHOLMOD, and Ladybug (--bal); skipped (77) without the data or python3.
if(TARGET eucsbademo)
  set(SBA_DEMO_DATA "${SBA_SHARED_DATA}/sba-demo")
  foreach(case "7cams;7cams.txt;7pts.txt;calib.txt"
                "7cams_mot;7cams.txt;7pts.txt;calib.txt;--mode;mot"
                "54cams_cholmod;54cams.txt;54pts.txt;calib.txt;--solver;cholmod;--itmax;5"
                "ladybug;--bal;${SBA_SHARED_DATA}/bal/problem-49-7776-pre.txt;--itmax;3")
    list(GET case 0 tname)
    list(REMOVE_AT case 0)
    add_test(NAME eucsbademo_sparsity_${tname}
      COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sparsity_svg_check.sh
              $<TARGET_FILE:eucsbademo>
              ${CMAKE_CURRENT_BINARY_DIR}/sparsity-${tname}.svg ${case}
      WORKING_DIRECTORY ${SBA_DEMO_DATA})
    set_tests_properties(eucsbademo_sparsity_${tname} PROPERTIES
      SKIP_RETURN_CODE 77 TIMEOUT 300)
  endforeach()
endif()

# ---- benchmark (tests/bench/: bench_quick, optional ceres_compare) ----
add_subdirectory(bench)
include(${PROJECT_SOURCE_DIR}/cmake/sbaMpiTests.cmake)   # libsba_mpi (issue 16)
