# eucdemo: the camera models and file I/O, shared by eucsbademo and by the
# tests of tests/.
set(EUCDEMO_SOURCES euc_camera.c euc_io.c bal_camera.c bal_io.c text_file.c
                    similarity_gauge.c)

add_library(eucdemo STATIC ${EUCDEMO_SOURCES})
target_include_directories(eucdemo PUBLIC ${PROJECT_SOURCE_DIR}/include
                           ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(eucdemo PUBLIC sba_static m)
