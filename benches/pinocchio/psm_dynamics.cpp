// Side-by-side timing of Pinocchio's rnea and computeJointTorqueRegressor on the classic serial
// PSM (the modified-DH rows of psm-spec/psm-classic.toml) with the inertias of
// tests/fixtures/psm_classic_dynamics.toml, over 10 000 SplitMix64 states (seed 1: q within
// the joint limits, then qd and qdd in [-1, 1], per state), the states benches/dynamics.rs
// times poekin on. Prints the torque and the regressor at a few seeded states as JSON
// (`--json`) for a look by hand; the test reference of the same arm,
// tests/reference/dynamics/pinocchio_psm_classic.json, is written by Pinocchio's Python API
// (pinocchio_psm_classic_gen.py next to it), whose first state is the fixed state below. Not
// part of the build or CI; see benches/pinocchio/README.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

using pinocchio::SE3;

static SE3 rot_x(double a) { return SE3(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(), Eigen::Vector3d::Zero()); }
static SE3 rot_z(double a) { return SE3(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d::Zero()); }
static SE3 trans(double x, double y, double z) { return SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x, y, z)); }

struct SplitMix {
  uint64_t s;
  double next() {
    s += 0x9E3779B97F4A7C15ull;
    uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return double((z ^ (z >> 31)) >> 11) / double(1ull << 53);
  }
};

template <class F> static double median_ns(int calls, int passes, F f) {
  f();
  std::vector<double> t;
  for (int p = 0; p < passes; ++p) {
    auto a = std::chrono::steady_clock::now();
    f();
    auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::nano>(b - a).count() / calls);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// Inertia of a body with its COM c (in the joint frame) and its tensor about the COM.
static pinocchio::Inertia body(double m, double cx, double cy, double cz, double xx, double yy, double zz,
                               double xy, double xz, double yz) {
  Eigen::Matrix3d i;
  i << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  return pinocchio::Inertia(m, Eigen::Vector3d(cx, cy, cz), i);
}

static void print_vec(const Eigen::VectorXd &v) {
  std::printf("[");
  for (int i = 0; i < v.size(); ++i) std::printf("%s%.17g", i ? ", " : "", v[i]);
  std::printf("]");
}

int main(int argc, char **argv) {
  const double h = M_PI / 2;
  pinocchio::Model model;
  // Modified DH rows: placement = RotX(alpha) TransX(a) RotZ(offset) [TransZ(d)]; the joint
  // frame is the DH frame of the row, where the spec's bodies are given.
  auto j1 = model.addJoint(0, pinocchio::JointModelRZ(), rot_x(h) * rot_z(h), "yaw");
  auto j2 = model.addJoint(j1, pinocchio::JointModelRZ(), rot_x(-h) * rot_z(-h), "pitch");
  auto j3 = model.addJoint(j2, pinocchio::JointModelPZ(), rot_x(h) * trans(0, 0, -0.4318), "insertion");
  auto j4 = model.addJoint(j3, pinocchio::JointModelRZ(), trans(0, 0, 0.4162), "roll");
  auto j5 = model.addJoint(j4, pinocchio::JointModelRZ(), rot_x(-h) * rot_z(-h), "wrist_pitch");
  auto j6 = model.addJoint(j5, pinocchio::JointModelRZ(), rot_x(-h) * trans(0.0091, 0, 0) * rot_z(-h), "wrist_yaw");
  // tests/fixtures/psm_classic_dynamics.toml, body by body (inertia about the COM).
  model.appendBodyToJoint(j1, body(2.0, 0.0, -0.03, 0.08, 0.02, 0.018, 0.006, 0.0005, 0, 0));
  model.appendBodyToJoint(j2, body(1.2, 0.02, -0.05, 0.0, 0.006, 0.003, 0.0065, 0, 0.0002, 0));
  model.appendBodyToJoint(j3, body(0.45, 0.0, 0.0, 0.2, 0.006, 0.006, 0.0001, 0, 0, 0));
  model.appendBodyToJoint(j4, body(0.1, 0.0, 0.0, -0.05, 0.0001, 0.0001, 0.00002, 0, 0, 0.000005));
  model.appendBodyToJoint(j5, body(0.02, 0.004, 0.0, 0.0, 0.000001, 0.000002, 0.000002, 0, 0, 0));
  model.appendBodyToJoint(j6, body(0.01, 0.005, 0.001, 0.0, 0.0000005, 0.000001, 0.000001, 0.0000001, 0, 0));
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
  pinocchio::Data data(model);
  const int nv = model.nv;

  const double lo[6] = {-1.588, -0.925025, 0.0, -4.53786, -1.39626, -1.39626};
  const double hi[6] = {1.588, 0.925025, 0.24, 4.53786, 1.39626, 1.39626};

  if (argc > 1 && std::strcmp(argv[1], "--json") == 0) {
    // Reference states: seed 7, q within the limits, qd and qdd in [-2, 2].
    SplitMix r{7};
    std::printf("[\n");
    for (int k = 0; k < 5; ++k) {
      Eigen::VectorXd q(nv), v(nv), a(nv);
      for (int j = 0; j < nv; ++j) q[j] = lo[j] + (hi[j] - lo[j]) * r.next();
      for (int j = 0; j < nv; ++j) v[j] = -2 + 4 * r.next();
      for (int j = 0; j < nv; ++j) a[j] = -2 + 4 * r.next();
      Eigen::VectorXd tau = pinocchio::rnea(model, data, q, v, a);
      Eigen::MatrixXd y = pinocchio::computeJointTorqueRegressor(model, data, q, v, a);
      std::printf("  {\"q\": "); print_vec(q);
      std::printf(", \"qd\": "); print_vec(v);
      std::printf(", \"qdd\": "); print_vec(a);
      std::printf(", \"tau\": "); print_vec(tau);
      std::printf(", \"regressor\": [");
      for (int i = 0; i < nv; ++i) {
        std::printf("%s", i ? ", " : "");
        print_vec(y.row(i).transpose());
      }
      std::printf("]}%s\n", k < 4 ? "," : "");
    }
    std::printf("]\n");
    return 0;
  }

  SplitMix rng{1};
  const int n = 10000, passes = 31;
  std::vector<Eigen::VectorXd> qs(n, Eigen::VectorXd(nv)), vs(n, Eigen::VectorXd(nv)), as(n, Eigen::VectorXd(nv));
  for (int s = 0; s < n; ++s) {
    for (int j = 0; j < nv; ++j) qs[s][j] = lo[j] + (hi[j] - lo[j]) * rng.next();
    for (int j = 0; j < nv; ++j) vs[s][j] = -1 + 2 * rng.next();
    for (int j = 0; j < nv; ++j) as[s][j] = -1 + 2 * rng.next();
  }

  Eigen::VectorXd q0(nv), v0(nv), a0(nv);
  q0 << 0.3, -0.2, 0.12, 0.7, 0.4, 0.5;
  v0 << 0.5, -0.4, 0.1, 1.0, -0.7, 0.3;
  a0 << 1.0, 0.5, -0.2, -1.0, 0.4, 0.8;
  Eigen::VectorXd tau0 = pinocchio::rnea(model, data, q0, v0, a0);
  std::printf("pinocchio tau at q = (0.3, -0.2, 0.12, 0.7, 0.4, 0.5), qd = (0.5, -0.4, 0.1, 1, -0.7, 0.3),\n"
              "  qdd = (1, 0.5, -0.2, -1, 0.4, 0.8): ");
  print_vec(tau0);
  std::printf("\n");

  double sink = 0;
  double t_rnea = median_ns(n, passes, [&] {
    for (int s = 0; s < n; ++s) sink += pinocchio::rnea(model, data, qs[s], vs[s], as[s])[0];
  });
  double t_reg = median_ns(n, passes, [&] {
    for (int s = 0; s < n; ++s) sink += pinocchio::computeJointTorqueRegressor(model, data, qs[s], vs[s], as[s])(0, 0);
  });
  std::printf("pinocchio rnea: %.1f ns\n", t_rnea);
  std::printf("pinocchio computeJointTorqueRegressor: %.1f ns\n", t_reg);
  std::printf("(checksum %g)\n", sink);
  return 0;
}
