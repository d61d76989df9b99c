// sba_mpi.h compiles as C++ and declares its functions with C linkage and
// the types of include/sba_mpi.h (their addresses taken through typed
// pointers).
#include "sba_mpi.h"

int main()
{
  int (*levmar)(MPI_Comm, const struct sba_problem *, int, const int *,
                double *, const struct sba_options *, struct sba_result *) =
      sba_mpi_levmar;
  int (*rd)(MPI_Comm, const char *, struct sba_mpi_bal *, char *, size_t) =
      sba_mpi_bal_read;
  int (*wr)(MPI_Comm, const char *, const struct sba_mpi_bal *, int, char *,
            size_t) = sba_mpi_bal_write;
  void (*fr)(struct sba_mpi_bal *) = sba_mpi_bal_free;
  void (*fin)(void) = sba_mpi_finalize;
  return !(levmar && rd && wr && fr && fin);
}
