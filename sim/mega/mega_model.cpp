#include "sim/mega/mega_model.hpp"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "sim/ode_thread.hpp"

namespace gaitlab::sim {
namespace {

constexpr int kMaxContacts = 8;
constexpr double kMaxServoSpeedRadS = 20.0;
// Fraction of velocity removed per step: stands in for the bearings' and the support's friction.
constexpr double kLinearDamping = 0.001;
constexpr double kAngularDamping = 0.05;


enum class GeomKind : intptr_t { Ground = 1, Disc = 2, Foot = 3 };

GeomKind kind_of(dGeomID g) { return static_cast<GeomKind>(reinterpret_cast<intptr_t>(dGeomGetData(g))); }

}  // namespace

struct MegaModel::Ode {
  dWorldID world = nullptr;
  dSpaceID space = nullptr;
  dJointGroupID contacts = nullptr;
  dBodyID body = nullptr;
  dBodyID links[kJoints] = {};  // child of each joint: upper leg, lower leg, foot per side
  dBodyID discs[2] = {};
  dJointID hinges[kJoints] = {};
  dJointID support = nullptr;

  Ode() {
    world = dWorldCreate();
    space = dSimpleSpaceCreate(nullptr);  // a handful of geoms; the simple space is deterministic
    contacts = dJointGroupCreate(0);
  }
  ~Ode() {
    dJointGroupDestroy(contacts);
    dSpaceDestroy(space);  // destroys its geoms (cleanup mode is on by default)
    dWorldDestroy(world);  // destroys bodies and joints
  }
  // A nested type may call the model's private collide().
  static void near_callback(void* data, dGeomID o1, dGeomID o2) {
    static_cast<MegaModel*>(data)->collide(o1, o2);
  }
  Ode(const Ode&) = delete;
  Ode& operator=(const Ode&) = delete;
};

const char* MegaModel::joint_name(int i) {
  static constexpr const char* kNames[kJoints] = {"l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle"};
  return (i >= 0 && i < kJoints) ? kNames[i] : "?";
}

MegaModel::MegaModel(const MegaParams& params, uint64_t seed)
    : params_(params), accel_(params.accel, seed), pushes_(params.pushes, seed) {
  ensure_ode_for_this_thread();
  ode_ = std::make_unique<Ode>();
  const MegaParams& p = params_;
  dWorldSetGravity(ode_->world, 0, 0, -p.gravity_mps2);
  dWorldSetERP(ode_->world, p.erp);
  dWorldSetCFM(ode_->world, p.cfm);
  dWorldSetQuickStepNumIterations(ode_->world, p.quickstep_iterations);
  dWorldSetContactSurfaceLayer(ode_->world, p.surface_layer_m);
  dWorldSetLinearDamping(ode_->world, kLinearDamping);
  dWorldSetAngularDamping(ode_->world, kAngularDamping);
  dWorldSetAutoDisableFlag(ode_->world, 0);

  dGeomID ground = dCreatePlane(ode_->space, 0, 0, 1, 0);
  dGeomSetData(ground, reinterpret_cast<void*>(GeomKind::Ground));

  const double disc_top = p.disc_height_m;
  const double sole_z = disc_top + p.foot_clearance_m;
  const double ankle_z = sole_z + p.foot_size_m[2] + p.ankle_above_foot_m;
  const double knee_z = ankle_z + p.lower_leg_m;
  const double hip_z = knee_z + p.upper_leg_m;
  const double body_z = hip_z + p.hip_below_body_m + 0.5 * p.body_size_m[2];
  const double top_z = body_z + 0.5 * p.body_size_m[2];

  dMass m;
  ode_->body = dBodyCreate(ode_->world);
  dBodySetPosition(ode_->body, 0, 0, body_z);
  dMassSetBoxTotal(&m, p.body_mass_kg, p.body_size_m[0], p.body_size_m[1], p.body_size_m[2]);
  dBodySetMass(ode_->body, &m);

  // The top support: a ball joint at the middle of the body's top face, fixed to the world.
  ode_->support = dJointCreateBall(ode_->world, nullptr);
  dJointAttach(ode_->support, ode_->body, nullptr);
  dJointSetBallAnchor(ode_->support, 0, 0, top_z);

  for (int side = 0; side < 2; ++side) {
    const double y = side == 0 ? p.hip_offset_y_m : -p.hip_offset_y_m;
    const int j0 = side * 3;
    // Legs are 20 x 25 mm bars; the motor mass dominates, so a box inertia is close enough.
    dBodyID upper = dBodyCreate(ode_->world);
    dBodySetPosition(upper, 0, y, hip_z - 0.5 * p.upper_leg_m);
    dMassSetBoxTotal(&m, p.upper_leg_mass_kg, 0.020, 0.025, p.upper_leg_m);
    dBodySetMass(upper, &m);

    dBodyID lower = dBodyCreate(ode_->world);
    dBodySetPosition(lower, 0, y, knee_z - 0.5 * p.lower_leg_m);
    dMassSetBoxTotal(&m, p.lower_leg_mass_kg, 0.020, 0.025, p.lower_leg_m);
    dBodySetMass(lower, &m);

    dBodyID foot = dBodyCreate(ode_->world);
    dBodySetPosition(foot, p.foot_forward_m, y, sole_z + 0.5 * p.foot_size_m[2]);
    dMassSetBoxTotal(&m, p.foot_mass_kg, p.foot_size_m[0], p.foot_size_m[1], p.foot_size_m[2]);
    dBodySetMass(foot, &m);
    dGeomID foot_geom = dCreateBox(ode_->space, p.foot_size_m[0], p.foot_size_m[1], p.foot_size_m[2]);
    dGeomSetBody(foot_geom, foot);
    dGeomSetData(foot_geom, reinterpret_cast<void*>(GeomKind::Foot));

    dBodyID disc = dBodyCreate(ode_->world);
    dBodySetPosition(disc, 0, side == 0 ? p.disc_offset_y_m : -p.disc_offset_y_m, 0.5 * p.disc_height_m);
    dMassSetCylinderTotal(&m, p.disc_mass_kg, 3, p.disc_radius_m, p.disc_height_m);
    dBodySetMass(disc, &m);
    dGeomID disc_geom = dCreateCylinder(ode_->space, p.disc_radius_m, p.disc_height_m);  // axis = z
    dGeomSetBody(disc_geom, disc);
    dGeomSetData(disc_geom, reinterpret_cast<void*>(GeomKind::Disc));
    ode_->discs[side] = disc;

    const dBodyID parents[3] = {ode_->body, upper, lower};
    const dBodyID children[3] = {upper, lower, foot};
    const double anchors_z[3] = {hip_z, knee_z, ankle_z};
    for (int k = 0; k < 3; ++k) {
      dJointID h = dJointCreateHinge(ode_->world, nullptr);
      dJointAttach(h, parents[k], children[k]);
      dJointSetHingeAnchor(h, 0, y, anchors_z[k]);
      dJointSetHingeAxis(h, 0, 1, 0);
      ode_->hinges[j0 + k] = h;
      ode_->links[j0 + k] = children[k];
    }
  }

  const double at_rest[3] = {0.0, 0.0, p.gravity_mps2};  // body frame, before the sensor mapping
  const double sensor[3] = {at_rest[2], -at_rest[1], at_rest[0]};
  accel_.reset(sensor);
  settle();
}

void MegaModel::settle() {
  // The assembled model starts with every contact at zero depth; the first steps load the contacts
  // and kick the hanging body into a slow swing. Settle it with the coils holding and heavy damping,
  // then start the clock at zero with the coils off, as a freshly powered board has them.
  for (auto& s : steppers_) s.force_coil_state(0, true, false);
  dWorldSetAngularDamping(ode_->world, 0.2);
  dWorldSetLinearDamping(ode_->world, 0.2);
  const int settle_steps = static_cast<int>(std::lround(params_.settle_s / params_.dt_s));
  for (int i = 0; i < settle_steps; ++i) step();
  dWorldSetLinearDamping(ode_->world, kLinearDamping);
  dWorldSetAngularDamping(ode_->world, kAngularDamping);
  for (int i = 0; i < settle_steps; ++i) step();
  release();
  steps_ = 0;
  settled_ = true;
}

MegaModel::~MegaModel() = default;

bool MegaModel::drive_coils(int i, uint8_t pattern) {
  if (i < 0 || i >= kJoints) return false;
  return steppers_[i].drive(pattern, steps_);
}

bool MegaModel::energised() const {
  return std::any_of(std::begin(steppers_), std::end(steppers_), [](const auto& s) { return s.energised(); });
}

int32_t MegaModel::rotor_half_steps(int i) const {
  return (i >= 0 && i < kJoints) ? steppers_[i].half_steps() : 0;
}

void MegaModel::release() {
  for (auto& s : steppers_) (void)s.drive(0, steps_);
  drive_joints();
}

void MegaModel::set_coil_state(int i, int32_t half_steps, bool energised, bool moving) {
  if (i < 0 || i >= kJoints) return;
  steppers_[i].force_coil_state(half_steps, energised, moving);
}

void MegaModel::drive_joints() {
  for (int i = 0; i < kJoints; ++i) {
    const Stepper28byj48& s = steppers_[i];
    dJointID h = ode_->hinges[i];
    // The hinge follows the rotor's half-step angle through a stiff servo. No feed-forward: the
    // coils say where the rotor is, not how fast the firmware means it to go (at 1000 half-steps/s
    // the hinge trails by about three half-steps and catches up within a few ms of the last step).
    const double error = s.angle_rad() - dJointGetHingeAngle(h);
    const double vel = std::clamp(params_.servo_gain_per_s * error, -kMaxServoSpeedRadS, kMaxServoSpeedRadS);
    dJointSetHingeParam(h, dParamVel, vel);
    double torque_nm = params_.torque_holding_nm;
    if (!s.energised()) {
      // Coils off: the self-locking gearbox holds the joint against the legs' few mN*m. It holds it
      // on the rotor: the firmware releases the coils one tick (0.25 ms) after a move's last step,
      // and the half-step in progress is finished by the rotor's momentum and detent, not dropped.
      torque_nm = params_.torque_detent_nm;
    } else if (s.moving(steps_)) {
      torque_nm = params_.torque_moving_nm;
    }
    dJointSetHingeParam(h, dParamFMax, torque_nm);
  }
}

void MegaModel::collide(void* v1, void* v2) {
  dGeomID g1 = static_cast<dGeomID>(v1);
  dGeomID g2 = static_cast<dGeomID>(v2);
  GeomKind k1 = kind_of(g1);
  GeomKind k2 = kind_of(g2);
  if (k1 == GeomKind::Foot && k2 == GeomKind::Foot) return;
  double mu = params_.mu_foot_ground;
  const bool has_disc = k1 == GeomKind::Disc || k2 == GeomKind::Disc;
  const bool has_ground = k1 == GeomKind::Ground || k2 == GeomKind::Ground;
  const bool has_foot = k1 == GeomKind::Foot || k2 == GeomKind::Foot;
  if (has_disc && has_ground) mu = params_.mu_disc_ground;
  else if (has_disc && has_foot) mu = params_.mu_foot_disc;
  else if (has_disc) mu = params_.mu_disc_ground;  // disc against disc

  dContact contact[kMaxContacts];
  const int n = dCollide(g1, g2, kMaxContacts, &contact[0].geom, sizeof(dContact));
  for (int i = 0; i < n; ++i) {
    contact[i].surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
    contact[i].surface.mu = mu;
    contact[i].surface.soft_erp = params_.contact_soft_erp;
    contact[i].surface.soft_cfm = params_.contact_soft_cfm;
    dJointID c = dJointCreateContact(ode_->world, ode_->contacts, &contact[i]);
    dJointAttach(c, dGeomGetBody(g1), dGeomGetBody(g2));
  }
}

void MegaModel::update_accel() {
  // Specific force at the sensor (the body's centre of mass): the finite difference of its velocity
  // minus gravity, rotated into body axes and then into the sensor's axes.
  const dReal* v = dBodyGetLinearVel(ode_->body);
  const dReal* r = dBodyGetRotation(ode_->body);  // 3x4 row-major
  double f_world[3];
  for (int i = 0; i < 3; ++i) {
    f_world[i] = (v[i] - prev_point_vel_[i]) / params_.dt_s;
    prev_point_vel_[i] = v[i];
  }
  f_world[2] += params_.gravity_mps2;
  double f_body[3];
  for (int j = 0; j < 3; ++j) f_body[j] = r[0 * 4 + j] * f_world[0] + r[1 * 4 + j] * f_world[1] + r[2 * 4 + j] * f_world[2];
  const double f_sensor[3] = {f_body[2], -f_body[1], f_body[0]};
  accel_.update(f_sensor, params_.dt_s);
}

void MegaModel::step() {
  ensure_ode_for_this_thread();  // the thread that steps may not be the one that constructed
  drive_joints();
  push_n_ = settled_ ? pushes_.force_n(time_s()) : 0.0;  // the settling clock restarts at zero
  if (push_n_ != 0.0) {
    // Along the heading, not world x: the ball joint lets the body turn, and a push along a fixed
    // axis then rolls it, which no pitch joint can answer.
    const double yaw = yaw_rad();
    dBodyAddForce(ode_->body, push_n_ * std::cos(yaw), push_n_ * std::sin(yaw), 0);
  }
  dSpaceCollide(ode_->space, this, &Ode::near_callback);
  // QuickStep shuffles its constraint order with ODE's global RNG; reseeding makes each step a pure
  // function of the model's state, so equal seeds give equal runs even with other models alive.
  dRandSetSeed(0);
  if (params_.exact_solver) {
    dWorldStep(ode_->world, params_.dt_s);
  } else {
    dWorldQuickStep(ode_->world, params_.dt_s);
  }
  dJointGroupEmpty(ode_->contacts);
  ++steps_;
  update_accel();
}

void MegaModel::accel_raw(int16_t out[3]) { accel_.read_raw(out, steps_); }

void MegaModel::accel_g(double out[3]) const { accel_.read_g(out); }

double MegaModel::joint_angle_rad(int i) const {
  if (i < 0 || i >= kJoints) return 0.0;
  return dJointGetHingeAngle(ode_->hinges[i]);
}

double MegaModel::tilt_rad() const {
  const dReal* r = dBodyGetRotation(ode_->body);
  return std::acos(std::clamp(static_cast<double>(r[10]), -1.0, 1.0));
}

double MegaModel::roll_rad() const {
  const dReal* r = dBodyGetRotation(ode_->body);
  return std::asin(std::clamp(static_cast<double>(r[9]), -1.0, 1.0));
}

void MegaModel::disc_centre_m(int side, double out[3]) const {
  const dReal* p = dBodyGetPosition(ode_->discs[side == 0 ? 0 : 1]);
  for (int k = 0; k < 3; ++k) out[k] = p[k];
}

double MegaModel::yaw_rad() const {
  const dReal* r = dBodyGetRotation(ode_->body);
  return std::atan2(static_cast<double>(r[4]), static_cast<double>(r[0]));  // the body x axis, seen from above
}

double MegaModel::pitch_rad() const {
  const dReal* r = dBodyGetRotation(ode_->body);
  return std::asin(std::clamp(static_cast<double>(-r[8]), -1.0, 1.0));
}

}  // namespace gaitlab::sim
