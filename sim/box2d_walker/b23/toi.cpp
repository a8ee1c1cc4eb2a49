#include "sim/box2d_walker/b23/toi.hpp"

#include <algorithm>
#include <cstdint>

#include "sim/box2d_walker/b23/world.hpp"

namespace gaitlab::sim::b23 {
namespace {

// pybox2d builds Box2D with b2_maxPolygonVertices 16, which bounds the TOI's push-back loop.
constexpr int kMaxPushBackIterations = 16;
constexpr int kMaxToiIterations = 20;
constexpr int kMaxGjkIterations = 20;

int support(const DistanceProxy& p, Vec2 d) {
  int best = 0;
  float best_value = dot(p.vertices[0], d);
  for (int i = 1; i < p.count; ++i) {
    const float value = dot(p.vertices[i], d);
    if (value > best_value) {
      best = i;
      best_value = value;
    }
  }
  return best;
}

struct SimplexCache {
  float metric = 0.0f;
  int count = 0;
  uint8_t index_a[3] = {0, 0, 0};
  uint8_t index_b[3] = {0, 0, 0};
};

struct SimplexVertex {
  Vec2 wa, wb, w;  // support points on A and B, and wb - wa
  float a = 0.0f;  // barycentric coordinate of the closest point
  int index_a = 0, index_b = 0;
};

// b2Simplex: GJK with Voronoi regions and barycentric coordinates.
struct Simplex {
  SimplexVertex v[3];
  int count = 0;

  float metric() const {
    switch (count) {
      case 2: return std::sqrt(distance_squared(v[0].w, v[1].w));
      case 3: return cross(v[1].w - v[0].w, v[2].w - v[0].w);
      default: return 0.0f;
    }
  }

  void read_cache(const SimplexCache& cache, const DistanceProxy& pa, const Transform& xa, const DistanceProxy& pb,
                  const Transform& xb) {
    count = cache.count;
    for (int i = 0; i < count; ++i) {
      SimplexVertex& s = v[i];
      s.index_a = cache.index_a[i];
      s.index_b = cache.index_b[i];
      s.wa = mul(xa, pa.vertices[s.index_a]);
      s.wb = mul(xb, pb.vertices[s.index_b]);
      s.w = s.wb - s.wa;
      s.a = 0.0f;
    }
    // A cached simplex whose size changed a lot no longer fits: start over.
    if (count > 1) {
      const float metric1 = cache.metric;
      const float metric2 = metric();
      if (metric2 < 0.5f * metric1 || 2.0f * metric1 < metric2 || metric2 < FLT_EPSILON) count = 0;
    }
    if (count == 0) {
      SimplexVertex& s = v[0];
      s.index_a = s.index_b = 0;
      s.wa = mul(xa, pa.vertices[0]);
      s.wb = mul(xb, pb.vertices[0]);
      s.w = s.wb - s.wa;
      s.a = 1.0f;
      count = 1;
    }
  }

  void write_cache(SimplexCache& cache) const {
    cache.metric = metric();
    cache.count = count;
    for (int i = 0; i < count; ++i) {
      cache.index_a[i] = static_cast<uint8_t>(v[i].index_a);
      cache.index_b[i] = static_cast<uint8_t>(v[i].index_b);
    }
  }

  Vec2 search_direction() const {
    if (count == 1) return -v[0].w;
    const Vec2 e12 = v[1].w - v[0].w;
    return cross(e12, -v[0].w) > 0.0f ? cross(1.0f, e12) : cross(e12, 1.0f);
  }

  void witness_points(Vec2& pa, Vec2& pb) const {
    if (count == 1) {
      pa = v[0].wa;
      pb = v[0].wb;
    } else if (count == 2) {
      pa = v[0].a * v[0].wa + v[1].a * v[1].wa;
      pb = v[0].a * v[0].wb + v[1].a * v[1].wb;
    } else {
      pa = v[0].a * v[0].wa + v[1].a * v[1].wa + v[2].a * v[2].wa;
      pb = pa;
    }
  }

  void solve2() {
    const Vec2 w1 = v[0].w, w2 = v[1].w;
    const Vec2 e12 = w2 - w1;
    const float d12_2 = -dot(w1, e12);
    if (d12_2 <= 0.0f) {
      v[0].a = 1.0f;
      count = 1;
      return;
    }
    const float d12_1 = dot(w2, e12);
    if (d12_1 <= 0.0f) {
      v[1].a = 1.0f;
      count = 1;
      v[0] = v[1];
      return;
    }
    const float inv = 1.0f / (d12_1 + d12_2);
    v[0].a = d12_1 * inv;
    v[1].a = d12_2 * inv;
    count = 2;
  }

  void solve3() {
    const Vec2 w1 = v[0].w, w2 = v[1].w, w3 = v[2].w;
    const Vec2 e12 = w2 - w1;
    const float d12_1 = dot(w2, e12), d12_2 = -dot(w1, e12);
    const Vec2 e13 = w3 - w1;
    const float d13_1 = dot(w3, e13), d13_2 = -dot(w1, e13);
    const Vec2 e23 = w3 - w2;
    const float d23_1 = dot(w3, e23), d23_2 = -dot(w2, e23);
    const float n123 = cross(e12, e13);
    const float d123_1 = n123 * cross(w2, w3);
    const float d123_2 = n123 * cross(w3, w1);
    const float d123_3 = n123 * cross(w1, w2);
    if (d12_2 <= 0.0f && d13_2 <= 0.0f) {
      v[0].a = 1.0f;
      count = 1;
    } else if (d12_1 > 0.0f && d12_2 > 0.0f && d123_3 <= 0.0f) {
      const float inv = 1.0f / (d12_1 + d12_2);
      v[0].a = d12_1 * inv;
      v[1].a = d12_2 * inv;
      count = 2;
    } else if (d13_1 > 0.0f && d13_2 > 0.0f && d123_2 <= 0.0f) {
      const float inv = 1.0f / (d13_1 + d13_2);
      v[0].a = d13_1 * inv;
      v[2].a = d13_2 * inv;
      count = 2;
      v[1] = v[2];
    } else if (d12_1 <= 0.0f && d23_2 <= 0.0f) {
      v[1].a = 1.0f;
      count = 1;
      v[0] = v[1];
    } else if (d13_1 <= 0.0f && d23_1 <= 0.0f) {
      v[2].a = 1.0f;
      count = 1;
      v[0] = v[2];
    } else if (d23_1 > 0.0f && d23_2 > 0.0f && d123_1 <= 0.0f) {
      const float inv = 1.0f / (d23_1 + d23_2);
      v[1].a = d23_1 * inv;
      v[2].a = d23_2 * inv;
      count = 2;
      v[0] = v[2];
    } else {
      const float inv = 1.0f / (d123_1 + d123_2 + d123_3);
      v[0].a = d123_1 * inv;
      v[1].a = d123_2 * inv;
      v[2].a = d123_3 * inv;
      count = 3;
    }
  }
};

// b2Distance without radii: the distance between the proxies' cores.
float gjk_distance(SimplexCache& cache, const DistanceProxy& pa, const Transform& xa, const DistanceProxy& pb,
                   const Transform& xb) {
  Simplex simplex;
  simplex.read_cache(cache, pa, xa, pb, xb);
  int save_a[3], save_b[3];
  for (int iter = 0; iter < kMaxGjkIterations;) {
    const int save_count = simplex.count;
    for (int i = 0; i < save_count; ++i) {
      save_a[i] = simplex.v[i].index_a;
      save_b[i] = simplex.v[i].index_b;
    }
    if (simplex.count == 2) simplex.solve2();
    if (simplex.count == 3) simplex.solve3();
    if (simplex.count == 3) break;  // the origin is inside: overlap
    const Vec2 d = simplex.search_direction();
    if (d.length_squared() < FLT_EPSILON * FLT_EPSILON) break;
    SimplexVertex& vertex = simplex.v[simplex.count];
    vertex.index_a = support(pa, mul_t(xa.q, -d));
    vertex.wa = mul(xa, pa.vertices[vertex.index_a]);
    vertex.index_b = support(pb, mul_t(xb.q, d));
    vertex.wb = mul(xb, pb.vertices[vertex.index_b]);
    vertex.w = vertex.wb - vertex.wa;
    ++iter;
    bool duplicate = false;
    for (int i = 0; i < save_count; ++i) duplicate = duplicate || (vertex.index_a == save_a[i] && vertex.index_b == save_b[i]);
    if (duplicate) break;
    ++simplex.count;
  }
  Vec2 point_a, point_b;
  simplex.witness_points(point_a, point_b);
  simplex.write_cache(cache);
  return std::sqrt(distance_squared(point_a, point_b));
}

// b2SeparationFunction: the separation of the proxies along one axis as the sweeps advance.
class SeparationFunction {
 public:
  SeparationFunction(const SimplexCache& cache, const DistanceProxy& pa, const Sweep& sa, const DistanceProxy& pb,
                     const Sweep& sb, float t1)
      : pa_(pa), pb_(pb), sa_(sa), sb_(sb) {
    const Transform xa = sweep_transform(sa, t1), xb = sweep_transform(sb, t1);
    if (cache.count == 1) {
      type_ = Type::kPoints;
      axis_ = mul(xb, pb.vertices[cache.index_b[0]]) - mul(xa, pa.vertices[cache.index_a[0]]);
      axis_.normalize();
    } else if (cache.index_a[0] == cache.index_a[1]) {
      type_ = Type::kFaceB;  // two points on B, one on A
      const Vec2 b1 = pb.vertices[cache.index_b[0]], b2 = pb.vertices[cache.index_b[1]];
      axis_ = cross(b2 - b1, 1.0f);
      axis_.normalize();
      const Vec2 normal = mul(xb.q, axis_);
      local_point_ = 0.5f * (b1 + b2);
      const float s = dot(mul(xa, pa.vertices[cache.index_a[0]]) - mul(xb, local_point_), normal);
      if (s < 0.0f) axis_ = -axis_;
    } else {
      type_ = Type::kFaceA;  // two points on A, one or two on B
      const Vec2 a1 = pa.vertices[cache.index_a[0]], a2 = pa.vertices[cache.index_a[1]];
      axis_ = cross(a2 - a1, 1.0f);
      axis_.normalize();
      const Vec2 normal = mul(xa.q, axis_);
      local_point_ = 0.5f * (a1 + a2);
      const float s = dot(mul(xb, pb.vertices[cache.index_b[0]]) - mul(xa, local_point_), normal);
      if (s < 0.0f) axis_ = -axis_;
    }
  }

  // The deepest pair of points along the axis at t (a face keeps its own point, index -1), and
  // their separation.
  float find_min_separation(int& index_a, int& index_b, float t) const {
    const Transform xa = sweep_transform(sa_, t), xb = sweep_transform(sb_, t);
    index_a = type_ == Type::kFaceA ? -1 : support(pa_, mul_t(xa.q, type_ == Type::kFaceB ? -mul(xb.q, axis_) : axis_));
    index_b = type_ == Type::kFaceB ? -1 : support(pb_, mul_t(xb.q, type_ == Type::kFaceA ? -mul(xa.q, axis_) : -axis_));
    return separation(xa, xb, index_a, index_b);
  }

  float evaluate(int index_a, int index_b, float t) const {
    return separation(sweep_transform(sa_, t), sweep_transform(sb_, t), index_a, index_b);
  }

 private:
  enum class Type { kPoints, kFaceA, kFaceB };

  float separation(const Transform& xa, const Transform& xb, int index_a, int index_b) const {
    switch (type_) {
      case Type::kPoints:
        return dot(mul(xb, pb_.vertices[index_b]) - mul(xa, pa_.vertices[index_a]), axis_);
      case Type::kFaceA:
        return dot(mul(xb, pb_.vertices[index_b]) - mul(xa, local_point_), mul(xa.q, axis_));
      case Type::kFaceB:
      default:
        return dot(mul(xa, pa_.vertices[index_a]) - mul(xb, local_point_), mul(xb.q, axis_));
    }
  }

  const DistanceProxy& pa_;
  const DistanceProxy& pb_;
  Sweep sa_, sb_;
  Type type_ = Type::kPoints;
  Vec2 local_point_, axis_;
};

// b2Sweep::Normalize: large angles make the root finder fail.
void normalize_sweep(Sweep& s) {
  const float two_pi = 2.0f * 3.14159265359f;
  const float d = two_pi * std::floor(s.a0 / two_pi);
  s.a0 -= d;
  s.a -= d;
}

}  // namespace

Transform sweep_transform(const Sweep& s, float beta) {
  Transform xf;
  xf.p = (1.0f - beta) * s.c0 + beta * s.c;
  xf.q = Rot((1.0f - beta) * s.a0 + beta * s.a);
  xf.p -= mul(xf.q, s.local_center);
  return xf;
}

ToiOutput time_of_impact(const DistanceProxy& pa, const Sweep& sweep_a_in, const DistanceProxy& pb,
                         const Sweep& sweep_b_in, float t_max) {
  ToiOutput out;
  out.t = t_max;
  Sweep sa = sweep_a_in, sb = sweep_b_in;
  normalize_sweep(sa);
  normalize_sweep(sb);
  const float total_radius = pa.radius + pb.radius;
  const float target = std::max(kLinearSlop, total_radius - 3.0f * kLinearSlop);
  const float tolerance = 0.25f * kLinearSlop;
  float t1 = 0.0f;
  SimplexCache cache;
  for (int iter = 0;;) {
    const float distance = gjk_distance(cache, pa, sweep_transform(sa, t1), pb, sweep_transform(sb, t1));
    if (distance <= 0.0f) {  // overlapped: continuous collision gives up
      out.state = ToiOutput::State::kOverlapped;
      out.t = 0.0f;
      break;
    }
    if (distance < target + tolerance) {
      out.state = ToiOutput::State::kTouching;
      out.t = t1;
      break;
    }
    const SeparationFunction fcn(cache, pa, sa, pb, sb, t1);
    // Resolve the deepest point on this axis, one witness pair after another.
    bool done = false;
    float t2 = t_max;
    for (int push_back = 0;;) {
      int index_a, index_b;
      float s2 = fcn.find_min_separation(index_a, index_b, t2);
      if (s2 > target + tolerance) {
        out.state = ToiOutput::State::kSeparated;
        out.t = t_max;
        done = true;
        break;
      }
      if (s2 > target - tolerance) {
        t1 = t2;
        break;
      }
      float s1 = fcn.evaluate(index_a, index_b, t1);
      if (s1 < target - tolerance) {
        out.state = ToiOutput::State::kFailed;
        out.t = t1;
        done = true;
        break;
      }
      if (s1 <= target + tolerance) {
        out.state = ToiOutput::State::kTouching;
        out.t = t1;
        done = true;
        break;
      }
      // The root of separation(t) = target, by bisection and the secant rule in turn.
      float a1 = t1, a2 = t2;
      for (int root_iter = 0; root_iter < 50;) {
        const float t = (root_iter & 1) ? a1 + (target - s1) * (a2 - a1) / (s2 - s1) : 0.5f * (a1 + a2);
        ++root_iter;
        const float s = fcn.evaluate(index_a, index_b, t);
        if (std::abs(s - target) < tolerance) {
          t2 = t;
          break;
        }
        if (s > target) {
          a1 = t;
          s1 = s;
        } else {
          a2 = t;
          s2 = s;
        }
      }
      if (++push_back == kMaxPushBackIterations) break;
    }
    ++iter;
    if (done) break;
    if (iter == kMaxToiIterations) {
      out.state = ToiOutput::State::kFailed;
      out.t = t1;
      break;
    }
  }
  return out;
}

}  // namespace gaitlab::sim::b23
