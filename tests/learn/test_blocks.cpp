#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include "host/learn/adam.hpp"
#include "host/learn/losses.hpp"
#include "host/learn/mlp.hpp"
#include "host/learn/replay_buffer.hpp"
#include "host/learn/rng.hpp"
#include "tests/learn/through_storage.hpp"

using namespace gaitlab::host;

namespace {

Eigen::MatrixXf random_matrix(Rng& rng, Eigen::Index rows, Eigen::Index cols) {
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(2.0 * uniform01(rng) - 1.0);
  return m;
}

// loss = sum(output .* weights): its gradient w.r.t. the output is `weights`.
double weighted_output(const Mlp& net, const Eigen::MatrixXf& x, const Eigen::MatrixXf& weights) {
  MlpWorkspace ws;
  return static_cast<double>(net.forward(x, ws).cwiseProduct(weights).sum());
}

}  // namespace

TEST_CASE("mlp backward matches finite differences of the forward pass", "[mlp]") {
  Rng rng = make_rng(1);
  Mlp net({3, 5, 4, 2}, rng);
  for (Eigen::Index i = 0; i < net.param_count(); ++i) net.params()(i) += 0.05f;  // non-zero biases too
  const Eigen::MatrixXf x = random_matrix(rng, 3, 4);
  const Eigen::MatrixXf upstream = random_matrix(rng, 2, 4);

  MlpWorkspace ws;
  net.forward(x, ws);
  Eigen::VectorXf grad(net.param_count());
  net.backward(upstream, ws, grad.data());

  const float h = 1e-2f;
  int checked = 0;
  for (Eigen::Index i = 0; i < net.param_count(); ++i) {
    Mlp plus = net;
    Mlp minus = net;
    plus.params()(i) += h;
    minus.params()(i) -= h;
    const double numeric = (weighted_output(plus, x, upstream) - weighted_output(minus, x, upstream)) / (2.0 * h);
    INFO("param " << i);
    REQUIRE(grad(i) == Approx(numeric).margin(2e-3).epsilon(2e-2));
    ++checked;
  }
  CHECK(checked == 3 * 5 + 5 + 5 * 4 + 4 + 4 * 2 + 2);
}

TEST_CASE("mlp applies relu in hidden layers and none at the output", "[mlp]") {
  Rng rng = make_rng(2);
  Mlp net({2, 3, 2}, rng);
  const Eigen::MatrixXf x = random_matrix(rng, 2, 5);
  MlpWorkspace ws;
  const Eigen::MatrixXf out = net.forward(x, ws);
  const Eigen::MatrixXf hidden = ((net.weight(0) * x).colwise() + net.bias(0)).cwiseMax(0.0f);
  const Eigen::MatrixXf expected = (net.weight(1) * hidden).colwise() + net.bias(1);
  CHECK((out - expected).cwiseAbs().maxCoeff() < 1e-6f);
}

TEST_CASE("mlp initialisation depends on the seed alone", "[mlp]") {
  Rng a = make_rng(9);
  Rng b = make_rng(9);
  Rng c = make_rng(10);
  const Mlp na({6, 24, 12}, a);
  const Mlp nb({6, 24, 12}, b);
  const Mlp nc({6, 24, 12}, c);
  CHECK(na.params() == nb.params());
  CHECK(na.params() != nc.params());
  CHECK(na.bias(0).isZero());
}

TEST_CASE("mlp survives a json text round trip bit for bit", "[mlp]") {
  Rng rng = make_rng(3);
  const Mlp net({6, 24, 18, 14, 12}, rng);
  const Mlp back = Mlp::from_json(nlohmann::json::parse(net.to_json().dump()));
  CHECK(back.layer_sizes() == net.layer_sizes());
  CHECK(back.params() == net.params());
}

TEST_CASE("mlp json with a wrong shape is rejected with the field named", "[mlp]") {
  Rng rng = make_rng(3);
  nlohmann::json j = Mlp({2, 3, 1}, rng).to_json();
  j["biases"][0] = {1.0, 2.0};
  CHECK_THROWS_WITH(Mlp::from_json(j), Catch::Contains("mlp.biases[0]") && Catch::Contains("expected 3"));
}

TEST_CASE("adam drives a quadratic to its minimum", "[adam]") {
  Eigen::VectorXf x(3);
  x << 4.0f, -2.0f, 0.5f;
  const Eigen::VectorXf centre = (Eigen::VectorXf(3) << 1.0f, 1.0f, -1.0f).finished();
  const Eigen::VectorXf scale = (Eigen::VectorXf(3) << 1.0f, 10.0f, 0.1f).finished();
  Eigen::VectorXf grad(3);
  Adam adam({ParamBlock{x.data(), grad.data(), 3}}, AdamConfig{0.05f, 0.9f, 0.999f, 1e-8f});
  auto loss = [&] { return (scale.array() * (x - centre).array().square()).sum(); };
  const float start = loss();
  for (int i = 0; i < 2000; ++i) {
    grad = 2.0f * scale.cwiseProduct(x - centre);
    adam.step();
  }
  CHECK(adam.steps() == 2000);
  CHECK(loss() < 1e-4f * start);
  CHECK((x - centre).cwiseAbs().maxCoeff() < 0.02f);
}

TEST_CASE("adam's bias correction makes the first step the learning rate in size", "[adam]") {
  // Without correction the first step would be (1-b1)/sqrt(1-b2) = 3.16 times smaller or larger.
  Eigen::VectorXf x = Eigen::VectorXf::Zero(2);
  Eigen::VectorXf grad(2);
  grad << 3.0f, -0.001f;
  Adam adam({ParamBlock{x.data(), grad.data(), 2}}, AdamConfig{0.01f, 0.9f, 0.999f, 1e-8f});
  adam.step();
  CHECK(x(0) == Approx(-0.01f).epsilon(1e-3));
  CHECK(x(1) == Approx(0.01f).epsilon(1e-3));
}

TEST_CASE("adam resumed from its saved state continues identically", "[adam]") {
  auto run = [](Adam& adam, Eigen::VectorXf& x, Eigen::VectorXf& grad, int steps) {
    for (int i = 0; i < steps; ++i) {
      grad = x.cwiseProduct(x) - Eigen::VectorXf::Ones(x.size());
      adam.step();
    }
  };
  Eigen::VectorXf xa = Eigen::VectorXf::LinSpaced(4, -2.0f, 2.0f);
  Eigen::VectorXf ga(4);
  Adam a({ParamBlock{xa.data(), ga.data(), 4}}, AdamConfig{});
  run(a, xa, ga, 10);
  const nlohmann::json saved = nlohmann::json::parse(a.state().dump());
  Eigen::VectorXf xb = xa;
  Eigen::VectorXf gb(4);
  Adam b({ParamBlock{xb.data(), gb.data(), 4}}, AdamConfig{});
  b.restore(saved);
  run(a, xa, ga, 10);
  run(b, xb, gb, 10);
  CHECK(b.steps() == 20);
  CHECK(xa == xb);
}

TEST_CASE("replay buffer wraps around and keeps only the newest items", "[replay]") {
  ReplayBuffer buffer(3, 2);
  const std::vector<float> obs{0.0f, 1.0f};
  for (int i = 0; i < 5; ++i) buffer.add(obs, i, static_cast<float>(i), obs, false);
  CHECK(buffer.size() == 3);
  CHECK(buffer.added() == 5);
  // Slots 0 and 1 were overwritten by items 3 and 4; slot 2 still holds item 2.
  CHECK(buffer.action_at(0) == 3);
  CHECK(buffer.action_at(1) == 4);
  CHECK(buffer.action_at(2) == 2);
}

TEST_CASE("replay buffer samples only stored transitions, and all of them", "[replay]") {
  ReplayBuffer buffer(10, 1);
  for (int i = 0; i < 4; ++i) {
    const std::vector<float> obs{static_cast<float>(i)};
    const std::vector<float> next{static_cast<float>(i) + 0.5f};
    buffer.add(obs, i, static_cast<float>(10 * i), next, i == 3);
  }
  Rng rng = make_rng(4);
  ReplayBatch batch(1, 64);
  std::set<int> seen;
  for (int round = 0; round < 5; ++round) {
    buffer.sample(rng, batch);
    for (int b = 0; b < batch.size(); ++b) {
      const int a = batch.actions(b);
      REQUIRE(a >= 0);
      REQUIRE(a < 4);
      // Every field of a sampled row comes from the same transition.
      CHECK(batch.obs(0, b) == static_cast<float>(a));
      CHECK(batch.next_obs(0, b) == static_cast<float>(a) + 0.5f);
      CHECK(batch.rewards(b) == static_cast<float>(10 * a));
      CHECK(batch.dones(b) == (a == 3 ? 1.0f : 0.0f));
      seen.insert(a);
    }
  }
  CHECK(seen.size() == 4);
}

TEST_CASE("replay buffer restored from its stored checkpoint holds the same transitions", "[replay]") {
  ReplayBuffer buffer(4, 2);
  for (int i = 0; i < 6; ++i) {
    buffer.add(std::vector<float>{static_cast<float>(i), -1.0f}, i % 3, 0.25f * i, std::vector<float>{1.0f, 2.0f}, i % 2 == 0);
  }
  ReplayBuffer back(4, 2);
  back.restore(gaitlab::test::through_storage(buffer.to_json()));
  CHECK(back.size() == buffer.size());
  Rng ra = make_rng(5);
  Rng rb = make_rng(5);
  ReplayBatch x(2, 16);
  ReplayBatch y(2, 16);
  buffer.sample(ra, x);
  back.sample(rb, y);
  CHECK(x.obs == y.obs);
  CHECK(x.actions == y.actions);
  CHECK(x.rewards == y.rewards);
  CHECK(x.dones == y.dones);

  ReplayBuffer wrong(5, 2);
  CHECK_THROWS_WITH(wrong.restore(buffer.to_json()), Catch::Contains("capacity"));
}

TEST_CASE("replay records inline as base64, as checkpoints before the sidecar held them, still restore", "[replay]") {
  ReplayBuffer buffer(4, 2);
  for (int i = 0; i < 3; ++i) {
    buffer.add(std::vector<float>{static_cast<float>(i), 0.5f}, i, 1.5f * i, std::vector<float>{-1.0f, 2.0f}, i == 2);
  }
  nlohmann::json old = buffer.to_json();
  REQUIRE(old["records"].is_binary());
  const std::vector<uint8_t> bytes = old["records"].get_binary();
  old["records"] = bytes_to_base64(bytes.data(), bytes.size());
  ReplayBuffer back(4, 2);
  back.restore(old);
  CHECK(back.to_json() == buffer.to_json());
  CHECK(back.action_at(2) == 2);
  CHECK(back.reward_at(1) == 1.5f);

  old["records"] = bytes_to_base64(bytes.data(), bytes.size() - 4);
  CHECK_THROWS_WITH(back.restore(old), Catch::Contains("checkpoint.replay.records"));
  nlohmann::json short_binary = buffer.to_json();
  short_binary["records"] = nlohmann::json::binary(std::vector<uint8_t>(bytes.begin(), bytes.end() - 4));
  CHECK_THROWS_WITH(back.restore(short_binary), Catch::Contains("checkpoint.replay.records") && Catch::Contains("bytes"));
}

TEST_CASE("smooth l1 is quadratic inside delta and linear outside", "[loss]") {
  Eigen::VectorXf diff(4);
  diff << 0.5f, -2.0f, 3.0f, 0.0f;
  Eigen::VectorXf grad(4);
  const float delta = 1.0f;
  const float loss = smooth_l1(diff, delta, grad);
  // Per element: 0.5 x^2 for |x| <= delta, delta (|x| - delta/2) beyond; the mean over 4.
  const float expected = (0.5f * 0.25f + (2.0f - 0.5f) + (3.0f - 0.5f) + 0.0f) / 4.0f;
  CHECK(loss == Approx(expected));
  CHECK(grad(0) == Approx(0.5f / 4.0f));
  CHECK(grad(1) == Approx(-1.0f / 4.0f));
  CHECK(grad(2) == Approx(1.0f / 4.0f));
  CHECK(grad(3) == 0.0f);
}

TEST_CASE("smooth l1 gradient matches finite differences for other deltas", "[loss]") {
  Eigen::VectorXf diff(5);
  diff << -3.0f, -0.4f, 0.1f, 1.7f, 2.6f;
  Eigen::VectorXf grad(5);
  Eigen::VectorXf scratch(5);
  smooth_l1(diff, 2.0f, grad);
  const float h = 1e-3f;
  for (Eigen::Index i = 0; i < diff.size(); ++i) {
    Eigen::VectorXf plus = diff;
    Eigen::VectorXf minus = diff;
    plus(i) += h;
    minus(i) -= h;
    const float numeric = (smooth_l1(plus, 2.0f, scratch) - smooth_l1(minus, 2.0f, scratch)) / (2.0f * h);
    CHECK(grad(i) == Approx(numeric).margin(1e-3));
  }
}

TEST_CASE("rng state survives a text round trip", "[rng]") {
  Rng a = make_rng(42);
  for (int i = 0; i < 10; ++i) a();
  Rng b;
  rng_restore(b, rng_state(a));
  for (int i = 0; i < 5; ++i) CHECK(a() == b());
  CHECK_THROWS_AS(rng_restore(b, "not a state"), ConfigError);
}
