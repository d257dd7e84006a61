#include "jobs/kernels.h"

#include "guff/rig/mesh.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define GUFF_X86 1
#endif

namespace guff::kernels {
namespace {

// ---- interpolation -------------------------------------------------------------------------------
// Lanes of L joints: transpose AoS into per-component arrays, run the slerp series (see slerp() in
// math.h) lane-parallel so the compiler vectorises it, transpose back. With a shared t the series
// coefficients (u_i t^2 - v_i) are scalars per term.

constexpr int kLanes = 8;

struct SeriesCoefficients {
  float ct[detail::SlerpCoefficients::kTerms];
  float cd[detail::SlerpCoefficients::kTerms];
  explicit SeriesCoefficients(float t) {
    const float d = 1.0f - t;
    for (int i = 0; i < detail::SlerpCoefficients::kTerms; ++i) {
      ct[i] = detail::kSlerp.u[i] * t * t - detail::kSlerp.v[i];
      cd[i] = detail::kSlerp.u[i] * d * d - detail::kSlerp.v[i];
    }
  }
};

[[gnu::always_inline]] inline void interpolate_lanes(const Transform* a, const Transform* b, float t,
                                                     const SeriesCoefficients& c, Transform* out) {
  float aw[kLanes], ax[kLanes], ay[kLanes], az[kLanes];
  float bw[kLanes], bx[kLanes], by[kLanes], bz[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    aw[l] = a[l].rotation.w;
    ax[l] = a[l].rotation.x;
    ay[l] = a[l].rotation.y;
    az[l] = a[l].rotation.z;
    bw[l] = b[l].rotation.w;
    bx[l] = b[l].rotation.x;
    by[l] = b[l].rotation.y;
    bz[l] = b[l].rotation.z;
  }
  float wa[kLanes], wb[kLanes];
  {
    float xm1[kLanes], sign[kLanes], ft[kLanes], fd[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      const float dot = aw[l] * bw[l] + ax[l] * bx[l] + ay[l] * by[l] + az[l] * bz[l];
      sign[l] = dot < 0.0f ? -1.0f : 1.0f;
      xm1[l] = dot * sign[l] - 1.0f;
      ft[l] = 1.0f;
      fd[l] = 1.0f;
    }
    for (int i = detail::SlerpCoefficients::kTerms - 1; i >= 0; --i) {
      const float cti = c.ct[i], cdi = c.cd[i];
      for (int l = 0; l < kLanes; ++l) {
        ft[l] = 1.0f + cti * xm1[l] * ft[l];
        fd[l] = 1.0f + cdi * xm1[l] * fd[l];
      }
    }
    const float d = 1.0f - t;
    for (int l = 0; l < kLanes; ++l) {
      wa[l] = d * fd[l];
      wb[l] = t * ft[l] * sign[l];
    }
  }
  float tx[kLanes], ty[kLanes], tz[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    tx[l] = a[l].translation.x + (b[l].translation.x - a[l].translation.x) * t;
    ty[l] = a[l].translation.y + (b[l].translation.y - a[l].translation.y) * t;
    tz[l] = a[l].translation.z + (b[l].translation.z - a[l].translation.z) * t;
  }
  for (int l = 0; l < kLanes; ++l) {
    const float rw = wa[l] * aw[l] + wb[l] * bw[l];
    const float rx = wa[l] * ax[l] + wb[l] * bx[l];
    const float ry = wa[l] * ay[l] + wb[l] * by[l];
    const float rz = wa[l] * az[l] + wb[l] * bz[l];
    out[l].rotation = Quat(rw, rx, ry, rz);
    out[l].translation = Vec3(tx[l], ty[l], tz[l]);
  }
}

[[gnu::always_inline]] inline void interpolate_impl(const Transform* a, const Transform* b, float t, Transform* out,
                                                    size_t n) {
  const SeriesCoefficients c(t);
  size_t i = 0;
  for (; i + kLanes <= n; i += kLanes) interpolate_lanes(a + i, b + i, t, c, out + i);
  for (; i < n; ++i) {
    const Transform x = a[i], y = b[i];
    out[i].translation = x.translation + (y.translation - x.translation) * t;
    out[i].rotation = slerp(x.rotation, y.rotation, t);
  }
}

}  // namespace

void interpolate_baseline(const Transform* a, const Transform* b, float t, Transform* out, size_t n) {
  interpolate_impl(a, b, t, out, n);
}

namespace {

// ---- skinning ------------------------------------------------------------------------------------
// Each influence adds c0*ox + c1*oy + c2*oz + c3*ow (c = the joint's matrix columns). The four
// products go into separate accumulators so the adds do not form one long dependency chain.

}  // namespace

void skin_positions_baseline(const Mesh& mesh, const JointMatrix* palette, Vec3* out) {
  const uint32_t* offsets = mesh.influence_offsets().data();
  const SkinInfluence* inf = mesh.influences().data();
  const int nv = mesh.num_vertices();
#if defined(GUFF_X86)
  for (int v = 0; v < nv; ++v) {
    __m128 acc0 = _mm_setzero_ps(), acc1 = _mm_setzero_ps();
    for (uint32_t k = offsets[v], e = offsets[v + 1]; k < e; ++k) {
      const float(&c)[4][4] = palette[inf[k].joint].cols;
      const __m128 o = _mm_loadu_ps(&inf[k].weighted_offset.x);
      const __m128 p0 = _mm_mul_ps(_mm_load_ps(c[0]), _mm_shuffle_ps(o, o, _MM_SHUFFLE(0, 0, 0, 0)));
      const __m128 p1 = _mm_mul_ps(_mm_load_ps(c[1]), _mm_shuffle_ps(o, o, _MM_SHUFFLE(1, 1, 1, 1)));
      const __m128 p2 = _mm_mul_ps(_mm_load_ps(c[2]), _mm_shuffle_ps(o, o, _MM_SHUFFLE(2, 2, 2, 2)));
      const __m128 p3 = _mm_mul_ps(_mm_load_ps(c[3]), _mm_shuffle_ps(o, o, _MM_SHUFFLE(3, 3, 3, 3)));
      acc0 = _mm_add_ps(acc0, _mm_add_ps(p0, p1));
      acc1 = _mm_add_ps(acc1, _mm_add_ps(p2, p3));
    }
    alignas(16) float r[4];
    _mm_store_ps(r, _mm_add_ps(acc0, acc1));
    out[v] = Vec3(r[0], r[1], r[2]);
  }
#else
  for (int v = 0; v < nv; ++v) {
    float x = 0.0f, y = 0.0f, z = 0.0f;
    for (uint32_t k = offsets[v], e = offsets[v + 1]; k < e; ++k) {
      const float(&c)[4][4] = palette[inf[k].joint].cols;
      const Vec4& o = inf[k].weighted_offset;
      x += c[0][0] * o.x + c[1][0] * o.y + c[2][0] * o.z + c[3][0] * o.w;
      y += c[0][1] * o.x + c[1][1] * o.y + c[2][1] * o.z + c[3][1] * o.w;
      z += c[0][2] * o.x + c[1][2] * o.y + c[2][2] * o.z + c[3][2] * o.w;
    }
    out[v] = Vec3(x, y, z);
  }
#endif
}

namespace {

#if defined(GUFF_X86)
// ---- AVX2 + FMA ----------------------------------------------------------------------------------
// Eight Transforms are 56 floats = seven 8-float rows of 7 meaningful floats each (tx ty tz qx qy
// qz qw, then the next transform's tx). An 8x8 transpose turns the rows into component columns,
// the slerp series runs on whole registers, and the inverse transpose writes them back.
static_assert(sizeof(Transform) == 7 * sizeof(float), "Transform must be 7 packed floats");

[[gnu::target("avx2,fma"), gnu::always_inline]] inline void transpose8(__m256 (&r)[8]) {
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 u1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 u3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 u5 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 u7 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(3, 2, 3, 2));
  r[0] = _mm256_permute2f128_ps(u0, u4, 0x20);
  r[1] = _mm256_permute2f128_ps(u1, u5, 0x20);
  r[2] = _mm256_permute2f128_ps(u2, u6, 0x20);
  r[3] = _mm256_permute2f128_ps(u3, u7, 0x20);
  r[4] = _mm256_permute2f128_ps(u0, u4, 0x31);
  r[5] = _mm256_permute2f128_ps(u1, u5, 0x31);
  r[6] = _mm256_permute2f128_ps(u2, u6, 0x31);
  r[7] = _mm256_permute2f128_ps(u3, u7, 0x31);
}

[[gnu::target("avx2,fma"), gnu::always_inline]] inline void load_block(const Transform* p, __m256i mask7,
                                                                       __m256 (&r)[8]) {
  const float* f = reinterpret_cast<const float*>(p);
  for (int i = 0; i < 7; ++i) r[i] = _mm256_loadu_ps(f + 7 * i);
  r[7] = _mm256_maskload_ps(f + 49, mask7);  // the 8th row must not read past the block
  transpose8(r);
}

[[gnu::target("avx2,fma")]] void interpolate_avx2(const Transform* a, const Transform* b, float t, Transform* out,
                                                  size_t n) {
  const SeriesCoefficients c(t);
  const __m256i mask7 = _mm256_setr_epi32(-1, -1, -1, -1, -1, -1, -1, 0);
  const __m256 vt = _mm256_set1_ps(t), vd = _mm256_set1_ps(1.0f - t), one = _mm256_set1_ps(1.0f);
  const __m256 sign_bit = _mm256_set1_ps(-0.0f);
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    __m256 ra[8], rb[8];
    load_block(a + i, mask7, ra);
    load_block(b + i, mask7, rb);
    // Columns: 0..2 translation, 3..6 rotation x y z w.
    __m256 dot = _mm256_mul_ps(ra[3], rb[3]);
    dot = _mm256_fmadd_ps(ra[4], rb[4], dot);
    dot = _mm256_fmadd_ps(ra[5], rb[5], dot);
    dot = _mm256_fmadd_ps(ra[6], rb[6], dot);
    const __m256 sgn = _mm256_and_ps(dot, sign_bit);
    const __m256 xm1 = _mm256_sub_ps(_mm256_andnot_ps(sign_bit, dot), one);
    __m256 ft = one, fd = one;
    for (int k = detail::SlerpCoefficients::kTerms - 1; k >= 0; --k) {
      ft = _mm256_fmadd_ps(_mm256_mul_ps(_mm256_set1_ps(c.ct[k]), xm1), ft, one);
      fd = _mm256_fmadd_ps(_mm256_mul_ps(_mm256_set1_ps(c.cd[k]), xm1), fd, one);
    }
    const __m256 wa = _mm256_mul_ps(vd, fd);
    const __m256 wb = _mm256_xor_ps(_mm256_mul_ps(vt, ft), sgn);
    __m256 r[8];
    for (int k = 0; k < 3; ++k) r[k] = _mm256_fmadd_ps(_mm256_sub_ps(rb[k], ra[k]), vt, ra[k]);
    for (int k = 3; k < 7; ++k) r[k] = _mm256_fmadd_ps(wa, ra[k], _mm256_mul_ps(wb, rb[k]));
    r[7] = _mm256_setzero_ps();
    transpose8(r);
    // Rows in order: each 8-float store spills one float into the next row, which the next store
    // rewrites; the last row is masked so nothing past the block is touched. Every load of the block
    // happened above, so out may alias a or b.
    float* f = reinterpret_cast<float*>(out + i);
    for (int k = 0; k < 7; ++k) _mm256_storeu_ps(f + 7 * k, r[k]);
    _mm256_maskstore_ps(f + 49, mask7, r[7]);
  }
  for (; i < n; ++i) {
    const Transform x = a[i], y = b[i];
    out[i].translation = x.translation + (y.translation - x.translation) * t;
    out[i].rotation = slerp(x.rotation, y.rotation, t);
  }
}

// Skinning with 256-bit registers: a joint's columns (c0 c1) and (c2 c3) are two 8-float loads;
// the influence's (ox oy) and (oz ow) are spread over matching halves by one permute each; two FMAs
// per influence, halves summed once per vertex.
[[gnu::target("avx2,fma"), gnu::always_inline]] inline void skin_add_influence(const JointMatrix* palette,
                                                                               const SkinInfluence& in,
                                                                               __m256i spread_xy, __m256i spread_zw,
                                                                               __m256& a0, __m256& a1) {
  const float* c = &palette[in.joint].cols[0][0];
  const __m256 o = _mm256_castps128_ps256(_mm_load_ps(&in.weighted_offset.x));
  a0 = _mm256_fmadd_ps(_mm256_load_ps(c), _mm256_permutevar8x32_ps(o, spread_xy), a0);
  a1 = _mm256_fmadd_ps(_mm256_load_ps(c + 8), _mm256_permutevar8x32_ps(o, spread_zw), a1);
}

[[gnu::target("avx2,fma")]] void skin_avx2(const Mesh& mesh, const JointMatrix* palette, Vec3* out) {
  const uint32_t* offsets = mesh.influence_offsets().data();
  const SkinInfluence* inf = mesh.influences().data();
  const int nv = mesh.num_vertices();
  const __m256i spread_xy = _mm256_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1);
  const __m256i spread_zw = _mm256_setr_epi32(2, 2, 2, 2, 3, 3, 3, 3);
  for (int v = 0; v < nv; ++v) {
    // Two influences per step into separate accumulator pairs: shorter FMA dependency chains.
    __m256 acc0 = _mm256_setzero_ps(), acc1 = _mm256_setzero_ps();
    __m256 acc2 = _mm256_setzero_ps(), acc3 = _mm256_setzero_ps();
    uint32_t k = offsets[v];
    const uint32_t e = offsets[v + 1];
    for (; k + 2 <= e; k += 2) {
      skin_add_influence(palette, inf[k], spread_xy, spread_zw, acc0, acc1);
      skin_add_influence(palette, inf[k + 1], spread_xy, spread_zw, acc2, acc3);
    }
    if (k < e) skin_add_influence(palette, inf[k], spread_xy, spread_zw, acc0, acc1);
    acc0 = _mm256_add_ps(acc0, acc2);
    acc1 = _mm256_add_ps(acc1, acc3);
    const __m256 s = _mm256_add_ps(acc0, acc1);
    const __m128 r = _mm_add_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps(s, 1));
    alignas(16) float f[4];
    _mm_store_ps(f, r);
    out[v] = Vec3(f[0], f[1], f[2]);
  }
}

bool has_avx2_fma() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#endif

struct Dispatch {
  void (*interpolate)(const Transform*, const Transform*, float, Transform*, size_t) = interpolate_baseline;
  void (*skin)(const Mesh&, const JointMatrix*, Vec3*) = skin_positions_baseline;
  const char* isa = "baseline";
  Dispatch() {
#if defined(GUFF_X86)
    if (has_avx2_fma()) {
      interpolate = interpolate_avx2;
      skin = skin_avx2;
      isa = "avx2+fma";
    }
#endif
  }
};

const Dispatch& dispatch() {
  static const Dispatch d;
  return d;
}

}  // namespace

void interpolate(const Transform* a, const Transform* b, float t, Transform* out, size_t n) {
  dispatch().interpolate(a, b, t, out, n);
}

void skin_positions(const Mesh& mesh, const JointMatrix* palette, Vec3* positions) {
  dispatch().skin(mesh, palette, positions);
}

const char* active_isa() { return dispatch().isa; }

}  // namespace guff::kernels
