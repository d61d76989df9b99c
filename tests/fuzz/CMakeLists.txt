# libFuzzer harnesses (configure with -DSBA_FUZZ=ON -DCMAKE_C_COMPILER=clang;
# the whole build then has ASan + UBSan and coverage instrumentation, see
# cmake/sbaHardening.cmake).  Run them with tests/fuzz/run.sh.
#
#   fuzz_drivers      the six drivers of sba.h and sba_ext_levmar on small
#                     random problems with garbage-spitting callbacks
#   fuzz_euc_calib    include/sba_euc_io.h readers: calibration,
#   fuzz_euc_cameras  cameras
#   fuzz_euc_points   and points files
#   fuzz_bal          include/sba_bal_io.h, the BAL reader (when it is there)

function(sba_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/models ${PROJECT_SOURCE_DIR}/include
                                             ${CMAKE_CURRENT_SOURCE_DIR})
  # POSIX and Linux calls of fuzz_common.h (memfd_create, pwrite)
  set_target_properties(${name} PROPERTIES C_EXTENSIONS ON)
  list(APPEND SBA_FUZZERS ${name})
  set(SBA_FUZZERS ${SBA_FUZZERS} PARENT_SCOPE)
endfunction()

set(SBA_FUZZERS "")
sba_add_fuzzer(fuzz_drivers fuzz_drivers.c)
target_link_libraries(fuzz_drivers PRIVATE sba_static m)

set(_euc_io ${PROJECT_SOURCE_DIR}/models/euc_io.c ${PROJECT_SOURCE_DIR}/models/text_file.c)
sba_add_fuzzer(fuzz_euc_calib fuzz_euc_io.c ${_euc_io})
target_compile_definitions(fuzz_euc_calib PRIVATE FUZZ_READER=1)
sba_add_fuzzer(fuzz_euc_cameras fuzz_euc_io.c ${_euc_io})
target_compile_definitions(fuzz_euc_cameras PRIVATE FUZZ_READER=2)
sba_add_fuzzer(fuzz_euc_points fuzz_euc_io.c ${_euc_io})
target_compile_definitions(fuzz_euc_points PRIVATE FUZZ_READER=3)
# The readers' huge callocs fail instead of tripping libFuzzer's malloc
# limit (fuzz_common.h).
foreach(_f fuzz_euc_calib fuzz_euc_cameras fuzz_euc_points)
  target_link_libraries(${_f} PRIVATE m)
  target_compile_definitions(${_f} PRIVATE FUZZ_WRAP_CALLOC)
  target_link_options(${_f} PRIVATE -Wl,--wrap=calloc)
endforeach()

if(EXISTS ${PROJECT_SOURCE_DIR}/models/bal_io.c)
  sba_add_fuzzer(fuzz_bal fuzz_bal.c ${PROJECT_SOURCE_DIR}/models/bal_io.c
                 ${PROJECT_SOURCE_DIR}/models/text_file.c)
  target_link_libraries(fuzz_bal PRIVATE m)
  target_compile_definitions(fuzz_bal PRIVATE FUZZ_WRAP_CALLOC)
  target_link_options(fuzz_bal PRIVATE -Wl,--wrap=calloc)
endif()

# The list of harnesses built, for tests/fuzz/run.sh.
string(REPLACE ";" "\n" _list "${SBA_FUZZERS}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/fuzzers.txt "${_list}\n")
