#include "lexer.h"

#include <charconv>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>

namespace guff::md5::detail {

namespace {

// Doom's whitespace test on a signed char: <= ' ' also catches bytes >= 0x80.
inline bool is_space(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u <= 0x20 || u >= 0x80;
}
inline bool is_digit(char c) { return c >= '0' && c <= '9'; }
inline bool is_alpha(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
inline bool is_name_start(char c) { return is_alpha(c) || c == '_' || c == '/' || c == '\\' || c == '.'; }
inline bool is_name_char(char c) {
  return is_alpha(c) || is_digit(c) || c == '_' || c == '/' || c == '\\' || c == ':' || c == '.';
}
inline bool is_hex_digit(char c) { return is_digit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }
inline int digit_value(char c) {
  if (is_digit(c)) return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return c - 'A' + 10;
}

// Accumulates the digits of an integer token; false when the value exceeds `limit`.
bool accumulate(const Token& t, std::uint64_t limit, std::uint64_t& out) {
  std::string_view digits = t.value;
  std::uint64_t base = 10;
  switch (t.base) {
    case NumberBase::kDecimal: break;
    case NumberBase::kOctal: base = 8; break;
    case NumberBase::kHex:
      base = 16;
      digits.remove_prefix(2);
      break;
    case NumberBase::kBinary:
      base = 2;
      digits.remove_prefix(2);
      break;
  }
  std::uint64_t v = 0;
  for (const char c : digits) {
    v = v * base + static_cast<std::uint64_t>(digit_value(c));
    if (v > limit) return false;  // limit <= 2^62, so v * 16 + 15 cannot wrap before this
  }
  out = v;
  return true;
}

// A token's text for a message: printable ASCII kept, other bytes as \xNN, long text cut.
std::string printable(std::string_view s) {
  static constexpr std::size_t kMax = 40;
  std::string r;
  for (std::size_t i = 0; i < s.size() && i < kMax; ++i) {
    const auto u = static_cast<unsigned char>(s[i]);
    if (u >= 0x20 && u < 0x7f) {
      r += s[i];
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      r += "\\x";
      r += kHex[u >> 4];
      r += kHex[u & 15];
    }
  }
  if (s.size() > kMax) r += "...";
  return r;
}

std::string describe(const Token& t) {
  switch (t.kind) {
    case TokenKind::kNumber: return "number '" + printable(t.text) + "'";
    case TokenKind::kString: return "string " + printable(t.text);
    case TokenKind::kName: return "'" + printable(t.text) + "'";
    case TokenKind::kPunct: return "'" + printable(t.text) + "'";
    case TokenKind::kEnd:
    case TokenKind::kError: break;
  }
  return std::string();
}

}  // namespace

// ---- Lexer ---------------------------------------------------------------------------------

Lexer::Lexer(std::string_view text, bool concatenate_strings) : concatenate_(concatenate_strings) {
  if (const void* nul = std::memchr(text.data(), 0, text.size())) {
    text = text.substr(0, static_cast<std::size_t>(static_cast<const char*>(nul) - text.data()));
    nul_terminated_ = true;
  }
  text_ = text;
}

Lexer::Space Lexer::skip_space() {
  const std::size_t n = text_.size();
  while (pos_ < n) {
    const char c = text_[pos_];
    if (is_space(c)) {
      if (c == '\n') {
        ++line_;
        line_start_ = pos_ + 1;
      }
      ++pos_;
      continue;
    }
    if (c == '/' && pos_ + 1 < n && text_[pos_ + 1] == '/') {
      pos_ += 2;
      while (pos_ < n && text_[pos_] != '\n') ++pos_;
      continue;  // the newline itself is counted above
    }
    if (c == '/' && pos_ + 1 < n && text_[pos_ + 1] == '*') {
      // Doom closes the comment at the first '/' whose previous byte is '*', looking from the
      // byte after "/*" on: so "/*/" is a complete comment there, and here too.
      std::size_t p = pos_ + 2;
      for (; p < n; ++p) {
        if (text_[p] == '\n') {
          ++line_;
          line_start_ = p + 1;
        } else if (text_[p] == '/' && text_[p - 1] == '*') {
          break;
        }
      }
      if (p >= n) {
        pos_ = n;
        open_comment_ = true;
        return Space::kEnd;
      }
      pos_ = p + 1;
      // Doom steps over one more byte after "*/" unconditionally.
      if (pos_ < n && !is_space(text_[pos_])) return Space::kGlued;
      continue;
    }
    return Space::kToken;
  }
  return Space::kEnd;
}

void Lexer::next(Token& t) {
  t.is_float = false;
  t.base = NumberBase::kDecimal;
  t.note = {};
  const Space s = skip_space();
  t.line = line_;
  t.column = static_cast<int>(pos_ - line_start_) + 1;
  if (s == Space::kEnd) {
    t.kind = TokenKind::kEnd;
    t.text = t.value = {};
    if (open_comment_) {
      t.note = "inside an unterminated /* comment";
    } else if (nul_terminated_) {
      t.note = "at a NUL byte";
    }
    return;
  }
  if (s == Space::kGlued) {
    t.kind = TokenKind::kError;
    t.text = t.value = text_.substr(pos_, 1);
    t.note = "a token directly after '*/' (Doom 3 skips the byte after '*/'; put a space there)";
    return;
  }
  const char c = text_[pos_];
  if (is_digit(c) || (c == '.' && pos_ + 1 < text_.size() && is_digit(text_[pos_ + 1]))) {
    lex_number(t);
  } else if (c == '"' || c == '\'') {
    lex_string(t);
  } else if (is_name_start(c)) {
    const std::size_t start = pos_;
    ++pos_;
    while (pos_ < text_.size() && is_name_char(text_[pos_])) ++pos_;
    t.kind = TokenKind::kName;
    t.text = t.value = text_.substr(start, pos_ - start);
  } else {
    // Doom has a table of multi-byte operators; none of them is valid where the MD5 grammar
    // reads punctuation, so one byte per token gives the same accept/reject decisions.
    t.kind = TokenKind::kPunct;
    t.text = t.value = text_.substr(pos_, 1);
    ++pos_;
  }
}

void Lexer::lex_number(Token& t) {
  const std::size_t n = text_.size();
  const std::size_t start = pos_;
  auto at = [&](std::size_t i) { return i < n ? text_[i] : '\0'; };
  std::size_t num_end;
  t.kind = TokenKind::kNumber;
  if (text_[pos_] == '0' && at(pos_ + 1) != '.') {
    const char c2 = at(pos_ + 1);
    if (c2 == 'x' || c2 == 'X') {
      pos_ += 2;
      while (pos_ < n && is_hex_digit(text_[pos_])) ++pos_;
      t.base = NumberBase::kHex;
    } else if (c2 == 'b' || c2 == 'B') {
      pos_ += 2;
      while (pos_ < n && (text_[pos_] == '0' || text_[pos_] == '1')) ++pos_;
      t.base = NumberBase::kBinary;
    } else {
      // Leading zero: octal, as Doom ("010" is 8; "08" is the two numbers 0 and 8).
      ++pos_;
      while (pos_ < n && text_[pos_] >= '0' && text_[pos_] <= '7') ++pos_;
      t.base = NumberBase::kOctal;
    }
    num_end = pos_;
  } else {
    int dots = 0;
    while (pos_ < n && (is_digit(text_[pos_]) || text_[pos_] == '.')) {
      if (text_[pos_] == '.') ++dots;
      ++pos_;
    }
    // Only a lower-case 'e' starts an exponent: "1.5E-05" is 1.5 followed by the name "E".
    if (dots == 0 && at(pos_) == 'e') dots = 1;
    if (dots > 1) {
      t.kind = TokenKind::kError;
      t.text = t.value = text_.substr(start, pos_ - start);
      t.note = "more than one '.' in a number";
      return;
    }
    if (dots == 1) {
      t.is_float = true;
      if (at(pos_) == 'e') {
        ++pos_;
        if (at(pos_) == '-' || at(pos_) == '+') ++pos_;
        const std::size_t digits = pos_;
        while (pos_ < n && is_digit(text_[pos_])) ++pos_;
        if (pos_ == digits) {
          // Doom reads a missing exponent as 0; Guff treats it as a damaged number.
          t.kind = TokenKind::kError;
          t.text = t.value = text_.substr(start, pos_ - start);
          t.note = "exponent without digits in a number";
          return;
        }
      } else if (at(pos_) == '#') {
        t.kind = TokenKind::kError;
        t.text = t.value = text_.substr(start, pos_ + 1 - start);
        t.note = "float exceptions such as 1.#INF or 1.#IND are not numbers";
        return;
      }
      num_end = pos_;
      const char s = at(pos_);
      if (s == 'f' || s == 'F' || s == 'l' || s == 'L') ++pos_;  // precision suffix, ignored
      t.text = text_.substr(start, pos_ - start);
      t.value = text_.substr(start, num_end - start);
      return;
    }
    num_end = pos_;
  }
  // Integer suffixes (up to two of u U l L), accepted and ignored as Doom does.
  for (int i = 0; i < 2; ++i) {
    const char s = at(pos_);
    if (s != 'u' && s != 'U' && s != 'l' && s != 'L') break;
    ++pos_;
  }
  t.text = text_.substr(start, pos_ - start);
  t.value = text_.substr(start, num_end - start);
}

void Lexer::lex_string(Token& t) {
  const char quote = text_[pos_];
  const std::size_t start = pos_;
  const std::size_t n = text_.size();
  bool concatenated = false;
  std::string_view segment;
  for (;;) {
    const std::size_t seg_start = pos_ + 1;
    std::size_t p = seg_start;
    while (p < n && text_[p] != quote && text_[p] != '\n') ++p;
    if (p >= n || text_[p] == '\n') {
      t.kind = TokenKind::kError;
      t.text = t.value = text_.substr(start, p - start);
      t.note = p >= n ? "missing closing quote (end of file inside a quoted string)"
                      : "newline inside a quoted string (strings must close on their line)";
      pos_ = p;
      return;
    }
    segment = text_.substr(seg_start, p - seg_start);
    pos_ = p + 1;
    if (!concatenate_) break;
    // Look past whitespace and comments for another string with the same quote.
    const std::size_t save_pos = pos_, save_line_start = line_start_;
    const int save_line = line_;
    const bool save_open = open_comment_;
    if (skip_space() == Space::kToken && text_[pos_] == quote) {
      if (!concatenated) concat_.clear();
      concat_.append(segment);
      concatenated = true;
      continue;
    }
    pos_ = save_pos;
    line_start_ = save_line_start;
    line_ = save_line;
    open_comment_ = save_open;
    break;
  }
  t.kind = TokenKind::kString;
  t.text = text_.substr(start, pos_ - start);
  if (concatenated) {
    concat_.append(segment);
    t.value = concat_;
  } else {
    t.value = segment;
  }
}

// ---- numbers -------------------------------------------------------------------------------

NumberStatus to_int(const Token& t, bool negative, int& out) {
  std::uint64_t v = 0;
  if (!accumulate(t, static_cast<std::uint64_t>(INT_MAX), v)) return NumberStatus::kOutOfRange;
  const int i = static_cast<int>(v);
  out = negative ? -i : i;
  return NumberStatus::kOk;
}

NumberStatus to_float(const Token& t, bool negative, float& out) {
  float f = 0.0f;
  if (t.is_float || t.base == NumberBase::kDecimal) {
    const char* first = t.value.data();
    const char* last = first + t.value.size();
    const auto r = std::from_chars(first, last, f);
    if (r.ec == std::errc::result_out_of_range) {
      // from_chars reports underflow too; Doom reads tiny values as 0 or a denormal, so only
      // values beyond the float range are errors.
      double d = 0.0;
      const auto rd = std::from_chars(first, last, d);
      if (rd.ec != std::errc() || rd.ptr != last ||
          !(std::fabs(d) <= static_cast<double>(std::numeric_limits<float>::max())))
        return NumberStatus::kOutOfRange;
      f = static_cast<float>(d);
    } else if (r.ec != std::errc() || r.ptr != last) {
      return NumberStatus::kOutOfRange;  // cannot happen for a lexed number; stay safe anyway
    }
  } else {
    std::uint64_t v = 0;
    if (!accumulate(t, std::uint64_t{1} << 62, v)) return NumberStatus::kOutOfRange;
    f = static_cast<float>(v);
  }
  out = negative ? -f : f;
  return NumberStatus::kOk;
}

// ---- Reader --------------------------------------------------------------------------------

Reader::Reader(std::string_view text, std::string_view file_name, bool concatenate_strings)
    : lexer_(text, concatenate_strings), file_name_(file_name) {}

const Token& Reader::peek() {
  if (!have_token_) {
    lexer_.next(token_);
    have_token_ = true;
  }
  return token_;
}

std::string Reader::with_context(std::string message) const {
  if (ctx.item != nullptr) {
    message += " (";
    message += ctx.item;
    message += ' ' + std::to_string(ctx.index) + " of " + std::to_string(ctx.count);
    if (ctx.mesh >= 0) message += ", mesh " + std::to_string(ctx.mesh);
    message += ')';
  } else if (ctx.mesh >= 0) {
    message += " (mesh " + std::to_string(ctx.mesh) + ")";
  }
  return message;
}

bool Reader::fail_at(Where where, std::string message) {
  if (!failed_) {
    failed_ = true;
    error_.file = std::string(file_name_);
    error_.line = where.line;
    error_.column = where.column;
    error_.message = with_context(std::move(message));
  }
  return false;
}

bool Reader::fail_last(std::string message) { return fail_at(last_, std::move(message)); }

bool Reader::fail_expected(std::string_view what) {
  const Token& t = peek();
  std::string m;
  if (t.kind == TokenKind::kEnd) {
    m = "unexpected end of file";
    if (!t.note.empty()) {
      m += ' ';
      m += t.note;
    }
    m += ", expected ";
    m += what;
  } else if (t.kind == TokenKind::kError) {
    m = std::string(t.note) + ", expected ";
    m += what;
  } else {
    m = "expected ";
    m += what;
    m += ", found " + describe(t);
  }
  return fail_at(Where{t.line, t.column}, std::move(m));
}

bool Reader::keyword(std::string_view kw, std::string_view what) {
  if (failed_) return false;
  const Token& t = peek();
  if ((t.kind == TokenKind::kName || t.kind == TokenKind::kString || t.kind == TokenKind::kPunct) && t.value == kw) {
    last_ = Where{t.line, t.column};
    consume();
    return true;
  }
  return fail_expected(what);
}

bool Reader::optional_keyword(std::string_view kw) {
  if (failed_) return false;
  const Token& t = peek();
  if ((t.kind == TokenKind::kName || t.kind == TokenKind::kString) && t.value == kw) {
    last_ = Where{t.line, t.column};
    consume();
    return true;
  }
  return false;
}

bool Reader::open_block(std::string_view kw, std::string_view what) {
  return keyword(kw, what) && keyword("{", "'{' after '" + std::string(kw) + "'");
}

bool Reader::end_section() {
  if (!keyword("}", "'}'")) return false;
  ctx = {};
  return true;
}

bool Reader::close_block(std::string_view item, std::string_view count_name, int n) {
  if (!at_punct('}')) {
    return fail_expected("'}' after the last " + std::string(item) + " (" + std::string(count_name) + " is " +
                         std::to_string(n) + ")");
  }
  return keyword("}", "'}'");
}

bool Reader::item_index(std::string_view kw, std::string_view what, std::string_view label, int position) {
  int index = 0;
  if (!keyword(kw, "'" + std::string(kw) + "'") || !integer(index, what)) return false;
  if (index != position) {
    return fail_last(std::string(label) + " " + std::to_string(index) + " must equal its position " +
                     std::to_string(position));
  }
  return true;
}

bool Reader::at_punct(char c) {
  if (failed_) return false;
  const Token& t = peek();
  return t.kind == TokenKind::kPunct && t.value[0] == c;
}

const Token& Reader::signed_token(Where& first, bool& negative) {
  const Token* t = &peek();
  first = Where{t->line, t->column};
  negative = false;
  if (t->kind == TokenKind::kPunct && t->value[0] == '-') {
    negative = true;
    consume();
    t = &peek();
  }
  return *t;
}

bool Reader::integer(int& out, std::string_view what) {
  if (failed_) return false;
  Where first;
  bool negative = false;
  const Token* t = &signed_token(first, negative);
  if (t->kind != TokenKind::kNumber || t->is_float) return fail_expected(what);
  if (to_int(*t, negative, out) != NumberStatus::kOk) {
    return fail_at(first, "integer " + std::string(negative ? "-" : "") + printable(t->text) +
                              " is out of range (Guff accepts magnitudes up to 2147483647)");
  }
  last_ = first;
  consume();
  return true;
}

bool Reader::number(float& out, std::string_view what) { return read_number(out, {}, what); }

bool Reader::read_number(float& out, std::string_view prefix, std::string_view what) {
  if (failed_) return false;
  Where first;
  bool negative = false;
  const Token* t = &signed_token(first, negative);
  if (t->kind != TokenKind::kNumber) {
    return prefix.empty() ? fail_expected(what) : fail_expected(std::string(prefix) += what);
  }
  if (to_float(*t, negative, out) != NumberStatus::kOk) {
    return fail_at(first,
                   "number " + std::string(negative ? "-" : "") + printable(t->text) + " is out of the float range");
  }
  last_ = first;
  consume();
  return true;
}

bool Reader::name(std::string& out, std::string_view what) {
  if (failed_) return false;
  const Token& t = peek();
  if (t.kind != TokenKind::kName && t.kind != TokenKind::kString) return fail_expected(what);
  out.assign(t.value);
  last_ = Where{t.line, t.column};
  consume();
  return true;
}

bool Reader::vec(float* out, int n, std::string_view open_what, std::string_view what) {
  if (failed_) return false;
  {
    const Token& t = peek();
    if (t.kind != TokenKind::kPunct || t.value[0] != '(') {
      return fail_expected("'(' " + std::string(open_what));
    }
    consume();
  }
  for (int i = 0; i < n; ++i) {
    if (!read_number(out[i], "number in ", what)) return false;
  }
  const Token& t = peek();
  if (t.kind != TokenKind::kPunct || t.value[0] != ')') {
    return fail_expected("')' after the " + std::to_string(n) + " numbers of " + std::string(what));
  }
  consume();
  return true;
}

bool Reader::count(int& out, std::string_view keyword_name, std::string_view what, int min_value,
                   std::int64_t min_bytes_per_item) {
  if (!integer(out, what)) return false;
  const std::string head = std::string(keyword_name) + ' ' + std::to_string(out);
  if (out < min_value) {
    return fail_last(head + (min_value == 0 ? " is negative" : " is not allowed") +
                     " (must be >= " + std::to_string(min_value) + ")");
  }
  if (std::int64_t{out} * min_bytes_per_item > static_cast<std::int64_t>(remaining())) {
    return fail_last(head + " is more than the rest of the file can hold");
  }
  if (out > kMaxCount) {
    return fail_last(head + " is more than Guff's limit of " + std::to_string(kMaxCount));
  }
  return true;
}

bool Reader::keyed_count(int& out, std::string_view kw, std::string_view after, std::string_view what, int min_value,
                         std::int64_t min_bytes_per_item) {
  return keyword(kw, "'" + std::string(kw) + "' " + std::string(after)) &&
         count(out, kw, what, min_value, min_bytes_per_item);
}

bool read_header(Reader& r, std::string& commandline) {
  int version = 0;
  if (!r.keyword("MD5Version", "'MD5Version' at the start of the file")) return false;
  if (!r.integer(version, "integer version number after 'MD5Version'")) return false;
  if (version != 10) {
    return r.fail_last("MD5Version " + std::to_string(version) + " is not supported (Guff reads version 10)");
  }
  return r.keyword("commandline", "'commandline' after the version") &&
         r.name(commandline, "commandline string after 'commandline'");
}

bool read_joint_name_and_parent(Reader& r, int i, std::string& name, int& parent, Where* name_at, Where* parent_at) {
  int p = 0;
  if (!r.name(name, "joint name")) return false;
  if (name_at != nullptr) *name_at = r.last();
  if (!r.integer(p, "integer parent index after the joint name")) return false;
  if (parent_at != nullptr) *parent_at = r.last();
  // Any negative parent makes a root, as in Doom's md5mesh loader (which has no single-root
  // rule; Sauerbraten's player model has three roots). Joint 0 is always a root: its parent can
  // only be negative, because every parent must be an earlier joint (later stages rely on it).
  if (i == 0 && p >= 0) {
    return r.fail_last("joint 0 must be the root (parent < 0), but its parent is " + std::to_string(p));
  }
  if (i > 0 && p >= i) {
    return r.fail_last("parent " + std::to_string(p) + " of joint " + std::to_string(i) +
                       " must be an earlier joint (0.." + std::to_string(i - 1) + ") or negative (a root)");
  }
  parent = p < 0 ? -1 : p;
  return true;
}

}  // namespace guff::md5::detail
