// SPDX-License-Identifier: MIT
// Base64 (RFC 4648 section 4, with '=' padding, no line breaks): how the
// report embeds its PNG plots as data: URIs.
#pragma once

#include <string>
#include <string_view>

namespace irtrack::report {

std::string Base64Encode(std::string_view bytes);

// "data:<mime>;base64,<Base64Encode(bytes)>".
std::string DataUri(std::string_view mime_type, std::string_view bytes);

}  // namespace irtrack::report
