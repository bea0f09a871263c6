// Pinocchio 4.1 timings, ns/call, for the models of armhil's benches/dynamics.rs (see README.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <cstdio>
#include <random>
#include <vector>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include "load.hpp"

using namespace pinocchio;

// Batches of K calls, the functions taking turns batch by batch (as benches/dynamics.rs):
// returns min, p10 and median of the batch means, ns per call.
struct Stats { double min, p10, p50; };
static Stats order_statistics(std::vector<double> m) {
  std::sort(m.begin(), m.end());
  auto at = [&](double p) { return m[(size_t)std::lround((m.size() - 1) * p)]; };
  return {at(0.0), at(0.1), at(0.5)};
}
int main(int argc, char **argv) {
  Model model;
  model = load_dump(argv[1]);
  model.gravity.linear() << 0, 0, -9.81;
  Data data(model);
  std::mt19937 rng(120);
  std::uniform_real_distribution<double> u(-1, 1);
  const int S = 64;
  std::vector<Eigen::VectorXd> q(S), v(S), a(S);
  for (int s = 0; s < S; ++s) {
    q[s] = Eigen::VectorXd::NullaryExpr(model.nq, [&] { return 3.14159 * u(rng); });
    v[s] = Eigen::VectorXd::NullaryExpr(model.nv, [&] { return 3.0 * u(rng); });
    a[s] = Eigen::VectorXd::NullaryExpr(model.nv, [&] { return 10.0 * u(rng); });
  }
  const int K = 1000, B = argc > 2 ? std::atoi(argv[2]) : 1500;
  std::vector<std::function<void(int)>> fs = {
      [&](int i) { rnea(model, data, q[i % S], v[i % S], a[i % S]); },
      [&](int i) { crba(model, data, q[i % S]); },
      [&](int i) { aba(model, data, q[i % S], v[i % S], a[i % S]); },
      [&](int i) { computeGeneralizedGravity(model, data, q[i % S]); },
      [&](int i) { forwardKinematics(model, data, q[i % S]); }};
  const char *names[] = {"rnea", "crba", "aba", "gravity", "fk"};
  std::vector<std::vector<double>> means(fs.size());
  int call = 0;
  for (auto &f : fs)
    for (int i = 0; i < 10 * K; ++i) f(call++);
  for (int b = 0; b < B; ++b)
    for (size_t k = 0; k < fs.size(); ++k) {
      auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < K; ++i) fs[k](call++);
      auto t1 = std::chrono::steady_clock::now();
      means[k].push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / K);
    }
  std::printf("nq %d, ns per call, min / p10 / median of %d batches of %d calls\n", model.nq, B, K);
  for (size_t k = 0; k < fs.size(); ++k) {
    Stats st = order_statistics(means[k]);
    std::printf("%-8s %6.0f %6.0f %6.0f\n", names[k], st.min, st.p10, st.p50);
  }
}
