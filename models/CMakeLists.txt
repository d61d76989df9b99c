# libsba_models (include/sba_models.h): the camera models of eucsbademo
# with their analytic Jacobians, the readers and writers of sba's text
# files and of BAL files, and the one-call adjustment of such problems on
# top of sba_ext_levmar.  Installed beside libsba (cmake/sbaInstall.cmake:
# sba::models, sba::models_static, sba_models.pc); eucsbademo, the tests
# and the Python package (python/) use it.
set(SBA_MODELS_SOURCES
  euc_camera.c
  euc_io.c
  bal_camera.c
  bal_io.c
  text_file.c
  similarity_gauge.c
  obs_order.c
  model_adjust.c
)

add_library(sba_models_objects OBJECT ${SBA_MODELS_SOURCES})
set_target_properties(sba_models_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(sba_models_objects PRIVATE
  ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})

add_library(sba_models SHARED $<TARGET_OBJECTS:sba_models_objects>)
target_include_directories(sba_models PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(sba_models PUBLIC sba PRIVATE m)
set_target_properties(sba_models PROPERTIES
  EXPORT_NAME models
  # libsba.so beside it, wherever the prefix is moved
  INSTALL_RPATH "$ORIGIN"
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/libsba_models.map)
target_link_options(sba_models PRIVATE
  "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/libsba_models.map")

add_library(sba_models_static STATIC $<TARGET_OBJECTS:sba_models_objects>)
target_include_directories(sba_models_static PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(sba_models_static PUBLIC sba_static m)
set_target_properties(sba_models_static PROPERTIES
  EXPORT_NAME models_static OUTPUT_NAME sba_models)

# The tests of tests/ also reach the internal text_file.h.
add_library(sba_models_internal INTERFACE)
target_include_directories(sba_models_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sba_models_internal INTERFACE sba_models_static)
