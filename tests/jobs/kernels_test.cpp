// The dispatched kernels (AVX2 + FMA on machines that have it) against the baseline builds and
// against the textbook formulas, on sizes that exercise both the 8-joint blocks and the tails.
#include "runtime/src/jobs/kernels.h"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "guff/rig/model.h"
#include "support/synthetic.h"

namespace guff {
namespace {

std::vector<Transform> random_pose(std::mt19937& rng, size_t n) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<Transform> p(n);
  for (auto& t : p) {
    t.translation = Vec3(g(rng), g(rng), g(rng)) * 10.0f;
    t.rotation = glm::normalize(Quat(g(rng), g(rng), g(rng), g(rng)));
  }
  return p;
}

// The dispatcher picks the AVX2 build exactly when this CPU has AVX2 and FMA (asked here
// independently of the dispatcher), and the baseline everywhere else.
TEST(JobsKernels, ReportsTheBuildThisCpuSupports) {
  const std::string isa = kernels::active_isa();
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  const bool avx2_fma = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  const bool avx2_fma = false;
#endif
  EXPECT_EQ(isa, avx2_fma ? "avx2+fma" : "baseline");
  std::printf("kernels: %s (cpu %s AVX2+FMA)\n", isa.c_str(), avx2_fma ? "has" : "lacks");
}

TEST(JobsKernels, InterpolateMatchesBaselineAndReferenceForEverySize) {
  std::mt19937 rng(7);
  for (size_t n : {1u, 7u, 8u, 9u, 16u, 23u, 100u}) {
    const auto a = random_pose(rng, n), b = random_pose(rng, n);
    for (float t : {0.0f, 0.3f, 0.5f, 1.0f}) {
      std::vector<Transform> fast(n), base(n);
      kernels::interpolate(a.data(), b.data(), t, fast.data(), n);
      kernels::interpolate_baseline(a.data(), b.data(), t, base.data(), n);
      for (size_t i = 0; i < n; ++i) {
        EXPECT_NEAR(glm::length(fast[i].translation - base[i].translation), 0.0f, 1e-4f) << n << " " << i;
        EXPECT_NEAR(glm::length(fast[i].translation - glm::mix(a[i].translation, b[i].translation, t)), 0.0f, 1e-4f);
        const Quat ref = slerp_reference(a[i].rotation, b[i].rotation, t);
        const Quat& q = fast[i].rotation;
        EXPECT_NEAR(q.w, ref.w, 4e-6f) << n << " " << i << " t=" << t;
        EXPECT_NEAR(q.x, ref.x, 4e-6f);
        EXPECT_NEAR(q.y, ref.y, 4e-6f);
        EXPECT_NEAR(q.z, ref.z, 4e-6f);
      }
    }
  }
}

TEST(JobsKernels, InterpolateNeverWritesPastTheOutput) {
  std::mt19937 rng(8);
  const size_t n = 16;
  const auto a = random_pose(rng, n), b = random_pose(rng, n);
  std::vector<Transform> out(n + 1);
  const Vec3 guard(12345.0f);
  out[n].translation = guard;
  kernels::interpolate(a.data(), b.data(), 0.5f, out.data(), n);
  EXPECT_EQ(out[n].translation, guard);
}

TEST(JobsKernels, InterpolateInPlace) {
  std::mt19937 rng(9);
  const size_t n = 24;
  auto a = random_pose(rng, n);
  const auto b = random_pose(rng, n);
  std::vector<Transform> expect(n);
  kernels::interpolate(a.data(), b.data(), 0.25f, expect.data(), n);
  kernels::interpolate(a.data(), b.data(), 0.25f, a.data(), n);
  for (size_t i = 0; i < n; ++i) {
    EXPECT_EQ(a[i].translation, expect[i].translation) << i;
    EXPECT_EQ(a[i].rotation, expect[i].rotation) << i;
  }
}

TEST(JobsKernels, SkinMatchesBaseline) {
  auto model = build_model(test::make_chain_mesh(20), "chain20");
  ASSERT_TRUE(model) << model.error().to_string();
  auto clip = Clip::build(test::make_chain_anim(20, 4), *model->skeleton);
  ASSERT_TRUE(clip);
  std::vector<Transform> local(20), pose(20);
  ASSERT_TRUE((SampleJob{clip->get(), 1.7f, local}.run()));
  LocalToModelJob l2m;
  l2m.skeleton = model->skeleton.get();
  l2m.local = local;
  l2m.model = pose;
  ASSERT_TRUE(l2m.run());
  std::vector<JointMatrix> palette(20);
  to_matrices(pose, palette);
  const Mesh& m = *model->mesh;
  std::vector<Vec3> fast(size_t(m.num_vertices())), base(fast.size());
  kernels::skin_positions(m, palette.data(), fast.data());
  kernels::skin_positions_baseline(m, palette.data(), base.data());
  for (size_t v = 0; v < fast.size(); ++v) EXPECT_NEAR(glm::length(fast[v] - base[v]), 0.0f, 1e-4f) << v;
}

}  // namespace
}  // namespace guff
