// Our Box2D 2.3 (sim/box2d_walker/b23) on scenes small enough to know the answer: shapes and
// their mass, the edge-versus-polygon manifold and its feature ids, the ray cast, resting contact,
// sleep, motors, limits, and the time-of-impact pass that keeps a fast body from tunnelling.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include "sim/box2d_walker/b23/world.hpp"

using namespace gaitlab::sim::b23;

namespace {

constexpr float kDt = 1.0f / 50.0f;

Transform at(float x, float y, float angle = 0.0f) {
  Transform xf;
  xf.p = {x, y};
  xf.q = Rot(angle);
  return xf;
}

// A box on a long flat ground at y = 0, made of ten edges as the terrain is.
std::unique_ptr<World> flat_world(int& box, float y, float angle = 0.0f, Vec2 velocity = {}) {
  auto world = std::make_unique<World>(Vec2(0.0f, -10.0f));
  for (int i = 0; i < 10; ++i) world->add_ground_edge({i * 1.0f - 5.0f, 0.0f}, {i * 1.0f - 4.0f, 0.0f}, 2.5f);
  BodyDef def;
  def.position = {0.3f, y};
  def.angle = angle;
  def.shape = Polygon::box(0.2f, 0.1f);
  def.density = 1.0f;
  box = world->add_body(def);
  world->body(box).v = velocity;
  return world;
}

}  // namespace

TEST_CASE("b23 polygons: the hull is counter-clockwise from the rightmost point, with its mass", "[b23]") {
  // Given clockwise (as bipedal_walker.py lists the hull), Set() starts at the rightmost-lowest
  // vertex and turns counter-clockwise.
  const Vec2 clockwise[4] = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}};
  const Polygon p = Polygon::hull(clockwise, 4);
  REQUIRE(p.count == 4);
  CHECK(p.vertices[0].x == 1.0f);
  CHECK(p.vertices[0].y == -1.0f);
  CHECK(p.vertices[1].y == 1.0f);  // then up the right side
  for (int i = 0; i < 4; ++i) {
    CHECK(p.normals[i].length() == Approx(1.0f));
    CHECK(dot(p.normals[i], p.vertices[i] - p.centroid) > 0.0f);  // outward
  }
  const MassData box = Polygon::box(0.5f, 0.25f).mass(2.0f);
  CHECK(box.mass == Approx(2.0f * 1.0f * 0.5f));
  CHECK(box.inertia == Approx(box.mass * (1.0f + 0.25f) / 12.0f));
  const Vec2 triangle[3] = {{0, 0}, {3, 0}, {0, 3}};
  const MassData t = Polygon::hull(triangle, 3).mass(1.0f);
  CHECK(t.center.x == Approx(1.0f));
  CHECK(t.center.y == Approx(1.0f));
}

TEST_CASE("b23 manifold: a box resting on an edge gives the edge's face and two stable points", "[b23]") {
  const Edge edge{{-2.0f, 0.0f}, {2.0f, 0.0f}};
  const Polygon box = Polygon::box(0.2f, 0.1f);
  Manifold m;
  collide_edge_polygon(m, edge, box, at(0.0f, 0.1f - 0.004f));  // 4 mm into the skin
  REQUIRE(m.point_count == 2);
  CHECK(m.type == Manifold::Type::kFaceA);
  CHECK(m.local_normal.y == Approx(1.0f));
  const uint32_t id0 = m.points[0].id, id1 = m.points[1].id;
  CHECK(id0 != id1);
  collide_edge_polygon(m, edge, box, at(0.05f, 0.1f - 0.003f));  // slid and lifted a little
  REQUIRE(m.point_count == 2);
  CHECK(m.points[0].id == id0);  // warm starting follows these
  CHECK(m.points[1].id == id1);

  collide_edge_polygon(m, edge, box, at(0.0f, 0.1f + 0.05f));  // 5 cm above: beyond the skins
  CHECK(m.point_count == 0);
  collide_edge_polygon(m, edge, box, at(0.0f, 0.14f, 0.5f));  // tilted, one corner down
  CHECK(m.point_count == 1);
  collide_edge_polygon(m, edge, box, at(2.5f, 0.1f));  // past the edge's end
  CHECK(m.point_count == 0);
}

TEST_CASE("b23 ray cast: the fraction of the hit, none past the ends or beyond the range", "[b23]") {
  const Edge edge{{0.0f, 0.0f}, {2.0f, 0.0f}};
  float fraction = -1.0f;
  REQUIRE(ray_cast_edge(edge, {1.0f, 2.0f}, {1.0f, -2.0f}, 1.0f, fraction));
  CHECK(fraction == Approx(0.5f));
  CHECK_FALSE(ray_cast_edge(edge, {3.0f, 2.0f}, {3.0f, -2.0f}, 1.0f, fraction));
  CHECK_FALSE(ray_cast_edge(edge, {1.0f, 2.0f}, {1.0f, -2.0f}, 0.4f, fraction));
  CHECK_FALSE(ray_cast_edge(edge, {1.0f, 2.0f}, {1.0f, 1.0f}, 1.0f, fraction));

  int box = 0;
  const auto world = flat_world(box, 1.0f);
  CHECK(world->ray_cast_ground({0.0f, 1.0f}, {0.0f, -1.0f}) == Approx(0.5f));  // the box is not ground
  CHECK(world->ray_cast_ground({0.0f, 1.0f}, {0.0f, 0.5f}) == 1.0f);
}

TEST_CASE("b23 world: a dropped box comes to rest on the ground, then sleeps", "[b23]") {
  int box = 0;
  const auto owner = flat_world(box, 1.0f);
  World& world = *owner;
  struct Events : ContactListener {
    int begins = 0, ends = 0;
    void begin_contact(int) override { ++begins; }
    void end_contact(int) override { ++ends; }
  } events;
  int asleep_at = -1;
  for (int step = 0; step < 200; ++step) {
    world.step(kDt, 180, 60, &events);
    if (!world.body(box).awake && asleep_at < 0) asleep_at = step;
  }
  const Body& b = world.body(box);
  // Resting penetration is about the linear slop into the two 1 cm skins.
  CHECK(b.xf.p.y == Approx(0.1f + 2 * kPolygonRadius - kLinearSlop).margin(0.004f));
  CHECK(std::abs(b.sweep.a) < 1e-3f);
  CHECK(events.begins >= 1);
  CHECK(events.begins - events.ends >= 1);  // still touching
  CHECK(asleep_at > 0);  // half a second without motion, as Box2D's island sleep
  CHECK(b.v.length() == 0.0f);
}

TEST_CASE("b23 world: the time-of-impact pass keeps a fast box from passing through an edge", "[b23]") {
  // 60 m/s is 1.2 m per step, six times the box's height: without continuous collision it would
  // start the next step below the ground.
  int box = 0;
  const auto owner = flat_world(box, 0.6f, 0.0f, {0.0f, -60.0f});
  World& world = *owner;
  for (int step = 0; step < 5; ++step) world.step(kDt, 180, 60, nullptr);
  CHECK(world.body(box).xf.p.y > 0.0f);
  CHECK(world.body(box).xf.p.y < 0.2f);
}

TEST_CASE("b23 joints: a motor reaches its speed, a limit stops the joint at its stop", "[b23]") {
  // Two boxes in space (no gravity), joined at a shared corner.
  World world(Vec2(0.0f, 0.0f));
  BodyDef def;
  def.shape = Polygon::box(0.5f, 0.1f);
  def.density = 1.0f;
  def.position = {0.0f, 0.0f};
  const int a = world.add_body(def);
  def.position = {1.0f, 0.0f};
  const int b = world.add_body(def);
  RevoluteJointDef j;
  j.body_a = a;
  j.body_b = b;
  j.local_anchor_a = {0.5f, 0.0f};
  j.local_anchor_b = {-0.5f, 0.0f};
  j.enable_motor = true;
  j.motor_speed = 2.0f;
  j.max_motor_torque = 100.0f;
  j.enable_limit = true;
  j.lower_angle = -0.5f;
  j.upper_angle = 0.6f;
  const int joint = world.add_revolute_joint(j);
  world.step(kDt, 180, 60, nullptr);
  CHECK(world.joint_speed(joint) == Approx(2.0f).margin(1e-3));
  for (int step = 0; step < 50; ++step) world.set_motor(joint, 2.0f, 100.0f), world.step(kDt, 180, 60, nullptr);
  CHECK(world.joint_angle(joint) == Approx(0.6f).margin(kAngularSlop + 1e-3f));
  CHECK(std::abs(world.joint_speed(joint)) < 1e-3f);
  // The anchors stay together throughout.
  const Vec2 anchor_a = mul(world.body(a).xf, j.local_anchor_a);
  const Vec2 anchor_b = mul(world.body(b).xf, j.local_anchor_b);
  CHECK((anchor_a - anchor_b).length() < kLinearSlop);
  // A weak motor saturates: 1 N m for 0.02 s cannot spin the pair at 50 rad/s.
  world.set_motor(joint, -50.0f, 1.0f);
  world.step(kDt, 180, 60, nullptr);
  CHECK(world.joint_speed(joint) > -5.0f);
  CHECK(world.joint_speed(joint) < 0.0f);
}

TEST_CASE("b23 world: ground edges out of x order and joints on missing bodies are refused", "[b23]") {
  World world(Vec2(0.0f, -10.0f));
  world.add_ground_edge({0.0f, 0.0f}, {1.0f, 0.0f}, 1.0f);
  CHECK_THROWS_WITH(world.add_ground_edge({-1.0f, 0.0f}, {0.0f, 0.0f}, 1.0f), Catch::Contains("x -1"));
  RevoluteJointDef j;
  j.body_a = 0;
  j.body_b = 3;
  CHECK_THROWS_WITH(world.add_revolute_joint(j), Catch::Contains("bodies 0 and 3"));
}
