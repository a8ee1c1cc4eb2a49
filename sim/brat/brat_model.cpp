#include "sim/brat/brat_model.hpp"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <random>

#include "sim/ode_thread.hpp"

namespace gaitlab::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity = 9.81;
constexpr double kJointLimitRad = kPi / 2;  // HS-645: 180 degrees of mechanical span (SPEC §2)

// Dimensions and masses of the Lynxmotion BRAT kit. "estimate" = judged from the kit's parts and
// photos, not measured on a robot.
constexpr double kTorsoSize[3] = {0.05, 0.10, 0.06};  // x deep, y wide, z tall, m: estimate (brackets + SSC-32 + battery)
constexpr double kTorsoMassKg = 0.35;                  // estimate, battery and both hip servos included
constexpr double kThighM = 0.055;                      // hip axis to knee axis: estimate from the kit's brackets
constexpr double kShankM = 0.055;                      // knee axis to ankle axis: estimate
// Each leg segment carries one HS-645 (0.055 kg, Hitec datasheet) and aluminium brackets.
constexpr double kSegmentMassKg = 0.07;                // estimate
// Leg segment cross-section for the inertia only (the HS-645 is 40.6 x 19.8 mm, Hitec datasheet).
constexpr double kSegmentDepthM = 0.02, kSegmentWidthM = 0.04;
constexpr double kFootSize[3] = {0.09, 0.05, 0.005};   // plate, m: estimate
constexpr double kFootMassKg = 0.03;                   // estimate
constexpr double kHipSpacingM = 0.06;                  // between the hip centres: estimate
constexpr double kAnkleAboveGroundM = 0.02;            // ankle axis over the sole (the ankle bracket): estimate
constexpr double kHipBelowTorsoCentreM = 0.5 * kTorsoSize[2];  // hip axes at the torso's bottom face: estimate
// Total: 0.35 + 4 * 0.07 + 2 * 0.03 = 0.69 kg.

// A velocity-commanding position servo: rad/s per rad of error. 30 /s leaves the last 0.15 rad of
// a move to a 33 ms exponential approach, so a 0.5 rad step settles within 10 % in about 0.12 s,
// close to the HS-645's 0.115 s at 4.36 rad/s, and gain * dt = 0.06 is far from the step's
// stability limit: no overshoot.
constexpr double kServoGainPerS = 30.0;

// Ground contact as a spring-damper per contact point (ODE's manual, "Soft constraint and constraint
// force mixing"): erp = h kp / (h kp + kd), cfm = 1 / (h kp + kd). 2e4 N/m and 40 N*s/m per point keep
// the robot's 6.8 N within a millimetre of sinking on eight points and damp the bounce in a few steps.
constexpr double kContactKp = 2e4;
constexpr double kContactKd = 40.0;
constexpr int kMaxContacts = 4;  // a box on a plane touches at most at its four corners

constexpr int kJoints = 6;
constexpr double kFallTiltRad = 60.0 * kPi / 180.0;
constexpr double kFallHeightFraction = 0.4;


double standing_torso_z() {
  return kAnkleAboveGroundM + kShankM + kThighM + kHipBelowTorsoCentreM;
}

// R^T v: a world vector in a body's axes (ODE's rotation is 3x4 row-major).
void world_to_body(const dReal* r, const double v[3], double out[3]) {
  for (int j = 0; j < 3; ++j) out[j] = r[0 * 4 + j] * v[0] + r[1 * 4 + j] * v[1] + r[2 * 4 + j] * v[2];
}

}  // namespace

struct BratModel::Ode {
  dWorldID world = nullptr;
  dJointGroupID contacts = nullptr;
  dThreadingImplementationID threading = nullptr;
  dGeomID ground = nullptr;
  dGeomID torso_geom = nullptr;
  dGeomID foot_geoms[2] = {};
  dBodyID torso = nullptr;
  dBodyID bodies[kJoints] = {};  // child of each joint: thigh, shank, foot per side
  dJointID hinges[kJoints] = {};

  std::array<double, 6> targets{};
  double prev_vel[3] = {0, 0, 0};
  double accel_mps2[3] = {0, 0, 0};  // torso acceleration over the last step, world axes
  double start_x = 0.0;
  long steps = 0;
  std::mt19937_64 rng;
  bool has_spare = false;
  double spare = 0.0;

  ~Ode() { clear(); }
  void clear() {
    for (dGeomID* g : {&ground, &torso_geom, &foot_geoms[0], &foot_geoms[1]}) {
      if (*g) dGeomDestroy(*g);
      *g = nullptr;
    }
    if (contacts) dJointGroupDestroy(contacts);
    contacts = nullptr;
    if (world) dWorldDestroy(world);  // also destroys bodies and joints
    world = nullptr;
    if (threading) dThreadingFreeImplementation(threading);
    threading = nullptr;
  }

  // Box-Muller on the engine's raw output: std::normal_distribution's algorithm is up to the
  // standard library, and a recorded run should replay bit for bit everywhere.
  double gaussian() {
    if (has_spare) {
      has_spare = false;
      return spare;
    }
    const double u1 = (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]: log is finite
    const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    const double radius = std::sqrt(-2.0 * std::log(u1));
    spare = radius * std::sin(2.0 * kPi * u2);
    has_spare = true;
    return radius * std::cos(2.0 * kPi * u2);
  }

  void collide_with_ground(dGeomID g, double mu, double dt_s) {
    dContact contact[kMaxContacts];
    const int n = dCollide(g, ground, kMaxContacts, &contact[0].geom, sizeof(dContact));
    const double soft_erp = dt_s * kContactKp / (dt_s * kContactKp + kContactKd);
    const double soft_cfm = 1.0 / (dt_s * kContactKp + kContactKd);
    for (int i = 0; i < n; ++i) {
      contact[i].surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
      contact[i].surface.mu = mu;
      contact[i].surface.soft_erp = soft_erp;
      contact[i].surface.soft_cfm = soft_cfm;
      dJointID c = dJointCreateContact(world, contacts, &contact[i]);
      dJointAttach(c, dGeomGetBody(g), nullptr);
    }
  }
};

BratModel::BratModel(const BratConfig& config, uint64_t seed) : config_(config), ode_(std::make_unique<Ode>()) {
  reset(seed);
}

BratModel::~BratModel() = default;

void BratModel::reset(uint64_t seed) {
  ensure_ode_for_this_thread();
  Ode& o = *ode_;
  o.clear();

  o.world = dWorldCreate();
  // Without its own threading implementation a world steps through one process-wide default whose
  // fake synchronisation asserts when two threads step worlds at once.
  o.threading = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(o.world, dThreadingImplementationGetFunctions(o.threading), o.threading);
  dWorldSetGravity(o.world, 0, 0, -kGravity);
  dWorldSetERP(o.world, 0.2);
  dWorldSetCFM(o.world, 1e-5);
  dWorldSetContactSurfaceLayer(o.world, 0.0005);
  dWorldSetAutoDisableFlag(o.world, 0);
  o.contacts = dJointGroupCreate(0);
  // No space: four geoms, each tested against the plane directly, in a fixed order.
  o.ground = dCreatePlane(nullptr, 0, 0, 1, 0);

  const double ankle_z = kAnkleAboveGroundM;
  const double knee_z = ankle_z + kShankM;
  const double hip_z = knee_z + kThighM;
  const double torso_z = hip_z + kHipBelowTorsoCentreM;

  dMass m;
  o.torso = dBodyCreate(o.world);
  dBodySetPosition(o.torso, 0, 0, torso_z);
  dMassSetBoxTotal(&m, kTorsoMassKg, kTorsoSize[0], kTorsoSize[1], kTorsoSize[2]);
  dBodySetMass(o.torso, &m);
  o.torso_geom = dCreateBox(nullptr, kTorsoSize[0], kTorsoSize[1], kTorsoSize[2]);
  dGeomSetBody(o.torso_geom, o.torso);

  for (int side = 0; side < 2; ++side) {
    const double y = (side == 0 ? 0.5 : -0.5) * kHipSpacingM;  // left leg on +y (+x forward, +z up)
    const int j0 = 3 * side;

    dBodyID thigh = dBodyCreate(o.world);
    dBodySetPosition(thigh, 0, y, hip_z - 0.5 * kThighM);
    dMassSetBoxTotal(&m, kSegmentMassKg, kSegmentDepthM, kSegmentWidthM, kThighM);
    dBodySetMass(thigh, &m);

    dBodyID shank = dBodyCreate(o.world);
    dBodySetPosition(shank, 0, y, knee_z - 0.5 * kShankM);
    dMassSetBoxTotal(&m, kSegmentMassKg, kSegmentDepthM, kSegmentWidthM, kShankM);
    dBodySetMass(shank, &m);

    // Sole exactly at z = 0: the robot starts touching the ground, neither above nor in it.
    dBodyID foot = dBodyCreate(o.world);
    dBodySetPosition(foot, 0, y, 0.5 * kFootSize[2]);
    dMassSetBoxTotal(&m, kFootMassKg, kFootSize[0], kFootSize[1], kFootSize[2]);
    dBodySetMass(foot, &m);
    o.foot_geoms[side] = dCreateBox(nullptr, kFootSize[0], kFootSize[1], kFootSize[2]);
    dGeomSetBody(o.foot_geoms[side], foot);

    const dBodyID parents[3] = {o.torso, thigh, shank};
    const dBodyID children[3] = {thigh, shank, foot};
    const double anchor_z[3] = {hip_z, knee_z, ankle_z};
    // ODE's hinge angle grows as the parent turns about the axis relative to the child. Axis +y
    // makes a positive angle swing the child about -y: the foot forward for the hip, the toe up for
    // the ankle. Axis -y for the knee makes a positive angle swing the shank back: a bend.
    const double axis_y[3] = {1.0, -1.0, 1.0};
    for (int k = 0; k < 3; ++k) {
      dJointID h = dJointCreateHinge(o.world, nullptr);
      dJointAttach(h, parents[k], children[k]);
      dJointSetHingeAnchor(h, 0, y, anchor_z[k]);
      dJointSetHingeAxis(h, 0, axis_y[k], 0);  // zero angle = this pose: standing straight
      dJointSetHingeParam(h, dParamLoStop, -kJointLimitRad);
      dJointSetHingeParam(h, dParamHiStop, kJointLimitRad);
      // The HS-645's end stops are metal gears: near rigid, unlike ODE's default soft stops.
      dJointSetHingeParam(h, dParamStopERP, 0.8);
      dJointSetHingeParam(h, dParamStopCFM, 0.0);
      dJointSetHingeParam(h, dParamFMax, config_.servo_torque_nm);
      dJointSetHingeParam(h, dParamVel, 0.0);
      o.hinges[j0 + k] = h;
      o.bodies[j0 + k] = children[k];
    }
  }

  o.targets.fill(0.0);
  for (double& v : o.prev_vel) v = 0.0;
  for (double& a : o.accel_mps2) a = 0.0;
  o.start_x = 0.0;
  o.steps = 0;
  o.rng.seed(seed);
  o.has_spare = false;
  o.spare = 0.0;
}

void BratModel::set_targets(const std::array<double, 6>& target_rad) {
  for (size_t i = 0; i < target_rad.size(); ++i)
    ode_->targets[i] = std::clamp(target_rad[i], -kJointLimitRad, kJointLimitRad);
}

void BratModel::step() {
  ensure_ode_for_this_thread();  // the thread that steps may not be the one that reset
  Ode& o = *ode_;
  const double dt = config_.dt_s;
  for (int i = 0; i < kJoints; ++i) {
    dJointID h = o.hinges[i];
    const double error = o.targets[static_cast<size_t>(i)] - dJointGetHingeAngle(h);
    const double vel = std::clamp(kServoGainPerS * error, -config_.servo_speed_rad_s, config_.servo_speed_rad_s);
    dJointSetHingeParam(h, dParamVel, vel);
    dJointSetHingeParam(h, dParamFMax, config_.servo_torque_nm);
  }
  o.collide_with_ground(o.foot_geoms[0], config_.friction, dt);
  o.collide_with_ground(o.foot_geoms[1], config_.friction, dt);
  o.collide_with_ground(o.torso_geom, config_.friction, dt);
  // dWorldStep, not dWorldQuickStep: QuickStep reorders constraints with ODE's process-wide random
  // generator, which would make a run depend on what other models did before.
  dWorldStep(o.world, dt);
  dJointGroupEmpty(o.contacts);
  ++o.steps;

  const dReal* v = dBodyGetLinearVel(o.torso);
  for (int i = 0; i < 3; ++i) {
    o.accel_mps2[i] = (v[i] - o.prev_vel[i]) / dt;
    o.prev_vel[i] = v[i];
  }
}

double BratModel::dt_s() const { return config_.dt_s; }

double BratModel::time_s() const { return static_cast<double>(ode_->steps) * config_.dt_s; }

std::array<double, 6> BratModel::joint_angles() const {
  std::array<double, 6> out{};
  for (int i = 0; i < kJoints; ++i) out[static_cast<size_t>(i)] = dJointGetHingeAngle(ode_->hinges[i]);
  return out;
}

std::array<double, 6> BratModel::targets() const { return ode_->targets; }

std::array<double, 3> BratModel::accel_g() {
  Ode& o = *ode_;
  // Specific force: what an accelerometer feels is acceleration minus gravity (0, 0, -g).
  const double f_world[3] = {o.accel_mps2[0], o.accel_mps2[1], o.accel_mps2[2] + kGravity};
  double f_body[3];
  world_to_body(dBodyGetRotation(o.torso), f_world, f_body);
  std::array<double, 3> out{};
  for (size_t i = 0; i < 3; ++i) out[i] = f_body[i] / kGravity + config_.accel_noise_g * o.gaussian();
  return out;
}

std::array<double, 3> BratModel::gyro_dps() const {
  const dReal* w = dBodyGetAngularVel(ode_->torso);
  const double w_world[3] = {w[0], w[1], w[2]};
  double w_body[3];
  world_to_body(dBodyGetRotation(ode_->torso), w_world, w_body);
  return {w_body[0] * 180.0 / kPi, w_body[1] * 180.0 / kPi, w_body[2] * 180.0 / kPi};
}

BratTruth BratModel::truth() const {
  const dReal* p = dBodyGetPosition(ode_->torso);
  const dReal* r = dBodyGetRotation(ode_->torso);
  BratTruth t;
  t.sim_time_s = time_s();
  t.x = p[0];
  t.y = p[1];
  t.z = p[2];
  // ZYX: R = Rz(yaw) Ry(pitch) Rx(roll).
  t.roll = std::atan2(r[9], r[10]);
  t.pitch = std::asin(std::clamp(static_cast<double>(-r[8]), -1.0, 1.0));
  t.yaw = std::atan2(r[4], r[0]);
  t.distance = t.x - ode_->start_x;
  // R_zz is the world z component of the torso's up axis.
  const double tilt = std::acos(std::clamp(static_cast<double>(r[10]), -1.0, 1.0));
  t.fallen = tilt > kFallTiltRad || t.z < kFallHeightFraction * standing_torso_z();
  return t;
}

double BratModel::pulse_to_rad(double pulse_us) { return (pulse_us - 1500.0) * (kPi / 2) / 1000.0; }

double BratModel::rad_to_pulse(double rad) { return 1500.0 + rad * 1000.0 / (kPi / 2); }

double BratModel::standing_height_m() { return standing_torso_z(); }

}  // namespace gaitlab::sim
