// Pinocchio 4.1 timings, ns/call, for the models of armhil's benches/dynamics.rs (see README.md).
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include "load.hpp"

using namespace pinocchio;

template <class F> double ns_per_call(F f, int n) {
  for (int i = 0; i < n / 10; ++i) f(i);
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) f(i);
  auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / n;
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
  const int N = 2000000;
  for (int rep = 0; rep < 3; ++rep) {
    double t_rnea = ns_per_call([&](int i) { rnea(model, data, q[i % S], v[i % S], a[i % S]); }, N);
    double t_crba = ns_per_call([&](int i) { crba(model, data, q[i % S]); }, N);
    double t_aba = ns_per_call([&](int i) { aba(model, data, q[i % S], v[i % S], a[i % S]); }, N);
    double t_g = ns_per_call([&](int i) { computeGeneralizedGravity(model, data, q[i % S]); }, N);
    double t_fk = ns_per_call([&](int i) { forwardKinematics(model, data, q[i % S]); }, N);
    std::printf("nq %d: rnea %.0f crba %.0f aba %.0f gravity %.0f fk %.0f\n", model.nq, t_rnea, t_crba,
                t_aba, t_g, t_fk);
  }
}
