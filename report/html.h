// SPDX-License-Identifier: MIT
// The report page: one self-contained HTML file. Plots are PNGs embedded as
// base64 data: URIs, the style sheet and the one script are inline, nothing
// is fetched (no network, no side files).
//
// The script runs on the window's load event and writes on <body>
//   data-images-loaded   the number of <img> that decoded (complete, naturalWidth > 0)
//   data-images-total    the number of <img> in the page
//   data-images-status   "ok" when every image decoded and their number is
//                        data-images-expected (the number of figures the
//                        report put in), else "failed"
// so a headless browser's --dump-dom shows whether the page is whole.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/markup.h"  // EscapeXml

namespace irtrack::report {

// Text is escaped with EscapeXml (core/markup.h).

struct Table {
  std::string caption;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // each as long as header
};

class HtmlPage {
 public:
  explicit HtmlPage(std::string title);

  void Heading(int level, const std::string& text);  // level 2 or 3 (the title is the h1)
  void Paragraph(const std::string& text);
  void Preformatted(const std::string& text);
  // A PNG plot with its caption; alt text for readers without images.
  void Figure(const std::string& png_bytes, const std::string& alt, const std::string& caption);
  // Throws std::logic_error if a row's length differs from the header's.
  void AddTable(const Table& table);

  int figures() const { return figures_; }
  std::string Render() const;

 private:
  std::string title_;
  std::string body_;
  int figures_ = 0;
  bool in_figure_row_ = false;
  void CloseFigureRow();
};

}  // namespace irtrack::report
