# The Euclidean demo: camera models, file readers and writers, eucsbademo.

# eucsbademo: the command-line program (docs: ../shared/docs/demo-spec.md).
add_executable(eucsbademo eucsbademo.c sparsity_svg.c covariance_out.c
               shared_model.c trace_csv.c)
target_link_libraries(eucsbademo PRIVATE sba_models_static)
install(TARGETS eucsbademo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# vgg2sba: converts Oxford VGG data (Model House) into the demo's files.
add_executable(vgg2sba vgg2sba.c ${PROJECT_SOURCE_DIR}/models/euc_io.c
               ${PROJECT_SOURCE_DIR}/models/text_file.c
               ${PROJECT_SOURCE_DIR}/models/euc_camera.c)
target_include_directories(vgg2sba PRIVATE ${PROJECT_SOURCE_DIR}/include
                           ${PROJECT_SOURCE_DIR}/models)
target_link_libraries(vgg2sba PRIVATE m)

# Regression runs of eucsbademo on sba 1.6's demo sequences (when the shared
# data is beside the checkout): the final and initial mean squared errors
# must be those of sba 1.6's table (../shared/data/README.md), and the
# reason one that sba 1.6 gives on these runs: 2 (small dp, its README's)
# or 4 (no verifiable reduction left, its ATLAS runs').
if(SBA_BUILD_TESTS)
  enable_testing()
  set(EUCDEMO_DATA "${PROJECT_SOURCE_DIR}/../shared/data/sba-demo")
  function(eucdemo_run name final initial)
    add_test(NAME ${name} COMMAND eucsbademo ${ARGN}
             WORKING_DIRECTORY ${EUCDEMO_DATA})
    set_tests_properties(${name} PROPERTIES TIMEOUT 300
      PASS_REGULAR_EXPRESSION "reason [24], error ${final} \\[initial ${initial}\\]")
  endfunction()
  if(EXISTS "${EUCDEMO_DATA}/54camsvarKD.txt")
    eucdemo_run(eucsbademo_7cams "0\\.675396" "19\\.0947"
                7cams.txt 7pts.txt calib.txt)
    eucdemo_run(eucsbademo_9cams "0\\.619559" "8\\.17604"
                9cams.txt 9pts.txt calib.txt)
    eucdemo_run(eucsbademo_54cams "0\\.176473" "2\\.14707"
                54cams.txt 54pts.txt calib.txt)
    eucdemo_run(eucsbademo_54camsvarK "0\\.134928" "2\\.14707"
                54camsvarK.txt 54pts.txt)
    eucdemo_run(eucsbademo_54camsvarKD "0\\.128779" "2\\.14707"
                54camsvarKD.txt 54pts.txt)
    eucdemo_run(eucsbademo_7cams_simple "0\\.675396" "19\\.0947"
                --simple 7cams.txt 7pts.txt calib.txt)
  endif()
  # the BAL path of the command line, on Ladybug (the final error of
  # test_bal_ladybug_ext, with --bal's defaults: Ceres' 0.838132 to the
  # printed digits but the last; the default stagnation stop ends it after
  # 28 iterations, reason 10, instead of 32, reason 4)
  set(EUCDEMO_BAL "${PROJECT_SOURCE_DIR}/../shared/data/bal/problem-49-7776-pre.txt")
  if(EXISTS "${EUCDEMO_BAL}")
    add_test(NAME eucsbademo_bal_ladybug COMMAND eucsbademo --bal ${EUCDEMO_BAL})
    set_tests_properties(eucsbademo_bal_ladybug PROPERTIES TIMEOUT 300
      PASS_REGULAR_EXPRESSION "in [23][0-9] iter, reason (4|9|10), error 0\\.8381[0-3][0-9]* \\[initial 53\\.4442\\]")
    # one (f, k1, k2) for all 49 cameras: Ceres' optimum with one shared
    # intrinsics block (ceres_compare --shared-intrinsics: error 1.02144, f
    # 402.67868), by --shared-intrinsics and by a groups file of zeros
    string(REPEAT "0\n" 49 _zeros)
    file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/ladybug-one-group.txt" "# one group\n${_zeros}")
    file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/ladybug-short-groups.txt" "0 0 0\n")
    add_test(NAME eucsbademo_bal_ladybug_shared
             COMMAND eucsbademo --bal ${EUCDEMO_BAL} --shared-intrinsics)
    add_test(NAME eucsbademo_bal_ladybug_groups
             COMMAND eucsbademo --bal ${EUCDEMO_BAL} --intrinsics-groups
                     ${CMAKE_CURRENT_BINARY_DIR}/ladybug-one-group.txt)
    set_tests_properties(eucsbademo_bal_ladybug_shared
      eucsbademo_bal_ladybug_groups PROPERTIES TIMEOUT 300
      PASS_REGULAR_EXPRESSION "Shared intrinsics 0 \\(49 cameras\\): f 402\\.678[0-9]*.*\nSBA returned [0-9]+ in [0-9]+ iter, reason (2|4|9|10), error 1\\.0214[0-9]* \\[initial 75\\.7877\\]")
    add_test(NAME eucsbademo_bal_short_groups
             COMMAND eucsbademo --bal ${EUCDEMO_BAL} --intrinsics-groups
                     ${CMAKE_CURRENT_BINARY_DIR}/ladybug-short-groups.txt)
    set_tests_properties(eucsbademo_bal_short_groups PROPERTIES
      PASS_REGULAR_EXPRESSION "ladybug-short-groups.txt: 3 group numbers for 49 cameras")
  endif()
  add_test(NAME eucsbademo_bad_usage COMMAND eucsbademo --no-such-option a b)
  set_tests_properties(eucsbademo_bad_usage PROPERTIES WILL_FAIL TRUE)
endif()
