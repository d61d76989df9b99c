/*
 * bigalloc.c: large buffers on transparent huge pages where Linux offers
 * them (sba_internal.h, sbai_big_alloc).
 *
 * The first write to each 4 KB page of a fresh buffer is a page fault; on
 * the virtual machines this library is measured on one costs about 10 us,
 * so the Jacobian of the maquette (3.5 MB) took 8 ms of faults, and a
 * city's gigabytes seconds.  A buffer of at least SBAI_BIG_MIN bytes is
 * therefore aligned to 2 MB and marked MADV_HUGEPAGE: with the system's
 * transparent huge pages in their usual "madvise" mode it is then faulted
 * in 2 MB at a time.  Elsewhere, or for smaller buffers, plain malloc.
 * Either way the buffer is released with free().
 */
#define _DEFAULT_SOURCE /* madvise, MADV_HUGEPAGE, posix_memalign */
#include <stdint.h>
#include <stdlib.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "sba_internal.h"

#define HUGE_PAGE ((size_t)2 << 20)

void *sbai_big_alloc(size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= SBAI_BIG_MIN && bytes <= SIZE_MAX - HUGE_PAGE) {
    const size_t len = (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
    void *p = NULL;
    if (posix_memalign(&p, HUGE_PAGE, len) != 0) return NULL;
    (void)madvise(p, len, MADV_HUGEPAGE); /* a hint: failure is harmless */
    return p;
  }
#endif
  return malloc(bytes ? bytes : 1);
}
