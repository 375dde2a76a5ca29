// SPDX-License-Identifier: MIT
#include "report/html.h"

#include "core/error.h"
#include "core/version.h"
#include "report/base64.h"

namespace irtrack::report {
namespace {

constexpr char kStyle[] = R"(
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1900px; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { margin-top: 1.6em; border-bottom: 1px solid #ccc; } h3 { margin-top: 1.2em; }
.figures { display: flex; flex-wrap: wrap; gap: 1em; }
figure { margin: 0; max-width: 920px; flex: 1 1 600px; }
figure img { width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; margin-top: 0.3em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
caption { text-align: left; font-weight: bold; padding-bottom: 0.3em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f3f3f3; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
)";

// Runs once everything (the data: images included) has loaded.
constexpr char kScript[] = R"(
window.addEventListener('load', function () {
  var images = document.images, loaded = 0;
  for (var i = 0; i < images.length; ++i) {
    if (images[i].complete && images[i].naturalWidth > 0) ++loaded;
  }
  var body = document.body;
  var expected = parseInt(body.getAttribute('data-images-expected'), 10);
  var ok = loaded === images.length && images.length === expected;
  body.setAttribute('data-images-loaded', String(loaded));
  body.setAttribute('data-images-total', String(images.length));
  body.setAttribute('data-images-status', ok ? 'ok' : 'failed');
  document.title += ok ? ' [images ok]' : ' [images failed]';
});
)";

}  // namespace

HtmlPage::HtmlPage(std::string title) : title_(std::move(title)) {}

void HtmlPage::CloseFigureRow() {
  if (in_figure_row_) body_ += "</div>\n";
  in_figure_row_ = false;
}

void HtmlPage::Heading(int level, const std::string& text) {
  IRTRACK_CHECK(level == 2 || level == 3) << "heading level " << level;
  CloseFigureRow();
  const char* tag = level == 2 ? "h2" : "h3";
  body_ += '<';
  body_ += tag;
  body_ += '>';
  body_ += EscapeXml(text);
  body_ += "</";
  body_ += tag;
  body_ += ">\n";
}

void HtmlPage::Paragraph(const std::string& text) {
  CloseFigureRow();
  body_ += "<p>" + EscapeXml(text) + "</p>\n";
}

void HtmlPage::Preformatted(const std::string& text) {
  CloseFigureRow();
  body_ += "<pre>" + EscapeXml(text) + "</pre>\n";
}

void HtmlPage::Figure(const std::string& png_bytes, const std::string& alt, const std::string& caption) {
  if (!in_figure_row_) body_ += "<div class=\"figures\">\n";
  in_figure_row_ = true;
  ++figures_;
  body_ += "<figure><img alt=\"" + EscapeXml(alt) + "\" src=\"" + DataUri("image/png", png_bytes) +
           "\"><figcaption>" + EscapeXml(caption) + "</figcaption></figure>\n";
}

void HtmlPage::AddTable(const Table& table) {
  CloseFigureRow();
  body_ += "<table>\n";
  if (!table.caption.empty()) body_ += "<caption>" + EscapeXml(table.caption) + "</caption>\n";
  body_ += "<thead><tr>";
  for (const std::string& h : table.header) body_ += "<th>" + EscapeXml(h) + "</th>";
  body_ += "</tr></thead>\n<tbody>\n";
  for (const std::vector<std::string>& row : table.rows) {
    IRTRACK_CHECK(row.size() == table.header.size())
        << "table '" << table.caption << "': a row of " << row.size() << " cells under " << table.header.size()
        << " headers";
    body_ += "<tr>";
    for (const std::string& cell : row) body_ += "<td>" + EscapeXml(cell) + "</td>";
    body_ += "</tr>\n";
  }
  body_ += "</tbody></table>\n";
}

std::string HtmlPage::Render() const {
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                     EscapeXml(title_) + "</title>\n<style>" + kStyle + "</style>\n</head>\n";
  html += "<body data-images-expected=\"" + std::to_string(figures_) + "\">\n";
  html += "<h1>" + EscapeXml(title_) + "</h1>\n";
  html += body_;
  if (in_figure_row_) html += "</div>\n";
  html += "<p class=\"generator\">Written by irtrack " + EscapeXml(kVersion) + " (irtrack report).</p>\n";
  html += std::string("<script>") + kScript + "</script>\n</body>\n</html>\n";
  return html;
}

}  // namespace irtrack::report
