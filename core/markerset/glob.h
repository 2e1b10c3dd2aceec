#pragma once
/// Shell-style wildcard patterns for marker-set ignore lists (`*Angles`, `PEL[OALP]`, `\*[0-9]*`).

#include <string>
#include <string_view>

namespace mimic {

/// Whether `text` matches `pattern` as a whole (case-sensitive). The pattern language:
///   `*`      any run of characters, also empty;
///   `?`      any one character;
///   `[abc]`, `[a-z]`, `[!abc]` one character of (or, with `!` or `^`, not of) the set; a `]` right
///            after the opening `[` (or after `[!`) is a member;
///   `\c`     the character c itself (so `\*` is a literal star);
///   anything else matches itself.
/// A malformed pattern (see GlobError) matches nothing.
bool GlobMatch(std::string_view pattern, std::string_view text);

/// Why `pattern` is malformed ("unterminated '['", "trailing '\\'", "empty pattern"), or "" when it
/// is well formed.
std::string GlobError(std::string_view pattern);

}  // namespace mimic
