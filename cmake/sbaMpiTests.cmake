# The tests of libsba_mpi (tests/mpi/; issue 16), run with
# `mpirun --allow-run-as-root --oversubscribe -np P` for P = 1, 2, 4, one
# OpenMP thread a rank: on Ladybug (SBA_SHARED_DATA) and on a generated
# city of 60 cameras and 5000 points, each a few seconds.  Without
# libsba_mpi, one test says so and is skipped.
if(NOT SBA_MPI_BUILT OR NOT MPIEXEC_EXECUTABLE)
  add_test(NAME mpi_not_built COMMAND sh -c
    "echo 'SKIP: libsba_mpi is not built or mpiexec not found (SBA_MPI off, or MPI/PETSc missing: Debian libopenmpi-dev openmpi-bin petsc-dev)'; exit 77")
  set_tests_properties(mpi_not_built PROPERTIES SKIP_RETURN_CODE 77)
  return()
endif()
# FindMPI's mpiexec (/usr/bin/mpiexec): Open MPI takes the prefix of its
# own path, and a /bin/mpirun (merged /usr) would give it "/"
set(SBA_MPIRUN ${MPIEXEC_EXECUTABLE})
set(mpi_ladybug "${SBA_SHARED_DATA}/bal/problem-49-7776-pre.txt")
set(mpi_city "${CMAKE_CURRENT_BINARY_DIR}/mpi-city-60.bal")
add_test(NAME mpi_city_generate
  COMMAND $<TARGET_FILE:gen_city> 60 5000 --outliers 0 --out ${mpi_city})
set_tests_properties(mpi_city_generate PROPERTIES FIXTURES_SETUP mpi_city)
# under the sanitizers: what MPI and PETSc keep until exit is not ours
# (tests/mpi/lsan.supp; the slow unwinder, which follows their frames),
# and, to keep CI's time, 2 ranks only: the sanitized runs are 5-10 times
# slower
set(mpi_env "")
set(mpi_ranks 1 2 4)
set(mpi_fault_ranks 4)
if(SBA_SANITIZE)
  set(mpi_env "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/mpi/lsan.supp:print_suppressions=0:fast_unwind_on_malloc=0")
  set(mpi_ranks 2)
  set(mpi_fault_ranks 2)
endif()
set(mpi_problems city)
if(EXISTS "${mpi_ladybug}")
  list(APPEND mpi_problems ladybug)
endif()
foreach(prob ${mpi_problems})
  foreach(np ${mpi_ranks})
    add_test(NAME mpi_${prob}_np${np}
      COMMAND sh ${PROJECT_SOURCE_DIR}/tests/mpi/compare.sh
              $<TARGET_FILE:eucsbademo> $<TARGET_FILE:eucsbademo-mpi>
              ${SBA_MPIRUN} ${np} ${mpi_${prob}}
              ${CMAKE_CURRENT_BINARY_DIR}/mpi-${prob}-np${np})
    set_tests_properties(mpi_${prob}_np${np} PROPERTIES TIMEOUT 300
      PROCESSORS ${np} FIXTURES_REQUIRED mpi_city ENVIRONMENT "${mpi_env}")
  endforeach()
endforeach()
# a robust cost on 3 ranks (not a power of two), 10 iterations
if(EXISTS "${mpi_ladybug}" AND NOT SBA_SANITIZE)
  add_test(NAME mpi_ladybug_cauchy_np3
    COMMAND sh ${PROJECT_SOURCE_DIR}/tests/mpi/compare.sh
            $<TARGET_FILE:eucsbademo> $<TARGET_FILE:eucsbademo-mpi>
            ${SBA_MPIRUN} 3 ${mpi_ladybug}
            ${CMAKE_CURRENT_BINARY_DIR}/mpi-ladybug-cauchy-np3 --robust cauchy:2)
  set_tests_properties(mpi_ladybug_cauchy_np3 PROPERTIES TIMEOUT 300
    PROCESSORS 3)
endif()
add_test(NAME mpi_faults_np${mpi_fault_ranks}
  COMMAND sh ${PROJECT_SOURCE_DIR}/tests/mpi/faults.sh
          $<TARGET_FILE:eucsbademo-mpi> ${SBA_MPIRUN} ${mpi_fault_ranks}
          ${mpi_city} ${CMAKE_CURRENT_BINARY_DIR}/mpi-faults)
set_tests_properties(mpi_faults_np${mpi_fault_ranks} PROPERTIES TIMEOUT 300
  PROCESSORS ${mpi_fault_ranks} FIXTURES_REQUIRED mpi_city
  ENVIRONMENT "${mpi_env}")

# allocation failures on each rank: the library's objects linked
# statically with malloc & co. wrapped (alloc_wrap.h)
add_executable(test_mpi_alloc_fail mpi/test_mpi_alloc_fail.c alloc_wrap.c
  $<TARGET_OBJECTS:sba_objects> $<TARGET_OBJECTS:sba_mpi_objects>
  ${PROJECT_SOURCE_DIR}/models/bal_camera.c)
target_include_directories(test_mpi_alloc_fail PRIVATE
  ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_mpi_alloc_fail PRIVATE MPI::MPI_C PkgConfig::PETSC
  ${SBA_CHOLMOD_LIBRARIES} ${SBA_LAPACK} m)
if(SBA_OPENMP AND OpenMP_C_FOUND)
  target_link_libraries(test_mpi_alloc_fail PRIVATE OpenMP::OpenMP_C)
endif()
target_link_options(test_mpi_alloc_fail PRIVATE
  "-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free")
add_test(NAME mpi_alloc_fail_np2
  COMMAND ${SBA_MPIRUN} --allow-run-as-root --oversubscribe -np 2
          -x OMP_NUM_THREADS=1 $<TARGET_FILE:test_mpi_alloc_fail> ${mpi_city})
set_tests_properties(mpi_alloc_fail_np2 PROPERTIES TIMEOUT 300 PROCESSORS 2
  FIXTURES_REQUIRED mpi_city ENVIRONMENT "${mpi_env}")

# libsba_mpi exports exactly the functions of include/sba_mpi.h (its copy
# of libsba's objects stays hidden)
add_test(NAME mpi_exports COMMAND sh -c
  "got=$(nm -D --defined-only \"$1\" | awk '{ print $3 }' | sort | tr '\\n' ' ')
   want='sba_mpi_bal_free sba_mpi_bal_read sba_mpi_bal_write sba_mpi_finalize sba_mpi_levmar '
   [ \"$got\" = \"$want\" ] && echo \"ok: $got\" || { echo \"exports: $got\"; exit 1; }"
  sh $<TARGET_FILE:sba_mpi>)

# sba_mpi.h compiles as C++ (as the other public headers, test_header_cxx)
if(CMAKE_CXX_COMPILER)
  add_executable(test_mpi_header_cxx mpi/header_cxx.cpp)
  target_link_libraries(test_mpi_header_cxx PRIVATE sba_mpi MPI::MPI_C)
  # mpi.h's C API only, not Open MPI's (deprecated) C++ bindings
  target_compile_definitions(test_mpi_header_cxx PRIVATE OMPI_SKIP_MPICXX
                             MPICH_SKIP_MPICXX)
  add_test(NAME mpi_header_cxx COMMAND test_mpi_header_cxx)
endif()
