// b2World::SolveTOI for body-versus-ground contacts: find the earliest time of impact among the
// contacts, move that body back to it, solve it alone against the ground for the rest of the step,
// and repeat until no contact reports an impact before the end of the step.
#include <algorithm>

#include "sim/box2d_walker/b23/island_solver.hpp"
#include "sim/box2d_walker/b23/toi.hpp"
#include "sim/box2d_walker/b23/world.hpp"

namespace gaitlab::sim::b23 {
namespace {

constexpr int kMaxSubSteps = 8;  // b2_maxSubSteps

Sweep ground_sweep() { return Sweep{}; }  // a static body at the origin

}  // namespace

bool World::find_min_toi(Contact*& min_contact, int& min_body, float& min_alpha) {
  // The world's contact list order (newest first) breaks ties, as in Box2D.
  order_contacts_newest_first();
  min_contact = nullptr;
  min_alpha = 1.0f;
  const Sweep ground = ground_sweep();
  for (const ContactOrder& r : order_) {
    Contact& c = contact(r.body, r.seq);
    if (!c.enabled || c.toi_count > kMaxSubSteps) continue;
    float alpha = 1.0f;
    if (c.toi_valid) {
      alpha = c.toi;
    } else {
      const Body& b = bodies_[static_cast<size_t>(r.body)];
      if (!b.awake) continue;
      const float alpha0 = b.sweep.alpha0;
      const Edge& edge = edges_[static_cast<size_t>(c.edge)];
      const DistanceProxy proxy_a{&edge.v1, 2, kPolygonRadius};
      const DistanceProxy proxy_b{b.shape.vertices, b.shape.count, kPolygonRadius};
      const ToiOutput out = time_of_impact(proxy_a, ground, proxy_b, b.sweep, 1.0f);
      alpha = out.state == ToiOutput::State::kTouching ? std::min(alpha0 + (1.0f - alpha0) * out.t, 1.0f) : 1.0f;
      c.toi = alpha;
      c.toi_valid = true;
    }
    if (alpha < min_alpha) {
      min_contact = &c;
      min_body = r.body;
      min_alpha = alpha;
    }
  }
  return min_contact != nullptr && !(1.0f - 10.0f * FLT_EPSILON < min_alpha);
}

void World::solve_toi(float dt, int velocity_iterations, ContactListener* listener) {
  for (Body& b : bodies_) {
    b.sweep.alpha0 = 0.0f;
    for (Contact& c : b.contacts) {
      c.toi_valid = false;
      c.in_island = false;
      c.toi_count = 0;
      c.toi = 1.0f;
    }
  }
  for (;;) {
    Contact* min_contact = nullptr;
    int bi = -1;
    float min_alpha = 1.0f;
    if (!find_min_toi(min_contact, bi, min_alpha)) break;
    Body& b = bodies_[static_cast<size_t>(bi)];
    const Sweep backup = b.sweep;
    b.advance(min_alpha);
    update_contact(bi, *min_contact, listener);
    min_contact->toi_valid = false;
    ++min_contact->toi_count;
    if (!min_contact->enabled || !min_contact->touching) {
      min_contact->enabled = false;
      b.sweep = backup;
      b.synchronize_transform();
      continue;
    }
    b.set_awake(true);
    // The island: this body, the impact, and its other ground contacts touching at this time.
    island_contacts_.clear();
    island_contacts_.push_back({min_contact, 0, &b});
    min_contact->in_island = true;
    for (Contact& c : b.contacts) {
      if (c.in_island) continue;
      update_contact(bi, c, listener);
      if (!c.enabled || !c.touching) continue;
      c.in_island = true;
      island_contacts_.push_back({&c, 0, &b});
    }
    solver_->solve_toi(b, island_contacts_, (1.0f - min_alpha) * dt, velocity_iterations);
    synchronize_fixtures(bi);
    for (Contact& c : b.contacts) {
      c.toi_valid = false;
      c.in_island = false;
    }
    find_new_contacts();
  }
}

}  // namespace gaitlab::sim::b23
