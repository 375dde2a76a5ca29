// SPDX-License-Identifier: MIT
#include "report/html.h"

#include <gtest/gtest.h>

#include <regex>

namespace irtrack::report {
namespace {

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(EscapeXml, EscapesMarkupAndQuotes) {
  EXPECT_EQ(EscapeXml("a<b>&\"c\"'d'"), "a&lt;b&gt;&amp;&quot;c&quot;&#39;d&#39;");
  EXPECT_EQ(EscapeXml("±3σ [m/s]"), "±3σ [m/s]");  // UTF-8 passes through
}

TEST(HtmlPage, IsSelfContained) {
  HtmlPage page("run <1>");
  page.Heading(2, "Trajectory");
  page.Figure("\x89PNG fake", "alt \"text\"", "caption & more");
  page.Figure("\x89PNG fake2", "alt", "caption");
  page.Paragraph("x < y");
  const std::string html = page.Render();
  EXPECT_EQ(page.figures(), 2);
  EXPECT_EQ(Count(html, "<img "), 2);
  EXPECT_EQ(Count(html, "src=\"data:image/png;base64,"), 2);
  EXPECT_NE(html.find("data-images-expected=\"2\""), std::string::npos);
  EXPECT_NE(html.find("<title>run &lt;1&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("caption &amp; more"), std::string::npos);
  EXPECT_NE(html.find("alt=\"alt &quot;text&quot;\""), std::string::npos);
  EXPECT_NE(html.find("<p>x &lt; y</p>"), std::string::npos);
  EXPECT_NE(html.find("<meta charset=\"utf-8\">"), std::string::npos);
  // Nothing is fetched: no external src or href, no stylesheet link.
  EXPECT_FALSE(std::regex_search(html, std::regex("(src|href)=\"(https?:|file:|//|[a-zA-Z0-9_./-]+\\.(png|svg|css|js))")));
  EXPECT_EQ(Count(html, "<link"), 0);
  // The load-check script is there and sets the attributes the browser test reads.
  EXPECT_NE(html.find("data-images-status"), std::string::npos);
  EXPECT_NE(html.find("naturalWidth"), std::string::npos);
}

TEST(HtmlPage, FiguresShareARowUntilTheNextHeading) {
  HtmlPage page("t");
  page.Figure("a", "a", "a");
  page.Figure("b", "b", "b");
  page.Heading(2, "next");
  page.Figure("c", "c", "c");
  const std::string html = page.Render();
  EXPECT_EQ(Count(html, "<div class=\"figures\">"), 2);
  EXPECT_EQ(Count(html, "</div>"), 2);
}

TEST(HtmlPage, Tables) {
  HtmlPage page("t");
  page.AddTable({"caption <x>", {"quantity", "a"}, {{"impact error [km]", "0.032"}, {"x", "<1>"}}});
  const std::string html = page.Render();
  EXPECT_NE(html.find("<caption>caption &lt;x&gt;</caption>"), std::string::npos);
  EXPECT_NE(html.find("<th>quantity</th><th>a</th>"), std::string::npos);
  EXPECT_NE(html.find("<td>impact error [km]</td><td>0.032</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>&lt;1&gt;</td>"), std::string::npos);
  EXPECT_THROW(page.AddTable({"", {"a", "b"}, {{"only one"}}}), std::logic_error);
}

}  // namespace
}  // namespace irtrack::report
