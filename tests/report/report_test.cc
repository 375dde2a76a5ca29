// SPDX-License-Identifier: MIT
#include "report/report.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/output_dir.h"
#include "tests/testutil/testutil.h"

namespace irtrack::report {
namespace {

namespace fs = std::filesystem;

TEST(DetectDirKind, NeitherRunNorCampaignIsAnError) {
  testutil::TempDir dir;
  try {
    DetectDirKind(dir.path());
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("neither a run directory (truth/trajectory.csv and estimate.yaml"), std::string::npos);
    EXPECT_NE(what.find("nor a campaign directory (runs.csv and summary.csv"), std::string::npos);
  }
  EXPECT_THROW(DetectDirKind(dir.path() / "absent"), InputError);
  WriteFileAtomically(dir.path() / "summary.csv", "x\n");
  EXPECT_EQ(DetectDirKind(dir.path()), DirKind::kCampaign);
}

TEST(WriteReport, NothingIsWrittenOnError) {
  testutil::TempDir dir;
  // A campaign with a garbled summary.csv (no runs.csv at all).
  WriteFileAtomically(dir.path() / "summary.csv", "combination,method\n0,subpixel\n");
  EXPECT_THROW(WriteReport(dir.path(), {}, ReportOptions{}), InputError);
  EXPECT_FALSE(fs::exists(dir.path() / "report.html"));
  // An existing report stays as it was.
  WriteFileAtomically(dir.path() / "report.html", "old");
  EXPECT_THROW(WriteReport(dir.path(), {}, ReportOptions{}), InputError);
  EXPECT_EQ(ReadFile(dir.path() / "report.html"), "old");
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

}  // namespace
}  // namespace irtrack::report
