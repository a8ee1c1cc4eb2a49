#pragma once
// ODE's global set-up, once per process, and its per-thread collider caches, once per thread: every
// model calls this before it creates or steps a world, on whichever thread that is (population
// learners step many worlds on a pool's workers).
#include <ode/ode.h>

#include <mutex>

namespace gaitlab::sim {

inline void ensure_ode_for_this_thread() {
  static std::once_flag once;
  std::call_once(once, [] { dInitODE2(0); });
  thread_local bool allocated = false;
  if (!allocated) {
    dAllocateODEDataForThread(dAllocateMaskAll);
    allocated = true;
  }
}

}  // namespace gaitlab::sim
