#include "sim/box2d_walker/b23/collision.hpp"

#include <algorithm>

namespace gaitlab::sim::b23 {
namespace {

struct ClipVertex {
  Vec2 v;
  uint8_t index_a = 0, index_b = 0, type_a = kFeatureVertex, type_b = kFeatureVertex;
};

// b2ClipSegmentToLine: keeps the part of segment `in` behind the line dot(normal, x) = offset; a
// point made by the cut takes the clipping face's vertex as its feature.
int clip_segment_to_line(ClipVertex out[2], const ClipVertex in[2], Vec2 normal, float offset, int vertex_index_a) {
  int count = 0;
  const float d0 = dot(normal, in[0].v) - offset;
  const float d1 = dot(normal, in[1].v) - offset;
  if (d0 <= 0.0f) out[count++] = in[0];
  if (d1 <= 0.0f) out[count++] = in[1];
  if (d0 * d1 < 0.0f) {
    const float interp = d0 / (d0 - d1);
    out[count].v = in[0].v + interp * (in[1].v - in[0].v);
    out[count].index_a = static_cast<uint8_t>(vertex_index_a);
    out[count].index_b = in[0].index_b;
    out[count].type_a = kFeatureVertex;
    out[count].type_b = kFeatureFace;
    ++count;
  }
  return count;
}

struct Axis {
  enum class Type { kUnknown, kEdgeA, kEdgeB };
  Type type = Type::kUnknown;
  int index = -1;
  float separation = 0.0f;
};

}  // namespace

Polygon Polygon::box(float hx, float hy) {
  Polygon p;
  p.count = 4;
  p.vertices[0] = {-hx, -hy};
  p.vertices[1] = {hx, -hy};
  p.vertices[2] = {hx, hy};
  p.vertices[3] = {-hx, hy};
  p.normals[0] = {0.0f, -1.0f};
  p.normals[1] = {1.0f, 0.0f};
  p.normals[2] = {0.0f, 1.0f};
  p.normals[3] = {-1.0f, 0.0f};
  p.centroid = {0.0f, 0.0f};
  return p;
}

Polygon Polygon::hull(const Vec2* points, int count) {
  Vec2 ps[kMaxPolygonVertices];
  int n = 0;
  const float weld = 0.5f * kLinearSlop;
  for (int i = 0; i < std::min(count, kMaxPolygonVertices); ++i) {
    bool unique = true;
    for (int j = 0; j < n; ++j) unique = unique && distance_squared(points[i], ps[j]) >= weld * weld;
    if (unique) ps[n++] = points[i];
  }
  int i0 = 0;
  float x0 = ps[0].x;
  for (int i = 1; i < n; ++i) {
    if (ps[i].x > x0 || (ps[i].x == x0 && ps[i].y < ps[i0].y)) {
      i0 = i;
      x0 = ps[i].x;
    }
  }
  int hull[kMaxPolygonVertices];
  int m = 0;
  int ih = i0;
  for (;;) {
    hull[m] = ih;
    int ie = 0;
    for (int j = 1; j < n; ++j) {
      if (ie == ih) {
        ie = j;
        continue;
      }
      const Vec2 r = ps[ie] - ps[hull[m]];
      const Vec2 v = ps[j] - ps[hull[m]];
      const float c = cross(r, v);
      if (c < 0.0f) ie = j;
      if (c == 0.0f && v.length_squared() > r.length_squared()) ie = j;
    }
    ++m;
    ih = ie;
    if (ie == i0 || m == n) break;
  }

  Polygon p;
  p.count = m;
  for (int i = 0; i < m; ++i) p.vertices[i] = ps[hull[i]];
  for (int i = 0; i < m; ++i) {
    const Vec2 edge = p.vertices[i + 1 < m ? i + 1 : 0] - p.vertices[i];
    p.normals[i] = cross(edge, 1.0f);
    p.normals[i].normalize();
  }
  // b2ComputeCentroid: a triangle fan from the origin.
  Vec2 c;
  float area = 0.0f;
  const float inv3 = 1.0f / 3.0f;
  const Vec2 ref(0.0f, 0.0f);
  for (int i = 0; i < m; ++i) {
    const Vec2 p2 = p.vertices[i];
    const Vec2 p3 = p.vertices[i + 1 < m ? i + 1 : 0];
    const float triangle_area = 0.5f * cross(p2 - ref, p3 - ref);
    area += triangle_area;
    c += triangle_area * inv3 * (ref + p2 + p3);
  }
  c *= 1.0f / area;
  p.centroid = c;
  return p;
}

MassData Polygon::mass(float density) const {
  // b2PolygonShape::ComputeMass: a fan about the vertices' mean, shifted back to the origin.
  Vec2 s;
  for (int i = 0; i < count; ++i) s += vertices[i];
  s *= 1.0f / static_cast<float>(count);
  const float inv3 = 1.0f / 3.0f;
  Vec2 center;
  float area = 0.0f, inertia = 0.0f;
  for (int i = 0; i < count; ++i) {
    const Vec2 e1 = vertices[i] - s;
    const Vec2 e2 = (i + 1 < count ? vertices[i + 1] : vertices[0]) - s;
    const float d = cross(e1, e2);
    const float triangle_area = 0.5f * d;
    area += triangle_area;
    center += triangle_area * inv3 * (e1 + e2);
    const float intx2 = e1.x * e1.x + e2.x * e1.x + e2.x * e2.x;
    const float inty2 = e1.y * e1.y + e2.y * e1.y + e2.y * e2.y;
    inertia += (0.25f * inv3 * d) * (intx2 + inty2);
  }
  MassData md;
  md.mass = density * area;
  center *= 1.0f / area;
  md.center = center + s;
  md.inertia = density * inertia;
  md.inertia += md.mass * (dot(md.center, md.center) - dot(center, center));
  return md;
}

void collide_edge_polygon(Manifold& manifold, const Edge& edge, const Polygon& polygon, const Transform& xf) {
  manifold.point_count = 0;
  const Vec2 centroid_b = mul(xf, polygon.centroid);
  const Vec2 v1 = edge.v1, v2 = edge.v2;
  Vec2 edge1 = v2 - v1;
  edge1.normalize();
  const Vec2 normal1(edge1.y, -edge1.x);
  // Without neighbouring edges the edge is two-sided: the polygon's centroid picks the side.
  const bool front = dot(normal1, centroid_b - v1) >= 0.0f;
  const Vec2 normal = front ? normal1 : -normal1;

  Vec2 verts[kMaxPolygonVertices], norms[kMaxPolygonVertices];
  const int count = polygon.count;
  for (int i = 0; i < count; ++i) {
    verts[i] = mul(xf, polygon.vertices[i]);
    norms[i] = mul(xf.q, polygon.normals[i]);
  }
  const float radius = 2.0f * kPolygonRadius;

  Axis edge_axis;
  edge_axis.type = Axis::Type::kEdgeA;
  edge_axis.index = front ? 0 : 1;
  edge_axis.separation = FLT_MAX;
  for (int i = 0; i < count; ++i) edge_axis.separation = std::min(edge_axis.separation, dot(normal, verts[i] - v1));
  if (edge_axis.separation > radius) return;

  // With no neighbours the admissible normal range is the whole circle, so every polygon face is
  // a candidate axis (the adjacency test of ComputePolygonSeparation never rejects one).
  Axis polygon_axis;
  polygon_axis.separation = -FLT_MAX;
  for (int i = 0; i < count; ++i) {
    const Vec2 n = -norms[i];
    const float s = std::min(dot(n, verts[i] - v1), dot(n, verts[i] - v2));
    if (s > radius) return;  // a separating axis
    if (s > polygon_axis.separation) {
      polygon_axis.type = Axis::Type::kEdgeB;
      polygon_axis.index = i;
      polygon_axis.separation = s;
    }
  }

  // Box2D's hysteresis keeps the edge as reference face unless a polygon face is clearly better.
  const float relative_tol = 0.98f, absolute_tol = 0.001f;
  const Axis primary = (polygon_axis.type != Axis::Type::kUnknown &&
                        polygon_axis.separation > relative_tol * edge_axis.separation + absolute_tol)
                           ? polygon_axis
                           : edge_axis;

  ClipVertex incident[2];
  int rf_i1, rf_i2;
  Vec2 rf_v1, rf_v2, rf_normal;
  if (primary.type == Axis::Type::kEdgeA) {
    manifold.type = Manifold::Type::kFaceA;
    int best = 0;
    float best_value = dot(normal, norms[0]);
    for (int i = 1; i < count; ++i) {
      const float value = dot(normal, norms[i]);
      if (value < best_value) {
        best_value = value;
        best = i;
      }
    }
    const int i1 = best, i2 = best + 1 < count ? best + 1 : 0;
    incident[0] = {verts[i1], 0, static_cast<uint8_t>(i1), kFeatureFace, kFeatureVertex};
    incident[1] = {verts[i2], 0, static_cast<uint8_t>(i2), kFeatureFace, kFeatureVertex};
    rf_i1 = front ? 0 : 1;
    rf_i2 = front ? 1 : 0;
    rf_v1 = front ? v1 : v2;
    rf_v2 = front ? v2 : v1;
    rf_normal = front ? normal1 : -normal1;
  } else {
    manifold.type = Manifold::Type::kFaceB;
    const auto face = static_cast<uint8_t>(primary.index);
    incident[0] = {v1, 0, face, kFeatureVertex, kFeatureFace};
    incident[1] = {v2, 0, face, kFeatureVertex, kFeatureFace};
    rf_i1 = primary.index;
    rf_i2 = rf_i1 + 1 < count ? rf_i1 + 1 : 0;
    rf_v1 = verts[rf_i1];
    rf_v2 = verts[rf_i2];
    rf_normal = norms[rf_i1];
  }
  const Vec2 side_normal1(rf_normal.y, -rf_normal.x);
  const Vec2 side_normal2 = -side_normal1;
  const float side_offset1 = dot(side_normal1, rf_v1);
  const float side_offset2 = dot(side_normal2, rf_v2);

  ClipVertex clip1[2], clip2[2];
  if (clip_segment_to_line(clip1, incident, side_normal1, side_offset1, rf_i1) < 2) return;
  if (clip_segment_to_line(clip2, clip1, side_normal2, side_offset2, rf_i2) < 2) return;

  if (primary.type == Axis::Type::kEdgeA) {
    manifold.local_normal = rf_normal;
    manifold.local_point = rf_v1;
  } else {
    manifold.local_normal = polygon.normals[rf_i1];
    manifold.local_point = polygon.vertices[rf_i1];
  }
  int points = 0;
  for (const ClipVertex& cv : clip2) {
    if (dot(rf_normal, cv.v - rf_v1) > radius) continue;
    ManifoldPoint& mp = manifold.points[points++];
    if (primary.type == Axis::Type::kEdgeA) {
      mp.local_point = mul_t(xf, cv.v);
      mp.id = feature_key(cv.index_a, cv.index_b, cv.type_a, cv.type_b);
    } else {
      mp.local_point = cv.v;
      mp.id = feature_key(cv.index_b, cv.index_a, cv.type_b, cv.type_a);
    }
  }
  manifold.point_count = points;
}

bool ray_cast_edge(const Edge& edge, Vec2 p1, Vec2 p2, float max_fraction, float& fraction) {
  const Vec2 d = p2 - p1;
  const Vec2 e = edge.v2 - edge.v1;
  Vec2 normal(e.y, -e.x);
  normal.normalize();
  const float numerator = dot(normal, edge.v1 - p1);
  const float denominator = dot(normal, d);
  if (denominator == 0.0f) return false;
  const float t = numerator / denominator;
  if (t < 0.0f || max_fraction < t) return false;
  const Vec2 q = p1 + t * d;
  const float rr = dot(e, e);
  if (rr == 0.0f) return false;
  const float s = dot(q - edge.v1, e) / rr;
  if (s < 0.0f || 1.0f < s) return false;
  fraction = t;
  return true;
}

}  // namespace gaitlab::sim::b23
