#include "core/markerset/glob.h"

#include <cstddef>

namespace mimic {
namespace {

/// Matches the bracket expression starting at pattern[p] == '[' against c. Sets `end` to the index
/// one past the closing ']'. Returns false with end = npos when the bracket is unterminated.
bool MatchBracket(std::string_view pattern, std::size_t p, char c, std::size_t& end) {
  std::size_t i = p + 1;
  bool negate = false;
  if (i < pattern.size() && (pattern[i] == '!' || pattern[i] == '^')) {
    negate = true;
    ++i;
  }
  bool member = false;
  bool first = true;
  while (i < pattern.size() && (first || pattern[i] != ']')) {
    first = false;
    char lo = pattern[i];
    if (lo == '\\' && i + 1 < pattern.size()) lo = pattern[++i];
    char hi = lo;
    // a range a-z (a '-' before the closing ']' is a literal)
    if (i + 2 < pattern.size() && pattern[i + 1] == '-' && pattern[i + 2] != ']') {
      hi = pattern[i + 2];
      if (hi == '\\' && i + 3 < pattern.size()) {
        hi = pattern[i + 3];
        ++i;
      }
      i += 2;
    }
    if (lo <= c && c <= hi) member = true;
    ++i;
  }
  if (i >= pattern.size()) {
    end = std::string_view::npos;
    return false;
  }
  end = i + 1;
  return member != negate;
}

}  // namespace

std::string GlobError(std::string_view pattern) {
  if (pattern.empty()) return "empty pattern";
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] == '\\') {
      if (i + 1 == pattern.size()) return "trailing '\\'";
      ++i;
    } else if (pattern[i] == '[') {
      std::size_t end = 0;
      MatchBracket(pattern, i, '\0', end);
      if (end == std::string_view::npos) return "unterminated '['";
      i = end - 1;
    }
  }
  return "";
}

bool GlobMatch(std::string_view pattern, std::string_view text) {
  if (!GlobError(pattern).empty()) return false;
  // Iterative matcher with one backtrack point: the position after the last '*' and the text
  // position it was tried at. Linear in |pattern| * |text| at worst.
  std::size_t p = 0, t = 0;
  std::size_t star_p = std::string_view::npos, star_t = 0;
  while (t < text.size()) {
    bool advanced = false;
    if (p < pattern.size()) {
      const char pc = pattern[p];
      if (pc == '*') {
        star_p = ++p;
        star_t = t;
        continue;
      }
      if (pc == '?') {
        ++p;
        ++t;
        advanced = true;
      } else if (pc == '[') {
        std::size_t end = 0;
        if (MatchBracket(pattern, p, text[t], end)) {
          p = end;
          ++t;
          advanced = true;
        }
      } else {
        const std::size_t lit = (pc == '\\') ? p + 1 : p;
        if (pattern[lit] == text[t]) {
          p = lit + 1;
          ++t;
          advanced = true;
        }
      }
    }
    if (advanced) continue;
    // mismatch: let the last '*' swallow one more character, or fail
    if (star_p == std::string_view::npos) return false;
    p = star_p;
    t = ++star_t;
  }
  // the text is used up: what remains of the pattern must be stars
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

}  // namespace mimic
