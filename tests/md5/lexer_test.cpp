// The MD5 tokenizer on its own: Doom 3's idLexer rules (md5-format.md section 1).

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

// The lexer is internal to core; the tests reach it by path on purpose.
#include "md5/src/lexer.h"

namespace guff::md5::detail {
namespace {

struct Tok {
  TokenKind kind;
  std::string value;
  int line;
  int column;
  bool is_float;
  std::string note;
};

std::vector<Tok> lex(std::string_view text, bool concat = false) {
  Lexer lx(text, concat);
  std::vector<Tok> out;
  Token t;
  for (int guard = 0; guard < 10000; ++guard) {
    lx.next(t);
    out.push_back({t.kind, std::string(t.value), t.line, t.column, t.is_float, std::string(t.note)});
    if (t.kind == TokenKind::kEnd || t.kind == TokenKind::kError) break;
  }
  return out;
}

std::vector<std::string> values(std::string_view text, bool concat = false) {
  std::vector<std::string> v;
  for (const Tok& t : lex(text, concat)) {
    if (t.kind == TokenKind::kEnd) break;
    v.push_back(t.kind == TokenKind::kError ? "ERROR" : t.value);
  }
  return v;
}

using Strings = std::vector<std::string>;

TEST(LexerTest, WhitespaceIsEveryByteUpTo0x20) {
  EXPECT_EQ(values("a\tb\x01"
                   "c\x0b"
                   "d\x1f"
                   "e\r\nf\x0c"
                   "g"),
            (Strings{"a", "b", "c", "d", "e", "f", "g"}));
}

TEST(LexerTest, HighBytesOutsideQuotesAreWhitespaceInsideKept) {
  // UTF-8 "é" (C3 A9) splits a bare word, as Doom's signed-char test does; in quotes it stays.
  EXPECT_EQ(values("ab\xC3\xA9"
                   "cd \"x\xC3\xA9y\""),
            (Strings{"ab", "cd", "x\xC3\xA9y"}));
}

TEST(LexerTest, LineCommentsAndBlockCommentsBetweenTokens) {
  EXPECT_EQ(values("a // b c\nd /* e\n f */ g /**/ h\"s\"// x\n0/**/ 1"), (Strings{"a", "d", "g", "h", "s", "0", "1"}));
}

TEST(LexerTest, SlashInsideANameIsNotAComment) {
  // As in Doom: '/' continues a path-like name, so "d//x" is one name and "d/*" is not a comment.
  EXPECT_EQ(values("d//x d/* e"), (Strings{"d//x", "d/", "*", "e"}));
}

TEST(LexerTest, LinesAndColumnsCountBytesAndCrLf) {
  const auto t =
      lex("a\r\n  bc /* \n */ d\n\xC3\xA9"
          "e");
  ASSERT_EQ(t.size(), 5u);
  EXPECT_EQ(t[0].line, 1);
  EXPECT_EQ(t[0].column, 1);
  EXPECT_EQ(t[1].line, 2);
  EXPECT_EQ(t[1].column, 3);
  EXPECT_EQ(t[2].line, 3);  // after the newline inside the block comment
  EXPECT_EQ(t[2].column, 5);
  EXPECT_EQ(t[3].line, 4);
  EXPECT_EQ(t[3].column, 3);  // two UTF-8 bytes before it
  EXPECT_EQ(t[4].kind, TokenKind::kEnd);
}

TEST(LexerTest, SlashStarSlashIsAClosedCommentAsInDoom) { EXPECT_EQ(values("a /*/ b"), (Strings{"a", "b"})); }

TEST(LexerTest, TokenGluedToCommentEndIsAnError) {
  const auto t = lex("a /* x */b");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].kind, TokenKind::kError);
  EXPECT_EQ(t[1].column, 10);
  EXPECT_NE(t[1].note.find("'*/'"), std::string::npos);
}

TEST(LexerTest, UnterminatedBlockCommentEndsTheText) {
  const auto t = lex("a /* b c");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].kind, TokenKind::kEnd);
  EXPECT_NE(t[1].note.find("unterminated"), std::string::npos);
}

TEST(LexerTest, EmbeddedNulEndsTheText) {
  const std::string text("a b\0c d", 7);
  const auto t = lex(text);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[1].value, "b");
  EXPECT_EQ(t[2].kind, TokenKind::kEnd);
  EXPECT_NE(t[2].note.find("NUL"), std::string::npos);
}

TEST(LexerTest, QuotedStringsHaveNoEscapes) {
  const auto t = lex(R"("a\"b" 'c d')");
  // The backslash is an ordinary byte, so the string ends at the second quote.
  EXPECT_EQ(values(R"("a\" b")"), (Strings{"a\\", "b", "ERROR"}));
  ASSERT_GE(t.size(), 2u);
  EXPECT_EQ(t[0].kind, TokenKind::kString);
  EXPECT_EQ(t[0].value, "a\\");
}

TEST(LexerTest, SingleQuotedLiteralIsAString) {
  const auto t = lex("'c d'");
  ASSERT_EQ(t[0].kind, TokenKind::kString);
  EXPECT_EQ(t[0].value, "c d");
}

TEST(LexerTest, StringMustCloseOnItsLine) {
  const auto t = lex("x \"abc\ndef\"");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].kind, TokenKind::kError);
  EXPECT_EQ(t[1].line, 1);
  EXPECT_EQ(t[1].column, 3);
  EXPECT_NE(t[1].note.find("newline inside a quoted string"), std::string::npos);
}

TEST(LexerTest, StringAtEndOfTextNeedsClosingQuote) {
  const auto t = lex("\"abc");
  EXPECT_EQ(t[0].kind, TokenKind::kError);
  EXPECT_NE(t[0].note.find("missing closing quote"), std::string::npos);
}

TEST(LexerTest, ConcatenationOnlyWhenAsked) {
  EXPECT_EQ(values("\"ab\" /* c */ \"cd\"\n\"ef\" x", true), (Strings{"abcdef", "x"}));
  EXPECT_EQ(values("\"ab\" \"cd\"", false), (Strings{"ab", "cd"}));
  // Different quote kinds are not glued.
  EXPECT_EQ(values("\"ab\" 'cd'", true), (Strings{"ab", "cd"}));
}

TEST(LexerTest, ConcatenationDoesNotSwallowFollowingTokens) {
  const auto t = lex("\"ab\"\n  x", true);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[1].value, "x");
  EXPECT_EQ(t[1].line, 2);
  EXPECT_EQ(t[1].column, 3);
}

TEST(LexerTest, NamesAllowPathCharacters) {
  EXPECT_EQ(values("upperarm.L models/a\\b:c.d _x1 .hidden /abs"),
            (Strings{"upperarm.L", "models/a\\b:c.d", "_x1", ".hidden", "/abs"}));
  // '-' ends a name; ':' cannot start one.
  EXPECT_EQ(values("a-b :c"), (Strings{"a", "-", "b", ":", "c"}));
}

TEST(LexerTest, MinusIsASeparateToken) {
  const auto t = lex("-0 - 5 -.5");
  ASSERT_EQ(t.size(), 7u);
  EXPECT_EQ(t[0].kind, TokenKind::kPunct);
  EXPECT_EQ(t[0].value, "-");
  EXPECT_EQ(t[1].kind, TokenKind::kNumber);
  EXPECT_EQ(t[1].value, "0");
  EXPECT_EQ(t[2].value, "-");
  EXPECT_EQ(t[3].value, "5");
  EXPECT_EQ(t[4].value, "-");
  EXPECT_EQ(t[5].value, ".5");
  EXPECT_TRUE(t[5].is_float);
}

TEST(LexerTest, UpperCaseExponentIsNotPartOfTheNumber) {
  EXPECT_EQ(values("1.5E-05"), (Strings{"1.5", "E", "-", "05"}));
  const auto t = lex("1.5e-05 2e3");
  EXPECT_EQ(t[0].value, "1.5e-05");
  EXPECT_TRUE(t[0].is_float);
  EXPECT_EQ(t[1].value, "2e3");
  EXPECT_TRUE(t[1].is_float);
}

TEST(LexerTest, LeadingZeroIsOctal) {
  EXPECT_EQ(values("010 08 0.5 00.5"), (Strings{"010", "0", "8", "0.5", "00", ".5"}));
}

TEST(LexerTest, NumberErrors) {
  EXPECT_NE(lex("1.2.3")[0].note.find("more than one '.'"), std::string::npos);
  EXPECT_NE(lex("1.#INF")[0].note.find("1.#INF"), std::string::npos);
  EXPECT_NE(lex("1.#IND")[0].note.find("float exceptions"), std::string::npos);
  EXPECT_NE(lex("1e+ x")[0].note.find("exponent"), std::string::npos);
  EXPECT_EQ(lex("nan")[0].kind, TokenKind::kName);
  EXPECT_EQ(lex("inf")[0].kind, TokenKind::kName);
}

TEST(LexerTest, SuffixesAreAcceptedAndIgnored) {
  const auto t = lex("1.5f 2.5L 7u 9UL 3.0fx");
  EXPECT_EQ(t[0].value, "1.5");
  EXPECT_EQ(t[1].value, "2.5");
  EXPECT_EQ(t[2].value, "7");
  EXPECT_FALSE(t[2].is_float);
  EXPECT_EQ(t[3].value, "9");
  EXPECT_EQ(t[4].value, "3.0");
  EXPECT_EQ(t[5].value, "x");  // only one float suffix byte
}

// Token -> value helpers, through a real lexed token.
int int_of(std::string_view text, bool negative = false, bool* ok = nullptr) {
  Lexer lx(text, false);
  Token t;
  lx.next(t);
  EXPECT_EQ(t.kind, TokenKind::kNumber) << text;
  int v = 0;
  const bool good = to_int(t, negative, v) == NumberStatus::kOk;
  if (ok != nullptr) *ok = good;
  return v;
}

float float_of(std::string_view text, bool negative = false, bool* ok = nullptr) {
  Lexer lx(text, false);
  Token t;
  lx.next(t);
  EXPECT_EQ(t.kind, TokenKind::kNumber) << text;
  float v = 0.0f;
  const bool good = to_float(t, negative, v) == NumberStatus::kOk;
  if (ok != nullptr) *ok = good;
  return v;
}

TEST(LexerTest, IntegerBases) {
  EXPECT_EQ(int_of("010"), 8);
  EXPECT_EQ(int_of("0"), 0);
  EXPECT_EQ(int_of("0x1F"), 31);
  EXPECT_EQ(int_of("0XfF"), 255);
  EXPECT_EQ(int_of("0b101"), 5);
  EXPECT_EQ(int_of("123"), 123);
  EXPECT_EQ(int_of("5", true), -5);
}

TEST(LexerTest, IntegerOverflowIsAnError) {
  bool ok = false;
  EXPECT_EQ(int_of("2147483647", false, &ok), 2147483647);
  EXPECT_TRUE(ok);
  int_of("2147483648", false, &ok);
  EXPECT_FALSE(ok);
  int_of("4294967295", false, &ok);  // Doom reads -1 here
  EXPECT_FALSE(ok);
  int_of("2147483648", true, &ok);  // magnitude rule: -2147483648 is refused too
  EXPECT_FALSE(ok);
  int_of("0xffffffffffffffffff", false, &ok);
  EXPECT_FALSE(ok);
  int_of("99999999999999999999999999", false, &ok);
  EXPECT_FALSE(ok);
}

TEST(LexerTest, FloatValues) {
  EXPECT_EQ(float_of("0.5"), 0.5f);
  EXPECT_EQ(float_of(".25"), 0.25f);
  EXPECT_EQ(float_of("1."), 1.0f);
  EXPECT_EQ(float_of("1.5e-05"), 1.5e-05f);
  EXPECT_EQ(float_of("2e3"), 2000.0f);
  EXPECT_EQ(float_of("010"), 8.0f);  // an octal integer read as a float
  EXPECT_EQ(float_of("0x10"), 16.0f);
  EXPECT_EQ(float_of("0.1"), 0.1f);  // correctly rounded
  EXPECT_EQ(float_of("3.4028235e38"), 3.4028235e38f);
}

TEST(LexerTest, NegativeZeroStaysNegative) {
  const float a = float_of("0", true);
  const float b = float_of("0.000000", true);
  EXPECT_EQ(a, 0.0f);
  EXPECT_TRUE(std::signbit(a));
  EXPECT_TRUE(std::signbit(b));
  EXPECT_FALSE(std::signbit(float_of("0.000000")));
}

TEST(LexerTest, FloatOutOfRangeIsAnErrorUnderflowIsNot) {
  bool ok = true;
  float_of("1e39", false, &ok);
  EXPECT_FALSE(ok);
  float_of("3.5e38", true, &ok);
  EXPECT_FALSE(ok);
  float_of("1e400", false, &ok);
  EXPECT_FALSE(ok);
  EXPECT_EQ(float_of("1e-50", false, &ok), 0.0f);
  EXPECT_TRUE(ok);
  EXPECT_GT(float_of("1e-40", false, &ok), 0.0f);  // denormal
  EXPECT_TRUE(ok);
}

TEST(LexerTest, PunctuationIsOneByte) {
  EXPECT_EQ(values("(){}--+@"), (Strings{"(", ")", "{", "}", "-", "-", "+", "@"}));
}

TEST(LexerTest, EndRepeats) {
  Lexer lx("a", false);
  Token t;
  lx.next(t);
  lx.next(t);
  EXPECT_EQ(t.kind, TokenKind::kEnd);
  lx.next(t);
  EXPECT_EQ(t.kind, TokenKind::kEnd);
  EXPECT_EQ(lx.remaining(), 0u);
}

// ---- Reader ------------------------------------------------------------------------------------

TEST(LexerReader, CountsAreCappedEvenWhenTheTextCouldHoldThem) {
  // With a minimum item size of 0 only the cap can stop this count.
  Reader r("numx 16777217", "f", false);
  int n = 0;
  ASSERT_TRUE(r.keyword("numx", "'numx'"));
  EXPECT_FALSE(r.count(n, "numx", "integer count", 0, 0));
  const Error e = r.take_error();
  EXPECT_EQ(e.line, 1);
  EXPECT_EQ(e.column, 6);
  EXPECT_EQ(e.message, "numx 16777217 is more than Guff's limit of 16777216");
  Reader ok("16777216", "f", false);
  EXPECT_TRUE(ok.count(n, "numx", "integer count", 0, 0));
  EXPECT_EQ(n, 16777216);
}

TEST(LexerReader, FirstErrorWins) {
  Reader r("a b", "f", false);
  EXPECT_FALSE(r.keyword("x", "'x'"));
  EXPECT_FALSE(r.keyword("b", "'b'"));  // still failed, message unchanged
  const Error e = r.take_error();
  EXPECT_EQ(e.message, "expected 'x', found 'a'");
}

TEST(LexerReader, LexicalErrorsCarryTheExpectation) {
  Reader r("\n  \"abc\n", "f", false);
  std::string s;
  EXPECT_FALSE(r.name(s, "joint name"));
  const Error e = r.take_error();
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 3);
  EXPECT_EQ(e.message, "newline inside a quoted string (strings must close on their line), expected joint name");
}

TEST(LexerReader, MinusThenNumberAcrossComments) {
  Reader r("- /* c */ 5 -\n0.0", "f", false);
  int i = 0;
  float f = 1.0f;
  ASSERT_TRUE(r.integer(i, "int"));
  EXPECT_EQ(i, -5);
  ASSERT_TRUE(r.number(f, "float"));
  EXPECT_TRUE(std::signbit(f));
  EXPECT_EQ(r.last().line, 1);  // the '-' is where the value starts
  EXPECT_EQ(r.last().column, 13);
}

TEST(LexerReader, MinusWithoutNumber) {
  Reader r("- x", "f", false);
  int i = 0;
  EXPECT_FALSE(r.integer(i, "integer parent index"));
  EXPECT_EQ(r.take_error().message, "expected integer parent index, found 'x'");
}

}  // namespace
}  // namespace guff::md5::detail
