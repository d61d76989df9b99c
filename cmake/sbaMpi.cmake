# libsba_mpi (include/sba_mpi.h, src/mpi/): the adjustment distributed on
# MPI, the reduced camera system solved by PETSc's CG
# (docs/distributed.md), and eucsbademo-mpi.  Built when SBA_MPI is ON
# (the default) and MPI (Debian libopenmpi-dev) and PETSc (petsc-dev,
# pkg-config PETSc) are found; libsba itself is the same either way.
set(SBA_MPI_BUILT OFF)
if(SBA_MPI)
  find_package(MPI COMPONENTS C QUIET)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(PETSC QUIET IMPORTED_TARGET PETSc)
  endif()
  if(MPI_C_FOUND AND PETSC_FOUND)
    set(SBA_MPI_BUILT ON)
    message(STATUS "sba: MPI and PETSc ${PETSC_VERSION} found: building libsba_mpi")
  else()
    message(STATUS "sba: MPI or PETSc not found (Debian: libopenmpi-dev openmpi-bin petsc-dev): no libsba_mpi")
  endif()
endif()

if(SBA_MPI_BUILT)
  # the library's objects (their sbai_ internals hidden), the distributed
  # driver and the BAL reader, which shares the demo readers' number
  # parsing and formatting (models/text_file.c)
  add_library(sba_mpi_objects OBJECT
    src/mpi/dist.c
    src/mpi/solver_petsc.c
    src/mpi/bal_mpi.c
    models/text_file.c)
  set_target_properties(sba_mpi_objects PROPERTIES
    POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden)
  target_include_directories(sba_mpi_objects
    PUBLIC ${PROJECT_SOURCE_DIR}/include
    PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/models)
  target_link_libraries(sba_mpi_objects PUBLIC MPI::MPI_C PkgConfig::PETSC)
  add_library(sba_mpi SHARED
    $<TARGET_OBJECTS:sba_objects> $<TARGET_OBJECTS:sba_mpi_objects>)
  target_include_directories(sba_mpi
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
  set_target_properties(sba_mpi PROPERTIES
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
    LINK_DEPENDS ${PROJECT_SOURCE_DIR}/src/mpi/libsba_mpi.map)
  target_link_libraries(sba_mpi PUBLIC MPI::MPI_C
    PRIVATE PkgConfig::PETSC ${SBA_CHOLMOD_LIBRARIES} ${SBA_LAPACK} m)
  if(SBA_OPENMP AND OpenMP_C_FOUND)
    target_link_libraries(sba_mpi PRIVATE OpenMP::OpenMP_C)
  endif()
  target_link_options(sba_mpi PRIVATE
    "-Wl,--version-script=${PROJECT_SOURCE_DIR}/src/mpi/libsba_mpi.map")

  if(SBA_BUILD_DEMO)
    add_executable(eucsbademo-mpi demo/eucsbademo_mpi.c demo/trace_csv.c)
    target_link_libraries(eucsbademo-mpi PRIVATE sba_mpi sba_models_static m)
    set_target_properties(eucsbademo-mpi PROPERTIES
      RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/demo)
  endif()
endif()

if(SBA_MPI_BUILT)
  # installed beside libsba (include/sba_mpi.h goes with include/); the
  # run paths keep Debian's Open MPI and PETSc directories, which are not
  # the linker's defaults
  set_target_properties(sba_mpi PROPERTIES INSTALL_RPATH_USE_LINK_PATH TRUE)
  install(TARGETS sba_mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(SBA_BUILD_DEMO)
    set_target_properties(eucsbademo-mpi PROPERTIES
      INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}"
      INSTALL_RPATH_USE_LINK_PATH TRUE)
    install(TARGETS eucsbademo-mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endif()
