cmake_minimum_required(VERSION 3.16)
project(sba VERSION 6.0.0 LANGUAGES C)

include(GNUInstallDirs)

option(SBA_BUILD_TESTS "Build the test suite" ON)
option(SBA_BUILD_DEMO "Build the eucsbademo program" ON)
option(SBA_WERROR "Treat compiler warnings as errors" OFF)
option(SBA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SBA_OPENMP "Use OpenMP threads in the reduced camera system (if found)" ON)
option(SBA_PYTHON "Build the Python package sba (if Python 3 with numpy's headers is found)" ON)
option(SBA_MPI "Build libsba_mpi and eucsbademo-mpi, the adjustment distributed on MPI with PETSc (if both are found: Debian libopenmpi-dev, petsc-dev)" ON)
option(SBA_CHOLMOD "Offer CHOLMOD's sparse Cholesky for the reduced camera system (if found: Debian libsuitesparse-dev)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

# LAPACK and BLAS: the reference ones (BLA_VENDOR=Generic) unless the user
# chooses (-DBLA_VENDOR=OpenBLAS, ATLAS, All, ... or the environment's
# BLA_VENDOR, which CMake's FindBLAS prefers): otherwise FindBLAS would take
# ATLAS wherever its -dev files are installed, and results would depend on
# what else the machine has (docs/building.md).  If the reference ones are
# missing, whatever CMake finds.
set(SBA_BLA_DEFAULTED OFF)
if(NOT DEFINED BLA_VENDOR AND "$ENV{BLA_VENDOR}" STREQUAL "")
  set(BLA_VENDOR Generic CACHE STRING
      "LAPACK/BLAS implementation for FindLAPACK (Generic: the reference ones; All: the first found)")
  set(SBA_BLA_DEFAULTED ON)
endif()
if(SBA_BLA_DEFAULTED)
  find_package(LAPACK QUIET)
  if(NOT LAPACK_FOUND)
    message(STATUS "sba: no reference LAPACK/BLAS (BLA_VENDOR=Generic), taking the first found")
    set(BLA_VENDOR All CACHE STRING "" FORCE)
  endif()
endif()
find_package(LAPACK REQUIRED)   # brings BLAS too
# Link the imported target where CMake has it (>= 3.18): the installed
# package then names LAPACK::LAPACK, resolved on the consumer's machine,
# instead of this machine's absolute library paths.
if(TARGET LAPACK::LAPACK)
  set(SBA_LAPACK LAPACK::LAPACK)
else()
  set(SBA_LAPACK ${LAPACK_LIBRARIES})
endif()

set(SBA_WARNINGS -Wall -Wextra -pedantic)
if(SBA_WERROR)
  list(APPEND SBA_WARNINGS -Werror)
endif()
add_compile_options(${SBA_WARNINGS})
if(SBA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
include(cmake/sbaHardening.cmake)   # options SBA_FUZZ, SBA_TSAN

set(SBA_SOURCES
  src/crsm.c
  src/msg.c
  src/index.c
  src/weights.c
  src/linsolve.c
  src/smallmat.c
  src/normal_eqs.c
  src/shared.c
  src/schur.c
  src/schur_store.c
  src/ordering.c
  src/camera_order.c
  src/solver.c
  src/solver_direct.c
  src/solver_dense.c
  src/solver_envelope.c
  src/solver_cholmod.c
  src/solver_pcg.c
  src/solver_blockdiag.c
  src/rcs_pattern.c
  src/envchol.c
  src/fdjac.c
  src/lm.c
  src/tuner.c
  src/report.c
  src/bigalloc.c
  src/front.c
  src/drivers.c
  src/ext.c
  src/chkjac.c
  src/covariance.c
  src/covariance_border.c
  src/selinv.c
  src/chi2.c
)

add_library(sba_objects OBJECT ${SBA_SOURCES})
set_target_properties(sba_objects PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  C_VISIBILITY_PRESET hidden)
target_include_directories(sba_objects PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

# OpenMP (optional): threads in the normal equations and the solvers of the
# reduced camera system (normal_eqs.c, schur.c, envchol.c, solver_pcg.c); the library builds
# and works without it.
if(SBA_OPENMP)
  find_package(OpenMP COMPONENTS C)
endif()
if(SBA_OPENMP AND OpenMP_C_FOUND)
  target_link_libraries(sba_objects PRIVATE OpenMP::OpenMP_C)
endif()

# CHOLMOD (optional): SBA_SOLVER_CHOLMOD in solver_cholmod.c; without it that choice
# falls back to the envelope Cholesky.
set(SBA_CHOLMOD_LIBRARIES "")
if(SBA_CHOLMOD)
  find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
  find_library(CHOLMOD_LIBRARY cholmod)
  find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig)
  if(CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY AND SUITESPARSECONFIG_LIBRARY)
    set(SBA_CHOLMOD_LIBRARIES ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})
    target_compile_definitions(sba_objects PRIVATE SBA_HAVE_CHOLMOD)
    target_include_directories(sba_objects PRIVATE ${CHOLMOD_INCLUDE_DIR})
    message(STATUS "sba: CHOLMOD found (${CHOLMOD_LIBRARY})")
  else()
    message(STATUS "sba: CHOLMOD not found, SBA_SOLVER_CHOLMOD falls back")
  endif()
endif()

add_library(sba SHARED $<TARGET_OBJECTS:sba_objects>)
target_include_directories(sba PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(sba PRIVATE ${SBA_CHOLMOD_LIBRARIES} ${SBA_LAPACK} m)
if(SBA_OPENMP AND OpenMP_C_FOUND)
  target_link_libraries(sba PRIVATE OpenMP::OpenMP_C)
endif()
set_target_properties(sba PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/libsba.map)
target_link_options(sba PRIVATE
  "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/libsba.map")

add_library(sba_static STATIC $<TARGET_OBJECTS:sba_objects>)
set_target_properties(sba_static PROPERTIES OUTPUT_NAME sba)
target_include_directories(sba_static PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(sba_static PUBLIC ${SBA_CHOLMOD_LIBRARIES} ${SBA_LAPACK} m)
if(SBA_OPENMP AND OpenMP_C_FOUND)
  target_link_libraries(sba_static PUBLIC OpenMP::OpenMP_C)
endif()

add_subdirectory(models)   # libsba_models: camera models, readers, one-call adjustment
if(SBA_BUILD_DEMO)
  add_subdirectory(demo)
endif()
add_subdirectory(data)   # gen_city: synthetic city-scale BAL problems
include(cmake/sbaMpi.cmake)   # SBA_MPI: libsba_mpi, eucsbademo-mpi

if(SBA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SBA_PYTHON)
  add_subdirectory(python)   # after tests/: SBA_SHARED_DATA
endif()

# ---- install and export ----
# cmake --install puts the header, libsba.so.X.Y.Z (SONAME libsba.so.X) with
# its links, libsba.a, eucsbademo (demo/), the docs, a CMake package
# (find_package(sba CONFIG): sba::sba, sba::sba_static) and sba.pc in the
# GNUInstallDirs layout.  See docs/building.md.
include(cmake/sbaInstall.cmake)
# Fuzz harnesses (SBA_FUZZ) and the valgrind run of the demo.
include(cmake/sbaHardeningTests.cmake)
