// SPDX-License-Identifier: MIT
#include "report/report.h"

#include "core/error.h"
#include "core/output_dir.h"
#include "report/campaign_report.h"
#include "report/run_data.h"

namespace irtrack::report {

namespace fs = std::filesystem;

DirKind DetectDirKind(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir.string() + ": not a directory");
  if (LooksLikeCampaignDir(dir)) return DirKind::kCampaign;
  if (LooksLikeRunDir(dir)) return DirKind::kRun;
  throw InputError(dir.string() +
                   ": neither a run directory (truth/trajectory.csv and estimate.yaml, as written by irtrack run "
                   "--out) nor a campaign directory (runs.csv and summary.csv, as written by irtrack campaign --out)");
}

std::string ReportHtml(const fs::path& dir, const ReportOptions& options) {
  if (DetectDirKind(dir) == DirKind::kCampaign) return CampaignReportHtml(ReadCampaignDir(dir), options);
  return RunReportHtml(ReadRunDir(dir), options);
}

fs::path WriteReport(const fs::path& dir, const fs::path& out, const ReportOptions& options) {
  const fs::path path = out.empty() ? dir / "report.html" : out;
  const std::string html = ReportHtml(dir, options);
  WriteFileAtomically(path, html);
  return path;
}

}  // namespace irtrack::report
