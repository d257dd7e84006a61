// The compact header (guff/wire/header_codec.h; docs/wire-format.md "Compact header"): the golden
// vectors in tests/data/wire/header/ both ways (the encoder must produce exactly the committed
// bytes and rates; the decoder exactly the committed header, or the committed refusal), round
// trips of evolving headers, the prediction, and hostile bytes.
//
// Regenerate (only on purpose, after a deliberate change of the encoding; review the diff):
//   GUFF_WRITE_HEADER_VECTORS=1 build/release/bin/guff_tests --gtest_filter='HeaderGolden.*'
#include "guff/wire/header_codec.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <random>

#include "guff/base/json.h"
#include "guff/base/json_reader.h"
#include "guff/wire/header_history.h"
#include "support/test_support.h"

namespace guff::net {
namespace {

std::string header_dir() { return std::string(GUFF_SOURCE_DIR) + "/tests/data/wire/header"; }

std::string to_hex(std::string_view bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (char c : bytes) {
    out.push_back(digits[static_cast<uint8_t>(c) >> 4]);
    out.push_back(digits[static_cast<uint8_t>(c) & 15]);
  }
  return out;
}
std::string from_hex(std::string_view hex) {
  std::string out;
  for (size_t i = 0; i + 1 < hex.size(); i += 2)
    out.push_back(static_cast<char>(std::stoi(std::string(hex.substr(i, 2)), nullptr, 16)));
  return out;
}
std::string bits_hex(uint64_t v, int digits) {
  std::string s(static_cast<size_t>(digits), '0');
  for (int i = digits - 1; i >= 0; --i, v >>= 4) s[static_cast<size_t>(i)] = "0123456789abcdef"[v & 15];
  return s;
}

// ---- headers as JSON: float fields as their bits (hex), with the value beside for reading ---------

const char* const kWideNames[kHeaderWide] = {"clock", "frame"};
const char* const kNarrowNames[kHeaderNarrow] = {"x", "y", "z", "heading", "blend_weight"};
const char* const kIndexNames[kHeaderIndices] = {"state", "sequence", "following", "type", "format"};

CharacterHeader make(double clock, double frame, float x, float y, float z, float heading, float blend, uint32_t state,
                     uint32_t sequence, int32_t following, uint32_t type, uint32_t format) {
  CharacterHeader h;
  h.wide[0] = std::bit_cast<uint64_t>(clock);
  h.wide[1] = std::bit_cast<uint64_t>(frame);
  const float n[kHeaderNarrow] = {x, y, z, heading, blend};
  for (int i = 0; i < kHeaderNarrow; ++i) h.narrow[i] = std::bit_cast<uint32_t>(n[i]);
  h.index[0] = state;
  h.index[1] = sequence;
  h.index[2] = static_cast<uint32_t>(following) + 1u;
  h.index[3] = type;
  h.index[4] = format;
  return h;
}

void write_header(JsonWriter& w, const CharacterHeader& h) {
  w.begin_object();
  for (int i = 0; i < kHeaderWide; ++i) {
    w.field(std::string(kWideNames[i]) + "_bits", bits_hex(h.wide[i], 16));
    const double v = std::bit_cast<double>(h.wide[i]);
    if (std::isfinite(v)) w.field(kWideNames[i], v);
  }
  for (int i = 0; i < kHeaderNarrow; ++i) {
    w.field(std::string(kNarrowNames[i]) + "_bits", bits_hex(h.narrow[i], 8));
    const float v = std::bit_cast<float>(h.narrow[i]);
    if (std::isfinite(v)) w.field(kNarrowNames[i], v);
  }
  for (int i = 0; i < kHeaderIndices; ++i) {
    if (i == 2) w.field(kIndexNames[i], static_cast<long long>(static_cast<int32_t>(h.index[i] - 1u)));
    else w.field(kIndexNames[i], h.index[i]);
  }
  w.end_object();
}
void write_rates(JsonWriter& w, const HeaderBaseline& b) {
  w.begin_object();  // decimal strings: an int64 does not fit a JSON number exactly
  for (int i = 0; i < kHeaderWide; ++i) w.field(kWideNames[i], std::to_string(b.wide_rate[i]));
  for (int i = 0; i < kHeaderNarrow; ++i) w.field(kNarrowNames[i], std::to_string(b.narrow_rate[i]));
  w.end_object();
}

const JsonValue& member(const JsonValue& v, std::string_view key) {
  static const JsonValue none;
  const JsonMember* m = v.find(key);
  return m ? m->value : none;
}
CharacterHeader read_header(const JsonValue& v) {
  CharacterHeader h;
  for (int i = 0; i < kHeaderWide; ++i)
    h.wide[i] = std::stoull(member(v, std::string(kWideNames[i]) + "_bits").text, nullptr, 16);
  for (int i = 0; i < kHeaderNarrow; ++i)
    h.narrow[i] =
        static_cast<uint32_t>(std::stoul(member(v, std::string(kNarrowNames[i]) + "_bits").text, nullptr, 16));
  for (int i = 0; i < kHeaderIndices; ++i) {
    const double n = member(v, kIndexNames[i]).number;
    h.index[i] = i == 2 ? static_cast<uint32_t>(static_cast<int32_t>(n)) + 1u : static_cast<uint32_t>(n);
  }
  return h;
}
void read_rates(const JsonValue& v, HeaderBaseline& b) {
  for (int i = 0; i < kHeaderWide; ++i) b.wide_rate[i] = std::stoll(member(v, kWideNames[i]).text);
  for (int i = 0; i < kHeaderNarrow; ++i)
    b.narrow_rate[i] = static_cast<int32_t>(std::stol(member(v, kNarrowNames[i]).text));
}

bool same(const CharacterHeader& a, const CharacterHeader& b) {
  for (int i = 0; i < kHeaderWide; ++i)
    if (a.wide[i] != b.wide[i]) return false;
  for (int i = 0; i < kHeaderNarrow; ++i)
    if (a.narrow[i] != b.narrow[i]) return false;
  for (int i = 0; i < kHeaderIndices; ++i)
    if (a.index[i] != b.index[i]) return false;
  return true;
}
bool same(const HeaderBaseline& a, const HeaderBaseline& b) {
  if (!same(a.value, b.value)) return false;
  for (int i = 0; i < kHeaderWide; ++i)
    if (a.wide_rate[i] != b.wide_rate[i]) return false;
  for (int i = 0; i < kHeaderNarrow; ++i)
    if (a.narrow_rate[i] != b.narrow_rate[i]) return false;
  return true;
}

// ---- the cases -------------------------------------------------------------------------------------

struct Case {
  std::string name, note;
  std::optional<HeaderBaseline> baseline;
  uint32_t ticks = 0;
  std::optional<CharacterHeader> header;  // decode cases
  std::string payload;                    // reject cases
  std::string reject;                     // to_string(HeaderDecode) of a reject case
};

// A soldier walking in POSE_STATE: 60 Hz world, 30 fps stream (clock on the stream's grid).
const CharacterHeader kWalk = make(120.0, 12.5, 310.25f, -42.75f, 0.0f, 1.5f, 0.0f, 2, 1, -1, 0, 7);

HeaderBaseline absolute_of(const CharacterHeader& h) {
  std::string out;
  HeaderBaseline b;
  encode_header(h, nullptr, 0, out, b);
  return b;
}
// The baseline a delta of `ticks` from `base` to `h` establishes.
HeaderBaseline delta_of(const HeaderBaseline& base, uint32_t ticks, const CharacterHeader& h) {
  std::string out;
  HeaderBaseline b;
  encode_header(h, &base, ticks, out, b);
  return b;
}

std::vector<Case> cases() {
  std::vector<Case> out;
  auto decode = [&](std::string name, std::string note, std::optional<HeaderBaseline> base, uint32_t ticks,
                    const CharacterHeader& h) {
    Case c;
    c.name = std::move(name);
    c.note = std::move(note);
    c.baseline = std::move(base);
    c.ticks = ticks;
    c.header = h;
    out.push_back(std::move(c));
  };
  auto refuse = [&](std::string name, std::string note, std::optional<HeaderBaseline> base, std::string hex,
                    HeaderDecode status) {
    Case c;
    c.name = std::move(name);
    c.note = std::move(note);
    c.baseline = std::move(base);
    c.payload = from_hex(hex);
    c.reject = to_string(status);
    out.push_back(std::move(c));
  };
  decode("absolute_defaults", "the default header: ticks 0, an empty mask", std::nullopt, 0, CharacterHeader{});
  decode("absolute_walk", "a first header: every field that is not its default, against the defaults", std::nullopt, 0,
         kWalk);
  // Two ticks later (a 30 fps stream on a 60 Hz world): the clock and frame moved 1, x 1.25.
  const CharacterHeader walk2 = make(121.0, 13.5, 311.5f, -42.75f, 0.0f, 1.5f, 0.0f, 2, 1, -1, 0, 7);
  const HeaderBaseline first = absolute_of(kWalk);
  decode("delta_learns_rates", "the first delta after an absolute record: rates 0, so the residuals are the moves",
         first, 2, walk2);
  const HeaderBaseline second = delta_of(first, 2, walk2);
  const CharacterHeader walk3 = make(122.0, 14.5, 312.75f, -42.75f, 0.0f, 1.5f, 0.0f, 2, 1, -1, 0, 7);
  decode("delta_predicted", "the same moves again: exactly the prediction, so an empty mask (2 bytes)", second, 2,
         walk3);
  // Four ticks on from walk2 (an acknowledgement that lags): the prediction is 4 x the rate.
  const CharacterHeader walk4 = make(123.0, 15.5, 314.0f, -42.5f, 0.0f, 1.5f, 0.0f, 2, 1, -1, 0, 7);
  decode("delta_four_ticks", "4 ticks from the baseline: clock, frame and x as predicted; y moved", second, 4, walk4);
  const CharacterHeader blend =
      make(122.0, 0.5, 312.75f, -42.75f, 0.0f, 1.75f, 0.25f, 3, 1, 4, 0, 7);  // a transition started
  decode("delta_transition", "a transition: state, following and blend weight change, the frame restarts", second, 2,
         blend);
  const CharacterHeader wrap = make(122.0, 14.5, -0.5f, -42.75f, 0.0f, -0.0f, 0.0f, 2, 1, -1, 0, 7);
  decode("delta_sign_change", "x crosses zero and the heading is -0: residuals wrap modulo 2^32", second, 2, wrap);
  CharacterHeader nan = kWalk;
  nan.narrow[4] = 0x7fc00001u;  // a NaN with a payload: carried bit for bit
  nan.index[3] = 70000;
  nan.index[4] = 99;  // a format this build does not name
  decode("absolute_nan_and_big_indices", "a NaN payload and indices of 3 bytes are kept exactly", std::nullopt, 0, nan);

  refuse("reject_no_baseline", "a delta (ticks 2) decoded without its baseline", std::nullopt, "0200",
         HeaderDecode::kNoBaseline);
  refuse("reject_unknown_field", "mask bit 12 is not a field", std::nullopt, "008020", HeaderDecode::kMalformed);
  refuse("reject_zero_residual", "the clock present with a residual of 0", std::nullopt, "000100",
         HeaderDecode::kMalformed);
  refuse("reject_unchanged_index", "state_index present and equal to the reference's (0)", std::nullopt, "00800100",
         HeaderDecode::kMalformed);
  refuse("reject_truncated", "the clock's varint stops after its continuation bit", std::nullopt, "000180",
         HeaderDecode::kMalformed);
  refuse("reject_trailing_byte", "the default header and one byte more", std::nullopt, "000000",
         HeaderDecode::kMalformed);
  refuse("reject_overlong_varint", "ticks written in two bytes (80 00)", std::nullopt, "800000",
         HeaderDecode::kMalformed);
  refuse("reject_wide_beyond_64_bits", "a clock residual whose 10th byte holds more than bit 63", std::nullopt,
         "0001ffffffffffffffffff02", HeaderDecode::kMalformed);
  refuse("reject_narrow_beyond_32_bits", "an x residual of 2^32 (5 bytes, 33 bits)", std::nullopt,
         "000480808080"
         "10",
         HeaderDecode::kMalformed);
  refuse("reject_ticks_beyond_32_bits", "ticks of 2^32", std::nullopt, "808080801000", HeaderDecode::kMalformed);
  return out;
}

std::string encode(const Case& c, HeaderBaseline* next = nullptr) {
  std::string out;
  HeaderBaseline n;
  encode_header(*c.header, c.baseline ? &*c.baseline : nullptr, c.ticks, out, n);
  if (next) *next = n;
  return out;
}

void write_case(const Case& c) {
  std::string text;
  JsonWriter w(text);
  w.begin_object();
  w.field("format", "guff.header-vector.v1").field("name", c.name).field("note", c.note);
  w.field("expect", c.reject.empty() ? "decode" : "reject");
  if (!c.reject.empty()) w.field("status", c.reject);
  if (c.baseline) {
    w.key("baseline");
    write_header(w, c.baseline->value);
    w.key("baseline_rates");
    write_rates(w, *c.baseline);
  }
  if (c.header) {
    w.field("ticks", c.ticks);
    w.key("header");
    write_header(w, *c.header);
    HeaderBaseline next;
    const std::string bytes = encode(c, &next);
    w.key("rates");
    write_rates(w, next);
    w.field("payload_hex", to_hex(bytes));
  } else {
    w.field("payload_hex", to_hex(c.payload));
  }
  w.end_object();
  std::filesystem::create_directories(header_dir());
  std::ofstream(header_dir() + "/" + c.name + ".json") << text << "\n";
}

TEST(HeaderGolden, Vectors) {
  const bool write = std::getenv("GUFF_WRITE_HEADER_VECTORS") != nullptr;
  size_t checked = 0;
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    if (write) write_case(c);
    const std::string text = test::read_file(header_dir() + "/" + c.name + ".json");
    auto json = read_json(text, c.name + ".json");
    ASSERT_TRUE(json.ok()) << json.error().to_string();
    EXPECT_EQ(member(*json, "format").text, "guff.header-vector.v1");
    const std::string payload = from_hex(member(*json, "payload_hex").text);
    std::optional<HeaderBaseline> baseline;
    if (json->find("baseline")) {
      HeaderBaseline b;
      b.value = read_header(member(*json, "baseline"));
      read_rates(member(*json, "baseline_rates"), b);
      baseline = b;
    }
    ASSERT_EQ(baseline.has_value(), c.baseline.has_value());
    if (baseline) {
      EXPECT_TRUE(same(*baseline, *c.baseline));
    }
    HeaderBaseline got;
    const HeaderDecode status = decode_header(payload, baseline ? &*baseline : nullptr, got);
    if (member(*json, "expect").text == "reject") {
      EXPECT_EQ(to_string(status), member(*json, "status").text);
      EXPECT_EQ(to_string(status), c.reject);
      EXPECT_EQ(payload, c.payload);
    } else {
      // The file's header is the code's, the code encodes it to the file's bytes and rates, and the
      // bytes decode to both bit for bit.
      HeaderBaseline want;
      want.value = read_header(member(*json, "header"));
      read_rates(member(*json, "rates"), want);
      ASSERT_TRUE(c.header.has_value());
      EXPECT_TRUE(same(want.value, *c.header));
      EXPECT_EQ(static_cast<uint32_t>(member(*json, "ticks").number), c.ticks);
      HeaderBaseline next;
      EXPECT_EQ(to_hex(encode(c, &next)), to_hex(payload));
      EXPECT_TRUE(same(next, want));
      ASSERT_EQ(status, HeaderDecode::kOk);
      EXPECT_TRUE(same(got, want));
      uint32_t ticks = 99;
      EXPECT_TRUE(read_header_ticks(payload, ticks));
      EXPECT_EQ(ticks, c.ticks);
    }
    ++checked;
  }
  EXPECT_GE(checked, 18u);
}

// The sizes the specification quotes.
TEST(HeaderGolden, Sizes) {
  std::map<std::string, size_t> size;
  for (const Case& c : cases())
    if (c.header) size[c.name] = encode(c).size();
  EXPECT_EQ(size["absolute_defaults"], 2u);
  EXPECT_EQ(size["delta_predicted"], 2u);
  EXPECT_LE(size["delta_learns_rates"], 2u + 3 * 10u);
}

// ---- round trips, prediction, hostile bytes --------------------------------------------------------

TEST(HeaderCodec, EvolvingHeadersRoundTripBitForBitAndBothEndsKeepTheSameRates) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  CharacterHeader h = kWalk;
  HeaderBaseline sender = absolute_of(h), receiver = sender;
  double clock = 120.0, frame = 12.5;
  float x = 310.25f, y = -42.75f, heading = 1.5f;
  size_t bytes = 0, records = 0, clock_sent = 0;
  for (int k = 0; k < 5000; ++k) {
    const uint32_t ticks = 1 + static_cast<uint32_t>(rng() % 4);
    for (uint32_t t = 0; t < ticks; ++t) {  // a walker: clocks step, position integrates a wobbling velocity
      clock += 0.5;
      frame = std::fmod(frame + 0.5, 40.0);
      x += 1.25f + 0.05f * u(rng);
      y += 0.3f * u(rng);
      if (rng() % 50 == 0) heading += u(rng);
    }
    h = make(clock, frame, x, y, 0.0f, heading, 0.0f, 2, 1, -1, 0, 7);
    if (rng() % 97 == 0) h.index[0] = static_cast<uint32_t>(rng() % 6);
    if (rng() % 211 == 0) h.narrow[4] = static_cast<uint32_t>(rng());  // any bits at all, NaNs included
    std::string rec;
    HeaderBaseline next;
    encode_header(h, &sender, ticks, rec, next);
    HeaderBaseline got;
    ASSERT_EQ(decode_header(rec, &receiver, got), HeaderDecode::kOk) << k;
    ASSERT_TRUE(same(got, next)) << k;
    ASSERT_TRUE(same(got.value, h)) << k;
    sender = next;
    receiver = got;
    bytes += rec.size();
    ++records;
    if (static_cast<uint8_t>(rec[1]) & kHeaderClock)
      ++clock_sent;  // rec[0]: ticks (1-4), rec[1]: the mask's low 7 bits
  }
  // A clock on a fixed step costs nothing once its rate is known: it is sent in the first delta
  // and around each change of binade (128, 256, ... 4096: the bits' step halves), in the record
  // that crosses and the next, whose rate straddled it: at most 1 + 2 x 6.
  EXPECT_GT(clock, 4096.0);
  EXPECT_LE(clock_sent, 13u);
  // The walker's wobbling x and y take a few bytes each; every record stays small.
  EXPECT_LT(static_cast<double>(bytes) / static_cast<double>(records), 12.0);
}

TEST(HeaderCodec, AFixedStepClockIsPredictedExactlyAfterOneDelta) {
  HeaderBaseline b = absolute_of(kWalk);
  CharacterHeader h = kWalk;
  double clock = 120.0;
  for (int k = 0; k < 200; ++k) {
    clock += 0.5;  // exact in binary: the bits move by the same amount each tick within a binade
    h.wide[0] = std::bit_cast<uint64_t>(clock);
    std::string rec;
    HeaderBaseline next;
    encode_header(h, &b, 1, rec, next);
    if (k >= 1 && clock != 128.5) {
      EXPECT_EQ(rec.size(), 2u) << "clock " << clock;  // ticks, empty mask
    }
    b = next;
  }
}

TEST(HeaderCodec, EveryTruncationAndRandomBytesAreRefusedNeverRead) {
  std::string rec;
  HeaderBaseline next;
  CharacterHeader h = kWalk;
  h.narrow[4] = std::bit_cast<uint32_t>(0.5f);
  h.index[2] = 5;
  encode_header(h, nullptr, 0, rec, next);
  for (size_t n = 0; n < rec.size(); ++n) {
    HeaderBaseline out;
    EXPECT_EQ(decode_header(std::string_view(rec).substr(0, n), nullptr, out), HeaderDecode::kMalformed) << n;
  }
  std::mt19937 rng(7);
  const HeaderBaseline base = absolute_of(kWalk);
  size_t ok = 0;
  for (int k = 0; k < 20000; ++k) {
    std::string bytes(1 + rng() % 24, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    HeaderBaseline out = base;
    const HeaderDecode d = decode_header(bytes, &base, out);
    if (d == HeaderDecode::kOk) {
      // Whatever decodes re-encodes to the same bytes: one encoding per header and reference.
      uint32_t ticks = 0;
      ASSERT_TRUE(read_header_ticks(bytes, ticks));
      std::string again;
      HeaderBaseline n;
      encode_header(out.value, &base, ticks, again, n);
      EXPECT_EQ(to_hex(again), to_hex(bytes));
      ++ok;
    } else {
      EXPECT_TRUE(same(out, base)) << "an error leaves out as it was";
    }
  }
  EXPECT_GT(ok, 0u);
}

TEST(HeaderHistory, FindsACharactersHeaderByTickAndForgetsTheOldest) {
  HeaderHistory hist(3, 2);
  for (uint64_t t = 1; t <= 5; ++t) {
    hist.begin_frame(t * 10);
    HeaderBaseline b;
    b.value.index[0] = static_cast<uint32_t>(t);
    EXPECT_TRUE(hist.add(7, b));
    EXPECT_TRUE(hist.add(3, b));
    EXPECT_FALSE(hist.add(9, b)) << "beyond max_characters";
    hist.commit();
  }
  EXPECT_EQ(hist.find(20, 7), nullptr) << "only the last 3 frames are kept";
  ASSERT_NE(hist.find(30, 7), nullptr);
  EXPECT_EQ(hist.find(30, 7)->value.index[0], 3u);
  ASSERT_NE(hist.find(50, 3), nullptr);
  EXPECT_EQ(hist.find(50, 3)->value.index[0], 5u);
  EXPECT_EQ(hist.find(50, 9), nullptr);
  hist.clear();
  EXPECT_EQ(hist.find(50, 3), nullptr);
}

}  // namespace
}  // namespace guff::net
