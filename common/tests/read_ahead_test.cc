#include "v4d/read_ahead.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace v4d {
namespace {

// Fails on one chosen step, counting the reads it serves.
class FlakySequence final : public VolumeSequence {
 public:
  FlakySequence(VolumeSequence& inner, uint32_t bad) : inner_(inner), bad_(bad) {}
  const VolumeInfo& info() const override { return inner_.info(); }
  uint32_t step_count() const override { return inner_.step_count(); }
  Status read_step(uint32_t t, Volume& out) override {
    ++reads;
    if (t == bad_) return Status(ErrorCode::kCorrupt, "step " + std::to_string(t) + " is damaged");
    return inner_.read_step(t, out);
  }
  int reads = 0;

 private:
  VolumeSequence& inner_;
  uint32_t bad_;
};

TEST(ReadAhead, given_sequential_and_random_reads_expect_the_inner_volumes) {
  auto seq = testing::make_test_sequence(VoxelType::kU16, {9, 7, 5}, 6);
  ReadAheadSequence ahead(*seq);
  EXPECT_EQ(ahead.step_count(), 6u);
  EXPECT_TRUE(ahead.info() == seq->info());
  Volume v;
  for (uint32_t t : {0u, 1u, 2u, 3u, 4u, 5u, 2u, 0u, 5u, 3u, 4u}) {
    ASSERT_TRUE(ahead.read_step(t, v).ok()) << t;
    EXPECT_TRUE(v == seq->step(t)) << "step " << t;
  }
}

TEST(ReadAhead, given_a_damaged_step_expect_its_error_only_when_asked_for) {
  auto seq = testing::make_test_sequence(VoxelType::kU8, {4, 4, 4}, 4);
  FlakySequence flaky(*seq, 2);
  ReadAheadSequence ahead(flaky);
  Volume v;
  ASSERT_TRUE(ahead.read_step(0, v).ok());
  ASSERT_TRUE(ahead.read_step(1, v).ok());  // step 2 fails in the background, unreported
  const Status s = ahead.read_step(2, v);
  EXPECT_EQ(s.code(), ErrorCode::kCorrupt);
  EXPECT_NE(s.message().find("step 2"), std::string::npos);
  ASSERT_TRUE(ahead.read_step(3, v).ok());
  EXPECT_TRUE(v == seq->step(3));
  EXPECT_EQ(flaky.reads, 4) << "each step read once";
}

}  // namespace
}  // namespace v4d
