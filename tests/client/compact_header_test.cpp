// The SDK's resolver of compact headers (guff/client/delta.h) under loss, reordering and a lost
// history: a sender that does what guffd's publisher does (each character's header against the
// header of the newest frame the receiver acknowledged, from the sender's own HeaderHistory;
// everything forgotten on a missing-baseline report) feeds client::DeltaResolver through a link
// that drops and reorders frames. Every header the resolver restores is the sent one bit for bit;
// one it cannot is left unresolved and reported, never guessed; and the resolver allocates nothing
// once warm. The same path against the real guffd: tests/net/compact_header_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <random>

#include "guff/client/delta.h"
#include "guff/wire/header_codec.h"
#include "guff/wire/header_history.h"
#include "support/alloc_counter.h"

namespace guff::client {
namespace {

constexpr int kCharacters = 20;

// The authoritative headers of tick t: walkers whose clocks step and whose positions integrate.
guff::v1::CharacterFrame truth(uint64_t tick, int i) {
  guff::v1::CharacterFrame c;
  c.set_id(static_cast<uint32_t>(100 + i));
  c.set_type_index(static_cast<uint32_t>(i % 3));
  c.set_format(guff::v1::POSE_STATE);
  c.set_clock(0.5 * static_cast<double>(tick) + i);
  c.set_frame(std::fmod(0.5 * static_cast<double>(tick), 30.0 + i));
  c.mutable_position()->set_x(static_cast<float>(i * 10) + 1.3f * static_cast<float>(tick));
  c.mutable_position()->set_y(-5.0f + 0.01f * static_cast<float>(tick * tick % 977));
  c.set_heading(0.25f * static_cast<float>((tick / 40) % 7));
  c.set_state_index(static_cast<uint32_t>((tick / 60 + i) % 5));
  c.set_sequence_index(static_cast<uint32_t>((tick / 45) % 4));
  const bool blending = (tick / 20) % 3 == 1;
  c.set_following_index(blending ? static_cast<int32_t>(tick % 4) : -1);
  c.set_blend_weight(blending ? static_cast<float>(tick % 20) / 20.0f : 0.0f);
  c.set_pose("record");  // (POSE_STATE records are the application's to decode: left alone)
  return c;
}

// guffd's side of compact headers (server/publisher_encode.cpp): baselines from acknowledged frames.
struct Sender {
  net::HeaderHistory history{16, 1024};
  std::map<uint64_t, bool> acked;  // ticks the receiver acknowledged (among the history's)
  guff::v1::Frame frame(uint64_t tick) {
    guff::v1::Frame f;
    f.set_tick(tick);
    while (!acked.empty() && acked.begin()->first + 64 < tick) acked.erase(acked.begin());  // beyond the history
    history.begin_frame(tick);
    for (int i = 0; i < kCharacters; ++i) {
      guff::v1::CharacterFrame* c = f.add_characters();
      *c = truth(tick, i);
      uint64_t base = 0;  // the newest acknowledged frame still in the history
      for (auto it = acked.rbegin(); it != acked.rend(); ++it)
        if (history.find(it->first, c->id()) != nullptr) {
          base = it->first;
          break;
        }
      const net::HeaderBaseline* b = base != 0 ? history.find(base, c->id()) : nullptr;
      net::HeaderBaseline next;
      net::encode_header(net::header_of(*c), b, b != nullptr ? static_cast<uint32_t>(tick - base) : 0,
                         *c->mutable_header(), next);
      history.add(c->id(), next);
      net::clear_header_fields(*c);
      c->clear_position();
    }
    history.commit();
    return f;
  }
  void forget() {
    history.clear();
    acked.clear();
  }
};

TEST(CompactHeaderResolver, LossAndReorderingNeverGiveAWrongHeader) {
  std::mt19937 rng(42);
  Sender sender;
  DeltaResolver resolver;
  std::deque<guff::v1::Frame> link;  // in flight: delivered out of order at times
  size_t restored = 0, unresolved = 0, deltas = 0, missing_reports = 0, sent_bytes = 0, sent = 0;
  guff::v1::Frame in;
  auto deliver = [&] {
    resolver.recycle(in);
    const DeltaResolution r = resolver.resolve(in);
    for (const auto& c : in.characters()) {
      const int i = static_cast<int>(c.id()) - 100;
      if (!c.header().empty()) {
        ++unresolved;
        EXPECT_EQ(c.format(), guff::v1::POSE_NONE) << "an unresolved header restores nothing";
        continue;
      }
      const guff::v1::CharacterFrame want = truth(in.tick(), i);
      const net::CharacterHeader a = net::header_of(c), b = net::header_of(want);
      ASSERT_TRUE(std::equal(std::begin(a.wide), std::end(a.wide), std::begin(b.wide)) &&
                  std::equal(std::begin(a.narrow), std::end(a.narrow), std::begin(b.narrow)) &&
                  std::equal(std::begin(a.index), std::end(a.index), std::begin(b.index)))
          << "tick " << in.tick() << " id " << c.id();
      EXPECT_EQ(c.pose(), "record");
      ++restored;
    }
    EXPECT_EQ(r.headers + r.unresolved_headers, static_cast<size_t>(in.characters_size()));
    if (r.missing) {
      ++missing_reports;
      sender.forget();  // guffd forgets every baseline of the stream
    } else {
      sender.acked[in.tick()] = true;  // what the application acknowledges once it has the frame
    }
  };
  for (uint64_t tick = 2; tick <= 2400; tick += 2) {
    guff::v1::Frame f = sender.frame(tick);
    for (const auto& c : f.characters()) {
      uint32_t ticks = 0;
      ASSERT_TRUE(net::read_header_ticks(c.header(), ticks));
      deltas += ticks != 0;
      sent_bytes += c.header().size();
      ++sent;
    }
    if (tick == 1200) resolver.reset();  // a reconnect: the receiver's history is gone, the sender's is not
    if (rng() % 5 == 0) continue;        // lost
    link.push_back(std::move(f));
    // At most 2 in flight; sometimes the newer overtakes the older.
    while (link.size() > 2 || (!link.empty() && rng() % 4 != 0)) {
      const size_t pick = link.size() > 1 && rng() % 3 == 0 ? link.size() - 1 : 0;
      in = std::move(link[pick]);
      link.erase(link.begin() + static_cast<long>(pick));
      deliver();
    }
  }
  std::printf("[ compact  ] %zu restored, %zu unresolved, %zu of %zu sent as deltas, %.2f bytes per header\n", restored,
              unresolved, deltas, sent, static_cast<double>(sent_bytes) / static_cast<double>(sent));
  EXPECT_GT(restored, 10000u);
  EXPECT_GT(deltas, sent * 3 / 4) << "acknowledged frames become baselines despite loss and reordering";
  EXPECT_GT(unresolved, 0u) << "the reconnect leaves deltas without their baseline";
  EXPECT_GE(missing_reports, 1u);
  EXPECT_LT(unresolved, static_cast<size_t>(kCharacters) * 4) << "after the report the sender starts again";
}

TEST(CompactHeaderResolver, AWarmResolverAllocatesNothing) {
  Sender sender;
  DeltaResolver resolver;
  guff::v1::Frame in;
  auto step = [&](uint64_t tick) {
    guff::v1::Frame f = sender.frame(tick);
    resolver.recycle(in);
    in.Swap(&f);  // as a Read into the recycled frame: `f` keeps what the parse would have freed
    const DeltaResolution r = resolver.resolve(in);
    EXPECT_FALSE(r.missing);
    sender.acked[tick] = true;
    return r;
  };
  for (uint64_t t = 1; t <= 40; ++t) step(t);
  // The frames above are built here, in the test: count only the resolver.
  size_t counted = 0;
  for (uint64_t t = 41; t <= 100; ++t) {
    guff::v1::Frame f = sender.frame(t);
    resolver.recycle(in);
    // A parse clears the characters (their positions were taken back above) and fills them again.
    in.set_tick(f.tick());
    for (int i = 0; i < in.characters_size(); ++i) in.mutable_characters(i)->CopyFrom(f.characters(i));
    DeltaResolution r;
    {
      test::AllocationCounter counter;
      r = resolver.resolve(in);
      counted += counter.count();
    }
    EXPECT_EQ(r.headers, static_cast<size_t>(kCharacters));
    sender.acked[t] = true;
  }
  EXPECT_EQ(counted, 0u);
}

}  // namespace
}  // namespace guff::client
