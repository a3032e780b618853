#pragma once
// Text for XML character data and attribute values (GPX, SVG): &, <, > and " escaped.
#include <string>

namespace stepcal::app {

[[nodiscard]] std::string xml_escape(const std::string& text);

}  // namespace stepcal::app
