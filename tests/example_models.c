/* Adjusts the BAL problem of argv[1], writes it to argv[2] (README.md). */
#include <stdio.h>
#include "sba_models.h"

int main(int argc, char **argv)
{
  struct sba_bal_problem bp;
  struct sba_model_problem mp;
  struct sba_result res;
  char err[512] = "usage: example_models IN.txt OUT.txt";

  if (argc != 3 || sba_bal_read(argv[1], SBA_BAL_NO_VMASK, &bp, err,
                                sizeof err) != 0) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  sba_model_problem_bal(&mp, &bp); /* BAL cameras, cameras and points */
  if (sba_model_adjust(&mp, NULL, &res) == SBA_ERROR) /* NULL: defaults */
    return 1;                                         /* (said on stderr) */
  if (sba_bal_write(argv[2], &bp, NULL, 0, err, sizeof err) != 0) {
    fprintf(stderr, "%s\n", err);
    return 1;
  }
  printf("%d iterations, error %g [initial %g] pixels^2\n", res.iterations,
         res.final_error / bp.nvis, res.initial_error / bp.nvis);
  sba_bal_free(&bp);
  return 0;
}
