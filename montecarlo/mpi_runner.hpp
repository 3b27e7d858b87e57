// The campaign runner over MPI ranks (built when CMake finds MPI, PFMC_MPI).
// Rank 0 runs the command line as a single process would; the other ranks
// serve it: for each runner session rank 0 sends them the resolved campaign,
// then hands out blocks of runs as they ask for work (runs differ in length,
// so a fixed split would leave ranks idle), and writes the records it gets
// back in run order. Rank 0 simulates too, in a thread beside the
// coordination. Each rank runs its blocks with oneTBB (--threads per rank).
// A record does not depend on which rank made it, so runs.jsonl is the
// single-process file for any number of ranks and threads.
#pragma once

#include <string>

#include "montecarlo/campaign.hpp"

namespace pfmc::mpi {

/// True when this process was started by mpirun (OpenMPI's or a PMIx/PMI
/// launcher's environment): only then is MPI initialised, so the same binary
/// run on its own behaves as a build without MPI.
bool launched_by_mpirun();

/// MPI_Init (funneled: only the main thread calls MPI). Returns this rank.
int init(int& argc, char**& argv);
int rank();
int size();  ///< 1 when MPI is not initialised

/// On ranks other than 0: serve rank 0's runner sessions until it says stop,
/// then finalise MPI. Returns the exit code the rank ends with.
int serve();

/// On rank 0, at the end: tells the serving ranks to stop and finalises MPI.
void finish();

/// On rank 0, when it ends on an error or a signal: MPI_Abort, so no rank waits forever.
[[noreturn]] void abort(int code);

/// True while rank 0 is inside a runner session, the other ranks waiting on
/// it: a program ending then must abort() rather than finish().
bool session_open();

/// run_campaign() spread over every rank; called on rank 0 only.
RunnerResult run_campaign(const Campaign& c, const std::string& out_dir, const RunnerOptions& opt);

/// "OpenMPI 4.1.4" or similar: the library this build uses.
std::string library_version();

}  // namespace pfmc::mpi
