#pragma once
// How validation messages print a value (private to the core): every digit a double needs.

#include <sstream>
#include <string>

namespace cdnc::detail {

inline std::string format(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

}  // namespace cdnc::detail
