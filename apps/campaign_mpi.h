// SPDX-License-Identifier: MIT
// MPI for `irtrack campaign`: started by `mpirun -np K irtrack campaign ...`
// (OpenMPI, or any launcher that sets PMI_SIZE / PMIX_RANK), the ranks take
// disjoint jobs and rank 0 gathers their rows as they finish and writes
// the campaign directory. MPI is initialised for the campaign command only
// and only under a launcher: a plain `irtrack campaign` never touches MPI.
// Only the calling (main) thread of each rank calls MPI (MPI_THREAD_FUNNELED);
// the job workers are plain threads.
#pragma once

#include <memory>

#include "apps/campaign.h"

namespace irtrack::apps {

// True if this irtrack was built with MPI (CMake IRTRACK_WITH_MPI).
bool BuiltWithMpi();

// The number of processes the MPI launcher started (OMPI_COMM_WORLD_SIZE or
// PMI_SIZE; 1 under a launcher that gives only PMIX_RANK), and 0 when the
// process was not started by one.
int MpiLauncherSize();

// Processes of this job on this node (OMPI_COMM_WORLD_LOCAL_SIZE or
// MPI_LOCALNRANKS; 1 if unknown): the share of the cores each rank takes.
int MpiLocalSize();

// Initialises MPI (MPI_Finalize when the transport is destroyed). Throws
// ConfigError when built without MPI.
std::unique_ptr<CampaignTransport> StartMpi();

}  // namespace irtrack::apps
