#include "agent/learning/variable.h"

#include <cctype>

namespace bootstrap::learning {
namespace {

bool IsName(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

}  // namespace

std::string Variable::Name() const {
  switch (kind) {
    case Kind::kSurface:
      return first;
    case Kind::kDeriv: {
      std::string name = "d(";
      name += first;
      name += ')';
      return name;
    }
    case Kind::kDiff: {
      std::string name = first;
      name += " - ";
      name += second;
      return name;
    }
  }
  return first;
}

p2p::Result<Variable> ParseVariable(std::string_view text) {
  const std::string_view t = Trim(text);
  if (t.size() > 3 && t.substr(0, 2) == "d(" && t.back() == ')') {
    const std::string_view inner = Trim(t.substr(2, t.size() - 3));
    if (IsName(inner)) return Variable::Deriv(std::string(inner));
  } else if (const size_t minus = t.find('-'); minus != std::string_view::npos) {
    const std::string_view a = Trim(t.substr(0, minus));
    const std::string_view b = Trim(t.substr(minus + 1));
    if (IsName(a) && IsName(b)) return Variable::Diff(std::string(a), std::string(b));
  } else if (IsName(t)) {
    return Variable::Surface(std::string(t));
  }
  std::string message = "'";
  message += text;
  message +=
      "' is not a variable: write a surface variable (y_l), its derivative (d(y_l)) or a "
      "difference (y_l - y_p)";
  return p2p::InvalidArgument(std::move(message));
}

}  // namespace bootstrap::learning
