// The strict JSON reader (guff/base/json_reader.h) and the did-you-mean helper (guff/base/suggest.h).
#include "guff/base/json_reader.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>

#include "guff/base/json.h"
#include "guff/base/suggest.h"

namespace guff {
namespace {

// "file:line:col: message" of a failed read, "" when it parsed.
std::string error_of(std::string_view text, const JsonReadOptions& options = {}) {
  auto r = read_json(text, "t.json", options);
  return r.ok() ? std::string() : r.error().to_string();
}

std::string path_of(std::string_view text) {
  std::string path = "(unset)";
  auto r = read_json(text, "t.json", {}, &path);
  EXPECT_FALSE(r.ok()) << text;
  return path;
}

constexpr const char* kDocument = R"({
  "name": "walker",
  "list": [1, -2.5e3, true, false, null, "x\n\u00e9"],
  "nested": {"a": {"b": []}, "c": {}},
  "big": 9007199254740993
})";

// The writer's escapes are the reader's: every ASCII character, written and read back, is itself;
// the two-character escapes are used where JSON has one (but "\/": '/' needs no escape).
TEST(JsonReader, ReadsBackEveryStringTheWriterWrites) {
  std::string all;
  for (int c = 1; c < 0x80; ++c) all += static_cast<char>(c);
  all += "\xc3\xa9";  // UTF-8 passes through
  std::string json;
  append_json_string(json, all);
  EXPECT_NE(json.find("\\b\\t\\n"), std::string::npos) << json;
  EXPECT_NE(json.find("\\u0001"), std::string::npos) << json;
  EXPECT_EQ(json.find("\\/"), std::string::npos) << json;
  auto back = read_json(json, "w.json");
  ASSERT_TRUE(back.ok()) << back.error().to_string();
  EXPECT_EQ(back->text, all);
  // And every escape the reader knows reads as its character.
  for (const JsonEscape& e : kJsonEscapes) {
    auto one = read_json(std::string("\"\\") + e.letter + "\"", "e.json");
    ASSERT_TRUE(one.ok()) << e.letter;
    EXPECT_EQ(one->text, std::string(1, e.character)) << e.letter;
  }
}

TEST(JsonReader, ReadsEveryKindWithPositions) {
  auto r = read_json(kDocument, "t.json");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  const JsonValue& root = *r;
  ASSERT_EQ(root.type, JsonValue::Type::kObject);
  EXPECT_EQ(root.line, 1);
  EXPECT_EQ(root.column, 1);
  ASSERT_EQ(root.members.size(), 4u);
  EXPECT_EQ(root.members[0].key, "name");
  EXPECT_EQ(root.members[0].line, 2);
  EXPECT_EQ(root.members[0].column, 3);
  EXPECT_EQ(root.members[0].value.column, 11);
  EXPECT_EQ(root.members[0].value.text, "walker");
  const JsonValue& list = root.find("list")->value;
  ASSERT_EQ(list.items.size(), 6u);
  EXPECT_EQ(list.items[1].type, JsonValue::Type::kNumber);
  EXPECT_EQ(list.items[1].number, -2500.0);
  EXPECT_EQ(list.items[1].text, "-2.5e3");  // the source text is kept
  EXPECT_EQ(list.items[1].line, 3);
  EXPECT_EQ(list.items[1].column, 15);
  EXPECT_TRUE(list.items[2].boolean);
  EXPECT_EQ(list.items[4].type, JsonValue::Type::kNull);
  EXPECT_EQ(list.items[5].text, "x\n\xc3\xa9");
  EXPECT_EQ(root.find("nested")->value.find("a")->value.find("b")->value.type, JsonValue::Type::kArray);
  EXPECT_EQ(root.find("absent"), nullptr);
  // Integers are read from the text: 2^53 + 1 has no double, but it is read exactly.
  int64_t big = 0;
  EXPECT_EQ(json_integer(root.find("big")->value, INT64_MIN, INT64_MAX, big), JsonInteger::kOk);
  EXPECT_EQ(big, 9007199254740993);
}

TEST(JsonReader, EveryErrorHasItsLineAndColumn) {
  struct Case {
    const char* text;
    const char* error;
  };
  for (const Case& c : {
           Case{"", "t.json:1:1: invalid JSON: expected a value, got the end of the file"},
           Case{"  \n ", "t.json:2:2: invalid JSON: expected a value, got the end of the file"},
           Case{"{\"a\": 1,}", "t.json:1:9: invalid JSON: expected a string key"},
           Case{"{\"a\" 1}", "t.json:1:6: invalid JSON: expected ':' after the key"},
           Case{"{\"a\": 1\n \"b\": 2}", "t.json:2:2: invalid JSON: expected ',' or '}', got '\"'"},
           Case{"[1 2]", "t.json:1:4: invalid JSON: expected ',' or ']', got '2'"},
           Case{"[1,", "t.json:1:4: invalid JSON: expected a value, got the end of the file"},
           Case{"[1", "t.json:1:3: invalid JSON: expected ',' or ']', got the end of the file"},
           Case{"{\"a\": 1", "t.json:1:8: invalid JSON: expected ',' or '}', got the end of the file"},
           Case{"[01]", "t.json:1:3: invalid JSON: expected ',' or ']', got '1'"},
           Case{"[-]", "t.json:1:3: invalid JSON: a number needs digits"},
           Case{"[1.]", "t.json:1:4: invalid JSON: a number needs digits after '.'"},
           Case{"[1e+]", "t.json:1:5: invalid JSON: a number needs digits in its exponent"},
           Case{"[1e999]", "t.json:1:2: invalid JSON: number out of range"},
           Case{"[+1]", "t.json:1:2: invalid JSON: expected a value, got '+'"},
           Case{"[NaN]", "t.json:1:2: invalid JSON: expected a value, got 'N'"},
           Case{"[tru]", "t.json:1:2: invalid JSON: expected a value, got 't'"},
           Case{"// c\n{}", "t.json:1:1: invalid JSON: expected a value, got '/'"},
           Case{"{'a': 1}", "t.json:1:2: invalid JSON: expected a string key"},
           Case{"[\"a\tb\"]", "t.json:1:4: invalid JSON: control character in a string (escape it)"},
           Case{"[\"a\\qb\"]", "t.json:1:5: invalid JSON: unknown escape '\\q'"},
           Case{"[\"\\u12G4\"]", "t.json:1:7: invalid JSON: \\u needs four hex digits"},
           Case{"[\"ab", "t.json:1:5: invalid JSON: unterminated string"},
           Case{"[\"\\ud83d\"]", "t.json:1:3: invalid JSON: a high surrogate must be followed by \\u and a low one"},
           Case{"[\"x\\ud83d\\u0041\"]", "t.json:1:4: invalid JSON: a high surrogate must be followed by a low one"},
           Case{"[\"\\ude00\"]", "t.json:1:3: invalid JSON: a low surrogate without a high one"},
           Case{"{} []", "t.json:1:4: invalid JSON: unexpected text after the JSON value"},
           Case{"[\x01]", "t.json:1:2: invalid JSON: expected a value, got the control character U+0001"},
           Case{"{\"a\": 1,\n \"b\": 2,\n \"a\": 3}", "t.json:3:2: duplicate key \"a\" (first at line 1)"},
           Case{"[{\"k\": 1, \"k\": 1}]", "t.json:1:11: duplicate key \"k\" (first at line 1)"},
           // A column counts characters, not bytes: "é" is two bytes, one column.
           Case{"{\"\xc3\xa9\": x}", "t.json:1:7: invalid JSON: expected a value, got 'x'"},
           Case{"[\xc3\xa9]", "t.json:1:2: invalid JSON: expected a value, got '\xc3\xa9'"},
       }) {
    EXPECT_EQ(error_of(c.text), c.error) << c.text;
  }
}

TEST(JsonReader, InvalidUtf8IsAnErrorAnywhere) {
  struct Case {
    std::string text;
    const char* error;
  };
  for (const Case& c : {
           Case{"[\"a\xff\"]", "t.json:1:4: invalid JSON: invalid UTF-8 (byte 0xFF)"},
           Case{"[\"\x80\"]", "t.json:1:3: invalid JSON: invalid UTF-8 (byte 0x80)"},              // stray continuation
           Case{"[\"\xc0\xaf\"]", "t.json:1:3: invalid JSON: invalid UTF-8 (byte 0xC0)"},          // overlong '/'
           Case{"[\"\xe0\x80\xaf\"]", "t.json:1:3: invalid JSON: invalid UTF-8 (byte 0xE0)"},      // overlong
           Case{"[\"\xed\xa0\x80\"]", "t.json:1:3: invalid JSON: invalid UTF-8 (byte 0xED)"},      // encoded surrogate
           Case{"[\"\xf4\x90\x80\x80\"]", "t.json:1:3: invalid JSON: invalid UTF-8 (byte 0xF4)"},  // past U+10FFFF
           Case{"[\"\xe2\x82\"]", "t.json:1:3: invalid JSON: invalid UTF-8 (byte 0xE2)"},          // cut short
           Case{"[\"\xe2\x82", "t.json:1:3: invalid JSON: invalid UTF-8 (byte 0xE2)"},             // cut at the end
           Case{"{\"k\xfe\": 1}", "t.json:1:4: invalid JSON: invalid UTF-8 (byte 0xFE)"},          // in a key
           Case{"[1, \xff]", "t.json:1:5: invalid JSON: invalid UTF-8 (byte 0xFF)"},               // outside strings
           Case{"{\"a\": 1}\n\xc3", "t.json:2:1: invalid JSON: invalid UTF-8 (byte 0xC3)"},
       }) {
    EXPECT_EQ(error_of(c.text), c.error);
  }
  // Well-formed multi-byte characters of every length pass through unchanged.
  auto r = read_json("[\"\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80\xf4\x8f\xbf\xbf\"]", "t.json");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->items[0].text, "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80\xf4\x8f\xbf\xbf");
  EXPECT_TRUE(valid_utf8("a\xc3\xa9"));
  EXPECT_FALSE(valid_utf8("a\xc3"));
}

TEST(JsonReader, ErrorsNameThePathInsideTheDocument) {
  EXPECT_EQ(path_of("{\"a\": {\"b\": [1, {\"c\": tru}]}}"), "a.b[1].c");
  EXPECT_EQ(path_of("[[0], [1, -]]"), "[1][1]");
  EXPECT_EQ(path_of("{\"a\": 1,}"), "");
  EXPECT_EQ(path_of("{\"s\": [{\"n\": 1, \"n\": 2}]}"), "s[0]");  // the object holding the duplicate
}

TEST(JsonReader, DepthIsLimited) {
  const std::string deep32 = std::string(32, '[') + std::string(32, ']');
  EXPECT_EQ(error_of(deep32), "");
  EXPECT_EQ(error_of("[" + deep32 + "]"), "t.json:1:33: invalid JSON: nested deeper than 32 levels");
  JsonReadOptions shallow;
  shallow.max_depth = 2;
  EXPECT_EQ(error_of("{\"a\": [1]}", shallow), "");
  EXPECT_EQ(error_of("{\"a\": [{}]}", shallow), "t.json:1:8: invalid JSON: nested deeper than 2 levels");
  // Far deeper than the limit: an error, not a stack overflow.
  EXPECT_EQ(error_of(std::string(100000, '[')), "t.json:1:33: invalid JSON: nested deeper than 32 levels");
}

TEST(JsonReader, EveryTruncationFailsWithAPosition) {
  const std::string doc = kDocument;
  for (size_t n = 0; n < doc.size(); ++n) {
    const std::string cut = doc.substr(0, n);
    auto r = read_json(cut, "t.json");
    ASSERT_FALSE(r.ok()) << n;
    const Error& e = r.error();
    EXPECT_EQ(e.file, "t.json");
    EXPECT_EQ(e.message.rfind("invalid JSON: ", 0), 0u) << e.message;
    // The error is at the end of what is left or before it, never past it.
    int lines = 1;
    size_t line_start = 0;
    for (size_t k = 0; k < cut.size(); ++k)
      if (cut[k] == '\n') ++lines, line_start = k + 1;
    EXPECT_GE(e.line, 1) << n;
    EXPECT_LE(e.line, lines) << n;
    EXPECT_GE(e.column, 1) << n;
    if (e.line == lines) {
      EXPECT_LE(static_cast<size_t>(e.column), cut.size() - line_start + 1) << n << ": " << e.to_string();
    }
  }
  EXPECT_TRUE(read_json(doc, "t.json").ok());
}

TEST(JsonReader, CrLfLineEndsGiveTheSamePositions) {
  std::string crlf;
  for (const char c : std::string(kDocument)) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  auto lf = read_json(kDocument, "t.json");
  auto cr = read_json(crlf, "t.json");
  ASSERT_TRUE(lf.ok() && cr.ok());
  ASSERT_EQ(lf->members.size(), cr->members.size());
  for (size_t i = 0; i < lf->members.size(); ++i) {
    EXPECT_EQ(lf->members[i].line, cr->members[i].line);
    EXPECT_EQ(lf->members[i].column, cr->members[i].column);
    EXPECT_EQ(lf->members[i].value.line, cr->members[i].value.line);
    EXPECT_EQ(lf->members[i].value.column, cr->members[i].value.column);
  }
  EXPECT_EQ(error_of("{\r\n  \"a\": 1,\r\n  \"a\": 2\r\n}"), "t.json:3:3: duplicate key \"a\" (first at line 2)");
  // A CR inside a string is a control character like any other.
  EXPECT_EQ(error_of("[\"a\r\nb\"]"), "t.json:1:4: invalid JSON: control character in a string (escape it)");
}

TEST(JsonReader, ALeadingByteOrderMarkIsSkipped) {
  auto r = read_json("\xEF\xBB\xBF{\"a\": 1}", "t.json");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->column, 1);  // not counted
  EXPECT_EQ(r->members[0].column, 2);
  EXPECT_EQ(error_of("\xEF\xBB\xBF{\"a\": x}"), "t.json:1:7: invalid JSON: expected a value, got 'x'");
  EXPECT_EQ(error_of("\xEF\xBB\xBF"), "t.json:1:1: invalid JSON: expected a value, got the end of the file");
  // Anywhere else it is a character, and outside a string not a JSON one.
  EXPECT_EQ(error_of(" \xEF\xBB\xBF{}"), "t.json:1:2: invalid JSON: expected a value, got '\xEF\xBB\xBF'");
  EXPECT_EQ(error_of("\xEF\xBB\xBF\xEF\xBB\xBF{}"), "t.json:1:1: invalid JSON: expected a value, got '\xEF\xBB\xBF'");
}

TEST(JsonReader, IntegersAreExactAndRangeChecked) {
  auto number = [](const char* text) {
    auto r = read_json(text, "n.json");
    EXPECT_TRUE(r.ok()) << text;
    return r.ok() ? *r : JsonValue{};
  };
  int64_t i = 0;
  uint64_t u = 0;
  constexpr int64_t kMin = std::numeric_limits<int64_t>::min(), kMax = std::numeric_limits<int64_t>::max();
  EXPECT_EQ(json_integer(number("9223372036854775807"), kMin, kMax, i), JsonInteger::kOk);
  EXPECT_EQ(i, kMax);
  EXPECT_EQ(json_integer(number("-9223372036854775808"), kMin, kMax, i), JsonInteger::kOk);
  EXPECT_EQ(i, kMin);
  EXPECT_EQ(json_integer(number("9223372036854775808"), kMin, kMax, i), JsonInteger::kOutOfRange);
  EXPECT_EQ(json_integer(number("-9223372036854775809"), kMin, kMax, i), JsonInteger::kOutOfRange);
  EXPECT_EQ(json_integer(number("2147483648"), INT32_MIN, INT32_MAX, i), JsonInteger::kOutOfRange);
  EXPECT_EQ(json_integer(number("-2147483648"), INT32_MIN, INT32_MAX, i), JsonInteger::kOk);
  EXPECT_EQ(json_integer(number("1.0"), kMin, kMax, i), JsonInteger::kNotAnInteger);
  EXPECT_EQ(json_integer(number("1e2"), kMin, kMax, i), JsonInteger::kNotAnInteger);
  EXPECT_EQ(json_integer(number("1E2"), kMin, kMax, i), JsonInteger::kNotAnInteger);
  EXPECT_EQ(json_integer(number("-0"), kMin, kMax, i), JsonInteger::kOk);
  EXPECT_EQ(i, 0);
  EXPECT_EQ(json_integer(number("\"3\""), kMin, kMax, i), JsonInteger::kNotANumber);
  EXPECT_EQ(json_unsigned(number("18446744073709551615"), UINT64_MAX, u), JsonInteger::kOk);
  EXPECT_EQ(u, UINT64_MAX);
  EXPECT_EQ(json_unsigned(number("18446744073709551616"), UINT64_MAX, u), JsonInteger::kOutOfRange);
  EXPECT_EQ(json_unsigned(number("-1"), UINT64_MAX, u), JsonInteger::kOutOfRange);
  EXPECT_EQ(json_unsigned(number("-0"), UINT64_MAX, u), JsonInteger::kOk);
  EXPECT_EQ(json_unsigned(number("4294967296"), UINT32_MAX, u), JsonInteger::kOutOfRange);
  EXPECT_EQ(json_unsigned(number("2.5"), UINT64_MAX, u), JsonInteger::kNotAnInteger);
  // Values built in code have no text: the double decides.
  JsonValue built;
  built.type = JsonValue::Type::kNumber;
  built.number = 7;
  EXPECT_EQ(json_integer(built, 0, 10, i), JsonInteger::kOk);
  EXPECT_EQ(i, 7);
  built.number = 7.5;
  EXPECT_EQ(json_integer(built, 0, 10, i), JsonInteger::kNotAnInteger);
  built.number = 1e300;
  EXPECT_EQ(json_integer(built, kMin, kMax, i), JsonInteger::kOutOfRange);
  EXPECT_EQ(json_unsigned(built, UINT64_MAX, u), JsonInteger::kOutOfRange);
}

TEST(JsonReader, DescribesValuesForMessages) {
  auto r = read_json(R"([null, true, 2.50, "a\"b", [], {}])", "t.json");
  ASSERT_TRUE(r.ok());
  std::vector<std::string> described;
  for (const JsonValue& v : r->items) described.push_back(describe_json(v));
  EXPECT_EQ(described, (std::vector<std::string>{"null", "true", "the number 2.50", "the string \"a\\\"b\"", "an array",
                                                 "an object"}));
  JsonValue built;
  built.type = JsonValue::Type::kNumber;
  built.number = 1e9;
  EXPECT_EQ(describe_json(built), "the number 1000000000");
}

TEST(Suggest, ClosestNames) {
  const std::vector<std::string_view> names = {"root_motion", "name", "segments", "timing", "plan"};
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(closest_name("rootMotion", names), "root_motion");  // case and '_' only
  EXPECT_EQ(closest_name("root-motion", names), "root_motion");
  EXPECT_EQ(closest_name("segmets", names), "segments");  // one typo
  EXPECT_EQ(closest_name("timnig", names), "timing");     // two
  EXPECT_EQ(closest_name("colour", names), "");           // nothing close
  EXPECT_EQ(closest_name("p", {"q"}), "");                // not the whole name
  EXPECT_EQ(closest_name("plna", names), "plan");
  EXPECT_EQ(did_you_mean("nmae", names), " (did you mean \"name\"?)");
  EXPECT_EQ(did_you_mean("zzzzzz", names), "");
  EXPECT_EQ(closest_name("DETERMINISTC", {"KIND_UNSPECIFIED", "DETERMINISTIC", "NON_DETERMINISTIC"}), "DETERMINISTIC");
}

}  // namespace
}  // namespace guff
