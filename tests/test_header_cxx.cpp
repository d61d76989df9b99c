// The public header compiles as C++ with C linkage, and every function has
// exactly the sba 1.6 signature: each is assigned to a pointer of the
// documented type, which fails to compile on any mismatch.
#include "sba.h"
#include "sba_ext.h" // the extended interface compiles as C++ too
#include "sba_covariance.h" // and the covariance's
#include "sba_models.h" // and the camera models' headers

#include <cstdio>
#include <cstring>

typedef void (*func_t)(double *, struct sba_crsm *, int *, int *, double *,
                       void *);
typedef void (*fjac_t)(double *, struct sba_crsm *, int *, int *, double *,
                       void *);

int main()
{
  int (*motstr_x)(const int, const int, const int, const int, char *,
                  double *, const int, const int, double *, double *,
                  const int, func_t, fjac_t, void *, const int, const int,
                  const double *, double *) = sba_motstr_levmar_x;
  int (*mot_x)(const int, const int, const int, char *, double *, const int,
               double *, double *, const int, func_t, fjac_t, void *,
               const int, const int, const double *, double *) =
      sba_mot_levmar_x;
  int (*str_x)(const int, const int, const int, char *, double *, const int,
               double *, double *, const int, func_t, fjac_t, void *,
               const int, const int, const double *, double *) =
      sba_str_levmar_x;
  int (*motstr)(const int, const int, const int, const int, char *, double *,
                const int, const int, double *, double *, const int,
                void (*)(int, int, double *, double *, double *, void *),
                void (*)(int, int, double *, double *, double *, double *,
                         void *),
                void *, const int, const int, const double *, double *) =
      sba_motstr_levmar;
  int (*mot)(const int, const int, const int, char *, double *, const int,
             double *, double *, const int,
             void (*)(int, int, double *, double *, void *),
             void (*)(int, int, double *, double *, void *), void *,
             const int, const int, const double *, double *) = sba_mot_levmar;
  int (*str)(const int, const int, const int, char *, double *, const int,
             double *, double *, const int,
             void (*)(int, int, double *, double *, void *),
             void (*)(int, int, double *, double *, void *), void *,
             const int, const int, const double *, double *) = sba_str_levmar;
  int (*axb[])(double *, double *, double *, int, int) = {
      sba_Axb_QR, sba_Axb_QRnoQ, sba_Axb_Chol, sba_Axb_LDLt,
      sba_Axb_LU, sba_Axb_SVD,   sba_Axb_BK};
  int (*cg)(double *, double *, double *, int, int, double, int, int) =
      sba_Axb_CG;
  int (*inv[])(double *, int) = {sba_symat_invert_LU, sba_symat_invert_Chol,
                                 sba_symat_invert_BK};
  int (*cholinv)(double *, double *, int) = sba_mat_cholinv;
  void (*alloc)(struct sba_crsm *, int, int, int) = sba_crsm_alloc;
  void (*cfree)(struct sba_crsm *) = sba_crsm_free;
  int (*elmidx)(struct sba_crsm *, int, int) = sba_crsm_elmidx;
  int (*elmidxp)(struct sba_crsm *, int, int, int, int) = sba_crsm_elmidxp;
  int (*rowidx)(struct sba_crsm *, int, int *, int *) = sba_crsm_row_elmidxs;
  int (*colidx)(struct sba_crsm *, int, int *, int *) = sba_crsm_col_elmidxs;
  void (*chk_ms)(func_t, fjac_t, double *, struct sba_crsm *, int *, int *,
                 int, int, int, int, int, void *, void *) =
      sba_motstr_chkjac_x;
  void (*chk_m)(func_t, fjac_t, double *, struct sba_crsm *, int *, int *,
                int, int, int, void *, void *) = sba_mot_chkjac_x;
  void (*chk_s)(func_t, fjac_t, double *, struct sba_crsm *, int *, int *,
                int, int, int, void *, void *) = sba_str_chkjac_x;
  const void *all[] = {(const void *)motstr_x, (const void *)mot_x,
                       (const void *)str_x,    (const void *)motstr,
                       (const void *)mot,      (const void *)str,
                       (const void *)axb[0],   (const void *)cg,
                       (const void *)inv[0],   (const void *)cholinv,
                       (const void *)alloc,    (const void *)cfree,
                       (const void *)elmidx,   (const void *)elmidxp,
                       (const void *)rowidx,   (const void *)colidx,
                       (const void *)chk_ms,   (const void *)chk_m,
                       (const void *)chk_s};
  for (unsigned k = 0; k < sizeof all / sizeof all[0]; ++k)
    if (!all[k]) {
      std::printf("test_header_cxx: function %u missing\n", k);
      return 1;
    }
  // constants with sba 1.6's values
  if (SBA_OPTSSZ != 5 || SBA_INFOSZ != 10 || SBA_ERROR != -1 ||
      SBA_INIT_MU != 1E-03 || SBA_STOP_THRESH != 1E-12 ||
      SBA_CG_NOPREC != 0 || SBA_CG_JACOBI != 1 || SBA_CG_SSOR != 2 ||
      SBA_MIN_DELTA != 1E-06 || SBA_DELTA_SCALE != 1E-04) {
    std::printf("test_header_cxx: a constant differs from sba 1.6\n");
    return 1;
  }
  // sba_covariance.h: declared, linked, callable from C++
  {
    struct sba_cov_options co;
    struct sba_covariance cov;
    sba_cov_options_default(&co);
    if (co.cameras != SBA_COV_ALL || co.gauge != SBA_GAUGE_FIXED ||
        sba_covariance(NULL, NULL, NULL, &co, &cov) != SBA_ERROR ||
        sba_covariance_report(NULL, NULL, 0) != 0 ||
        !(sba_chi2_quantile(0.5, 2.0) > 1.38 &&
          sba_chi2_quantile(0.5, 2.0) < 1.39)) {
      std::printf("test_header_cxx: sba_covariance.h misbehaves\n");
      return 1;
    }
    sba_covariance_free(&cov);
  }
  // sba_models.h: the one-call adjustment refuses a NULL problem
  int (*madj)(struct sba_model_problem *, const struct sba_options *,
              struct sba_result *) = sba_model_adjust;
  struct sba_options quiet;
  sba_options_default(&quiet);
  quiet.message = [](int, const char *, void *) {};
  if (madj(NULL, &quiet, NULL) != SBA_ERROR) {
    std::printf("test_header_cxx: sba_model_adjust accepted NULL\n");
    return 1;
  }
  // sba_ext.h: the pattern of the reduced camera system
  int (*rcs)(const struct sba_problem *, const struct sba_options *,
             struct sba_rcs_pattern *) = sba_rcs_pattern;
  void (*rcs_free)(struct sba_rcs_pattern *) = sba_rcs_pattern_free;
  struct sba_rcs_pattern pat;
  if (rcs(NULL, NULL, NULL) != SBA_ERROR) {
    std::printf("test_header_cxx: sba_rcs_pattern accepted NULL\n");
    return 1;
  }
  std::memset(&pat, 0, sizeof pat);
  rcs_free(&pat);
  struct sba_crsm sm;
  sba_crsm_alloc(&sm, 2, 3, 2);
  if (!sm.val || !sm.colidx || !sm.rowptr || sm.nr != 2 || sm.nc != 3 ||
      sm.nnz != 2) {
    std::printf("test_header_cxx: sba_crsm_alloc failed\n");
    return 1;
  }
  sba_crsm_free(&sm);
  std::printf("test_header_cxx: all checks passed (%s)\n", SBA_VERSION);
  return 0;
}
