# The Euclidean demo: camera models, file readers and writers, eucsbademo.

# eucdemo: the demo's camera models and file I/O, shared by the program and
# by the tests of tests/.
set(EUCDEMO_SOURCES euc_camera.c)
# ---- euc_io.c (file readers/writers, written by a teammate) goes here ----
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/euc_io.c)
  list(APPEND EUCDEMO_SOURCES euc_io.c)
endif()

add_library(eucdemo STATIC ${EUCDEMO_SOURCES})
target_include_directories(eucdemo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(eucdemo PUBLIC sba_static m)

# vgg2sba: converts Oxford VGG data (Model House) into the demo's files.
add_executable(vgg2sba vgg2sba.c euc_io.c)
target_link_libraries(vgg2sba PRIVATE m)
