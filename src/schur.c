/*
 * schur.c: the augmented normal equations solved through the reduced
 * camera system, paper eqs. 18-23.
 *
 *   V*_i = V_i + mu I,  Y_ij = W_ij V*_i^-1,
 *   S = U* - W V*^-1 W^T:  S_jk = delta_jk U*_j - sum_i Y_ij W_ik^T   (21)
 *   S da = eps_a - sum_i Y_ij eps_b_i                                  (21)
 *   db_i = V*_i^-1 (eps_b_i - sum_j W_ij^T da_j)                       (23)
 *
 * Only the blocks S_jk with j <= k of camera pairs that share a point are
 * accumulated (upper triangle, column-major for LAPACK), and S is factored
 * by dense Cholesky (dpotrf).  Motion only (pnp == 0) makes S block
 * diagonal, structure only (cnp == 0) leaves only the V*_i: both are solved
 * block by block.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lapack.h"
#include "sba_internal.h"

int sbai_schur_alloc(const struct sbai_problem *pb, struct sbai_schur *sc)
{
  const size_t cnp = (size_t)pb->cnp, pnp = (size_t)pb->pnp;
  size_t nc;

  memset(sc, 0, sizeof *sc);
  sc->nfc = cnp ? pb->m - pb->mcon : 0;
  nc = (size_t)sc->nfc * cnp;
  if (pnp) sc->Vinv = malloc((size_t)pb->n * pnp * pnp * sizeof(double));
  if (cnp && pnp) {
    sc->Y = malloc(((size_t)pb->nvis * cnp * pnp + 1) * sizeof(double));
    sc->S = malloc((nc * nc + 1) * sizeof(double));
  } else if (cnp) {
    sc->S = malloc((cnp * cnp + 1) * sizeof(double)); /* one block */
  }
  sc->rhs = malloc((nc + 1) * sizeof(double));
  sc->tmp = malloc((2 * (cnp > pnp ? cnp : pnp) + 1) * sizeof(double));
  if ((pnp && !sc->Vinv) || (cnp && pnp && !sc->Y) || (cnp && !sc->S) ||
      !sc->rhs || !sc->tmp) {
    sbai_schur_free(sc);
    return SBA_ERROR;
  }
  return 0;
}

void sbai_schur_free(struct sbai_schur *sc)
{
  free(sc->Vinv);
  free(sc->Y);
  free(sc->S);
  free(sc->rhs);
  free(sc->tmp);
  memset(sc, 0, sizeof *sc);
}

/* y (p) = a x for a (p x q) row-major */
static void matvec(double *y, const double *a, const double *x, int p, int q)
{
  int r, c;
  for (r = 0; r < p; ++r) {
    double s = 0.0;
    for (c = 0; c < q; ++c) s += a[r * q + c] * x[c];
    y[r] = s;
  }
}

/* solve the k x k SPD system a x = b in place of b; a (row-major) is
   destroyed.  0 or -1 */
static int spd_solve_small(double *a, double *b, int k)
{
  int r, t;
  if (sbai_chol_lower(a, k)) return -1;
  for (r = 0; r < k; ++r) { /* L y = b */
    double s = b[r];
    for (t = 0; t < r; ++t) s -= a[r * k + t] * b[t];
    b[r] = s / a[r * k + r];
  }
  for (r = k - 1; r >= 0; --r) { /* L^T x = y */
    double s = b[r];
    for (t = r + 1; t < k; ++t) s -= a[t * k + r] * b[t];
    b[r] = s / a[r * k + r];
  }
  return 0;
}

int sbai_schur_solve(const struct sbai_problem *pb,
                     const struct sbai_normal *ne, double mu,
                     struct sbai_schur *sc, double *dp)
{
  const int cnp = pb->cnp, pnp = pb->pnp, m = pb->m, n = pb->n;
  const int mcon = pb->mcon, ncon = pb->ncon, nfc = sc->nfc;
  const size_t ucnt = (size_t)cnp * cnp, vcnt = (size_t)pnp * pnp;
  const size_t wcnt = (size_t)cnp * pnp, nc = (size_t)nfc * cnp;
  const double *ga = ne->g, *gb = ne->g + (size_t)m * cnp;
  double *da = dp, *db = dp + (size_t)m * cnp;
  int i, j, k, k2, a, b, t;
  size_t q;

  memset(dp, 0, pb->nparams * sizeof(double));

  /* V*_i^-1 for the free points */
  for (i = ncon; pnp && i < n; ++i) {
    double *Vi = sc->Vinv + (size_t)i * vcnt;
    memcpy(Vi, ne->V + (size_t)i * vcnt, vcnt * sizeof(double));
    for (a = 0; a < pnp; ++a) Vi[a * pnp + a] += mu;
    if (sbai_spd_inverse(Vi, pnp)) return 1;
  }

  if (!cnp) { /* structure only: db_i = V*_i^-1 eps_b_i */
    for (i = ncon; i < n; ++i)
      matvec(db + (size_t)i * pnp, sc->Vinv + (size_t)i * vcnt,
             gb + (size_t)i * pnp, pnp, pnp);
    goto check;
  }

  if (!pnp) { /* motion only: S = U*, block diagonal */
    for (j = mcon; j < m; ++j) {
      memcpy(sc->S, ne->U + (size_t)j * ucnt, ucnt * sizeof(double));
      for (a = 0; a < cnp; ++a) sc->S[a * cnp + a] += mu;
      memcpy(da + (size_t)j * cnp, ga + (size_t)j * cnp,
             (size_t)cnp * sizeof(double));
      if (spd_solve_small(sc->S, da + (size_t)j * cnp, cnp)) return 1;
    }
    goto check;
  }

  /* Y_ij = W_ij V*_i^-1 */
  for (k = 0; k < pb->nvis; ++k) {
    const int ii = pb->meas_pt[k];
    const double *Vi, *Wk;
    double *Yk;
    if (pb->meas_cam[k] < mcon || ii < ncon) continue;
    Vi = sc->Vinv + (size_t)ii * vcnt;
    Wk = ne->W + (size_t)k * wcnt;
    Yk = sc->Y + (size_t)k * wcnt;
    for (a = 0; a < cnp; ++a)
      for (b = 0; b < pnp; ++b) {
        double s = 0.0;
        for (t = 0; t < pnp; ++t) s += Wk[a * pnp + t] * Vi[t * pnp + b];
        Yk[a * pnp + b] = s;
      }
  }

  /* S := U* on the diagonal blocks, 0 elsewhere; rhs := eps_a */
  memset(sc->S, 0, nc * nc * sizeof(double));
  for (j = mcon; j < m; ++j) {
    const double *Uj = ne->U + (size_t)j * ucnt;
    const size_t off = (size_t)(j - mcon) * cnp;
    for (a = 0; a < cnp; ++a)
      for (b = a; b < cnp; ++b)
        sc->S[(off + a) + (off + b) * nc] = Uj[a * cnp + b] + (a == b ? mu : 0.0);
  }
  memcpy(sc->rhs, ga + (size_t)mcon * cnp, nc * sizeof(double));

  /* S_jk -= Y_ij W_ik^T over each free point's pairs of free cameras j <= k;
     rhs_j -= Y_ij eps_b_i */
  for (i = ncon; i < n; ++i) {
    const int k0 = pb->idx.rowptr[i], k1 = pb->idx.rowptr[i + 1];
    const double *gbi = gb + (size_t)i * pnp;
    for (k = k0; k < k1; ++k) {
      const int fj = pb->idx.colidx[k] - mcon;
      const double *Yk = sc->Y + (size_t)k * wcnt;
      if (fj < 0) continue;
      for (a = 0; a < cnp; ++a) {
        double s = 0.0;
        for (t = 0; t < pnp; ++t) s += Yk[a * pnp + t] * gbi[t];
        sc->rhs[(size_t)fj * cnp + a] -= s;
      }
      for (k2 = k; k2 < k1; ++k2) {
        const int fk = pb->idx.colidx[k2] - mcon;
        const double *Wk2 = ne->W + (size_t)k2 * wcnt;
        double *Sjk;
        if (fk < 0) continue;
        Sjk = sc->S + (size_t)fj * cnp + (size_t)fk * cnp * nc;
        for (b = 0; b < cnp; ++b)
          for (a = 0; a < cnp; ++a) {
            double s = 0.0;
            for (t = 0; t < pnp; ++t) s += Yk[a * pnp + t] * Wk2[b * pnp + t];
            Sjk[a + (size_t)b * nc] -= s;
          }
      }
    }
  }

  /* S da = rhs by dense Cholesky (nothing to solve when every camera is
     fixed) */
  if (nc > 0) {
    const int ncn = (int)nc, one = 1;
    int info = 0;
    dpotrf_("U", &ncn, sc->S, &ncn, &info, 1);
    if (info != 0) return 1;
    dpotrs_("U", &ncn, &one, sc->S, &ncn, sc->rhs, &ncn, &info, 1);
    if (info != 0) return 1;
    memcpy(da + (size_t)mcon * cnp, sc->rhs, nc * sizeof(double));
  }

  /* back substitution, eq. 23 */
  for (i = ncon; i < n; ++i) {
    double *r = sc->tmp;
    memcpy(r, gb + (size_t)i * pnp, (size_t)pnp * sizeof(double));
    for (k = pb->idx.rowptr[i]; k < pb->idx.rowptr[i + 1]; ++k) {
      const int jj = pb->idx.colidx[k];
      const double *Wk = ne->W + (size_t)k * wcnt, *daj;
      if (jj < mcon) continue;
      daj = da + (size_t)jj * cnp;
      for (b = 0; b < pnp; ++b) {
        double s = 0.0;
        for (a = 0; a < cnp; ++a) s += Wk[a * pnp + b] * daj[a];
        r[b] -= s;
      }
    }
    matvec(db + (size_t)i * pnp, sc->Vinv + (size_t)i * vcnt, r, pnp, pnp);
  }

check:
  for (q = 0; q < pb->nparams; ++q)
    if (!isfinite(dp[q])) return 1;
  return 0;
}
