// SPDX-License-Identifier: MIT
// `irtrack report DIR [--out FILE]`: one self-contained HTML page (plots
// embedded as PNG data: URIs; no side files, no network) for a run
// directory (irtrack run --out, report/run_report.h) or a campaign
// directory (irtrack campaign --out, report/campaign_report.h).
//
// The page is written atomically (core/output_dir.h): on any error nothing
// is written, and an existing report is left as it was.
#pragma once

#include <filesystem>

#include "report/run_report.h"

namespace irtrack::report {

enum class DirKind { kRun, kCampaign };

// A campaign if DIR holds runs.csv or summary.csv, a run if it holds
// truth/trajectory.csv and an estimate; else InputError saying what either
// must contain.
DirKind DetectDirKind(const std::filesystem::path& dir);

// The page for DIR (either kind).
std::string ReportHtml(const std::filesystem::path& dir, const ReportOptions& options);

// Writes ReportHtml(dir) to `out` (default DIR/report.html); returns the path written.
std::filesystem::path WriteReport(const std::filesystem::path& dir, const std::filesystem::path& out,
                                  const ReportOptions& options);

}  // namespace irtrack::report
