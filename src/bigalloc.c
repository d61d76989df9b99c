/*
 * bigalloc.c: large buffers on transparent huge pages where Linux offers
 * them (sba_internal.h, sbai_big_alloc and sbai_big_free).
 *
 * The first write to each 4 KB page of a fresh buffer is a page fault; on
 * the virtual machines this library is measured on one costs about 10 us,
 * so the Jacobian of the maquette (3.5 MB) took 8 ms of faults, and a
 * city's gigabytes seconds.  A buffer of at least SBAI_BIG_MIN bytes is
 * therefore placed at a 2 MB boundary inside a malloc'ed block 4 MB
 * larger (whose untouched slack costs address space, not memory) and
 * marked MADV_HUGEPAGE: with the system's transparent huge pages in their
 * usual "madvise" mode it is then faulted in 2 MB at a time.  The block's
 * own address is kept just below the buffer, for sbai_big_free.  Going
 * through malloc keeps every allocation visible to malloc's replacements
 * (the allocation-failure tests among them).
 */
#define _DEFAULT_SOURCE /* madvise, MADV_HUGEPAGE */
#include <stdint.h>
#include <stdlib.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "sba_internal.h"

#define HUGE_PAGE ((size_t)2 << 20)

#if defined(__linux__) && defined(MADV_HUGEPAGE)
#define BIG_PAGES 1
#else
#define BIG_PAGES 0
#endif

/* the room below a buffer for the block malloc returned: a multiple of
   malloc's own alignment, so that small buffers keep it */
#define HEAD ((size_t)32)

void *sbai_big_alloc(size_t bytes)
{
  const size_t head = HEAD;
  unsigned char *block, *buf;
  size_t extra;
  if (!bytes) bytes = 1;
  /* small, or no huge pages here: the same header, no alignment */
  extra = BIG_PAGES && bytes >= SBAI_BIG_MIN ? 2 * HUGE_PAGE : 0;
  if (bytes > SIZE_MAX - extra - head) return NULL;
  block = malloc(bytes + extra + head);
  if (!block) return NULL;
  buf = block + head;
  if (extra) {
    const uintptr_t a = (uintptr_t)buf;
    buf += (HUGE_PAGE - a % HUGE_PAGE) % HUGE_PAGE;
#if BIG_PAGES
    { /* whole huge pages up to the buffer's end: they fit, since the
         shift is below one huge page and the rounding too */
      const size_t len = (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
      (void)madvise(buf, len, MADV_HUGEPAGE); /* a hint only */
    }
#endif
  }
  ((void **)buf)[-1] = block;
  return buf;
}

void sbai_big_free(void *buf)
{
  if (buf) free(((void **)buf)[-1]);
}
