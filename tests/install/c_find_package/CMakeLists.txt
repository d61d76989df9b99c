# An outside project that uses the installed sba through its CMake package:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<sba prefix>
# Builds the same program twice, against sba::sba (libsba.so) and against
# sba::sba_static (libsba.a, which brings LAPACK/BLAS along).
cmake_minimum_required(VERSION 3.16)
project(sba_consumer_c LANGUAGES C)

find_package(sba 6 CONFIG REQUIRED)
message(STATUS "sba ${sba_VERSION} from ${sba_DIR}")

foreach(_t sba::sba sba::sba_static)
  if(NOT TARGET ${_t})
    message(FATAL_ERROR "find_package(sba) did not define ${_t}")
  endif()
endforeach()

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)

add_executable(consumer_shared main.c)
target_link_libraries(consumer_shared PRIVATE sba::sba m)
target_compile_options(consumer_shared PRIVATE -Wall -Wextra -pedantic)

add_executable(consumer_static main.c)
target_link_libraries(consumer_static PRIVATE sba::sba_static m)
target_compile_options(consumer_static PRIVATE -Wall -Wextra -pedantic)

# The models' example of README.md (tests/example_models.c, given as
# -DSBA_MODELS_EXAMPLE=path), against sba::models (libsba_models.so over
# libsba.so) and sba::models_static (both static libraries).
if(SBA_MODELS_EXAMPLE)
  foreach(_t sba::models sba::models_static)
    if(NOT TARGET ${_t})
      message(FATAL_ERROR "find_package(sba) did not define ${_t}")
    endif()
  endforeach()
  add_executable(models_shared ${SBA_MODELS_EXAMPLE})
  target_link_libraries(models_shared PRIVATE sba::models)
  add_executable(models_static ${SBA_MODELS_EXAMPLE})
  target_link_libraries(models_static PRIVATE sba::models_static)
endif()
