#pragma once
// Gymnasium's BipedalWalker-v3 constants (gymnasium/envs/box2d/bipedal_walker.py; SPEC.md §6), in
// its world units (metres = pixels / kScale). One place for both walker models: the Box2D port
// (sim/box2d_walker) and the ODE model (sim/walker), which derive from it.

namespace gaitlab::sim {

struct BipedalWalkerConstants {
  static constexpr int kObsDim = 24;
  static constexpr int kActionDim = 4;  // hip0 knee0 hip1 knee1
  static constexpr int kFps = 50;
  static constexpr double kScale = 30.0;
  static constexpr double kMotorsTorque = 80.0;
  static constexpr double kSpeedHip = 4.0;
  static constexpr double kSpeedKnee = 6.0;
  static constexpr double kLidarRange = 160.0 / kScale;
  static constexpr double kInitialRandom = 5.0;
  static constexpr double kLegDown = -8.0 / kScale;
  static constexpr double kLegW = 8.0 / kScale;
  static constexpr double kLegH = 34.0 / kScale;
  static constexpr double kViewportW = 600.0;
  static constexpr double kViewportH = 400.0;
  static constexpr double kTerrainStep = 14.0 / kScale;
  static constexpr int kTerrainLength = 200;  // in steps
  static constexpr double kTerrainHeight = kViewportH / kScale / 4.0;
  static constexpr int kTerrainGrass = 10;
  static constexpr int kTerrainStartpad = 20;
  static constexpr double kFriction = 2.5;  // the ground's
  static constexpr double kHipLo = -0.8, kHipHi = 1.1, kKneeLo = -1.6, kKneeHi = -0.1;
  static constexpr double kHullPoly[5][2] = {{-30, +9}, {+6, +9}, {+34, +1}, {+34, -8}, {-30, -8}};  // pixels
};

}  // namespace gaitlab::sim
