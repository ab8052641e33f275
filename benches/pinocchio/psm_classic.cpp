// Side-by-side timing of Pinocchio on the same arm as psm-spec/psm-classic.toml (the dVRK's
// serial PSM, frame tool_tip = measured_cp), over the same 10 000 SplitMix64 configurations
// within the joint limits (seed 1) that `poekin bench` uses. Not part of the build or CI; see
// benches/pinocchio/README.md for how to build it against the `pin` wheel from PyPI.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <algorithm>
#include <vector>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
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

int main() {
  const double h = M_PI / 2;
  pinocchio::Model model;
  // Modified DH rows of PSM.json: placement = RotX(alpha) TransX(a) RotZ(offset) [TransZ(d)].
  auto j1 = model.addJoint(0, pinocchio::JointModelRZ(), rot_x(h) * rot_z(h), "yaw");
  auto j2 = model.addJoint(j1, pinocchio::JointModelRZ(), rot_x(-h) * rot_z(-h), "pitch");
  auto j3 = model.addJoint(j2, pinocchio::JointModelPZ(), rot_x(h) * trans(0, 0, -0.4318), "insertion");
  auto j4 = model.addJoint(j3, pinocchio::JointModelRZ(), trans(0, 0, 0.4162), "roll");
  auto j5 = model.addJoint(j4, pinocchio::JointModelRZ(), rot_x(-h) * rot_z(-h), "wrist_pitch");
  auto j6 = model.addJoint(j5, pinocchio::JointModelRZ(), rot_x(-h) * trans(0.0091, 0, 0) * rot_z(-h), "wrist_yaw");
  Eigen::Matrix3d tip;
  tip << 0, -1, 0, 0, 0, 1, -1, 0, 0;
  auto fid = model.addFrame(pinocchio::Frame("tool_tip", j6, SE3(tip, Eigen::Vector3d::Zero()), pinocchio::OP_FRAME));
  pinocchio::Data data(model);

  const double lo[6] = {-1.588, -0.925025, 0.0, -4.53786, -1.39626, -1.39626};
  const double hi[6] = {1.588, 0.925025, 0.24, 4.53786, 1.39626, 1.39626};
  SplitMix rng{1};
  std::vector<Eigen::VectorXd> qs(10000, Eigen::VectorXd(6));
  for (auto &q : qs)
    for (int j = 0; j < 6; ++j) q[j] = lo[j] + (hi[j] - lo[j]) * rng.next();

  Eigen::VectorXd q0(6);
  q0 << 0.3, -0.2, 0.12, 0.7, 0.4, 0.5;
  pinocchio::forwardKinematics(model, data, q0);
  pinocchio::updateFramePlacement(model, data, fid);
  std::printf("tool_tip at q = (0.3, -0.2, 0.12, 0.7, 0.4, 0.5):\n");
  const auto &m = data.oMf[fid];
  for (int i = 0; i < 3; ++i)
    std::printf("  %.17g %.17g %.17g %.17g\n", m.rotation()(i, 0), m.rotation()(i, 1), m.rotation()(i, 2), m.translation()(i));

  pinocchio::Data::Matrix6x J(6, model.nv);
  double sink = 0;
  const int n = int(qs.size()), passes = 31;
  double fk = median_ns(n, passes, [&] {
    for (auto &q : qs) {
      pinocchio::forwardKinematics(model, data, q);
      pinocchio::updateFramePlacement(model, data, fid);
      sink += data.oMf[fid].translation()(0);
    }
  });
  double fkj = median_ns(n, passes, [&] {
    for (auto &q : qs) {
      J.setZero();
      pinocchio::computeFrameJacobian(model, data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
      pinocchio::updateFramePlacement(model, data, fid);
      sink += J(0, 0) + data.oMf[fid].translation()(0);
    }
  });
  std::printf("pinocchio fk (forwardKinematics + updateFramePlacement): %.1f ns\n", fk);
  std::printf("pinocchio fk + frame Jacobian (computeFrameJacobian + updateFramePlacement): %.1f ns\n", fkj);
  std::printf("(checksum %g)\n", sink);
  return 0;
}
