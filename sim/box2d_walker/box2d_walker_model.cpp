#include "sim/box2d_walker/box2d_walker_model.hpp"

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/box2d_walker/numpy_random.hpp"

namespace gaitlab::sim {
namespace {

using Model = Box2dWalkerModel;

// pybox2d's b2World() default; Box2D's b2World takes it explicitly.
const b2Vec2 kGravity(0.0f, -10.0f);
constexpr int kVelocityIterations = 6 * 30;
constexpr int kPositionIterations = 2 * 30;
constexpr uint16 kGroundCategory = 0x0001;
constexpr uint16 kWalkerCategory = 0x0020;
constexpr int kLidarRays = 10;
constexpr int kCloudCount = Model::kTerrainLength / 20;
constexpr int kCloudVertices = 5;

// Python's float arguments reach Box2D as float32; every double expression below follows the
// reference's evaluation order before that one rounding.
b2Vec2 vec(double x, double y) { return b2Vec2(static_cast<float>(x), static_cast<float>(y)); }

double numpy_sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

double clip_unit(double v) { return std::clamp(v, 0.0, 1.0); }

// The reference's LidarCallback: skips fixtures outside the ground category, clips the ray at each
// hit, so the fraction left is the nearest ground hit (1.0 when nothing is within range).
class LidarCallback : public b2RayCastCallback {
 public:
  float ReportFixture(b2Fixture* fixture, const b2Vec2&, const b2Vec2&, float fraction) override {
    if ((fixture->GetFilterData().categoryBits & kGroundCategory) == 0) return -1.0f;
    fraction_ = fraction;
    return fraction;
  }
  float fraction_ = 1.0f;
};

// Box2D fills its table of contact functions (b2Contact::s_registers) on the first contact any
// world makes, without a lock, so two models meeting their first contact on two threads would
// race on it. Two overlapping circles stepped once fill it; a function-local static runs that
// exactly once, thread-safely, before any model steps.
void fill_contact_table_once() {
  static const bool filled = [] {
    b2World world(kGravity);
    b2CircleShape circle;
    circle.m_radius = 1.0f;
    for (int k = 0; k < 2; ++k) {
      b2BodyDef def;
      def.type = b2_dynamicBody;
      world.CreateBody(&def)->CreateFixture(&circle, 1.0f);
    }
    world.Step(0.01f, 1, 1);
    return true;
  }();
  (void)filled;
}

}  // namespace

// The reference's ContactDetector: any contact of the hull is game over; a lower leg's ground flag
// is set by its latest BeginContact and cleared by its latest EndContact (a flag, not a count, as
// in the reference, so a foot leaving one edge while on the next reads as not in contact).
class Box2dWalkerModel::ContactDetector : public b2ContactListener {
 public:
  explicit ContactDetector(Box2dWalkerModel& model) : model_(model) {}
  void BeginContact(b2Contact* contact) override { update(contact, true); }
  void EndContact(b2Contact* contact) override { update(contact, false); }

 private:
  void update(b2Contact* contact, bool begin);
  Box2dWalkerModel& model_;
};

struct Box2dWalkerModel::Box2d {
  explicit Box2d(uint64_t seed) : rng(seed) {}
  NumpyPcg64 rng;
  // Declared before the world so the world (which holds a pointer to it) goes first.
  std::unique_ptr<ContactDetector> listener;
  std::unique_ptr<b2World> world;
  b2Body* hull = nullptr;
  std::array<b2Body*, 4> legs{};  // upper 0, lower 0, upper 1, lower 1
  std::array<b2RevoluteJoint*, 4> joints{};  // hip 0, knee 0, hip 1, knee 1
};

void Box2dWalkerModel::ContactDetector::update(b2Contact* contact, bool begin) {
  const b2Body* a = contact->GetFixtureA()->GetBody();
  const b2Body* b = contact->GetFixtureB()->GetBody();
  const Box2d& box2d = *model_.box2d_;
  if (begin && (a == box2d.hull || b == box2d.hull)) model_.game_over_ = true;
  for (int side = 0; side < 2; ++side) {
    const b2Body* lower = box2d.legs[static_cast<size_t>(2 * side + 1)];
    if (a == lower || b == lower) model_.ground_contact_[side] = begin;
  }
}

Box2dWalkerModel::Box2dWalkerModel() = default;
Box2dWalkerModel::~Box2dWalkerModel() = default;

void Box2dWalkerModel::require_reset(const char* what) const {
  if (!box2d_) throw std::logic_error(std::string("Box2dWalkerModel::") + what + " called before reset()");
}

std::array<float, 24> Box2dWalkerModel::reset(uint64_t seed) {
  // A fresh world, as on a freshly made env: reusing one would carry the broad-phase proxy ids and
  // the previous step's dt ratio into the next episode (see README.md).
  fill_contact_table_once();
  box2d_.reset();
  box2d_ = std::make_unique<Box2d>(seed);
  box2d_->listener = std::make_unique<ContactDetector>(*this);
  box2d_->world = std::make_unique<b2World>(kGravity);
  box2d_->world->SetContactListener(box2d_->listener.get());
  game_over_ = false;
  ground_contact_[0] = ground_contact_[1] = false;
  has_prev_shaping_ = false;
  prev_shaping_ = 0.0;

  generate_terrain();
  consume_cloud_draws();
  create_walker();
  return step(std::array<double, 4>{0.0, 0.0, 0.0, 0.0}).obs;
}

void Box2dWalkerModel::generate_terrain() {
  // The normal-terrain branch of _generate_terrain: the state is always GRASS; after each grass
  // stretch a new length is drawn and the next step keeps its height (oneshot).
  NumpyPcg64& rng = box2d_->rng;
  terrain_x_.clear();
  terrain_y_.clear();
  double velocity = 0.0;
  double y = kTerrainHeight;
  int64_t counter = kTerrainStartpad;
  bool oneshot = false;
  for (int i = 0; i < kTerrainLength; ++i) {
    terrain_x_.push_back(i * kTerrainStep);
    if (!oneshot) {
      velocity = 0.8 * velocity + 0.01 * numpy_sign(kTerrainHeight - y);
      if (i > kTerrainStartpad) velocity += rng.uniform(-1.0, 1.0) / kScale;
      y += velocity;
    }
    oneshot = false;
    terrain_y_.push_back(y);
    counter -= 1;
    if (counter == 0) {
      // integers(TERRAIN_GRASS / 2, TERRAIN_GRASS): numpy truncates the float low 5.0 to 5.
      counter = rng.integers(kTerrainGrass / 2, kTerrainGrass);
      oneshot = true;
    }
  }

  b2EdgeShape edge;
  b2FixtureDef edge_fixture;
  edge_fixture.shape = &edge;
  edge_fixture.friction = static_cast<float>(kFriction);
  edge_fixture.filter.categoryBits = kGroundCategory;
  for (int i = 0; i + 1 < kTerrainLength; ++i) {
    const size_t k = static_cast<size_t>(i);
    // Box2D 2.3's edges are two-sided; 2.4 calls that SetTwoSided.
    edge.SetTwoSided(vec(terrain_x_[k], terrain_y_[k]), vec(terrain_x_[k + 1], terrain_y_[k + 1]));
    b2BodyDef ground;  // static
    box2d_->world->CreateBody(&ground)->CreateFixture(&edge_fixture);
  }
}

void Box2dWalkerModel::consume_cloud_draws() {
  // _generate_clouds draws, per cloud, its x and then an (x, y) jitter for each of its 5 vertices,
  // all before the hull's push: the clouds are not simulated, but the push depends on these draws.
  NumpyPcg64& rng = box2d_->rng;
  for (int cloud = 0; cloud < kCloudCount; ++cloud) {
    (void)rng.uniform(0.0, kTerrainLength);
    for (int v = 0; v < kCloudVertices; ++v) {
      (void)rng.uniform(0.0, 5 * kTerrainStep);
      (void)rng.uniform(0.0, 5 * kTerrainStep);
    }
  }
}

void Box2dWalkerModel::create_walker() {
  b2World& world = *box2d_->world;
  const double init_x = kTerrainStep * kTerrainStartpad / 2;
  const double init_y = kTerrainHeight + 2 * kLegH;

  b2Vec2 hull_vertices[5];
  for (int i = 0; i < 5; ++i) hull_vertices[i] = vec(kHullPoly[i][0] / kScale, kHullPoly[i][1] / kScale);
  b2PolygonShape hull_shape;
  hull_shape.Set(hull_vertices, 5);
  b2FixtureDef hull_fixture;
  hull_fixture.shape = &hull_shape;
  hull_fixture.density = 5.0f;
  hull_fixture.friction = 0.1f;
  hull_fixture.restitution = 0.0f;
  hull_fixture.filter.categoryBits = kWalkerCategory;
  hull_fixture.filter.maskBits = kGroundCategory;

  b2BodyDef hull_def;
  hull_def.type = b2_dynamicBody;
  hull_def.position = vec(init_x, init_y);
  b2Body* hull = world.CreateBody(&hull_def);
  hull->CreateFixture(&hull_fixture);
  box2d_->hull = hull;
  const double push = box2d_->rng.uniform(-kInitialRandom, kInitialRandom);
  hull->ApplyForceToCenter(vec(push, 0.0), true);

  b2PolygonShape upper_shape, lower_shape;
  upper_shape.SetAsBox(static_cast<float>(kLegW / 2), static_cast<float>(kLegH / 2));
  lower_shape.SetAsBox(static_cast<float>(0.8 * kLegW / 2), static_cast<float>(kLegH / 2));
  b2FixtureDef leg_fixture;  // friction stays Box2D's default 0.2, as in the reference
  leg_fixture.density = 1.0f;
  leg_fixture.restitution = 0.0f;
  leg_fixture.filter.categoryBits = kWalkerCategory;
  leg_fixture.filter.maskBits = kGroundCategory;

  // The reference places each leg with its top anchor 16 px above the hull's hip anchor and leaves
  // the joint solver to pull them together on the first step; so does this port.
  for (int side = 0; side < 2; ++side) {
    const double i = side == 0 ? -1.0 : +1.0;
    b2BodyDef upper_def;
    upper_def.type = b2_dynamicBody;
    upper_def.position = vec(init_x, init_y - kLegH / 2 - kLegDown);
    upper_def.angle = static_cast<float>(i * 0.05);
    b2Body* upper = world.CreateBody(&upper_def);
    leg_fixture.shape = &upper_shape;
    upper->CreateFixture(&leg_fixture);

    b2RevoluteJointDef hip;
    hip.bodyA = hull;
    hip.bodyB = upper;
    hip.localAnchorA = vec(0.0, kLegDown);
    hip.localAnchorB = vec(0.0, kLegH / 2);
    hip.enableMotor = true;
    hip.enableLimit = true;
    hip.maxMotorTorque = static_cast<float>(kMotorsTorque);
    hip.motorSpeed = static_cast<float>(i);
    hip.lowerAngle = static_cast<float>(kHipLo);
    hip.upperAngle = static_cast<float>(kHipHi);
    box2d_->legs[static_cast<size_t>(2 * side)] = upper;
    box2d_->joints[static_cast<size_t>(2 * side)] = static_cast<b2RevoluteJoint*>(world.CreateJoint(&hip));

    b2BodyDef lower_def;
    lower_def.type = b2_dynamicBody;
    lower_def.position = vec(init_x, init_y - kLegH * 3 / 2 - kLegDown);
    lower_def.angle = static_cast<float>(i * 0.05);
    b2Body* lower = world.CreateBody(&lower_def);
    leg_fixture.shape = &lower_shape;
    lower->CreateFixture(&leg_fixture);

    b2RevoluteJointDef knee;
    knee.bodyA = upper;
    knee.bodyB = lower;
    knee.localAnchorA = vec(0.0, -kLegH / 2);
    knee.localAnchorB = vec(0.0, kLegH / 2);
    knee.enableMotor = true;
    knee.enableLimit = true;
    knee.maxMotorTorque = static_cast<float>(kMotorsTorque);
    knee.motorSpeed = 1.0f;
    knee.lowerAngle = static_cast<float>(kKneeLo);
    knee.upperAngle = static_cast<float>(kKneeHi);
    box2d_->legs[static_cast<size_t>(2 * side + 1)] = lower;
    box2d_->joints[static_cast<size_t>(2 * side + 1)] = static_cast<b2RevoluteJoint*>(world.CreateJoint(&knee));
  }
}

Box2dWalkerStepResult Box2dWalkerModel::step(const std::array<float, 4>& action) {
  return step(std::array<double, 4>{action[0], action[1], action[2], action[3]});
}

Box2dWalkerStepResult Box2dWalkerModel::step(const std::array<double, 4>& action) {
  require_reset("step");
  for (size_t j = 0; j < 4; ++j) {
    if (std::isnan(action[j])) {
      throw std::invalid_argument("Box2dWalkerModel::step: action[" + std::to_string(j) + "] is NaN");
    }
  }
  Box2d& box2d = *box2d_;
  for (size_t j = 0; j < 4; ++j) {
    b2RevoluteJoint* joint = box2d.joints[j];
    // Box2D 2.3's motor setters always woke both bodies; 2.4's wake them only on a change, so a
    // walker holding a constant action could fall asleep here and never in the reference.
    for (b2Body* body : {joint->GetBodyA(), joint->GetBodyB()}) {
      if (!body->IsAwake()) body->SetAwake(true);
    }
    const double speed = (j % 2 == 0) ? kSpeedHip : kSpeedKnee;
    joint->SetMotorSpeed(static_cast<float>(speed * numpy_sign(action[j])));
    joint->SetMaxMotorTorque(static_cast<float>(kMotorsTorque * clip_unit(std::abs(action[j]))));
  }

  // Box2D 2.3 decides each limit's state once, at the start of the step, from the angle alone:
  // a limit binds only once the joint is at or past its stop, so a joint may overshoot within a
  // step and the position pass pulls it back. 2.4's limits are speculative (they brake a joint
  // before it reaches the stop), which holds a loaded leg differently. Enabling 2.4's limit only
  // while 2.3's would be active gives 2.3's activation; once enabled, the 2.4 formulas match 2.3's
  // at-limit velocity and position constraints.
  for (b2RevoluteJoint* joint : box2d.joints) {
    const float angle = joint->GetJointAngle();
    joint->EnableLimit(angle <= joint->GetLowerLimit() || angle >= joint->GetUpperLimit());
  }
  box2d.world->Step(static_cast<float>(1.0 / kFps), kVelocityIterations, kPositionIterations);

  const b2Vec2 pos = box2d.hull->GetPosition();
  const b2Vec2 vel = box2d.hull->GetLinearVelocity();
  std::array<double, kObsDim> state{};
  for (int i = 0; i < kLidarRays; ++i) {
    LidarCallback lidar;
    const b2Vec2 p2 = vec(pos.x + std::sin(1.5 * i / 10.0) * kLidarRange, pos.y - std::cos(1.5 * i / 10.0) * kLidarRange);
    box2d.world->RayCast(&lidar, pos, p2);
    state[static_cast<size_t>(14 + i)] = lidar.fraction_;
  }
  const double angle = box2d.hull->GetAngle();
  state[0] = angle;
  state[1] = 2.0 * box2d.hull->GetAngularVelocity() / kFps;
  state[2] = 0.3 * vel.x * (kViewportW / kScale) / kFps;
  state[3] = 0.3 * vel.y * (kViewportH / kScale) / kFps;
  for (size_t side = 0; side < 2; ++side) {
    const b2RevoluteJoint* hip = box2d.joints[2 * side];
    const b2RevoluteJoint* knee = box2d.joints[2 * side + 1];
    const size_t base = 4 + 5 * side;
    state[base + 0] = hip->GetJointAngle();
    state[base + 1] = hip->GetJointSpeed() / kSpeedHip;
    state[base + 2] = knee->GetJointAngle() + 1.0;
    state[base + 3] = knee->GetJointSpeed() / kSpeedKnee;
    state[base + 4] = ground_contact_[side] ? 1.0 : 0.0;
  }

  Box2dWalkerStepResult result;
  for (size_t k = 0; k < state.size(); ++k) result.obs[k] = static_cast<float>(state[k]);

  double shaping = 130 * static_cast<double>(pos.x) / kScale;
  shaping -= 5.0 * std::abs(angle);
  double reward = has_prev_shaping_ ? shaping - prev_shaping_ : 0.0;
  prev_shaping_ = shaping;
  has_prev_shaping_ = true;
  for (double a : action) reward -= 0.00035 * kMotorsTorque * clip_unit(std::abs(a));

  if (game_over_ || pos.x < 0) {
    reward = -100;
    result.terminated = true;
  }
  if (pos.x > (kTerrainLength - kTerrainGrass) * kTerrainStep) result.terminated = true;
  result.reward = reward;
  result.hull_contact = game_over_;
  return result;
}

double Box2dWalkerModel::hull_x() const {
  require_reset("hull_x");
  return box2d_->hull->GetPosition().x;
}

double Box2dWalkerModel::hull_y() const {
  require_reset("hull_y");
  return box2d_->hull->GetPosition().y;
}

double Box2dWalkerModel::hull_angle() const {
  require_reset("hull_angle");
  return box2d_->hull->GetAngle();
}

double Box2dWalkerModel::joint_angle(int joint) const {
  require_reset("joint_angle");
  if (joint < 0 || joint >= kActionDim) {
    throw std::out_of_range("Box2dWalkerModel::joint_angle: joint " + std::to_string(joint) + " is not in 0..3");
  }
  return box2d_->joints[static_cast<size_t>(joint)]->GetJointAngle();
}

}  // namespace gaitlab::sim
