/*
 * sba_bench_rusage: runs a command and reports its wall time and peak
 * memory, for tests/bench/run.sh.
 *
 *   sba_bench_rusage OUT COMMAND [ARGS...]
 *
 * forks, runs COMMAND (its stdin, stdout and stderr are ours), waits for it
 * and writes one line to the file OUT:
 *
 *   WALL_SECONDS CPU_SECONDS MAXRSS_KB STATUS
 *
 * WALL_SECONDS is the monotonic time from just before fork() to the return
 * of wait4(): the whole process (exec, dynamic loading, reading the files,
 * the adjustment, writing, exit); CPU_SECONDS the child's user + system
 * time (less sensitive than the wall time to other load on the machine).
 * MAXRSS_KB is the child's ru_maxrss
 * (kilobytes on Linux), STATUS its exit code (128+N when killed by signal
 * N).  The program's own exit code is that STATUS too, or 127 when the
 * command could not be run.
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#define _DEFAULT_SOURCE /* wait4 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static double now_seconds(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
  struct rusage ru;
  double t0, t1;
  pid_t pid;
  int status = 0, code;
  FILE *out;

  if (argc < 3) {
    fprintf(stderr, "usage: %s OUT COMMAND [ARGS...]\n", argv[0]);
    return 127;
  }
  t0 = now_seconds();
  pid = fork();
  if (pid < 0) {
    fprintf(stderr, "%s: fork: %s\n", argv[0], strerror(errno));
    return 127;
  }
  if (pid == 0) {
    execvp(argv[2], argv + 2);
    fprintf(stderr, "%s: %s: %s\n", argv[0], argv[2], strerror(errno));
    _exit(127);
  }
  memset(&ru, 0, sizeof ru);
  while (wait4(pid, &status, 0, &ru) < 0) {
    if (errno != EINTR) {
      fprintf(stderr, "%s: wait4: %s\n", argv[0], strerror(errno));
      return 127;
    }
  }
  t1 = now_seconds();
  if (WIFEXITED(status))
    code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status))
    code = 128 + WTERMSIG(status);
  else
    code = 127;

  out = fopen(argv[1], "w");
  if (!out) {
    fprintf(stderr, "%s: %s: %s\n", argv[0], argv[1], strerror(errno));
    return 127;
  }
  fprintf(out, "%.6f %.6f %ld %d\n", t1 - t0,
          (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
              (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec,
          (long)ru.ru_maxrss, code);
  if (fclose(out) != 0) {
    fprintf(stderr, "%s: %s: write error\n", argv[0], argv[1]);
    return 127;
  }
  return code;
}
