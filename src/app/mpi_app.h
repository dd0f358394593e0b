// `--mpi` for the hyperfit subcommands: the module controllers in other MPI processes
// (hyperfit/dist/mpi_executor.h). Compiled whether or not MPI is: without it, --mpi is a
// one-line error.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "hyperfit/io/report.h"
#include "hyperfit/scheme/executor.h"

namespace hyperfit {

/// Whether this build has the MPI executor.
bool MpiBuilt();

/// Whether this process is an MPI rank other than 0 (by mpirun's environment): it prints no
/// command-line errors, rank 0 does.
bool MpiOtherRank();

/// Starts MPI for --mpi (deadline and lost limit of a call in seconds). On rank 0 returns -1:
/// go on with the command. On any other rank serves module-controller calls until rank 0's stop
/// and returns that rank's exit code. Throws BadInput when MPI is not built or the settings are
/// bad.
int MpiStart(int* argc, char*** argv, double deadline_seconds, double lost_seconds);

/// Whether --mpi is on (rank 0, after MpiStart).
bool MpiActive();

/// Rank 0: the executor for a robot of `modules` modules (made once; the same one after).
/// Throws BadInput with fewer than 2 ranks.
std::shared_ptr<ModuleExecutor> MpiExecutorFor(int modules);

/// The `mpi` block of a report (null when --mpi is off).
Json MpiReport();

/// A moving run's per-tick columns and their values since the last call (see MpiExecutor).
std::vector<std::string> MpiTickColumns();
std::vector<double> MpiTickRow();

/// One line per module that missed a deadline: the ticks it did, and that its previous
/// targets were kept (empty when none did).
std::vector<std::string> MpiLateNotes();

/// Ends MPI (rank 0 sends the stop first). Called once, at exit.
void MpiFinish();

/// Calls MpiFinish when it goes out of scope.
struct MpiGuard {
  MpiGuard() = default;
  MpiGuard(const MpiGuard&) = delete;
  MpiGuard& operator=(const MpiGuard&) = delete;
  ~MpiGuard() { MpiFinish(); }
};

}  // namespace hyperfit
