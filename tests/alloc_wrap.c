/*
 * alloc_wrap.c: allocation failures injected for the tests (alloc_wrap.h):
 * malloc, calloc, realloc and free wrapped at link time.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <stdlib.h>

#include "alloc_wrap.h"

#define MAXLIVE 65536
static void *g_live[MAXLIVE];
int g_nlive;       /* tracked live blocks */
int g_armed;       /* count / inject only while set */
long g_nalloc;     /* allocations while armed */
long g_failat;     /* 0: never fail; else fail allocation #g_failat */
int g_failafter;   /* also fail every later allocation */
int g_hit;         /* an injected failure happened */
int g_overflow;    /* the table overflowed */
int g_badfree;     /* free of an untracked pointer while armed */

static void track(void *p)
{
  if (g_nlive < MAXLIVE) g_live[g_nlive++] = p;
  else g_overflow = 1;
}

static int untrack(void *p)
{
  int k;
  for (k = g_nlive - 1; k >= 0; k--)
    if (g_live[k] == p) {
      g_live[k] = g_live[--g_nlive];
      return 1;
    }
  return 0;
}

static int inject(void)
{
  g_nalloc++;
  if (g_failat > 0 && (g_nalloc == g_failat ||
                       (g_failafter && g_nalloc > g_failat))) {
    g_hit = 1;
    return 1;
  }
  return 0;
}

void *__wrap_malloc(size_t size)
{
  void *p;
  if (!g_armed) return __real_malloc(size);
  if (inject()) return NULL;
  p = __real_malloc(size);
  if (p) track(p);
  return p;
}

void *__wrap_calloc(size_t nmemb, size_t size)
{
  void *p;
  if (!g_armed) return __real_calloc(nmemb, size);
  if (inject()) return NULL;
  p = __real_calloc(nmemb, size);
  if (p) track(p);
  return p;
}

void *__wrap_realloc(void *ptr, size_t size)
{
  void *p;
  if (!g_armed) return __real_realloc(ptr, size);
  if (inject()) return NULL;
  p = __real_realloc(ptr, size);
  if (p || size == 0) {
    if (ptr && !untrack(ptr)) g_badfree = 1;
    if (p) track(p);
  }
  return p;
}

void __wrap_free(void *ptr)
{
  if (ptr && !untrack(ptr) && g_armed) g_badfree = 1;
  __real_free(ptr);
}
