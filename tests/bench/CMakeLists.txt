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
