// SIMD sums of Eq. 3 across agents (see repulsion.hpp for why the
// lanes give the bits of the scalar loop).
#include "repulsion.hpp"

#include <cmath>
#include <string_view>

#if defined(__x86_64__) || defined(__i386__)
// GCC 12's own _mm512_undefined_pd trips -Wmaybe-uninitialized in sqrt.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#define FORMATION_X86 1
#endif

namespace formation {
namespace repulsion {

void TeamColumns::Assign(std::span<const PeerState> team) {
  x.resize(team.size());
  y.resize(team.size());
  id.resize(team.size());
  for (std::size_t j = 0; j < team.size(); ++j) {
    x[j] = team[j].p_m.x();
    y[j] = team[j].p_m.y();
    id[j] = static_cast<double>(team[j].robot_id);
  }
}

namespace {

using LanesFn = void (*)(const TeamColumns&, const double*, const double*, const double*, double*,
                         double*);
using ExpandFn = void (*)(const TeamColumns&, const double*, const double*, const double*, double,
                          FarField&, NearList&);
using ApproximateFn = void (*)(const TeamColumns&, const FarField&, const NearList&, const double*,
                               const double*, double*, double*);

// Portable version: the scalar loop per lane.
void LanesScalar(const TeamColumns& team, const double* px, const double* py, const double* self_id,
                 double* sum_x, double* sum_y) {
  for (int l = 0; l < kLanes; ++l) {
    double sx = 0.0, sy = 0.0;
    for (std::size_t j = 0; j < team.size(); ++j) {
      if (team.id[j] == self_id[l]) continue;
      const double dx = px[l] - team.x[j], dy = py[l] - team.y[j];
      const double r2 = dx * dx + dy * dy;
      if (r2 <= 0.0) continue;
      const double s = r2 * std::sqrt(r2);
      sx += dx / s;
      sy += dy / s;
    }
    sum_x[l] = sx;
    sum_y[l] = sy;
  }
}

// Far-field option, portable versions (the AVX-512 ones below do the same
// operations per lane in the same order).
void ExpandScalar(const TeamColumns& team, const double* p0x, const double* p0y,
                  const double* self_id, double radius2, FarField& far, NearList& near) {
  for (int l = 0; l < kLanes; ++l) {
    far.p0x[l] = p0x[l];
    far.p0y[l] = p0y[l];
    far.fx[l] = far.fy[l] = far.jxx[l] = far.kxy[l] = far.jyy[l] = 0.0;
  }
  near.index.clear();
  near.lanes.clear();
  for (std::size_t j = 0; j < team.size(); ++j) {
    unsigned mask = 0;
    for (int l = 0; l < kLanes; ++l) {
      const double dx = p0x[l] - team.x[j], dy = p0y[l] - team.y[j];
      const double r2 = dx * dx + dy * dy;
      if (r2 <= 0.0 || team.id[j] == self_id[l]) continue;
      if (!(r2 > radius2)) {
        mask |= 1u << l;
        continue;
      }
      const double inv = 1.0 / (r2 * std::sqrt(r2));
      const double e = 3.0 / r2;
      far.fx[l] += dx * inv;
      far.fy[l] += dy * inv;
      far.jxx[l] += (1.0 - e * dx * dx) * inv;
      far.kxy[l] += e * dx * dy * inv;
      far.jyy[l] += (1.0 - e * dy * dy) * inv;
    }
    if (mask != 0) {
      near.index.push_back(static_cast<int>(j));
      near.lanes.push_back(static_cast<unsigned char>(mask));
    }
  }
}

void ApproximateScalar(const TeamColumns& team, const FarField& far, const NearList& near,
                       const double* px, const double* py, double* sum_x, double* sum_y) {
  for (int l = 0; l < kLanes; ++l) {
    const double ddx = px[l] - far.p0x[l], ddy = py[l] - far.p0y[l];
    const double ax = far.fx[l] + (far.jxx[l] * ddx - far.kxy[l] * ddy);
    const double ay = far.fy[l] + (far.jyy[l] * ddy - far.kxy[l] * ddx);
    double nx = 0.0, ny = 0.0;
    for (std::size_t k = 0; k < near.index.size(); ++k) {
      if (!((near.lanes[k] >> l) & 1u)) continue;
      const std::size_t j = static_cast<std::size_t>(near.index[k]);
      const double dx = px[l] - team.x[j], dy = py[l] - team.y[j];
      const double r2 = dx * dx + dy * dy;
      if (r2 <= 0.0) continue;
      const double s = r2 * std::sqrt(r2);
      nx += dx / s;
      ny += dy / s;
    }
    sum_x[l] = ax + nx;
    sum_y[l] = ay + ny;
  }
}

#if FORMATION_X86

// SSE2 (every x86-64): four vectors of two lanes. A skipped peer leaves the
// lane's sum untouched (select, not "add zero").
void LanesSse2(const TeamColumns& team, const double* px, const double* py, const double* self_id,
               double* sum_x, double* sum_y) {
  __m128d X[4], Y[4], I[4], SX[4], SY[4];
  for (int v = 0; v < 4; ++v) {
    X[v] = _mm_loadu_pd(px + 2 * v);
    Y[v] = _mm_loadu_pd(py + 2 * v);
    I[v] = _mm_loadu_pd(self_id + 2 * v);
    SX[v] = _mm_setzero_pd();
    SY[v] = _mm_setzero_pd();
  }
  const __m128d zero = _mm_setzero_pd();
  for (std::size_t j = 0; j < team.size(); ++j) {
    const __m128d qx = _mm_set1_pd(team.x[j]), qy = _mm_set1_pd(team.y[j]);
    const __m128d qi = _mm_set1_pd(team.id[j]);
    for (int v = 0; v < 4; ++v) {
      const __m128d dx = _mm_sub_pd(X[v], qx), dy = _mm_sub_pd(Y[v], qy);
      const __m128d r2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
      const __m128d s = _mm_mul_pd(r2, _mm_sqrt_pd(r2));
      const __m128d nx = _mm_add_pd(SX[v], _mm_div_pd(dx, s));
      const __m128d ny = _mm_add_pd(SY[v], _mm_div_pd(dy, s));
      // keep = !(r2 <= 0) && id != self (NaN r2 is kept, as in the scalar loop).
      const __m128d keep = _mm_andnot_pd(_mm_or_pd(_mm_cmple_pd(r2, zero), _mm_cmpeq_pd(I[v], qi)),
                                         _mm_castsi128_pd(_mm_set1_epi32(-1)));
      SX[v] = _mm_or_pd(_mm_and_pd(keep, nx), _mm_andnot_pd(keep, SX[v]));
      SY[v] = _mm_or_pd(_mm_and_pd(keep, ny), _mm_andnot_pd(keep, SY[v]));
    }
  }
  for (int v = 0; v < 4; ++v) {
    _mm_storeu_pd(sum_x + 2 * v, SX[v]);
    _mm_storeu_pd(sum_y + 2 * v, SY[v]);
  }
}

__attribute__((target("avx2"))) void LanesAvx2(const TeamColumns& team, const double* px,
                                               const double* py, const double* self_id,
                                               double* sum_x, double* sum_y) {
  __m256d X[2], Y[2], I[2], SX[2], SY[2];
  for (int v = 0; v < 2; ++v) {
    X[v] = _mm256_loadu_pd(px + 4 * v);
    Y[v] = _mm256_loadu_pd(py + 4 * v);
    I[v] = _mm256_loadu_pd(self_id + 4 * v);
    SX[v] = _mm256_setzero_pd();
    SY[v] = _mm256_setzero_pd();
  }
  const __m256d zero = _mm256_setzero_pd();
  for (std::size_t j = 0; j < team.size(); ++j) {
    const __m256d qx = _mm256_set1_pd(team.x[j]), qy = _mm256_set1_pd(team.y[j]);
    const __m256d qi = _mm256_set1_pd(team.id[j]);
    for (int v = 0; v < 2; ++v) {
      const __m256d dx = _mm256_sub_pd(X[v], qx), dy = _mm256_sub_pd(Y[v], qy);
      const __m256d r2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
      const __m256d s = _mm256_mul_pd(r2, _mm256_sqrt_pd(r2));
      const __m256d nx = _mm256_add_pd(SX[v], _mm256_div_pd(dx, s));
      const __m256d ny = _mm256_add_pd(SY[v], _mm256_div_pd(dy, s));
      const __m256d skip =
          _mm256_or_pd(_mm256_cmp_pd(r2, zero, _CMP_LE_OQ), _mm256_cmp_pd(I[v], qi, _CMP_EQ_OQ));
      SX[v] = _mm256_blendv_pd(nx, SX[v], skip);
      SY[v] = _mm256_blendv_pd(ny, SY[v], skip);
    }
  }
  for (int v = 0; v < 2; ++v) {
    _mm256_storeu_pd(sum_x + 4 * v, SX[v]);
    _mm256_storeu_pd(sum_y + 4 * v, SY[v]);
  }
}

__attribute__((target("avx512f"))) void LanesAvx512(const TeamColumns& team, const double* px,
                                                    const double* py, const double* self_id,
                                                    double* sum_x, double* sum_y) {
  const __m512d X = _mm512_loadu_pd(px), Y = _mm512_loadu_pd(py), I = _mm512_loadu_pd(self_id);
  const __m512d zero = _mm512_setzero_pd();
  __m512d SX = zero, SY = zero;
  for (std::size_t j = 0; j < team.size(); ++j) {
    const __m512d dx = _mm512_sub_pd(X, _mm512_set1_pd(team.x[j]));
    const __m512d dy = _mm512_sub_pd(Y, _mm512_set1_pd(team.y[j]));
    const __m512d r2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
    const __m512d s = _mm512_mul_pd(r2, _mm512_sqrt_pd(r2));
    const __mmask8 skip =
        static_cast<__mmask8>(_mm512_cmp_pd_mask(r2, zero, _CMP_LE_OQ) |
                              _mm512_cmp_pd_mask(I, _mm512_set1_pd(team.id[j]), _CMP_EQ_OQ));
    const __mmask8 keep = static_cast<__mmask8>(~skip);
    SX = _mm512_mask_add_pd(SX, keep, SX, _mm512_div_pd(dx, s));
    SY = _mm512_mask_add_pd(SY, keep, SY, _mm512_div_pd(dy, s));
  }
  _mm512_storeu_pd(sum_x, SX);
  _mm512_storeu_pd(sum_y, SY);
}

__attribute__((target("avx512f"))) void ExpandAvx512(const TeamColumns& team, const double* p0x,
                                                     const double* p0y, const double* self_id,
                                                     double radius2, FarField& far,
                                                     NearList& near) {
  const __m512d X = _mm512_loadu_pd(p0x), Y = _mm512_loadu_pd(p0y), I = _mm512_loadu_pd(self_id);
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), three = _mm512_set1_pd(3.0);
  const __m512d R2 = _mm512_set1_pd(radius2);
  __m512d FX = zero, FY = zero, JXX = zero, KXY = zero, JYY = zero;
  near.index.clear();
  near.lanes.clear();
  for (std::size_t j = 0; j < team.size(); ++j) {
    const __m512d dx = _mm512_sub_pd(X, _mm512_set1_pd(team.x[j]));
    const __m512d dy = _mm512_sub_pd(Y, _mm512_set1_pd(team.y[j]));
    const __m512d r2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
    const __mmask8 skip =
        static_cast<__mmask8>(_mm512_cmp_pd_mask(r2, zero, _CMP_LE_OQ) |
                              _mm512_cmp_pd_mask(I, _mm512_set1_pd(team.id[j]), _CMP_EQ_OQ));
    const __mmask8 near_mask =
        static_cast<__mmask8>(_mm512_cmp_pd_mask(r2, R2, _CMP_NGT_UQ) & ~skip);
    const __mmask8 far_mask = static_cast<__mmask8>(~skip & ~near_mask);
    if (near_mask != 0) {
      near.index.push_back(static_cast<int>(j));
      near.lanes.push_back(static_cast<unsigned char>(near_mask));
    }
    if (far_mask == 0) continue;
    const __m512d inv = _mm512_div_pd(one, _mm512_mul_pd(r2, _mm512_sqrt_pd(r2)));
    const __m512d e = _mm512_div_pd(three, r2);
    const __m512d edx = _mm512_mul_pd(e, dx);
    FX = _mm512_mask_add_pd(FX, far_mask, FX, _mm512_mul_pd(dx, inv));
    FY = _mm512_mask_add_pd(FY, far_mask, FY, _mm512_mul_pd(dy, inv));
    JXX = _mm512_mask_add_pd(JXX, far_mask, JXX,
                             _mm512_mul_pd(_mm512_sub_pd(one, _mm512_mul_pd(edx, dx)), inv));
    KXY = _mm512_mask_add_pd(KXY, far_mask, KXY, _mm512_mul_pd(_mm512_mul_pd(edx, dy), inv));
    JYY = _mm512_mask_add_pd(
        JYY, far_mask, JYY,
        _mm512_mul_pd(_mm512_sub_pd(one, _mm512_mul_pd(_mm512_mul_pd(e, dy), dy)), inv));
  }
  _mm512_storeu_pd(far.p0x, X);
  _mm512_storeu_pd(far.p0y, Y);
  _mm512_storeu_pd(far.fx, FX);
  _mm512_storeu_pd(far.fy, FY);
  _mm512_storeu_pd(far.jxx, JXX);
  _mm512_storeu_pd(far.kxy, KXY);
  _mm512_storeu_pd(far.jyy, JYY);
}

__attribute__((target("avx512f"))) void ApproximateAvx512(const TeamColumns& team,
                                                          const FarField& far, const NearList& near,
                                                          const double* px, const double* py,
                                                          double* sum_x, double* sum_y) {
  const __m512d X = _mm512_loadu_pd(px), Y = _mm512_loadu_pd(py);
  const __m512d zero = _mm512_setzero_pd();
  const __m512d ddx = _mm512_sub_pd(X, _mm512_loadu_pd(far.p0x));
  const __m512d ddy = _mm512_sub_pd(Y, _mm512_loadu_pd(far.p0y));
  const __m512d kxy = _mm512_loadu_pd(far.kxy);
  const __m512d ax = _mm512_add_pd(
      _mm512_loadu_pd(far.fx),
      _mm512_sub_pd(_mm512_mul_pd(_mm512_loadu_pd(far.jxx), ddx), _mm512_mul_pd(kxy, ddy)));
  const __m512d ay = _mm512_add_pd(
      _mm512_loadu_pd(far.fy),
      _mm512_sub_pd(_mm512_mul_pd(_mm512_loadu_pd(far.jyy), ddy), _mm512_mul_pd(kxy, ddx)));
  __m512d NX = zero, NY = zero;
  for (std::size_t k = 0; k < near.index.size(); ++k) {
    const std::size_t j = static_cast<std::size_t>(near.index[k]);
    const __m512d dx = _mm512_sub_pd(X, _mm512_set1_pd(team.x[j]));
    const __m512d dy = _mm512_sub_pd(Y, _mm512_set1_pd(team.y[j]));
    const __m512d r2 = _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy));
    const __m512d s = _mm512_mul_pd(r2, _mm512_sqrt_pd(r2));
    const __mmask8 keep =
        static_cast<__mmask8>(near.lanes[k] & ~_mm512_cmp_pd_mask(r2, zero, _CMP_LE_OQ));
    NX = _mm512_mask_add_pd(NX, keep, NX, _mm512_div_pd(dx, s));
    NY = _mm512_mask_add_pd(NY, keep, NY, _mm512_div_pd(dy, s));
  }
  _mm512_storeu_pd(sum_x, _mm512_add_pd(ax, NX));
  _mm512_storeu_pd(sum_y, _mm512_add_pd(ay, NY));
}

bool CpuHas(InstructionSet isa) {
  switch (isa) {
    case InstructionSet::kScalar:
    case InstructionSet::kSse2:
      return true;
    case InstructionSet::kAvx2:
      return __builtin_cpu_supports("avx2");
    case InstructionSet::kAvx512:
      return __builtin_cpu_supports("avx512f");
  }
  return false;
}

#else

bool CpuHas(InstructionSet isa) {
  return isa == InstructionSet::kScalar;
}

#endif

/// `isa` if this CPU runs it, else the best it has (the same bits).
InstructionSet Usable(InstructionSet isa) {
  return CpuHas(isa) ? isa : BestInstructionSet();
}

}  // namespace

void SumLanes(InstructionSet isa, const TeamColumns& team, const double* px, const double* py,
              const double* self_id, double* sum_x, double* sum_y) {
  switch (Usable(isa)) {
#if FORMATION_X86
    case InstructionSet::kAvx512:
      return LanesAvx512(team, px, py, self_id, sum_x, sum_y);
    case InstructionSet::kAvx2:
      return LanesAvx2(team, px, py, self_id, sum_x, sum_y);
    case InstructionSet::kSse2:
      return LanesSse2(team, px, py, self_id, sum_x, sum_y);
#endif
    default:
      return LanesScalar(team, px, py, self_id, sum_x, sum_y);
  }
}

// The far-field option has lanes in AVX-512 only; every other instruction
// set runs the portable version (the same bits).
void ExpandLanes(InstructionSet isa, const TeamColumns& team, const double* p0x, const double* p0y,
                 const double* self_id, double radius2, FarField& far, NearList& near) {
#if FORMATION_X86
  if (Usable(isa) == InstructionSet::kAvx512) {
    return ExpandAvx512(team, p0x, p0y, self_id, radius2, far, near);
  }
#endif
  ExpandScalar(team, p0x, p0y, self_id, radius2, far, near);
}

void ApproximateSumLanes(InstructionSet isa, const TeamColumns& team, const FarField& far,
                         const NearList& near, const double* px, const double* py, double* sum_x,
                         double* sum_y) {
#if FORMATION_X86
  if (Usable(isa) == InstructionSet::kAvx512) {
    return ApproximateAvx512(team, far, near, px, py, sum_x, sum_y);
  }
#endif
  ApproximateScalar(team, far, near, px, py, sum_x, sum_y);
}

}  // namespace repulsion

// ---------------------------------------------------------------------------
// Choosing an instruction set (public, navigation.hpp)
// ---------------------------------------------------------------------------

InstructionSet BestInstructionSet() {
#if FORMATION_X86
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return InstructionSet::kAvx512;
  if (__builtin_cpu_supports("avx2")) return InstructionSet::kAvx2;
  return InstructionSet::kSse2;
#else
  return InstructionSet::kScalar;
#endif
}

bool IsAvailable(InstructionSet isa) {
#if FORMATION_X86
  __builtin_cpu_init();
#endif
  return repulsion::CpuHas(isa);
}

const char* InstructionSetName(InstructionSet isa) {
  switch (isa) {
    case InstructionSet::kScalar:
      return "scalar";
    case InstructionSet::kSse2:
      return "sse2";
    case InstructionSet::kAvx2:
      return "avx2";
    case InstructionSet::kAvx512:
      return "avx512";
  }
  return "unknown";
}

std::optional<InstructionSet> ParseInstructionSet(std::string_view name) {
  if (name == "best") return BestInstructionSet();
  for (InstructionSet isa : {InstructionSet::kScalar, InstructionSet::kSse2, InstructionSet::kAvx2,
                             InstructionSet::kAvx512}) {
    if (name == InstructionSetName(isa)) {
      if (!IsAvailable(isa)) return std::nullopt;
      return isa;
    }
  }
  return std::nullopt;
}

}  // namespace formation
