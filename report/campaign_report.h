// SPDX-License-Identifier: MIT
// The report of a campaign directory (`irtrack campaign ... --out DIR`):
//   runs.csv     combination,run,seed,method,<varied keys>,converged,failure,impact_error_km,
//                cep50_km,cep90_km,crlb_cep50_km,inside_90,nees,... (one row per run and method)
//   summary.csv  combination,method,<varied keys>,runs,failures,median_impact_error_km,
//                p90_impact_error_km,mean_nees,nees_lo95,nees_hi95,nees_consistent,coverage_90,
//                median_cep50_km,median_crlb_cep50_km,median_ratio_to_crlb,rms_position_error_m,
//                median_crlb_position_sigma_m,median_crlb_with_pose_cep50_km,
//                median_ratio_to_crlb_with_pose (docs/formats.md)
// The varied keys are the columns between `method` and `converged` in
// runs.csv and between `method` and `runs` in summary.csv (the same keys).
//
// Plots: impact error against each varied key (each run, and the median per
// value and method) with the Cramer-Rao CEP50 beside it, on a log axis; the
// mean NEES per combination with its 95 % interval; the coverage of the
// 90 % ellipse per combination; and the summary as a table.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/csv.h"
#include "report/run_report.h"

namespace irtrack::report {

struct CampaignData {
  std::filesystem::path dir;
  CsvTable runs;
  CsvTable summary;
  std::vector<std::string> varied_keys;
};

// True if `dir` holds runs.csv or summary.csv.
bool LooksLikeCampaignDir(const std::filesystem::path& dir);

// Reads and checks both files: every column of the contract present, the
// same varied keys in both. Throws InputError naming the file and column.
CampaignData ReadCampaignDir(const std::filesystem::path& dir);

// A number of a runs.csv / summary.csv cell: empty, "nan" or "-" is NaN (a
// failed run has no error); anything else must parse (InputError naming
// file:line and column).
double CellNumber(const CsvTable& table, size_t row, size_t column);
// A flag cell: 1/0, true/false, yes/no.
bool CellFlag(const CsvTable& table, size_t row, size_t column);

std::vector<ReportFigure> CampaignFigures(const CampaignData& campaign, const ReportOptions& options);
std::string CampaignReportHtml(const CampaignData& campaign, const ReportOptions& options);

}  // namespace irtrack::report
