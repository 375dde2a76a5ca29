// SPDX-License-Identifier: MIT
// Small string helpers of the CSV and command-line readers.
#pragma once

#include <string>
#include <vector>

namespace irtrack {

// Without leading and trailing spaces and tabs.
std::string Trim(const std::string& s);
// The fields between separators ("a,,b" -> a, "", b; "" -> one empty field).
std::vector<std::string> Split(const std::string& s, char separator);
// The parts with `separator` between them.
std::string Join(const std::vector<std::string>& parts, const std::string& separator);

}  // namespace irtrack
