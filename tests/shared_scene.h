/*
 * shared_scene.h: the tests' synthetic scene with parameters shared by
 * several cameras (sba_ext.h's ng, gnp, cam_group): intrinsics K = (f,
 * cx, cy) common to groups of cameras, over synth_scene.c's poses and
 * points, the measurements made again with each group's K.  The model
 * x = f q + (cx, cy), q the normalized projection of synth_proj, with its
 * analytic Jacobian blocks A_ij, B_ij, C_ij = dx/dK.  Used by test_shared
 * and test_covariance_shared.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef SHARED_SCENE_H
#define SHARED_SCENE_H

#include "sba_ext.h"
#include "synth_scene.h"

#define GNP 3

struct shared_model {
  const synth_scene *sc;
  int mot;           /* motion only: the points from pts */
  const double *pts; /* n*3 (motion only) */
  const int *group;  /* m */
  int ng;
  int nvis;
  int nan_c;         /* fjac: a NaN in a C block of the last group */
};

/* The test's problem: the scene's poses and points, group[j] = j % ng
   (camera m-1 of none when none), K_h = (800 (1 + 0.05 h), 320 + 7 h, 240
   - 5 h).  ptrue, pstart: the parameters (true; start: the scene's
   perturbed poses and points, K wrong), x: the measurements. */
struct shared_setup {
  synth_scene sc;
  struct shared_model md;
  int *group, ng, mot;
  double *ptrue, *pstart, *x, *pts;
  size_t plen;
  int *obs_ptr, *obs_cam;
};

/* x (2) and, with A non-NULL, A (2x6), B (2x3, may be NULL) and C (2x3)
   of camera a, point b and intrinsics g */
void shared_project(const double *a, const double *b, const double *g,
                    double *x, double *A, double *B, double *C);
/* the callbacks of sba_ext.h (adata: struct shared_model) */
void shared_func(double *p, struct sba_crsm *idx, int *ri, int *rs,
                 double *hx, void *adata);
void shared_fjac(double *p, struct sba_crsm *idx, int *ri, int *rs,
                 double *jac, void *adata);
/* n points, m cameras, ng groups (group[j] = j % ng; camera m-1 of none
   when none), motion only when mot, noise on the measurements: 0 or -1 */
int shared_setup_make(struct shared_setup *s, int n, int m, int ng, int none,
                      int mot, double noise, unsigned long long seed);
void shared_setup_free(struct shared_setup *s);
/* the problem of s (analytic Jacobians, or finite differences) */
void shared_problem(struct shared_setup *s, struct sba_problem *pr,
                    int analytic);

#endif /* SHARED_SCENE_H */
