/*
 * fuzz_common.h: what the harnesses share (each includes it once).
 *
 * fuzz_die(harness, what) reports a broken promise and aborts.  The
 * message goes to a copy of stderr taken before libFuzzer closes it
 * (tests/fuzz/run.sh passes -close_fd_mask=3 to mute the library), so it
 * stays in the log next to the sanitizer's report.
 *
 * The fuzz input as a file, for readers that take a path:
 * fuzz_file_path(data, size) writes the bytes to an in-memory file
 * (memfd_create, reached as /proc/self/fd/N) or, where that is missing, to
 * a temporary file, and returns its path; the same file is rewritten on
 * every call.  fuzz_out_path() gives a second one, for writers.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#ifndef FUZZ_COMMON_H
#define FUZZ_COMMON_H

#ifndef _GNU_SOURCE
#define _GNU_SOURCE /* memfd_create */
#endif
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#if defined(__GNUC__)
#define FUZZ_MAYBE_UNUSED __attribute__((unused))
#else
#define FUZZ_MAYBE_UNUSED
#endif

static int fuzz_stderr = 2;

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerInitialize(int *argc, char ***argv)
{
  int fd = dup(2);
  (void)argc, (void)argv;
  if (fd >= 0) fuzz_stderr = fd;
  return 0;
}

FUZZ_MAYBE_UNUSED static void fuzz_die(const char *harness, const char *what)
{
  char line[512];
  int len = snprintf(line, sizeof line, "%s: %s\n", harness, what);
  if (len > 0 && write(fuzz_stderr, line, (size_t)len) < 0) len = 0;
  abort();
}

/* Harnesses linked with -Wl,--wrap=calloc (tests/fuzz/CMakeLists.txt) get
 * calloc calls above FUZZ_CALLOC_CAP (64 MiB) failing, as they would on a
 * small machine: the readers must then fail cleanly.  (A huge calloc is
 * legitimate where the size comes from the data, like the n*m visibility
 * mask of a points file with a large camera index, and its untouched zero
 * pages cost nothing; libFuzzer would still report it as out of memory.)
 * malloc and realloc are left alone, so the fuzzer does see a reader that
 * fills memory out of proportion to its input. */
#ifdef FUZZ_WRAP_CALLOC
#define FUZZ_CALLOC_CAP ((size_t)1 << 26) /* 64 MiB */
void *__real_calloc(size_t n, size_t size);
void *__wrap_calloc(size_t n, size_t size);
void *__wrap_calloc(size_t n, size_t size)
{
  if (size != 0 && n > FUZZ_CALLOC_CAP / size) return NULL;
  return __real_calloc(n, size);
}
#endif

struct fuzz_file {
  int fd;
  char path[64];
};

FUZZ_MAYBE_UNUSED static int fuzz_file_open(struct fuzz_file *f, const char *name)
{
#ifdef MFD_CLOEXEC
  f->fd = memfd_create(name, MFD_CLOEXEC);
  if (f->fd >= 0) {
    snprintf(f->path, sizeof f->path, "/proc/self/fd/%d", f->fd);
    if (access(f->path, R_OK) == 0) return 0;
    close(f->fd);
  }
#endif
  (void)name;
  snprintf(f->path, sizeof f->path, "/tmp/sba-fuzz-XXXXXX");
  f->fd = mkstemp(f->path);
  if (f->fd < 0) {
    perror("fuzz_file: mkstemp");
    abort();
  }
  return 0;
}

FUZZ_MAYBE_UNUSED static const char *fuzz_file_write(struct fuzz_file *f, const uint8_t *data,
                                   size_t size)
{
  size_t done = 0;
  if (ftruncate(f->fd, 0) != 0) {
    perror("fuzz_file: ftruncate");
    abort();
  }
  while (done < size) {
    ssize_t w = pwrite(f->fd, data + done, size - done, (off_t)done);
    if (w <= 0) {
      perror("fuzz_file: pwrite");
      abort();
    }
    done += (size_t)w;
  }
  return f->path;
}

FUZZ_MAYBE_UNUSED static struct fuzz_file fuzz_in_file = {-1, ""}, fuzz_out_file = {-1, ""};

FUZZ_MAYBE_UNUSED static void fuzz_files_cleanup(void)
{
  if (strncmp(fuzz_in_file.path, "/tmp/", 5) == 0) unlink(fuzz_in_file.path);
  if (strncmp(fuzz_out_file.path, "/tmp/", 5) == 0) unlink(fuzz_out_file.path);
}

/* The path of a file that holds exactly data[0..size-1]. */
FUZZ_MAYBE_UNUSED static const char *fuzz_file_path(const uint8_t *data, size_t size)
{
  if (fuzz_in_file.fd < 0) {
    fuzz_file_open(&fuzz_in_file, "fuzz-input");
    atexit(fuzz_files_cleanup);
  }
  return fuzz_file_write(&fuzz_in_file, data, size);
}

/* The path of an empty file for a writer. */
FUZZ_MAYBE_UNUSED static const char *fuzz_out_path(void)
{
  if (fuzz_out_file.fd < 0) fuzz_file_open(&fuzz_out_file, "fuzz-output");
  return fuzz_file_write(&fuzz_out_file, NULL, 0);
}

#endif /* FUZZ_COMMON_H */
