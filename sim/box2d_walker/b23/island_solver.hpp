#pragma once
// One island's constraint solve, as b2Island::Solve / SolveTOI with b2ContactSolver and 2.3's
// b2RevoluteJoint: velocities and positions live in arrays indexed by the island's body order,
// contacts are body-versus-ground (the ground is static, so only side B moves).
#include <vector>

#include "sim/box2d_walker/b23/world.hpp"

namespace gaitlab::sim::b23 {

struct SolverPosition {
  Vec2 c;
  float a = 0.0f;
};
struct SolverVelocity {
  Vec2 v;
  float w = 0.0f;
};

class IslandSolver {
 public:
  // b2Island::Solve: integrate velocities, solve, integrate positions, position passes, sleep.
  // Returns nothing; bodies' sweeps, velocities and transforms are written back.
  void solve(std::vector<Body>& bodies, const std::vector<int>& island_bodies, std::vector<RevoluteJoint>& joints,
             const std::vector<int>& island_joints, const std::vector<IslandContact>& contacts, Vec2 gravity, float dt,
             float dt_ratio, int velocity_iterations, int position_iterations);
  // b2Island::SolveTOI for one dynamic body (island index 0) and its ground contacts.
  void solve_toi(Body& body, const std::vector<IslandContact>& contacts, float dt, int velocity_iterations);

 private:
  struct Point {
    Vec2 r_b;  // from the body's centre; the ground's arm is the point itself
    float normal_impulse = 0.0f, tangent_impulse = 0.0f;
    float normal_mass = 0.0f, tangent_mass = 0.0f, velocity_bias = 0.0f;
    float rn = 0.0f, rt = 0.0f;  // cross(r_b, normal), cross(r_b, tangent)
  };
  struct Constraint {
    Point points[2];
    Vec2 normal;
    Mat22 normal_mass, k;
    int body = 0;
    float inv_mass = 0.0f, inv_i = 0.0f;
    float friction = 0.0f;
    int point_count = 0;
    // position data
    Vec2 local_points[2];
    Vec2 local_normal, local_point, local_center;
    Manifold::Type type = Manifold::Type::kFaceA;
    int manifold_point_count = 0;
    Manifold* manifold = nullptr;
  };
  struct JointData {
    RevoluteJoint* joint = nullptr;
    int a = 0, b = 0;
    float inv_mass_a = 0.0f, inv_mass_b = 0.0f, inv_i_a = 0.0f, inv_i_b = 0.0f;
    Vec2 local_center_a, local_center_b;
    // The velocity pass's constraint in fused form (prepare_joint_velocity, island_velocity.cpp).
    bool motor = false, limit = false;
    float motor_mass = 0.0f, max_motor_impulse = 0.0f, motor_speed = 0.0f;
    Vec2 g_x, g_y, g_a, g_b, g_motor;  // point impulse = g_x dv.x + g_y dv.y + g_a wa + g_b wb + g_motor motor
    Vec3 h_x, h_y, h_a, h_b, h_motor;  // the same for point + limit (3x3 block)
    Vec2 reduced_z;                    // the point impulse's shift per unit of accumulated limit impulse
    Vec2 ia_ra, ib_rb;
  };

  void setup_contacts(const std::vector<IslandContact>& contacts, float dt_ratio, bool warm_starting);
  void initialize_velocity_constraints();
  void warm_start();
  void solve_velocity_constraints();
  void velocity_sweeps(int iterations);  // joints, then contacts, `iterations` times
  void store_impulses();
  bool solve_position_constraints(float baumgarte, float min_separation_ok);

  void init_joint(JointData& j, float dt_ratio);
  void prepare_joint_velocity(JointData& j, float dt);
  void solve_joint_velocity(JointData& j);
  bool solve_joint_position(JointData& j);

  std::vector<SolverPosition> positions_;
  std::vector<SolverVelocity> velocities_;
  std::vector<Constraint> constraints_;
  std::vector<JointData> joints_;
  std::vector<int> island_index_;
};

}  // namespace gaitlab::sim::b23
