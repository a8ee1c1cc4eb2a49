#pragma once
// The shapes and narrow phase BipedalWalker needs, with Box2D 2.3's algorithms: convex polygons
// (boxes and the hull), two-sided edges without neighbours (the terrain), the edge-versus-polygon
// manifold (b2EPCollider), and the edge ray cast the lidar uses.
#include <cstdint>

#include "sim/box2d_walker/b23/math.hpp"

namespace gaitlab::sim::b23 {

// b2Settings.h
inline constexpr float kLinearSlop = 0.005f;
inline constexpr float kAngularSlop = 2.0f / 180.0f * 3.14159265359f;
inline constexpr float kPolygonRadius = 2.0f * kLinearSlop;
inline constexpr int kMaxPolygonVertices = 8;

struct MassData {
  float mass = 0.0f;
  Vec2 center;  // in the body frame
  float inertia = 0.0f;  // about the body origin
};

struct Polygon {
  int count = 0;
  Vec2 vertices[kMaxPolygonVertices];
  Vec2 normals[kMaxPolygonVertices];
  Vec2 centroid;

  // b2PolygonShape::SetAsBox: centred, axis-aligned.
  static Polygon box(float half_width, float half_height);
  // b2PolygonShape::Set: welds near points, then the gift-wrapped convex hull counter-clockwise
  // from the rightmost point, so indices (and contact ids) follow Box2D's.
  static Polygon hull(const Vec2* points, int count);
  MassData mass(float density) const;
};

struct Edge {
  Vec2 v1, v2;
};

// A contact feature packed as b2ContactID's key: indexA | indexB << 8 | typeA << 16 | typeB << 24.
enum : uint8_t { kFeatureVertex = 0, kFeatureFace = 1 };
inline uint32_t feature_key(uint8_t index_a, uint8_t index_b, uint8_t type_a, uint8_t type_b) {
  return uint32_t{index_a} | uint32_t{index_b} << 8 | uint32_t{type_a} << 16 | uint32_t{type_b} << 24;
}

struct ManifoldPoint {
  Vec2 local_point;
  float normal_impulse = 0.0f;
  float tangent_impulse = 0.0f;
  uint32_t id = 0;
};

struct Manifold {
  enum class Type { kFaceA, kFaceB };
  ManifoldPoint points[2];
  Vec2 local_normal;
  Vec2 local_point;
  Type type = Type::kFaceA;
  int point_count = 0;
};

// b2CollideEdgeAndPolygon for an edge with no ghost vertices (the terrain's edges), the edge on a
// static body at the origin (its transform is the identity) and the polygon at xf_b.
void collide_edge_polygon(Manifold& manifold, const Edge& edge, const Polygon& polygon, const Transform& xf_b);

// b2EdgeShape::RayCast for an edge at the origin: the fraction along p1 -> p2 of the hit, if it
// is within max_fraction.
bool ray_cast_edge(const Edge& edge, Vec2 p1, Vec2 p2, float max_fraction, float& fraction);

}  // namespace gaitlab::sim::b23
