/*
 * trace_csv.h: the demos' --trace FILE: one CSV row per iteration (0: the
 * start), the columns those of struct sba_iteration (docs/formats.md),
 * written by the iteration callback of sba_options (eucsbademo,
 * eucsbademo-mpi).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef TRACE_CSV_H
#define TRACE_CSV_H

#include <stdio.h>

#include "sba_ext.h"

struct trace_csv {
  FILE *f;
  long nvis;  /* for the cost per measurement */
  int failed; /* a row could not be written */
};

/* Opens path and writes the header line: 0, or -1 (errno says why). */
int trace_csv_open(struct trace_csv *t, const char *path, long nvis);
/* The callback (data: the struct trace_csv); never asks to stop. */
int trace_csv_row(const struct sba_iteration *it, void *data);
/* Closes the file: 0, or -1 when a row or the close failed. */
int trace_csv_close(struct trace_csv *t);

#endif /* TRACE_CSV_H */
