#pragma once
// Float 2-D vectors, rotations and small matrices with Box2D 2.3's conventions (b2Math.h), written
// so an expression here rounds the way the same expression does in Box2D: the walker's physics
// (sim/box2d_walker/b23) is measured against Gymnasium on Box2D 2.3.10, which computes in float.
#include <cfloat>
#include <cmath>

namespace gaitlab::sim::b23 {

struct Vec2 {
  float x = 0.0f, y = 0.0f;
  Vec2() = default;
  constexpr Vec2(float x_, float y_) : x(x_), y(y_) {}
  Vec2 operator-() const { return {-x, -y}; }
  Vec2& operator+=(Vec2 v) { x += v.x; y += v.y; return *this; }
  Vec2& operator-=(Vec2 v) { x -= v.x; y -= v.y; return *this; }
  Vec2& operator*=(float s) { x *= s; y *= s; return *this; }
  float length() const { return std::sqrt(x * x + y * y); }
  float length_squared() const { return x * x + y * y; }
  // Box2D's Normalize: a vector shorter than FLT_EPSILON is left alone.
  void normalize() {
    const float len = length();
    if (len < FLT_EPSILON) return;
    const float inv = 1.0f / len;
    x *= inv;
    y *= inv;
  }
};

inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(float s, Vec2 v) { return {s * v.x, s * v.y}; }
inline float dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline float cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline Vec2 cross(Vec2 a, float s) { return {s * a.y, -s * a.x}; }
inline Vec2 cross(float s, Vec2 a) { return {-s * a.y, s * a.x}; }
inline float distance_squared(Vec2 a, Vec2 b) { return (a - b).length_squared(); }

struct Rot {
  float s = 0.0f, c = 1.0f;
  Rot() = default;
  explicit Rot(float angle) : s(std::sin(angle)), c(std::cos(angle)) {}
};

inline Vec2 mul(Rot q, Vec2 v) { return {q.c * v.x - q.s * v.y, q.s * v.x + q.c * v.y}; }
inline Vec2 mul_t(Rot q, Vec2 v) { return {q.c * v.x + q.s * v.y, -q.s * v.x + q.c * v.y}; }

struct Transform {
  Vec2 p;
  Rot q;
};

inline Vec2 mul(const Transform& t, Vec2 v) {
  return {(t.q.c * v.x - t.q.s * v.y) + t.p.x, (t.q.s * v.x + t.q.c * v.y) + t.p.y};
}
inline Vec2 mul_t(const Transform& t, Vec2 v) {
  const float px = v.x - t.p.x, py = v.y - t.p.y;
  return {t.q.c * px + t.q.s * py, -t.q.s * px + t.q.c * py};
}

struct Vec3 {
  float x = 0.0f, y = 0.0f, z = 0.0f;
};

inline float dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// Column-major like b2Mat22: ex, ey are the columns.
struct Mat22 {
  Vec2 ex, ey;
  Vec2 solve(Vec2 b) const {
    float det = ex.x * ey.y - ey.x * ex.y;
    if (det != 0.0f) det = 1.0f / det;
    return {det * (ey.y * b.x - ey.x * b.y), det * (ex.x * b.y - ex.y * b.x)};
  }
  Mat22 inverse() const {
    const float a = ex.x, b = ey.x, c = ex.y, d = ey.y;
    float det = a * d - b * c;
    if (det != 0.0f) det = 1.0f / det;
    return {{det * d, -det * c}, {-det * b, det * a}};
  }
};

inline Vec2 mul(const Mat22& m, Vec2 v) { return {m.ex.x * v.x + m.ey.x * v.y, m.ex.y * v.x + m.ey.y * v.y}; }

// b2Mat33, with the parts of Solve33/Solve22 that do not depend on the right-hand side computed
// once (prepare()), which gives bit-identical results to computing them on every call.
struct Mat33 {
  Vec3 ex, ey, ez;
  void prepare() {
    ey_cross_ez_ = cross(ey, ez);
    det33_ = dot(ex, ey_cross_ez_);
    if (det33_ != 0.0f) det33_ = 1.0f / det33_;
    det22_ = ex.x * ey.y - ey.x * ex.y;
    if (det22_ != 0.0f) det22_ = 1.0f / det22_;
  }
  Vec3 solve33(const Vec3& b) const {
    return {det33_ * dot(b, ey_cross_ez_), det33_ * dot(ex, cross(b, ez)), det33_ * dot(ex, cross(ey, b))};
  }
  Vec2 solve22(Vec2 b) const {
    return {det22_ * (ey.y * b.x - ey.x * b.y), det22_ * (ex.x * b.y - ex.y * b.x)};
  }

 private:
  Vec3 ey_cross_ez_;
  float det33_ = 0.0f, det22_ = 0.0f;
};

}  // namespace gaitlab::sim::b23
