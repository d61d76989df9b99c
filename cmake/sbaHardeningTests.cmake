# Hardening checks beyond the unit tests (included at the end of the
# top-level CMakeLists.txt):
#   - SBA_FUZZ: the libFuzzer harnesses of tests/fuzz (run by
#     tests/fuzz/run.sh, not by ctest);
#   - valgrind memcheck of eucsbademo on sba 1.6's 7-camera sequence
#     (ctest label valgrind; only when valgrind is found, and not in the
#     sanitizer builds, which valgrind cannot run).

if(SBA_FUZZ)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/fuzz
                   ${PROJECT_BINARY_DIR}/tests/fuzz)
endif()

if(SBA_BUILD_TESTS AND SBA_BUILD_DEMO AND TARGET eucsbademo AND
   NOT (SBA_SANITIZE OR SBA_FUZZ OR SBA_TSAN))
  find_program(VALGRIND_EXECUTABLE valgrind)
  mark_as_advanced(VALGRIND_EXECUTABLE)
  if(VALGRIND_EXECUTABLE)
    if(DEFINED SBA_SHARED_DATA)
      set(_vg_data "${SBA_SHARED_DATA}/sba-demo")
    else()
      set(_vg_data "${PROJECT_SOURCE_DIR}/../shared/data/sba-demo")
    endif()
    # Skipped (77) when the sequence is not there.  Errors and definite or
    # indirect leaks fail the test; the demo's own exit status counts too.
    add_test(NAME valgrind_eucsbademo_7cams
      COMMAND bash -c [=[
        d="$1"; shift
        for f in 7cams.txt 7pts.txt calib.txt; do
          [ -f "$d/$f" ] || { echo "skip: $d/$f not found"; exit 77; }
        done
        cd "$d" && exec "$@" 7cams.txt 7pts.txt calib.txt]=] valgrind
        "${_vg_data}"
        ${VALGRIND_EXECUTABLE} --error-exitcode=1 --leak-check=full
        --errors-for-leak-kinds=definite,indirect --track-origins=yes
        $<TARGET_FILE:eucsbademo>)
    set_tests_properties(valgrind_eucsbademo_7cams PROPERTIES
      LABELS valgrind SKIP_RETURN_CODE 77 TIMEOUT 600)
  endif()
endif()
