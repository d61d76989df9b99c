# Hardening builds: libFuzzer harnesses (SBA_FUZZ) and ThreadSanitizer
# (SBA_TSAN).  Included from the top-level CMakeLists.txt before any target
# is made, so that the flags reach the library as well as the programs.
# See docs/building.md.

option(SBA_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; the whole build gets ASan + UBSan and fuzzer coverage)" OFF)
option(SBA_TSAN "Build with ThreadSanitizer (for tests/test_threads.c)" OFF)

if(SBA_FUZZ AND SBA_TSAN)
  message(FATAL_ERROR "SBA_FUZZ and SBA_TSAN cannot be combined")
endif()
if((SBA_FUZZ OR SBA_TSAN) AND SBA_SANITIZE)
  message(FATAL_ERROR "SBA_SANITIZE is not combined with SBA_FUZZ or SBA_TSAN "
                      "(SBA_FUZZ has ASan and UBSan already)")
endif()

if(SBA_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SBA_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_C_COMPILER=clang (Debian: clang and "
                        "libclang-rt-14-dev)")
  endif()
  # Coverage instrumentation everywhere; the fuzzer's main() is linked into
  # the harnesses only (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SBA_TSAN)
  # libgomp is not built with ThreadSanitizer: its synchronisation would
  # show as races.  The threads of the test are the application's own.
  if(SBA_OPENMP)
    message(STATUS "SBA_TSAN: building without OpenMP (SBA_OPENMP ignored)")
    set(SBA_OPENMP OFF)
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=thread)
endif()
