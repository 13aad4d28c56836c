// Text from input files and command lines, made safe to print: messages
// that quote input (a key, a value, a file name) must not pass the input's
// raw bytes to the user's terminal, where an escape sequence would act.
#pragma once

#include <string>
#include <string_view>

namespace formation::io {

/// `bytes` with everything that is not printable text escaped: ASCII control
/// characters and DEL as \n, \t, \r or \xHH; bytes that are not valid UTF-8
/// (stray continuation bytes, overlong or truncated sequences, surrogates,
/// code points above U+10FFFF) as \xHH, one per byte; C1 controls
/// (U+0080-U+009F), the line and paragraph separators and the bidirectional
/// overrides and isolates as \u{HHHH}. Valid printable UTF-8 and backslashes
/// pass unchanged, so Printable(Printable(s)) == Printable(s).
std::string Printable(std::string_view bytes);

}  // namespace formation::io
