#pragma once
// Internal to core/src/md5: the tokenizer Doom 3 uses for MD5 files (idLexer with "allow path
// names" and "no escape characters"; md5anim also sets "no string concatenation"), plus the
// Reader the two parsers are written with. See docs/md5.md for what Guff accepts and
// ../shared/reference/md5-format.md section 1 for Doom's rules.
//
// Contract:
// * The lexer never reads outside the text it was given. A NUL byte ends the text (Doom reads
//   the file into a zero-terminated buffer).
// * Whitespace is every byte <= 0x20 and, outside quoted strings, every byte >= 0x80 (Doom
//   compares a signed char, so UTF-8 / Latin-1 bytes between tokens are skipped).
// * `//` and `/* */` comments may appear between any two tokens. Doom always skips the byte
//   after "*/"; a token glued to "*/" would lose its first byte in Doom, so Guff rejects it.
// * Token kinds: names (bare words), quoted strings ("..." or '...', no escapes, closed on the
//   same line), numbers (sign NOT included: '-' is its own token), single-byte punctuation.
// * Lexical errors come back as a TokenKind::kError token; the Reader turns them into Errors.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "guff/base/math.h"
#include "guff/base/result.h"

namespace guff::md5::detail {

enum class TokenKind : std::uint8_t { kEnd, kError, kName, kString, kNumber, kPunct };

enum class NumberBase : std::uint8_t { kDecimal, kOctal, kHex, kBinary };

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string_view text;   // the source bytes (quotes, "0x", suffixes included)
  std::string_view value;  // name / punctuation byte / string contents (after concatenation) /
                           // number without its suffix. Valid until the next Lexer::next().
  std::string_view note;   // kError: what is wrong; kEnd: why the text ended ("" = normally)
  int line = 1;            // 1-based
  int column = 1;          // 1-based, counted in bytes
  bool is_float = false;   // numbers: has a '.' or an 'e' exponent
  NumberBase base = NumberBase::kDecimal;
};

class Lexer {
 public:
  // `concatenate_strings`: glue quoted strings separated only by whitespace/comments ("a" "b"
  // is one string "ab"), as Doom does for md5mesh but not md5anim.
  Lexer(std::string_view text, bool concatenate_strings);

  // Reads the next token into `out`. After kEnd every further call returns kEnd again.
  void next(Token& out);

  // Bytes not yet consumed (from the end of the last token to the end of the text).
  std::size_t remaining() const { return text_.size() - pos_; }

 private:
  enum class Space { kToken, kEnd, kGlued };
  Space skip_space();
  void lex_number(Token& t);
  void lex_string(Token& t);

  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_start_ = 0;  // offset of the first byte of the current line
  int line_ = 1;
  bool concatenate_ = false;
  bool nul_terminated_ = false;  // the text was cut at a NUL byte
  bool open_comment_ = false;    // the text ended inside /* ... */
  std::string concat_;           // storage for concatenated strings
};

// Number conversion. `negative` applies a preceding '-' token.
enum class NumberStatus { kOk, kOutOfRange };
// Integer tokens only (callers reject floats first). Guff is stricter than Doom: the magnitude
// must be <= INT_MAX (Doom silently wraps 4294967295 to -1).
NumberStatus to_int(const Token& t, bool negative, int& out);
// Any number token. Floats are rounded once to the nearest float (std::from_chars); values
// beyond FLT_MAX are kOutOfRange (Guff never produces Inf or NaN); -0 stays negative zero.
NumberStatus to_float(const Token& t, bool negative, float& out);

// What the parser is in the middle of, appended to error messages as " (vert 3 of 24, mesh 0)".
// Plain fields so that updating it per item costs nothing.
struct Context {
  const char* item = nullptr;  // "joint", "vert", "frame", ... or nullptr
  int index = 0;
  int count = 0;
  int mesh = -1;  // >= 0: inside mesh block `mesh`
};

// A token position remembered for a later error.
struct Where {
  int line = 0;
  int column = 0;
};

// Pull parser over the Lexer with Doom's "expect" operations. Every method returns false after
// recording the first error; later calls keep that first error. Tokens are only lexed when a
// method asks for them, so nothing after the last token a grammar reads is ever looked at.
class Reader {
 public:
  Reader(std::string_view text, std::string_view file_name, bool concatenate_strings);

  // Consumes the keyword `kw` (a bare word, a quoted string or punctuation with that text, as
  // Doom compares token text). `what` completes "expected ..." when it is missing.
  bool keyword(std::string_view kw, std::string_view what);
  // True (and consumed) when the next token is `kw`; false otherwise, consuming nothing. A
  // lexical error is left for the next call to report.
  bool optional_keyword(std::string_view kw);
  // True when the next token is punctuation `c` (not consumed).
  bool at_punct(char c);
  // Optional '-' token then an integer token.
  bool integer(int& out, std::string_view what);
  // Optional '-' token then any number token.
  bool number(float& out, std::string_view what);
  // A quoted string or a bare word (Doom takes any token; Guff refuses numbers and punctuation).
  bool name(std::string& out, std::string_view what);
  // "( f f ... )" with exactly n numbers. `open_what` completes "expected '(' ...",
  // `what` names the vector in the other messages.
  bool vec(float* out, int n, std::string_view open_what, std::string_view what);
  template <typename V>  // Vec2 / Vec3
  bool vec(V& v, std::string_view open_what, std::string_view what) {
    float tmp[V::length()] = {};
    if (!vec(tmp, static_cast<int>(V::length()), open_what, what)) return false;
    for (typename V::length_type i = 0; i < V::length(); ++i) v[i] = tmp[i];
    return true;
  }

  // "KW {": `what` completes "expected ..." when KW is missing.
  bool open_block(std::string_view kw, std::string_view what);
  // The '}' closing a block of n items: "expected '}' after the last ITEM (COUNT_NAME is n)".
  bool close_block(std::string_view item, std::string_view count_name, int n);
  // The '}' that ends a section; the section's context (ctx) ends with it.
  bool end_section();
  // "KW INT" where INT must equal `position`; `what` completes "expected ..." for INT and
  // `label` names it when it differs ("vert index 3 must equal its position 2").
  bool item_index(std::string_view kw, std::string_view what, std::string_view label, int position);

  // Reads "INT" as a count of items that each take at least `min_bytes_per_item` bytes of text,
  // checking `min_value <= n`, n <= kMaxCount and that the rest of the text could hold n items.
  // `keyword` names the count in messages ("numverts").
  bool count(int& out, std::string_view keyword, std::string_view what, int min_value, std::int64_t min_bytes_per_item);
  // "KW INT": the keyword (`after` completes "expected 'KW' ...") then count(out, KW, ...).
  bool keyed_count(int& out, std::string_view kw, std::string_view after, std::string_view what, int min_value,
                   std::int64_t min_bytes_per_item);

  // Fails at the first token of the last value read, or at `where`.
  bool fail_last(std::string message);
  bool fail_at(Where where, std::string message);
  // Fails with "expected WHAT, found ..." at the next token.
  bool fail_expected(std::string_view what);

  // A Warning at `where` in this file (parsing goes on).
  Warning warning_at(Where where, std::string message) const {
    return Warning{std::string(file_name_), where.line, where.column, std::move(message)};
  }

  Where last() const { return last_; }
  // Where the next token starts (it is lexed, not consumed).
  Where next_at() {
    const Token& t = peek();
    return Where{t.line, t.column};
  }
  std::size_t remaining() const { return lexer_.remaining(); }
  Error take_error() { return std::move(error_); }

  Context ctx;

  static constexpr int kMaxCount = 1 << 24;

 private:
  const Token& peek();
  void consume() { have_token_ = false; }
  // number() with "expected " + prefix + what as the message.
  bool read_number(float& out, std::string_view prefix, std::string_view what);
  // A number's token: consumes a leading '-' (negative) and returns the token after it; first is
  // where the number starts (the '-' when there is one).
  const Token& signed_token(Where& first, bool& negative);
  std::string with_context(std::string message) const;

  Lexer lexer_;
  Token token_;
  bool have_token_ = false;
  bool failed_ = false;
  Where last_;
  std::string_view file_name_;
  Error error_;
};

// Reads "MD5Version 10 commandline TOKEN", the header both file types start with.
bool read_header(Reader& r, std::string& commandline);

// Reads "NAME PARENT" of joint i of a joints/hierarchy section and checks what both file types
// require of the hierarchy: joint 0 is a root and every other parent is negative (another root)
// or an earlier joint. A negative parent is stored as -1. name_at / parent_at (optional) get
// where the two tokens are.
bool read_joint_name_and_parent(Reader& r, int i, std::string& name, int& parent, Where* name_at = nullptr,
                                Where* parent_at = nullptr);

// Runs `parse` over the whole text: the file it filled, or the error that stopped it.
template <class File>
Result<File> parse_file(std::string_view text, std::string_view file_name, bool concatenate_strings,
                        bool (*parse)(Reader&, File&)) {
  Reader r(text, file_name, concatenate_strings);
  File file;
  if (!parse(r, file)) return r.take_error();
  return file;
}

}  // namespace guff::md5::detail
