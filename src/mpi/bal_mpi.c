/*
 * bal_mpi.c: a BAL file ("Bundle Adjustment in the Large", sba_bal_io.h)
 * read and written by all the ranks of a communicator, each handling
 * about 1/P of it, never the whole problem on one rank (sba_mpi.h;
 * docs/distributed.md section 1):
 *
 * - reading: every rank reads the header line, then the byte range
 *   [start_r, start_{r+1}) of the body, start_r being the first line
 *   beginning at or after (size - header) r / P; the counts of lines and of
 *   numbers before each range (MPI_Exscan) tell which numbers are
 *   observations (4 a line, one line each) and which parameters (any
 *   layout), and the line of each message;
 * - partition: the cameras are cut into P runs of consecutive indices of
 *   about equal observation counts (design option 1, "contiguous
 *   segments"; the counts per camera are summed over the ranks); each
 *   point goes to the rank owning its first camera.  Observations and
 *   point parameters go first to the point's "home" rank (points in P
 *   equal runs of indices), which finds each point's owner, and from there
 *   to the owner (MPI_Alltoallv); camera parameters go to their owner, and
 *   from there to the ranks holding ghost copies;
 * - writing: one file by MPI-IO, every rank writing the observation lines
 *   it read, the cameras it owns and the points of its home run at offsets
 *   from MPI_Exscan, in the file's order, numbers formatted as
 *   sba_bal_write formats them.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sba_internal.h"
#include "sba_mpi.h"
#include "text_file.h"

struct obs_rec { /* an observation on its way */
  int cam, pt;
  long line;
  double x, y;
};
struct val_rec { /* a parameter on its way: its index in the file's p */
  long q;
  double v;
};
struct pt_rec { /* a point's parameters */
  long pt;
  double X[3];
};

struct reader {
  MPI_Comm comm;
  int rank, size;
  const char *path;
  char *err;
  size_t errsz;
  long m, n, nobs;
};

/* ok on every rank; else the first failing rank's message into rank 0's
   err */
static int agree(struct reader *rd, int ok)
{
  int first = ok ? rd->size : rd->rank, who = rd->size;
  MPI_Allreduce(&first, &who, 1, MPI_INT, MPI_MIN, rd->comm);
  if (who == rd->size) return 1;
  if (who != 0) {
    char buf[512];
    memset(buf, 0, sizeof buf);
    if (rd->rank == who && rd->err)
      snprintf(buf, sizeof buf, "%s", rd->err);
    if (rd->rank == who) MPI_Send(buf, (int)sizeof buf, MPI_CHAR, 0, 17, rd->comm);
    if (rd->rank == 0) {
      MPI_Recv(buf, (int)sizeof buf, MPI_CHAR, who, 17, rd->comm,
               MPI_STATUS_IGNORE);
      if (rd->err && rd->errsz) snprintf(rd->err, rd->errsz, "%s", buf);
    }
  }
  return 0;
}

/* the message "out of memory" on this rank: 0 (not ok) */
static int nomem(struct reader *rd)
{
  sbai_textfile_fail(rd->err, rd->errsz, rd->path, 0, "out of memory");
  return 0;
}

/* records grouped by destination (cnt[r] of them for rank r, in order)
   sent to their ranks; *out (malloc'ed) and *nout what this rank gets.
   0, or -1 out of memory (then on this rank only: callers agree) */
static int exchange(struct reader *rd, const void *send, const int *cnt,
                    size_t rec, void **out, long *nout)
{
  const int P = rd->size;
  int *rcnt = malloc(4 * (size_t)P * sizeof(int)), r, ok = 1;
  int *sdis, *rdis;
  long tot = 0;
  MPI_Datatype t;
  *out = NULL;
  *nout = 0;
  if (!rcnt) ok = nomem(rd);
  if (!agree(rd, ok)) {
    free(rcnt);
    return -1;
  }
  sdis = rcnt + P, rdis = sdis + P;
  MPI_Alltoall((void *)cnt, 1, MPI_INT, rcnt, 1, MPI_INT, rd->comm);
  for (r = 0; r < P; ++r) {
    sdis[r] = r ? sdis[r - 1] + cnt[r - 1] : 0;
    rdis[r] = (int)tot;
    tot += rcnt[r];
  }
  if (tot > INT_MAX)
    ok = sbai_textfile_fail(rd->err, rd->errsz, rd->path, 0, "a rank "
                            "receives 2^31 records or more: use more ranks") + 1;
  else if (!(*out = malloc(((size_t)tot + 1) * rec)))
    ok = nomem(rd);
  if (!agree(rd, ok)) {
    free(*out);
    *out = NULL;
    free(rcnt);
    return -1;
  }
  MPI_Type_contiguous((int)rec, MPI_BYTE, &t);
  MPI_Type_commit(&t);
  MPI_Alltoallv((void *)send, (int *)cnt, sdis, t, *out, rcnt, rdis, t,
                rd->comm);
  MPI_Type_free(&t);
  *nout = tot;
  free(rcnt);
  return 0;
}

/* the rank of the home run of point i, and its first point */
static int home_of(const struct reader *rd, long i)
{
  return (int)(i * rd->size / rd->n);
}
static long home_first(const struct reader *rd, int r)
{
  return (r * rd->n + rd->size - 1) / rd->size;
}

/* ---- reading one's byte range ---- */

/* the first line starting at or after offset a (>= body), or size */
static long line_start(FILE *f, long a, long body, long size)
{
  int ch;
  if (a <= body) return body;
  if (a >= size) return size;
  if (fseek(f, a - 1, SEEK_SET) != 0) return -1;
  for (;;) {
    ch = getc(f);
    if (ch == EOF) return size;
    if (ch == '\n') return ftell(f);
  }
}

static int is_sp(char ch)
{
  return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\v' || ch == '\f' ||
         ch == '\n';
}

/* the header: three counts on the first line; *body its end */
static int read_header(struct reader *rd, FILE *f, long *body)
{
  char line[256], *e, *s;
  long v[3];
  int k;
  if (!fgets(line, sizeof line, f))
    return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 1,
                              "expected the header 'ncams npoints nobs', "
                              "found the end of the file");
  if (!strchr(line, '\n') && !feof(f))
    return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 1,
                              "expected the header 'ncams npoints nobs' on "
                              "one line of at most %d bytes",
                              (int)sizeof line - 2);
  line[strcspn(line, "\r\n")] = '\0';
  for (s = line, k = 0; k < 3; ++k) {
    errno = 0;
    v[k] = strtol(s, &e, 10);
    if (e == s || errno || v[k] < 1 || v[k] >= (1L << 30) ||
        (*e && !is_sp(*e)))
      return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 1,
                                "expected three counts in 1..2^30-1 (ncams "
                                "npoints nobs), found '%.60s'", line);
    s = e;
  }
  while (*s && is_sp(*s)) ++s;
  if (*s)
    return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 1,
                              "expected the end of the header line, found "
                              "'%.40s'", s);
  if ((double)v[0] * (double)v[1] < (double)v[2])
    return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 1,
                              "expected at most ncams*npoints = %.0f "
                              "observations, found %ld",
                              (double)v[0] * (double)v[1], v[2]);
  rd->m = v[0], rd->n = v[1], rd->nobs = v[2];
  *body = ftell(f);
  return 0;
}

/* what one rank read: its observations (file order) and parameters */
struct chunk {
  long obs0, nob;        /* observations obs0 .. obs0+nob-1 */
  struct obs_rec *ob;
  long q0, nq;           /* parameters q0 .. q0+nq-1 of the file's p */
  double *qv;
};

static int parse_chunk(struct reader *rd, char *buf, size_t len,
                       struct chunk *ch)
{
  long lines = 0, toks = 0, io[2], pre[2] = {0, 0}, line, t, nparam;
  size_t a;
  int in = 0, field;
  char *s, *e;
  for (a = 0; a < len; ++a) { /* numbers and lines of the range */
    if (buf[a] == '\n') ++lines;
    if (!is_sp(buf[a]) && !in) ++toks;
    in = !is_sp(buf[a]);
  }
  if (len && buf[len - 1] != '\n') ++lines; /* the last, unterminated */
  io[0] = lines, io[1] = toks;
  MPI_Exscan(io, pre, 2, MPI_LONG, MPI_SUM, rd->comm);
  if (rd->rank == 0) pre[0] = pre[1] = 0;
  nparam = 9 * rd->m + 3 * rd->n;
  /* what this rank's numbers are */
  t = pre[1]; /* body numbers before this range */
  ch->obs0 = t < 4 * rd->nobs ? (t + 3) / 4 : rd->nobs;
  ch->q0 = t > 4 * rd->nobs ? t - 4 * rd->nobs : 0;
  ch->nob = 0, ch->nq = 0;
  {
    const long tend = t + toks;
    const long o1 = tend < 4 * rd->nobs ? tend / 4 : rd->nobs;
    const long q1 = tend > 4 * rd->nobs ? tend - 4 * rd->nobs : 0;
    ch->ob = malloc(((size_t)(o1 > ch->obs0 ? o1 - ch->obs0 : 0) + 1) *
                    sizeof *ch->ob);
    ch->qv = malloc(((size_t)(q1 > ch->q0 ? q1 - ch->q0 : 0) + 1) *
                    sizeof(double));
    if (!ch->ob || !ch->qv)
      return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 0,
                                "out of memory for its numbers");
  }
  line = pre[0] + 2; /* the header is line 1 */
  s = buf;
  field = 0;
  while ((size_t)(s - buf) < len) {
    if (is_sp(*s)) {
      if (*s == '\n') ++line;
      ++s;
      continue;
    }
    e = s;
    while ((size_t)(e - buf) < len && !is_sp(*e)) ++e;
    if (t < 4 * rd->nobs) { /* observation t / 4, field t % 4 */
      struct obs_rec *o = ch->ob + (t / 4 - ch->obs0);
      const char *what[4] = {"the camera index", "the point index", "x",
                             "y"};
      char keep = *e, *end;
      field = (int)(t % 4);
      if (t / 4 >= ch->obs0 && field == 0) o->line = line;
      if (t / 4 < ch->obs0 || (field > 0 && o->line != line))
        return sbai_textfile_fail(rd->err, rd->errsz, rd->path, (int)line,
                                  "expected observation %ld on one line "
                                  "(camera point x y)", t / 4 + 1);
      *e = '\0';
      if (field < 2) {
        const long lim = field ? rd->n : rd->m;
        long v;
        errno = 0;
        v = strtol(s, &end, 10);
        if (end != e || errno || v < 0 || v >= lim) {
          *e = keep;
          return sbai_textfile_fail(rd->err, rd->errsz, rd->path, (int)line,
                                    "expected %s of observation %ld, an "
                                    "integer in 0..%ld, found '%.*s'",
                                    what[field], t / 4 + 1, lim - 1,
                                    (int)(e - s > 40 ? 40 : e - s), s);
        }
        if (field) o->pt = (int)v;
        else o->cam = (int)v, o->line = line;
      } else {
        const double v = sbai_textfile_strtod(s, &end);
        if (end != e || !isfinite(v)) {
          *e = keep;
          return sbai_textfile_fail(rd->err, rd->errsz, rd->path, (int)line,
                                    "expected %s of observation %ld, a finite "
                                    "number, found '%.*s'", what[field],
                                    t / 4 + 1, (int)(e - s > 40 ? 40 : e - s),
                                    s);
        }
        if (field == 2) o->x = v;
        else o->y = v;
        if (field == 3) ch->nob = t / 4 - ch->obs0 + 1;
      }
      *e = keep;
    } else if (t - 4 * rd->nobs < nparam) {
      const long q = t - 4 * rd->nobs;
      char *end;
      const double v = sbai_textfile_strtod(s, &end);
      if (end != e || !isfinite(v))
        return sbai_textfile_fail(rd->err, rd->errsz, rd->path, (int)line,
                                  "expected parameter %ld of %s %ld, a finite "
                                  "number, found '%.*s'",
                                  q < 9 * rd->m ? q % 9 : (q - 9 * rd->m) % 3,
                                  q < 9 * rd->m ? "camera" : "point",
                                  q < 9 * rd->m ? q / 9 : (q - 9 * rd->m) / 3,
                                  (int)(e - s > 40 ? 40 : e - s), s);
      ch->qv[q - ch->q0] = v;
      ch->nq = q - ch->q0 + 1;
    } else {
      return sbai_textfile_fail(rd->err, rd->errsz, rd->path, (int)line,
                                "expected the end of the file after the last "
                                "point, found '%.*s'",
                                (int)(e - s > 40 ? 40 : e - s), s);
    }
    ++t;
    s = e;
  }
  return 0;
}

/* the file's number count checked on the last rank */
static int check_total(struct reader *rd, const struct chunk *ch)
{
  long got[2] = {ch->nob, ch->nq}, all[2] = {0, 0};
  MPI_Allreduce(got, all, 2, MPI_LONG, MPI_SUM, rd->comm);
  if (rd->rank != 0) return 0;
  if (all[0] < rd->nobs)
    return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 0,
                              "expected %ld observations, found %ld "
                              "complete ones", rd->nobs, all[0]);
  if (all[1] < 9 * rd->m + 3 * rd->n)
    return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 0,
                              "expected %ld parameters (9 per camera, 3 per "
                              "point), found %ld: the file ends early",
                              9 * rd->m + 3 * rd->n, all[1]);
  return 0;
}

/* ---- the partition ---- */

static int cmp_obs(const void *a, const void *b)
{
  const struct obs_rec *x = a, *y = b;
  if (x->pt != y->pt) return x->pt < y->pt ? -1 : 1;
  return x->cam < y->cam ? -1 : x->cam > y->cam;
}

static int cmp_int(const void *a, const void *b)
{
  const int x = *(const int *)a, y = *(const int *)b;
  return x < y ? -1 : x > y;
}

static int cmp_pt(const void *a, const void *b)
{
  const struct pt_rec *x = a, *y = b;
  return x->pt < y->pt ? -1 : x->pt > y->pt;
}

/* the owner of camera j: cfirst[r] .. cfirst[r+1]-1 are rank r's */
static int cam_owner(const int *cfirst, int P, int j)
{
  int lo = 0, hi = P - 1;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (cfirst[mid] <= j) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

/* group records by destination: dest[k] for record k; into *out */
static int group(struct reader *rd, const void *recs, long nrec, size_t rec,
                 const int *dest, int *cnt, void **out)
{
  int r;
  long k, *pos = malloc(((size_t)rd->size + 1) * sizeof(long));
  char *o = malloc(((size_t)nrec + 1) * rec);
  *out = o;
  if (!pos || !o) {
    free(pos);
    free(o);
    *out = NULL;
    return sbai_textfile_fail(rd->err, rd->errsz, rd->path, 0,
                              "out of memory");
  }
  for (r = 0; r < rd->size; ++r) cnt[r] = 0;
  for (k = 0; k < nrec; ++k) cnt[dest[k]]++;
  for (pos[0] = 0, r = 1; r <= rd->size; ++r) pos[r] = pos[r - 1] + cnt[r - 1];
  for (k = 0; k < nrec; ++k)
    memcpy(o + (size_t)pos[dest[k]]++ * rec, (const char *)recs + (size_t)k * rec,
           rec);
  free(pos);
  return 0;
}

SBA_PUBLIC void sba_mpi_bal_free(struct sba_mpi_bal *bp)
{
  if (!bp) return;
  free(bp->ghost);
  free(bp->pt_global);
  free(bp->obs_ptr);
  free(bp->obs_cam);
  free(bp->x);
  free(bp->p);
  free(bp->fobs_ci);
  free(bp->fobs_x);
  memset(bp, 0, sizeof *bp);
}

/* everything of the read after the byte ranges are parsed; bp filled */
static int distribute(struct reader *rd, struct chunk *ch,
                      struct sba_mpi_bal *bp)
{
  const int P = rd->size;
  long *ccount = NULL, k, nrecv = 0, npr = 0, nown_obs = 0, nptr = 0, cum;
  int *cfirst = NULL, *cnt = NULL, *dest = NULL, r, ok = 1, j;
  struct obs_rec *home = NULL, *mine = NULL;
  struct val_rec *vals = NULL, *vrecv = NULL;
  struct pt_rec *prs = NULL;
  void *grp = NULL;
  int *need = NULL, *gidx = NULL, nneed = 0;
  double *creply = NULL, *cval = NULL;
  long nv = 0;

  /* observations per camera, over all ranks: the camera runs */
  ccount = calloc((size_t)rd->m + 1, sizeof(long));
  cfirst = malloc(((size_t)P + 1) * sizeof(int));
  cnt = malloc(((size_t)P + 1) * sizeof(int));
  dest = malloc(((size_t)(ch->nob > ch->nq ? ch->nob : ch->nq) + 1) * sizeof(int));
  if (!ccount || !cfirst || !cnt || !dest) ok = 0;
  if (!agree(rd, ok ? 1 : nomem(rd)))
    goto out;
  for (k = 0; k < ch->nob; ++k) ccount[ch->ob[k].cam]++;
  MPI_Allreduce(MPI_IN_PLACE, ccount, (int)rd->m, MPI_LONG, MPI_SUM, rd->comm);
  for (cum = 0, r = 0, j = 0; j < rd->m; ++j) {
    while (r < P && cum >= (rd->nobs * r + P - 1) / P) cfirst[r++] = j;
    cum += ccount[j];
  }
  while (r <= P) cfirst[r++] = (int)rd->m;
  for (r = 1; r <= P; ++r) /* every rank at least one camera, if it can */
    if (cfirst[r] <= cfirst[r - 1] && cfirst[r - 1] < rd->m && r < P)
      cfirst[r] = cfirst[r - 1] + 1;
  cfirst[P] = (int)rd->m;

  /* observations to their points' home ranks */
  for (k = 0; k < ch->nob; ++k) dest[k] = home_of(rd, ch->ob[k].pt);
  ok = group(rd, ch->ob, ch->nob, sizeof *ch->ob, dest, cnt, &grp) == 0;
  if (!agree(rd, ok)) goto out;
  if (exchange(rd, grp, cnt, sizeof *ch->ob, (void **)&home, &nrecv)) goto out;
  free(grp);
  grp = NULL;
  /* point parameters to the home ranks, camera parameters to owners */
  {
    long np = 0;
    vals = malloc(((size_t)ch->nq + 1) * sizeof *vals);
    ok = vals != NULL;
    if (!agree(rd, ok ? 1 : nomem(rd)))
      goto out;
    for (k = 0; k < ch->nq; ++k) {
      const long q = ch->q0 + k;
      vals[np].q = q, vals[np].v = ch->qv[k];
      dest[np++] = q < 9 * rd->m ? cam_owner(cfirst, P, (int)(q / 9))
                                 : home_of(rd, (q - 9 * rd->m) / 3);
    }
    ok = group(rd, vals, np, sizeof *vals, dest, cnt, &grp) == 0;
    if (!agree(rd, ok)) goto out;
    if (exchange(rd, grp, cnt, sizeof *vals, (void **)&vrecv, &nv)) goto out;
    free(grp);
    grp = NULL;
  }

  /* at home: each point's observations sorted, its owner the owner of its
     first camera (a point without observations stays home) */
  qsort(home, (size_t)nrecv, sizeof *home, cmp_obs);
  bp->m = (int)rd->m, bp->n = (int)rd->n, bp->nvis = rd->nobs;
  bp->first = cfirst[rd->rank];
  bp->nown = cfirst[rd->rank + 1] - cfirst[rd->rank];
  {
    const long p0 = home_first(rd, rd->rank), p1 = home_first(rd, rd->rank + 1);
    long i, a = 0, np = p1 - p0;
    int *pdest = malloc(((size_t)np + 1) * sizeof(int));
    struct pt_rec *pbuf = calloc((size_t)np + 1, sizeof *pbuf);
    int *odest = malloc(((size_t)nrecv + 1) * sizeof(int));
    ok = pdest && pbuf && odest;
    if (!ok) nomem(rd);
    for (k = 1; ok && k < nrecv; ++k)
      if (home[k].pt == home[k - 1].pt && home[k].cam == home[k - 1].cam) {
        sbai_textfile_fail(rd->err, rd->errsz, rd->path, (int)home[k].line,
                           "camera %d sees point %d again (first on line %ld)",
                           home[k].cam, home[k].pt, home[k - 1].line);
        ok = 0;
      }
    for (i = 0; ok && i < np; ++i) {
      pdest[i] = rd->rank;
      pbuf[i].pt = p0 + i;
      while (a < nrecv && home[a].pt < p0 + i) ++a;
      if (a < nrecv && home[a].pt == p0 + i)
        pdest[i] = cam_owner(cfirst, P, home[a].cam);
    }
    for (k = 0; ok && k < nrecv; ++k) odest[k] = pdest[home[k].pt - p0];
    for (k = 0; ok && k < nv; ++k) {
      const long q = vrecv[k].q;
      if (q < 9 * rd->m) continue;
      pbuf[(q - 9 * rd->m) / 3 - p0].X[(q - 9 * rd->m) % 3] = vrecv[k].v;
    }
    if (ok) ok = group(rd, home, nrecv, sizeof *home, odest, cnt, &grp) == 0;
    free(odest);
    if (!agree(rd, ok)) {
      free(pdest);
      free(pbuf);
      goto out;
    }
    ok = exchange(rd, grp, cnt, sizeof *home, (void **)&mine, &nown_obs) == 0;
    free(grp);
    grp = NULL;
    if (ok) ok = group(rd, pbuf, np, sizeof *pbuf, pdest, cnt, &grp) == 0;
    free(pdest);
    free(pbuf);
    if (!agree(rd, ok)) goto out;
    if (exchange(rd, grp, cnt, sizeof *prs, (void **)&prs, &npr)) goto out;
    free(grp);
    grp = NULL;
  }

  /* the owner: its points (sorted), their observations, its cameras */
  qsort(prs, (size_t)npr, sizeof *prs, cmp_pt);
  qsort(mine, (size_t)nown_obs, sizeof *mine, cmp_obs);
  /* ghosts: the cameras of its observations owned elsewhere */
  need = malloc(((size_t)nown_obs + 1) * sizeof(int));
  ok = need != NULL;
  for (k = 0; ok && k < nown_obs; ++k)
    if (mine[k].cam < bp->first || mine[k].cam >= bp->first + bp->nown)
      need[nneed++] = mine[k].cam;
  if (ok) {
    qsort(need, (size_t)nneed, sizeof(int), cmp_int);
    for (k = 0, j = 0; j < nneed; ++j)
      if (!k || need[j] != need[k - 1]) need[k++] = need[j];
    nneed = (int)k;
  }
  bp->nghost = nneed;
  bp->npts = (int)npr;
  bp->ghost = malloc(((size_t)nneed + 1) * sizeof(int));
  bp->pt_global = malloc(((size_t)npr + 1) * sizeof(int));
  bp->obs_ptr = malloc(((size_t)npr + 2) * sizeof(int));
  bp->obs_cam = malloc(((size_t)nown_obs + 1) * sizeof(int));
  bp->x = malloc((2 * (size_t)nown_obs + 1) * sizeof(double));
  bp->p = malloc(((size_t)9 * (bp->nown + nneed) + 3 * (size_t)npr + 1) *
                 sizeof(double));
  cval = malloc((9 * (size_t)bp->nown + 1) * sizeof(double));
  if (!bp->ghost || !bp->pt_global || !bp->obs_ptr || !bp->obs_cam ||
      !bp->x || !bp->p || !cval)
    ok = 0;
  if (!agree(rd, ok ? 1 : nomem(rd)))
    goto out;
  memcpy(bp->ghost, need, (size_t)nneed * sizeof(int));
  /* the owned cameras' parameters */
  for (k = 0; k < nv; ++k)
    if (vrecv[k].q < 9 * rd->m)
      cval[vrecv[k].q - 9 * (long)bp->first] = vrecv[k].v;
  memcpy(bp->p, cval, 9 * (size_t)bp->nown * sizeof(double));
  /* points and observations, local numbering */
  {
    long a = 0;
    int i;
    bp->obs_ptr[0] = 0;
    for (i = 0; i < bp->npts; ++i) {
      const long g = prs[i].pt;
      long b;
      bp->pt_global[i] = (int)g;
      memcpy(bp->p + 9 * (size_t)(bp->nown + nneed) + 3 * (size_t)i, prs[i].X,
             3 * sizeof(double));
      for (b = a; b < nown_obs && mine[b].pt == g; ++b) {
        const int cj = mine[b].cam;
        int loc;
        if (cj >= bp->first && cj < bp->first + bp->nown) loc = cj - bp->first;
        else
          loc = bp->nown + (int)((int *)bsearch(&cj, bp->ghost, (size_t)nneed,
                                               sizeof(int), cmp_int) -
                                 bp->ghost);
        bp->obs_cam[nptr] = loc;
        bp->x[2 * nptr] = mine[b].x, bp->x[2 * nptr + 1] = mine[b].y;
        ++nptr;
      }
      /* local cameras increasing: owned ones first, then ghosts, each
         sorted by global index, so an insertion sort of the few */
      {
        int u, v;
        for (u = bp->obs_ptr[i] + 1; u < (int)nptr; ++u)
          for (v = u; v > bp->obs_ptr[i] && bp->obs_cam[v - 1] > bp->obs_cam[v];
               --v) {
            const int tc = bp->obs_cam[v];
            const double tx = bp->x[2 * v], ty = bp->x[2 * v + 1];
            bp->obs_cam[v] = bp->obs_cam[v - 1];
            bp->x[2 * v] = bp->x[2 * v - 2], bp->x[2 * v + 1] = bp->x[2 * v - 1];
            bp->obs_cam[v - 1] = tc, bp->x[2 * v - 2] = tx, bp->x[2 * v - 1] = ty;
          }
      }
      bp->obs_ptr[i + 1] = (int)nptr;
      a = b;
    }
  }
  /* the ghosts' parameters from their owners: requests, then replies */
  {
    int *rc = NULL;
    long nreq = 0;
    for (r = 0; r < P; ++r) cnt[r] = 0;
    for (j = 0; j < nneed; ++j) /* ghost[] sorted: grouped by owner */
      cnt[cam_owner(cfirst, P, bp->ghost[j])]++;
    if (exchange(rd, bp->ghost, cnt, sizeof(int), (void **)&gidx, &nreq))
      goto out;
    creply = malloc((9 * (size_t)nreq + 1) * sizeof(double));
    rc = malloc(((size_t)P + 1) * sizeof(int));
    ok = creply && rc;
    if (!agree(rd, ok ? 1 : nomem(rd))) {
      free(rc);
      goto out;
    }
    for (k = 0; k < nreq; ++k)
      memcpy(creply + 9 * k, cval + 9 * (size_t)(gidx[k] - bp->first),
             9 * sizeof(double));
    /* the replies go back in the requests' grouping */
    MPI_Alltoall(cnt, 1, MPI_INT, rc, 1, MPI_INT, rd->comm);
    {
      void *back = NULL;
      long nb = 0;
      if (exchange(rd, creply, rc, 9 * sizeof(double), &back, &nb)) {
        free(rc);
        goto out;
      }
      memcpy(bp->p + 9 * (size_t)bp->nown, back, 9 * (size_t)nb * sizeof(double));
      free(back);
    }
    free(rc);
  }
  /* what the writer needs: this rank's observation lines */
  bp->fobs0 = ch->obs0, bp->nfobs = ch->nob;
  bp->fobs_ci = malloc((2 * (size_t)ch->nob + 1) * sizeof(int));
  bp->fobs_x = malloc((2 * (size_t)ch->nob + 1) * sizeof(double));
  ok = bp->fobs_ci && bp->fobs_x;
  for (k = 0; ok && k < ch->nob; ++k) {
    bp->fobs_ci[2 * k] = ch->ob[k].cam, bp->fobs_ci[2 * k + 1] = ch->ob[k].pt;
    bp->fobs_x[2 * k] = ch->ob[k].x, bp->fobs_x[2 * k + 1] = ch->ob[k].y;
  }
  if (!agree(rd, ok ? 1 : nomem(rd)))
    goto out;
  ok = 2; /* done */

out:
  free(ccount);
  free(cfirst);
  free(cnt);
  free(dest);
  free(home);
  free(mine);
  free(vals);
  free(vrecv);
  free(prs);
  free(grp);
  free(need);
  free(gidx);
  free(creply);
  free(cval);
  return ok == 2 ? 0 : -1;
}

SBA_PUBLIC int sba_mpi_bal_read(MPI_Comm comm, const char *path,
                                struct sba_mpi_bal *bp, char *err,
                                size_t errsz)
{
  struct reader rd;
  struct chunk ch;
  FILE *f = NULL;
  long body = 0, size = 0, a = 0, b = 0;
  char *buf = NULL;
  int ok;

  memset(&rd, 0, sizeof rd);
  memset(&ch, 0, sizeof ch);
  memset(bp, 0, sizeof *bp);
  if (err && errsz) err[0] = '\0';
  rd.comm = comm, rd.path = path ? path : "(null)", rd.err = err;
  rd.errsz = errsz;
  MPI_Comm_rank(comm, &rd.rank);
  MPI_Comm_size(comm, &rd.size);

  ok = path != NULL;
  if (!ok) sbai_textfile_fail(err, errsz, rd.path, 0, "no file name given");
  if (ok && !(f = fopen(path, "rb"))) {
    sbai_textfile_fail(err, errsz, path, 0, "cannot open: %s", strerror(errno));
    ok = 0;
  }
  if (ok && (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 ||
             fseek(f, 0, SEEK_SET) != 0)) {
    sbai_textfile_fail(err, errsz, path, 0, "cannot seek: %s", strerror(errno));
    ok = 0;
  }
  if (ok && read_header(&rd, f, &body)) ok = 0;
  if (!agree(&rd, ok)) goto fail;
  /* this rank's byte range */
  {
    const long span = size - body;
    a = line_start(f, body + (long)((double)span * rd.rank / rd.size), body, size);
    b = line_start(f, body + (long)((double)span * (rd.rank + 1) / rd.size),
                   body, size);
    if (rd.rank == rd.size - 1) b = size;
    ok = a >= 0 && b >= a;
    if (!ok)
      sbai_textfile_fail(err, errsz, path, 0, "cannot seek to its part");
    else if (!(buf = malloc((size_t)(b - a) + 1)))
      ok = nomem(&rd);
    if (ok && (fseek(f, a, SEEK_SET) != 0 ||
               fread(buf, 1, (size_t)(b - a), f) != (size_t)(b - a))) {
      sbai_textfile_fail(err, errsz, path, 0, "read error at byte %ld", a);
      ok = 0;
    }
    if (ok && memchr(buf, '\0', (size_t)(b - a))) {
      sbai_textfile_fail(err, errsz, path, 0, "a NUL byte in bytes %ld..%ld",
                         a, b);
      ok = 0;
    }
  }
  fclose(f);
  f = NULL;
  if (!agree(&rd, ok)) goto fail;
  ok = parse_chunk(&rd, buf, (size_t)(b - a), &ch) == 0;
  free(buf);
  buf = NULL;
  if (!agree(&rd, ok)) goto fail;
  if (!agree(&rd, check_total(&rd, &ch) == 0)) goto fail;
  if (distribute(&rd, &ch, bp)) goto fail;
  free(ch.ob);
  free(ch.qv);
  return 0;

fail:
  if (f) fclose(f);
  free(buf);
  free(ch.ob);
  free(ch.qv);
  sba_mpi_bal_free(bp);
  if (rd.rank != 0 && err && errsz) err[0] = '\0';
  return -1;
}

/* ---- writing ---- */

struct text {
  char *s;
  size_t len, cap;
};

/* v formatted and a newline (or a space) appended; cap is enough */
static void put_num(struct text *t, double v, int prec, char end)
{
  char b[40];
  size_t l;
  sbai_textfile_format_num(b, sizeof b, v, prec);
  l = strlen(b);
  memcpy(t->s + t->len, b, l);
  t->s[t->len + l] = end;
  t->len += l + 1;
}

static int text_alloc(struct text *t, size_t lines, size_t width)
{
  t->len = 0;
  t->cap = lines * width + 1;
  t->s = malloc(t->cap);
  return t->s != NULL;
}

/* section s of this rank at offset off, collectively */
static int write_at(MPI_File fh, MPI_Offset off, const struct text *t)
{
  return MPI_File_write_at_all(fh, off, t->s, (int)t->len, MPI_CHAR,
                               MPI_STATUS_IGNORE) == MPI_SUCCESS;
}

SBA_PUBLIC int sba_mpi_bal_write(MPI_Comm comm, const char *path,
                                 const struct sba_mpi_bal *bp, int prec,
                                 char *err, size_t errsz)
{
  struct reader rd;
  struct text sec[3];
  struct pt_rec *mine = NULL, *got = NULL;
  int *dest = NULL, *cnt = NULL, ok = 1, i, r, sec_i;
  long ngot = 0, k, len[3], pre[3] = {0, 0, 0}, tot[3] = {0, 0, 0};
  char hdr[64];
  const size_t ncp = 9 * (size_t)bp->nown;
  const double *pts = bp->p + 9 * (size_t)(bp->nown + bp->nghost);
  MPI_File fh;
  MPI_Offset off;
  int hl;

  memset(&rd, 0, sizeof rd);
  memset(sec, 0, sizeof sec);
  if (err && errsz) err[0] = '\0';
  rd.comm = comm, rd.path = path ? path : "(null)", rd.err = err;
  rd.errsz = errsz;
  MPI_Comm_rank(comm, &rd.rank);
  MPI_Comm_size(comm, &rd.size);
  rd.m = bp->m, rd.n = bp->n, rd.nobs = bp->nvis;

  for (k = 0; ok && (size_t)k < ncp; ++k)
    if (!isfinite(bp->p[k])) {
      sbai_textfile_fail(err, errsz, rd.path, 0, "refusing to write the "
                         "non-finite parameter %ld of camera %ld",
                         k % 9, bp->first + k / 9);
      ok = 0;
    }
  for (k = 0; ok && k < 3 * (long)bp->npts; ++k)
    if (!isfinite(pts[k])) {
      sbai_textfile_fail(err, errsz, rd.path, 0, "refusing to write the "
                         "non-finite parameter %ld of point %d", k % 3,
                         bp->pt_global[k / 3]);
      ok = 0;
    }
  if (!agree(&rd, ok)) return -1;
  /* the points to their home runs, in the file's order there */
  mine = malloc(((size_t)bp->npts + 1) * sizeof *mine);
  dest = malloc(((size_t)bp->npts + 1) * sizeof(int));
  cnt = malloc(((size_t)rd.size + 1) * sizeof(int));
  ok = mine && dest && cnt;
  if (!agree(&rd, ok ? 1 : nomem(&rd))) goto out;
  for (i = 0; i < bp->npts; ++i) {
    mine[i].pt = bp->pt_global[i];
    memcpy(mine[i].X, pts + 3 * (size_t)i, 3 * sizeof(double));
    dest[i] = home_of(&rd, bp->pt_global[i]);
  }
  {
    void *grp = NULL;
    ok = group(&rd, mine, bp->npts, sizeof *mine, dest, cnt, &grp) == 0;
    if (!agree(&rd, ok)) goto out;
    ok = exchange(&rd, grp, cnt, sizeof *mine, (void **)&got, &ngot) == 0;
    free(grp);
    if (!ok) goto out;
  }
  qsort(got, (size_t)ngot, sizeof *got, cmp_pt);
  ok = ngot == home_first(&rd, rd.rank + 1) - home_first(&rd, rd.rank);
  for (k = 0; ok && k < ngot; ++k)
    ok = got[k].pt == home_first(&rd, rd.rank) + k;
  if (!ok)
    sbai_textfile_fail(err, errsz, rd.path, 0, "the points of %ld..%ld are "
                       "not each held by one rank",
                       home_first(&rd, rd.rank), home_first(&rd, rd.rank + 1) - 1);
  if (!agree(&rd, ok)) goto out;
  /* the three sections of this rank as text */
  ok = text_alloc(&sec[0], (size_t)bp->nfobs, 2 * 12 + 2 * 26) &&
       text_alloc(&sec[1], ncp, 26) && text_alloc(&sec[2], 3 * (size_t)ngot, 26);
  if (!agree(&rd, ok ? 1 : nomem(&rd))) goto out;
  for (k = 0; k < bp->nfobs; ++k) {
    sec[0].len += (size_t)sprintf(sec[0].s + sec[0].len, "%d %d ",
                                  bp->fobs_ci[2 * k], bp->fobs_ci[2 * k + 1]);
    put_num(&sec[0], bp->fobs_x[2 * k], prec, ' ');
    put_num(&sec[0], bp->fobs_x[2 * k + 1], prec, '\n');
  }
  for (k = 0; (size_t)k < ncp; ++k) put_num(&sec[1], bp->p[k], prec, '\n');
  for (k = 0; k < ngot; ++k)
    for (i = 0; i < 3; ++i) put_num(&sec[2], got[k].X[i], prec, '\n');
  for (sec_i = 0; sec_i < 3; ++sec_i) len[sec_i] = (long)sec[sec_i].len;
  MPI_Exscan(len, pre, 3, MPI_LONG, MPI_SUM, comm);
  if (rd.rank == 0) pre[0] = pre[1] = pre[2] = 0;
  MPI_Allreduce(len, tot, 3, MPI_LONG, MPI_SUM, comm);
  hl = snprintf(hdr, sizeof hdr, "%d %d %ld\n", bp->m, bp->n, bp->nvis);
  ok = len[0] < INT_MAX && len[1] < INT_MAX && len[2] < INT_MAX;
  if (!ok)
    sbai_textfile_fail(err, errsz, rd.path, 0, "a rank's share is 2 GB or "
                       "more: write it with more ranks");
  if (!agree(&rd, ok)) goto out;
  r = MPI_File_open(comm, (char *)path, MPI_MODE_CREATE | MPI_MODE_WRONLY,
                    MPI_INFO_NULL, &fh);
  if (!agree(&rd, r == MPI_SUCCESS ? 1 : (sbai_textfile_fail(err, errsz, rd.path, 0,
                                                              "cannot open for writing"), 0)))
    goto out;
  off = (MPI_Offset)hl + tot[0] + tot[1] + tot[2];
  ok = MPI_File_set_size(fh, off) == MPI_SUCCESS;
  if (ok && rd.rank == 0)
    ok = MPI_File_write_at(fh, 0, hdr, hl, MPI_CHAR, MPI_STATUS_IGNORE) ==
         MPI_SUCCESS;
  ok &= write_at(fh, (MPI_Offset)hl + pre[0], &sec[0]);
  ok &= write_at(fh, (MPI_Offset)hl + tot[0] + pre[1], &sec[1]);
  ok &= write_at(fh, (MPI_Offset)hl + tot[0] + tot[1] + pre[2], &sec[2]);
  ok &= MPI_File_close(&fh) == MPI_SUCCESS;
  if (!ok) sbai_textfile_fail(err, errsz, rd.path, 0, "write error");
  if (!agree(&rd, ok)) goto out;
  ok = 2;
out:
  for (sec_i = 0; sec_i < 3; ++sec_i) free(sec[sec_i].s);
  free(mine);
  free(dest);
  free(cnt);
  free(got);
  if (ok != 2 && rd.rank != 0 && err && errsz) err[0] = '\0';
  return ok == 2 ? 0 : -1;
}
