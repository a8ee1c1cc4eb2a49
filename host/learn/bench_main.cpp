#include <cstdlib>
#include <iostream>

#include "host/learn/bench.hpp"

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 3.0;
  std::cout << gaitlab::host::bench_dqn_update(seconds > 0.0 ? seconds : 3.0).dump() << "\n";
  return 0;
}
