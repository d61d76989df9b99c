# Checks that the shared library exports exactly the public interface:
# every function of include/sba.h, sba_ext.h and sba_covariance.h, and no
# other symbol; with -DMODELS=1, that libsba_models.so exports those of
# include/sba_models.h and the headers it includes (sba_bal_*.h,
# sba_euc_*.h, sba_similarity_gauge.h).
# Usage: cmake [-DMODELS=1] -DLIB=path/to/libsba.so -P check_exports.cmake
find_program(NM nm REQUIRED)
execute_process(COMMAND ${NM} -D --defined-only ${LIB}
                OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "nm failed on ${LIB}")
endif()
set(expected
  sba_motstr_levmar_x sba_mot_levmar_x sba_str_levmar_x
  sba_motstr_levmar sba_mot_levmar sba_str_levmar
  sba_Axb_QR sba_Axb_QRnoQ sba_Axb_Chol sba_Axb_LDLt sba_Axb_LU sba_Axb_SVD
  sba_Axb_BK sba_Axb_CG sba_symat_invert_LU sba_symat_invert_Chol
  sba_symat_invert_BK sba_mat_cholinv
  sba_crsm_alloc sba_crsm_free sba_crsm_elmidx sba_crsm_elmidxp
  sba_crsm_row_elmidxs sba_crsm_col_elmidxs
  sba_motstr_chkjac_x sba_mot_chkjac_x sba_str_chkjac_x
  sba_options_default sba_ext_levmar sba_stop_text sba_report
  sba_rcs_pattern sba_rcs_pattern_free
  sba_cov_options_default sba_covariance sba_covariance_free
  sba_covariance_report sba_chi2_quantile)
if(MODELS)
  set(expected
    sba_model_problem_init sba_model_problem_bal sba_model_cam_params sba_model_options_default
    sba_model_adjust sba_model_adjust_state sba_model_state_free
    sba_model_levmar sba_obs_order
    sba_bal_globs_init sba_bal_globs_free sba_bal_rotate sba_bal_rotmat
    sba_bal_project sba_bal_proj sba_bal_projac sba_bal_func sba_bal_fjac
    sba_bal_shared_init sba_bal_shared_free sba_bal_shared_func
    sba_bal_shared_fjac
    sba_bal_read sba_bal_free sba_bal_write
    sba_euc_cnp sba_euc_file_cnp sba_euc_globs_init sba_euc_globs_free
    sba_euc_quat_mult sba_euc_quat_to_rotmat sba_euc_rotmat_to_quat
    sba_euc_local_to_quat sba_euc_cam_from_file sba_euc_cam_to_file
    sba_euc_proj_motstr sba_euc_projac_motstr sba_euc_proj_mot
    sba_euc_projac_mot sba_euc_proj_str sba_euc_projac_str
    sba_euc_func_motstr sba_euc_fjac_motstr sba_euc_func_mot
    sba_euc_fjac_mot sba_euc_func_str sba_euc_fjac_str
    sba_eucio_read_calib sba_eucio_read_cameras sba_eucio_read_points
    sba_eucio_free_cameras sba_eucio_free_points sba_eucio_write_calib
    sba_eucio_write_cameras sba_eucio_write_points
    sba_bal_similarity_gauge sba_euc_similarity_gauge)
endif()
string(REPLACE "\n" ";" lines "${out}")
set(found "")
foreach(line IN LISTS lines)
  if(line MATCHES "^[0-9a-fA-F]+ ([A-Za-z]) ([^ @]+)")
    set(kind ${CMAKE_MATCH_1})
    set(sym ${CMAKE_MATCH_2})
    if(kind STREQUAL "A")   # version nodes
      continue()
    endif()
    # sanitizer runtimes interpose these in instrumented builds
    if(sym MATCHES "^(_init|_fini|__asan|__ubsan|__sanitizer|__lsan)")
      continue()
    endif()
    list(FIND expected ${sym} idx)
    if(idx EQUAL -1)
      message(SEND_ERROR "unexpected exported symbol: ${sym}")
    endif()
    list(APPEND found ${sym})
  endif()
endforeach()
foreach(sym IN LISTS expected)
  list(FIND found ${sym} idx)
  if(idx EQUAL -1)
    message(SEND_ERROR "public function not exported: ${sym}")
  endif()
endforeach()
list(LENGTH found nfound)
message(STATUS "test_exports: ${nfound} public symbols exported, no others")
