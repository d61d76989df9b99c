/*
 * alloc_wrap.h: allocation failures injected for the tests
 * (test_alloc_fail.c, mpi/test_mpi_alloc_fail.c).  A test linked with
 * alloc_wrap.c and -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,
 * --wrap=free has the references of its statically linked objects
 * redirected to the __wrap_ functions; shared libraries (libc, LAPACK,
 * MPI, PETSc) are not affected.  While g_armed is set, allocations are
 * counted (g_nalloc), allocation number g_failat fails (and with
 * g_failafter every later one), g_hit tells that one did, and the blocks
 * are tracked: g_nlive of them live, g_badfree a free of an untracked
 * pointer, g_overflow a full table.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef ALLOC_WRAP_H
#define ALLOC_WRAP_H

#include <stddef.h>

void *__real_malloc(size_t size);
void *__real_calloc(size_t nmemb, size_t size);
void *__real_realloc(void *ptr, size_t size);
void __real_free(void *ptr);
void *__wrap_malloc(size_t size);
void *__wrap_calloc(size_t nmemb, size_t size);
void *__wrap_realloc(void *ptr, size_t size);
void __wrap_free(void *ptr);

extern int g_nlive, g_armed, g_failafter, g_hit, g_overflow, g_badfree;
extern long g_nalloc, g_failat;

#endif /* ALLOC_WRAP_H */
