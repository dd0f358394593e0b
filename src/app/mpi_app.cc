#include "app/mpi_app.h"

#include <cmath>
#include <cstdlib>
#include <mutex>

#include "app/commands.h"
#ifdef HYPERFIT_HAVE_MPI
#include "hyperfit/dist/mpi_executor.h"
#endif

namespace hyperfit {

bool MpiOtherRank() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
    if (const char* r = std::getenv(v)) return std::string(r) != "0";
  return false;
}

#ifdef HYPERFIT_HAVE_MPI
namespace {
std::unique_ptr<MpiSession> g_session;
std::shared_ptr<MpiExecutor> g_executor;
MpiOptions g_options;
}  // namespace

bool MpiBuilt() { return true; }

int MpiStart(int* argc, char*** argv, double deadline_seconds, double lost_seconds) {
  if (!std::isfinite(deadline_seconds) || deadline_seconds <= 0 || deadline_seconds > 1e6)
    throw BadInput("--mpi-deadline: " + std::to_string(deadline_seconds) + " must be positive (seconds)");
  if (!std::isfinite(lost_seconds) || lost_seconds < deadline_seconds || lost_seconds > 1e6)
    throw BadInput("--mpi-lost: " + std::to_string(lost_seconds) + " must be at least --mpi-deadline (seconds)");
  g_options.deadline_seconds = deadline_seconds;
  g_options.lost_seconds = lost_seconds;
  try {
    g_session = std::make_unique<MpiSession>(argc, argv);
  } catch (const std::runtime_error& e) {
    throw BadInput(e.what());
  }
  if (g_session->rank() != 0) return g_session->Serve();
  return -1;
}

bool MpiActive() { return g_session && g_session->rank() == 0; }

std::shared_ptr<ModuleExecutor> MpiExecutorFor(int modules) {
  if (!MpiActive()) return nullptr;
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  if (!g_executor) {
    try {
      g_executor = g_session->Executor(modules, g_options);
    } catch (const std::invalid_argument& e) {
      throw BadInput(e.what());
    }
  }
  return g_executor;
}

Json MpiReport() { return g_executor ? g_executor->Report() : Json(nullptr); }

std::vector<std::string> MpiTickColumns() { return g_executor ? g_executor->TickColumns() : std::vector<std::string>(); }

std::vector<double> MpiTickRow() { return g_executor ? g_executor->TickRow() : std::vector<double>(); }

std::vector<std::string> MpiLateNotes() {
  std::vector<std::string> notes;
  if (!g_executor) return notes;
  const std::vector<long>& late = g_executor->late_ticks();
  for (size_t j = 0; j < late.size(); ++j)
    if (late[j] > 0)
      notes.push_back("module " + std::to_string(j + 1) + " (rank " + std::to_string(g_executor->RankOf(static_cast<int>(j))) +
                      ") missed its deadline on " + std::to_string(late[j]) +
                      " tick(s): its previous targets were kept (log column mpi_late_module" + std::to_string(j + 1) + ")");
  return notes;
}

void MpiFinish() {
  if (!g_session) return;
  g_executor.reset();
  g_session.reset();
}

#else

bool MpiBuilt() { return false; }
int MpiStart(int*, char***, double, double) {
  throw BadInput("--mpi: this build has no MPI (install libopenmpi-dev openmpi-bin and configure again)");
}
bool MpiActive() { return false; }
std::shared_ptr<ModuleExecutor> MpiExecutorFor(int) { return nullptr; }
Json MpiReport() { return Json(nullptr); }
std::vector<std::string> MpiTickColumns() { return {}; }
std::vector<double> MpiTickRow() { return {}; }
std::vector<std::string> MpiLateNotes() { return {}; }
void MpiFinish() {}

#endif

}  // namespace hyperfit
