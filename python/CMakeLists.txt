# The Python package sba (docs/python.md): the C extension sba._sba built
# against Debian's python3-dev and python3-numpy, with libsba_models and
# libsba linked in statically (the module stands alone), laid out as a
# package in <build>/python/sba, where the tests of python/tests import it.
#
# Debian's /usr/bin/python3 is taken when it is there, since another
# Python may come first on PATH (pyenv's, without numpy); choose another
# with -DPython3_EXECUTABLE=/path/to/python3 (it needs numpy's headers).
if(SBA_FUZZ OR SBA_TSAN)
  return()   # those builds are for the harnesses and test_threads only
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python of the sba package")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
if(NOT Python3_NumPy_FOUND)
  message(STATUS "sba: no Python with numpy's headers (python3-dev, python3-numpy): the Python package is not built")
  return()
endif()
message(STATUS "sba: the Python package for ${Python3_EXECUTABLE} (${Python3_VERSION}, numpy ${Python3_NumPy_VERSION})")

Python3_add_library(sba_python MODULE WITH_SOABI sba/_sba.c)
target_link_libraries(sba_python PRIVATE sba_models_static Python3::NumPy)
set_target_properties(sba_python PROPERTIES
  OUTPUT_NAME _sba
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/sba
  C_VISIBILITY_PRESET hidden)
# numpy's headers are not -pedantic clean
target_compile_options(sba_python PRIVATE -Wno-pedantic)
add_custom_command(TARGET sba_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different
          ${CMAKE_CURRENT_SOURCE_DIR}/sba/__init__.py
          ${CMAKE_CURRENT_BINARY_DIR}/sba/__init__.py)

if(SBA_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest"
                  RESULT_VARIABLE _no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(_no_pytest)
    message(STATUS "sba: no pytest for ${Python3_EXECUTABLE} (python3-pytest): no Python tests")
  else()
    add_test(NAME python_tests
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
              ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    # the tests compare with eucsbademo (when built) on synthetic cities
    # of gen_city and, when the shared data is there, on Ladybug
    set(_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}"
             "SBA_SHARED_DATA=${SBA_SHARED_DATA}"
             "SBA_GEN_CITY=$<TARGET_FILE:gen_city>")
    if(TARGET eucsbademo)
      list(APPEND _env "SBA_EUCSBADEMO=$<TARGET_FILE:eucsbademo>")
    endif()
    if(SBA_SANITIZE)
      # an instrumented module in an uninstrumented interpreter: the ASan
      # runtime must be loaded first; Python's own allocations are not
      # freed at exit, so no leak check
      execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libasan.so
                      OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
      list(APPEND _env "LD_PRELOAD=${_asan}" "ASAN_OPTIONS=detect_leaks=0")
    endif()
    set_tests_properties(python_tests PROPERTIES TIMEOUT 600 ENVIRONMENT "${_env}")
    # docs/python.md's example (with matplotlib, on Ladybug)
    set(_lady "${SBA_SHARED_DATA}/bal/problem-49-7776-pre.txt")
    execute_process(COMMAND ${Python3_EXECUTABLE} -c "import matplotlib"
                    RESULT_VARIABLE _no_mpl OUTPUT_QUIET ERROR_QUIET)
    if(EXISTS "${_lady}" AND NOT _no_mpl AND NOT SBA_SANITIZE)
      add_test(NAME python_example_ladybug
        COMMAND ${Python3_EXECUTABLE}
                ${CMAKE_CURRENT_SOURCE_DIR}/examples/ladybug_convergence.py
                ${_lady} ${CMAKE_CURRENT_BINARY_DIR}/ladybug.png)
      set_tests_properties(python_example_ladybug PROPERTIES TIMEOUT 300
        ENVIRONMENT "${_env}"
        PASS_REGULAR_EXPRESSION "squared error: [0-9]+ iterations.*-> 0\\.838")
    endif()
    # `pip install .` of a copy of the checkout into a virtual environment
    # (offline: --no-index), then the same tests against what it installed
    if(NOT SBA_SANITIZE)
      add_test(NAME python_pip_install
        COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/pip_install_test.sh
                ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}
                ${CMAKE_CURRENT_BINARY_DIR}/pip-test)
      list(REMOVE_AT _env 0)   # not the build's package
      set_tests_properties(python_pip_install PROPERTIES TIMEOUT 900
        LABELS pip ENVIRONMENT "${_env}")
    endif()
  endif()
endif()
