// numpy's published outputs (the Generator docs and its quick start) for default_rng(seed), which
// Gymnasium's reset(seed=...) uses: a wrong SeedSequence, PCG64 seeding, output function, double
// conversion or 32-bit buffer each changes these digits.
#include <catch2/catch.hpp>

#include "sim/box2d_walker/numpy_random.hpp"

using gaitlab::sim::NumpyPcg64;

TEST_CASE("default_rng(0).random() gives numpy's first three values", "[numpy_random]") {
  NumpyPcg64 rng(0);
  CHECK(rng.random() == 0.6369616873214543);
  CHECK(rng.random() == 0.2697867137638703);
  CHECK(rng.random() == 0.04097352393619469);
}

TEST_CASE("default_rng(1), (42), (12345) and (658) start where numpy's do", "[numpy_random]") {
  CHECK(NumpyPcg64(1).random() == 0.5118216247002567);
  CHECK(NumpyPcg64(42).random() == 0.7739560485559633);
  CHECK(NumpyPcg64(12345).random() == 0.22733602246716966);
  CHECK(NumpyPcg64(658).random() == 0.13691146845619506);
}

TEST_CASE("default_rng(658).random((3, 3)) matches numpy's docs to 8 digits", "[numpy_random]") {
  const double expected[9] = {0.13691147, 0.01942912, 0.6677121, 0.53724923, 0.96555969,
                              0.96332317, 0.99939053, 0.21081741, 0.89918228};
  NumpyPcg64 rng(658);
  for (double e : expected) CHECK(rng.random() == Approx(e).margin(5e-9));
}

TEST_CASE("integers(0, 10) uses Lemire on buffered 32-bit halves as numpy does", "[numpy_random]") {
  // Five draws take three 64-bit outputs: low half, high half, low, high, low.
  NumpyPcg64 a(658);
  const int64_t expected_658[5] = {4, 1, 6, 0, 0};
  for (int64_t e : expected_658) CHECK(a.integers(0, 10) == e);
  NumpyPcg64 b(12345);
  const int64_t expected_12345[3] = {6, 2, 7};
  for (int64_t e : expected_12345) CHECK(b.integers(0, 10) == e);
}

TEST_CASE("a 32-bit draw keeps its high half while 64-bit draws pass it by", "[numpy_random]") {
  NumpyPcg64 reference(3);
  const uint64_t first = reference.next_uint64();
  const uint64_t second = reference.next_uint64();
  NumpyPcg64 rng(3);
  CHECK(rng.next_uint32() == static_cast<uint32_t>(first));
  CHECK(rng.next_uint64() == second);
  CHECK(rng.next_uint32() == static_cast<uint32_t>(first >> 32));
}

TEST_CASE("uniform(lo, hi) is lo + (hi - lo) * random()", "[numpy_random]") {
  NumpyPcg64 a(0), b(0);
  CHECK(a.uniform(-5.0, 5.0) == -5.0 + 10.0 * b.random());
  CHECK(a.uniform(2.0, 3.0) == 2.0 + 1.0 * b.random());
}

TEST_CASE("integers over a full 32-bit range takes one buffered word", "[numpy_random]") {
  NumpyPcg64 reference(5);
  const uint64_t word = reference.next_uint64();
  NumpyPcg64 rng(5);
  CHECK(rng.integers(10, 10 + (int64_t{1} << 32)) == 10 + static_cast<int64_t>(word & 0xffffffffu));
  CHECK(rng.integers(0, int64_t{1} << 32) == static_cast<int64_t>(word >> 32));
}

TEST_CASE("integers rejects an empty range, naming both bounds", "[numpy_random]") {
  NumpyPcg64 rng(0);
  CHECK_THROWS_WITH(rng.integers(0, int64_t{1} << 40), Catch::Contains("range 1099511627775"));
  CHECK_THROWS_WITH(rng.integers(5, 5), Catch::Contains("5 >= high 5"));
  CHECK(rng.integers(7, 8) == 7);
}
