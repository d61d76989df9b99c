# Benchmark (docs/performance.md): run.sh times eucsbademo on sba 1.6's demo
# sequences and the BAL Ladybug problem; ceres_compare solves the same
# problems with Ceres Solver for the comparison.

# bench_quick: one run of each, 7cams only, so that CI checks that the
# script works without spending time; skipped (77) when the shared data is
# absent.  The full benchmark is `tests/bench/run.sh` by hand.
add_test(NAME bench_quick
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --quick --no-build
          --only 7cams --data ${SBA_SHARED_DATA} ${PROJECT_BINARY_DIR})
set_tests_properties(bench_quick PROPERTIES LABELS bench
  SKIP_RETURN_CODE 77 TIMEOUT 300)

# covariance_city: sba_covariance() on a BAL file, timed (covariance.sh)
add_executable(covariance_city covariance_city.c)
target_link_libraries(covariance_city PRIVATE sba_models_static)

# ceres_compare: needs Debian's libceres-dev.  CAUTION: that package pulls
# ATLAS, which takes over libblas.so.3 and liblapack.so.3 through
# update-alternatives; docs/performance.md says how to keep the reference
# BLAS/LAPACK for every measurement.
option(SBA_BENCH_CERES "Build tests/bench/ceres_compare against Ceres Solver"
       OFF)
if(SBA_BENCH_CERES)
  enable_language(CXX)
  find_package(Ceres REQUIRED)
  add_executable(ceres_compare ceres_compare.cc)
  target_compile_features(ceres_compare PRIVATE cxx_std_17)
  # Both programs on the same BLAS: libceres (through SuiteSparse) also
  # needs ATLAS's libf77blas; the BLAS of our build comes first in the
  # needed libraries (--no-as-needed keeps it there), so every BLAS symbol
  # of the process resolves to it, not to ATLAS.
  target_link_libraries(ceres_compare PRIVATE sba_models_static ${SBA_LAPACK}
                        ${BLAS_LIBRARIES} Ceres::ceres)
  target_link_options(ceres_compare PRIVATE "LINKER:--no-as-needed")
  # ceres_covariance: ceres::Covariance against sba_covariance()
  # (covariance.sh)
  add_executable(ceres_covariance ceres_covariance.cc)
  target_compile_features(ceres_covariance PRIVATE cxx_std_17)
  target_link_libraries(ceres_covariance PRIVATE sba_models_static ${SBA_LAPACK}
                        ${BLAS_LIBRARIES} Ceres::ceres)
  target_link_options(ceres_covariance PRIVATE "LINKER:--no-as-needed")
endif()

# stall_scenes: the default stagnation stop against none on synthetic
# scenes (one camera centre, and well posed), alternated; by hand:
# build/tests/bench/stall_scenes [REPS [ITMAX]].  stall.sh does the same on
# sba's demo sequences and Ladybug through eucsbademo.
add_executable(stall_scenes stall_scenes.c ${PROJECT_SOURCE_DIR}/tests/synth_scene.c)
target_include_directories(stall_scenes PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(stall_scenes PRIVATE sba_static m)

# shared_cost: the per-iteration cost of one shared intrinsics block
# (issue 14), by hand: build/tests/bench/shared_cost FILE.bal
add_executable(shared_cost shared_cost.c
               ${PROJECT_SOURCE_DIR}/demo/shared_model.c)
target_include_directories(shared_cost PRIVATE ${PROJECT_SOURCE_DIR}/demo)
target_link_libraries(shared_cost PRIVATE sba_models_static)
