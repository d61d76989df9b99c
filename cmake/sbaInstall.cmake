# Install rules, the CMake package and the pkg-config file of libsba.
# Included at the end of the top-level CMakeLists.txt, once the targets sba,
# sba_static and (with SBA_BUILD_DEMO) eucsbademo exist.
#
# Layout (GNUInstallDirs, prefix P):
#   P/include/sba.h (and the other headers of include/)
#   P/lib*/libsba.so.X.Y.Z, libsba.so.X (SONAME), libsba.so, libsba.a
#   P/lib*/libsba_models.so.X.Y.Z (and its links), libsba_models.a
#   P/lib*/cmake/sba/{sbaConfig,sbaConfigVersion,sbaTargets*}.cmake
#   P/lib*/pkgconfig/sba.pc, sba-static.pc, sba_models.pc
#   P/bin/eucsbademo
#   P/share/doc/sba/ (README.md, LICENSE, docs/, data/README.md: the
#   source tree's layout, so that the documents' relative links hold)

include(CMakePackageConfigHelpers)

# In-tree users (add_subdirectory) get the same names as find_package users.
add_library(sba::sba ALIAS sba)
add_library(sba::sba_static ALIAS sba_static)
add_library(sba::models ALIAS sba_models)
add_library(sba::models_static ALIAS sba_models_static)

set(SBA_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/sba" CACHE STRING
    "Where the CMake package files of sba are installed (relative to the prefix)")
mark_as_advanced(SBA_INSTALL_CMAKEDIR)

# Every public header of include/ (sba.h, sba_ext.h, ...).
install(DIRECTORY "${PROJECT_SOURCE_DIR}/include/"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
        FILES_MATCHING PATTERN "*.h")
install(TARGETS sba sba_static sba_models sba_models_static EXPORT sbaTargets
  RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}")

# ---- CMake package: find_package(sba CONFIG) ----
# Does the library need OpenMP at link time?  (Looked up rather than
# assumed, so that a later OpenMP build of the library is exported right.)
set(SBA_USES_OPENMP OFF)
foreach(_tgt sba sba_static)
  get_target_property(_libs ${_tgt} LINK_LIBRARIES)
  if(_libs AND "${_libs}" MATCHES "OpenMP::")
    set(SBA_USES_OPENMP ON)
  endif()
endforeach()
# The consumer's find_dependency(LAPACK) looks for the vendor the library
# was built against, unless the consumer sets BLA_VENDOR itself.
set(SBA_BLA_VENDOR "${BLA_VENDOR}")
set(SBA_BLA_STATIC "${BLA_STATIC}")

install(EXPORT sbaTargets NAMESPACE sba::
        DESTINATION "${SBA_INSTALL_CMAKEDIR}" FILE sbaTargets.cmake)
# The build tree is usable as a package too (-Dsba_DIR=<build dir>).
export(EXPORT sbaTargets NAMESPACE sba::
       FILE "${PROJECT_BINARY_DIR}/sbaTargets.cmake")
configure_package_config_file(
  "${CMAKE_CURRENT_LIST_DIR}/sbaConfig.cmake.in"
  "${PROJECT_BINARY_DIR}/sbaConfig.cmake"
  INSTALL_DESTINATION "${SBA_INSTALL_CMAKEDIR}")
write_basic_package_version_file(
  "${PROJECT_BINARY_DIR}/sbaConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES "${PROJECT_BINARY_DIR}/sbaConfig.cmake"
              "${PROJECT_BINARY_DIR}/sbaConfigVersion.cmake"
        DESTINATION "${SBA_INSTALL_CMAKEDIR}")

# ---- pkg-config: sba.pc and sba-static.pc ----
# sba.pc: Libs -lsba, and Libs.private (for `pkg-config --static`, i.e. a
# fully static link with -static) what linking libsba.a needs: the
# LAPACK/BLAS that CMake found (BLA_VENDOR) and CHOLMOD if used, as -L/-l
# flags, then libm (and -fopenmp).  sba-static.pc: libsba.a by its path
# (the linker would take libsba.so for -lsba) followed by the same list, in
# Libs: libsba.a with the shared system libraries, no flags to rewrite.
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(SBA_PC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
else()
  set(SBA_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
endif()
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(SBA_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
else()
  set(SBA_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
set(_pc_libs "")
set(_pc_dirs "")
foreach(_lib IN LISTS SBA_CHOLMOD_LIBRARIES LAPACK_LIBRARIES LAPACK_LINKER_FLAGS)
  if(_lib MATCHES "^-")                  # already a flag (-lpthread, -fopenmp)
    list(APPEND _pc_libs "${_lib}")
  elseif(_lib MATCHES "^(.*)/lib([^/]+)\\.(so|a|dylib)(\\.[0-9.]+)?$")
    set(_dir "${CMAKE_MATCH_1}")
    set(_name "${CMAKE_MATCH_2}")
    list(FIND CMAKE_C_IMPLICIT_LINK_DIRECTORIES "${_dir}" _implicit)
    if(_implicit EQUAL -1 AND NOT _dir MATCHES "^/(usr/)?lib(64|32)?(/.*-linux-gnu)?$")
      list(APPEND _pc_dirs "-L${_dir}")
    endif()
    list(APPEND _pc_libs "-l${_name}")
  elseif(IS_ABSOLUTE "${_lib}")          # a library file of an odd name
    list(APPEND _pc_libs "${_lib}")
  elseif(_lib)
    list(APPEND _pc_libs "-l${_lib}")
  endif()
endforeach()
list(APPEND _pc_libs "-lm")
if(SBA_USES_OPENMP)
  list(APPEND _pc_libs "-fopenmp")
endif()
list(REMOVE_DUPLICATES _pc_dirs)
list(REMOVE_DUPLICATES _pc_libs)
list(JOIN _pc_dirs " " _pc_dirs)
list(JOIN _pc_libs " " _pc_libs)
string(STRIP "${_pc_dirs} ${_pc_libs}" SBA_PC_LIBS_PRIVATE)
set(SBA_PC_STATIC_LIB "${CMAKE_STATIC_LIBRARY_PREFIX}sba${CMAKE_STATIC_LIBRARY_SUFFIX}")
# prefix= is the prefix of the installation, which `cmake --install --prefix`
# may change after configuring: it is filled in at install time.
set(SBA_PC_PREFIX "@SBA_PC_PREFIX@")
foreach(_pc sba sba-static sba_models)
  configure_file("${CMAKE_CURRENT_LIST_DIR}/${_pc}.pc.in"
                 "${PROJECT_BINARY_DIR}/${_pc}.pc.in" @ONLY)
  install(CODE "
    set(SBA_PC_PREFIX \"\${CMAKE_INSTALL_PREFIX}\")
    configure_file(\"${PROJECT_BINARY_DIR}/${_pc}.pc.in\"
                   \"${PROJECT_BINARY_DIR}/${_pc}.pc\" @ONLY)")
  install(FILES "${PROJECT_BINARY_DIR}/${_pc}.pc"
          DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
endforeach()

# ---- documentation ----
# The documents keep the source tree's layout (README.md links docs/*.md,
# docs/index.md links ../README.md and ../data/README.md), so every
# relative link of an installed document names an installed file.
install(FILES "${PROJECT_SOURCE_DIR}/README.md" "${PROJECT_SOURCE_DIR}/LICENSE"
        DESTINATION "${CMAKE_INSTALL_DOCDIR}")
if(IS_DIRECTORY "${PROJECT_SOURCE_DIR}/docs")
  install(DIRECTORY "${PROJECT_SOURCE_DIR}/docs/"
          DESTINATION "${CMAKE_INSTALL_DOCDIR}/docs")
endif()
install(FILES "${PROJECT_SOURCE_DIR}/data/README.md"
        DESTINATION "${CMAKE_INSTALL_DOCDIR}/data")
