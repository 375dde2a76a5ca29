// SPDX-License-Identifier: MIT
#include "apps/campaign_mpi.h"

#include <cstdlib>
#include <string>
#include <vector>

#include "core/error.h"

#ifdef IRTRACK_WITH_MPI
#include <mpi.h>
#endif

namespace irtrack::apps {

namespace {

int EnvInt(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return 0;
  return std::atoi(v);
}

}  // namespace

int MpiLauncherSize() {
  if (const int n = EnvInt("OMPI_COMM_WORLD_SIZE"); n > 0) return n;
  if (const int n = EnvInt("PMI_SIZE"); n > 0) return n;
  if (std::getenv("PMIX_RANK") != nullptr) return 1;
  return 0;
}

int MpiLocalSize() {
  if (const int n = EnvInt("OMPI_COMM_WORLD_LOCAL_SIZE"); n > 0) return n;
  if (const int n = EnvInt("MPI_LOCALNRANKS"); n > 0) return n;
  return 1;
}

#ifdef IRTRACK_WITH_MPI

namespace {

constexpr int kTagRows = 1;
constexpr int kTagDone = 2;

class MpiTransport : public CampaignTransport {
 public:
  MpiTransport() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    if (provided < MPI_THREAD_FUNNELED) {
      MPI_Finalize();
      throw RuntimeFailure("MPI does not provide MPI_THREAD_FUNNELED (got level " + std::to_string(provided) + ")");
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiTransport() override { MPI_Finalize(); }

  int rank() const override { return rank_; }
  int size() const override { return size_; }

  void Broadcast(std::string* text) override {
    long long n = static_cast<long long>(text->size());
    MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    text->resize(static_cast<size_t>(n));
    if (n > 0) MPI_Bcast(text->data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
  }

  void Send(const std::string& lines) override {
    MPI_Send(lines.data(), static_cast<int>(lines.size()), MPI_CHAR, 0, kTagRows, MPI_COMM_WORLD);
  }

  void Finish() override { MPI_Send(nullptr, 0, MPI_CHAR, 0, kTagDone, MPI_COMM_WORLD); }

  bool Poll(std::string* lines, int* finished_rank) override {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (!flag) return false;
    int count = 0;
    MPI_Get_count(&status, MPI_CHAR, &count);
    std::vector<char> buffer(static_cast<size_t>(count) + 1);
    MPI_Recv(buffer.data(), count, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (status.MPI_TAG == kTagDone) {
      *finished_rank = status.MPI_SOURCE;
    } else {
      lines->assign(buffer.data(), static_cast<size_t>(count));
    }
    return true;
  }

  [[noreturn]] void Abort(int exit_code) override {
    MPI_Abort(MPI_COMM_WORLD, exit_code);
    std::_Exit(exit_code);
  }

 private:
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace

bool BuiltWithMpi() { return true; }

std::unique_ptr<CampaignTransport> StartMpi() { return std::make_unique<MpiTransport>(); }

#else

bool BuiltWithMpi() { return false; }

std::unique_ptr<CampaignTransport> StartMpi() {
  throw ConfigError("this irtrack was built without MPI (configure with -DIRTRACK_WITH_MPI=ON and libopenmpi-dev)");
}

#endif

}  // namespace irtrack::apps
