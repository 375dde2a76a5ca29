// SPDX-License-Identifier: MIT
// Text for HTML and XML documents (the report's HTML, the KML exports).
#pragma once

#include <string>
#include <string_view>

namespace irtrack {

// Escapes & < > " ' for text and attribute values (valid in HTML and XML).
std::string EscapeXml(std::string_view text);

}  // namespace irtrack
