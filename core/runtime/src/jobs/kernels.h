#pragma once
// The inner loops of the jobs, with a baseline (SSE2) build and an AVX2 + FMA build chosen once at
// start-up from the CPU's features. Both compute the same formulas; results may differ in the last
// bits (FMA rounds once), never in meaning.

#include <cstddef>

#include "guff/base/math.h"
#include "guff/jobs/jobs.h"

namespace guff {
class Mesh;
}

namespace guff::kernels {

// out[i] = (lerp(a[i].t, b[i].t, t), slerp(a[i].r, b[i].r, t)) for i < n. out may alias a or b.
void interpolate(const Transform* a, const Transform* b, float t, Transform* out, size_t n);

// positions[v] = sum over v's influences of palette[joint] * (bias * offset, bias).
void skin_positions(const Mesh& mesh, const JointMatrix* palette, Vec3* positions);

// The baseline builds, callable directly so tests can compare them with the dispatched ones.
void interpolate_baseline(const Transform* a, const Transform* b, float t, Transform* out, size_t n);
void skin_positions_baseline(const Mesh& mesh, const JointMatrix* palette, Vec3* positions);

// Which build runs: "avx2+fma" or "baseline".
const char* active_isa();

}  // namespace guff::kernels
