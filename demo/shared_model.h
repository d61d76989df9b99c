/*
 * shared_model.h: a camera model whose intrinsics are shared by groups of
 * cameras (sba_ext.h's shared blocks), made from a model with
 * intrinsics per camera (bal_camera.h's, euc_camera.h's).
 *
 * The per-camera model has cf parameters per camera, of which gk are the
 * intrinsics at column intr_at and cf - gk the pose at column pose_at.
 * Shared: camera j keeps its pose (cnp = cf - gk) and group h holds one
 * set of intrinsics (gnp = gk) for every camera of the group; a camera of
 * group -1 keeps the intrinsics it was given, held.  The parameter vector
 * p = (poses, points, the groups' intrinsics): m*cnp + n*pnp + ng*gk
 * (pnp 3, or 0 for motion only: the per-camera model's callbacks then take
 * the points from their adata, as euc_camera.h's motion-only ones do).
 *
 * The callbacks lay p out for the per-camera model and call its expert
 * callbacks, then split each Jacobian block (cf + pnp columns) into A_ij
 * (the pose's), B_ij and C_ij (the intrinsics'), in the layout of
 * sba_ext.h: nvis (A, B) blocks, then nvis C blocks, which take exactly
 * the room of the per-camera blocks, so the split is made in place.
 * One struct must not serve two adjustments at once.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SHARED_MODEL_H
#define SHARED_MODEL_H

#include "sba.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef void (*shared_cb)(double *p, struct sba_crsm *idxij, int *rcidxs,
                          int *rcsubs, double *out, void *adata);

struct shared_model {
  int n, m, nvis, ng;
  int cf, gk, pose_at, intr_at, pnp, mnp;
  shared_cb func, fjac; /* the per-camera model's */
  void *adata;          /* theirs */
  int *group;  /* m: the camera's group, or -1 */
  double *p;   /* m*(cf-gk) + n*pnp + ng*gk: the shared problem's */
  double *own; /* m*gk: the intrinsics given, for cameras of group -1 */
  double *pf;  /* scratch: m*cf + n*pnp, the per-camera layout */
  double *cscr; /* scratch: nvis*mnp*gk, the C blocks */
  double *jfull; /* NULL, or (shared_model_hold) the per-camera blocks */
};

/* Sets s up from the per-camera parameters pfull (m*cf, then n*pnp point
   parameters) and nvis measurements of mnp numbers: group NULL puts every
   camera in group 0 (ng = 1), else group[j] in -1 .. ng-1.  Each group's
   intrinsics start at the mean of its cameras' (an empty group: the mean
   of all).  0, or -1 (bad arguments, out of memory; s empty). */
int shared_model_init(struct shared_model *s, int n, int m, int nvis,
                      int mnp, int cf, int gk, int pose_at, int intr_at,
                      int pnp, const double *pfull, const int *group, int ng,
                      shared_cb func, shared_cb fjac, void *adata);
void shared_model_free(struct shared_model *s);
/* pfull := s->p in the per-camera layout (each camera with its group's
   intrinsics) */
void shared_model_store(const struct shared_model *s, double *pfull);
/* For a problem of ng = 0 on s->p's first m*cnp + n*pnp numbers (the
   groups' intrinsics held at their values in s->p: a benchmark's
   baseline): the callbacks read the intrinsics from s->p, and fjac writes
   no C blocks, the per-camera blocks going to scratch first.  0 or -1
   (out of memory). */
int shared_model_hold(struct shared_model *s);
/* cnp for sba_problem: cf - gk */
int shared_model_cnp(const struct shared_model *s);

/* the expert callbacks (adata: the struct shared_model) */
void shared_model_func(double *p, struct sba_crsm *idxij, int *rcidxs,
                       int *rcsubs, double *hx, void *adata);
void shared_model_fjac(double *p, struct sba_crsm *idxij, int *rcidxs,
                       int *rcsubs, double *jac, void *adata);

/* Reads one group number per camera (integers separated by white space,
   -1 for none; '#' starts a comment to the end of the line) from path
   into a malloc'ed array of m (*groups) and their count, max + 1 (*ng).
   0, or -1 with a message "path:line: ..." in err. */
int shared_groups_read(const char *path, int m, int **groups, int *ng,
                       char *err, size_t errsz);

#ifdef __cplusplus
}
#endif

#endif /* SHARED_MODEL_H */
