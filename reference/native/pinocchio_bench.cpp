// Native Pinocchio, one sample at a time, timed per algorithm (the peer `lagdyn bench` measures
// against). Header-only: the model is read from the plain text that reference/native.py writes
// from Python Pinocchio's Model (joint kinds, parents, placements, inertias, gravity), so nothing
// is linked from the wheel.
//
//   pinocchio_bench MODEL.txt STATES.bin BATCH REPEATS VALUES_OUT.bin CHECK_SAMPLES
//
// STATES.bin: BATCH records of (q[nq], v[nv], a[nv], tau[nv]) as float64.
// Prints "name median_ns_per_sample" per algorithm; writes, for the first CHECK_SAMPLES samples,
// M (upper triangle filled), nonLinearEffects, gravity, rnea, aba and the Coriolis matrix.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Vec = Eigen::VectorXd;

// The joint kinds a lagdyn robot becomes in Pinocchio, and no others: the algorithms are
// instantiated for these alone (plus the mimic wrapper Pinocchio's Model requires), which keeps
// the build short (the default collection has 25).
template <typename _Scalar, int _Options>
struct LagdynJoints {
  typedef _Scalar Scalar;
  enum { Options = _Options };
  typedef pin::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
  typedef pin::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
  typedef pin::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
  typedef pin::JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
  typedef pin::JointModelPrismaticUnalignedTpl<Scalar, Options> JointModelPrismaticUnaligned;
  typedef pin::JointModelRevoluteUnboundedTpl<Scalar, Options, 0> JointModelRUBX;
  typedef pin::JointModelRevoluteUnboundedTpl<Scalar, Options, 1> JointModelRUBY;
  typedef pin::JointModelRevoluteUnboundedTpl<Scalar, Options, 2> JointModelRUBZ;
  typedef pin::JointModelRevoluteUnboundedUnalignedTpl<Scalar, Options> JointModelRUBU;
  typedef pin::JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
  typedef pin::JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
  typedef pin::JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
  typedef pin::JointDataPrismaticTpl<Scalar, Options, 0> JointDataPX;
  typedef pin::JointDataPrismaticTpl<Scalar, Options, 1> JointDataPY;
  typedef pin::JointDataPrismaticTpl<Scalar, Options, 2> JointDataPZ;
  typedef pin::JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
  typedef pin::JointDataPrismaticUnalignedTpl<Scalar, Options> JointDataPrismaticUnaligned;
  typedef pin::JointDataRevoluteUnboundedTpl<Scalar, Options, 0> JointDataRUBX;
  typedef pin::JointDataRevoluteUnboundedTpl<Scalar, Options, 1> JointDataRUBY;
  typedef pin::JointDataRevoluteUnboundedTpl<Scalar, Options, 2> JointDataRUBZ;
  typedef pin::JointDataRevoluteUnboundedUnalignedTpl<Scalar, Options> JointDataRUBU;
  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelPX, JointModelPY,
                         JointModelPZ, JointModelRevoluteUnaligned, JointModelPrismaticUnaligned,
                         JointModelRUBX, JointModelRUBY, JointModelRUBZ, JointModelRUBU,
                         boost::recursive_wrapper<pin::JointModelMimicTpl<Scalar, Options, LagdynJoints>>>
      JointModelVariant;
  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataPX, JointDataPY,
                         JointDataPZ, JointDataRevoluteUnaligned, JointDataPrismaticUnaligned,
                         JointDataRUBX, JointDataRUBY, JointDataRUBZ, JointDataRUBU,
                         boost::recursive_wrapper<pin::JointDataMimicTpl<Scalar, Options, LagdynJoints>>>
      JointDataVariant;
};
typedef pin::ModelTpl<double, 0, LagdynJoints> Model;
typedef pin::DataTpl<double, 0, LagdynJoints> Data;
typedef pin::JointModelTpl<double, 0, LagdynJoints> JointModel;

static JointModel joint_of(const std::string& kind, const Eigen::Vector3d& axis) {
  typedef LagdynJoints<double, 0> J;
  if (kind == "JointModelRX") return J::JointModelRX();
  if (kind == "JointModelRY") return J::JointModelRY();
  if (kind == "JointModelRZ") return J::JointModelRZ();
  if (kind == "JointModelPX") return J::JointModelPX();
  if (kind == "JointModelPY") return J::JointModelPY();
  if (kind == "JointModelPZ") return J::JointModelPZ();
  if (kind == "JointModelRUBX") return J::JointModelRUBX();
  if (kind == "JointModelRUBY") return J::JointModelRUBY();
  if (kind == "JointModelRUBZ") return J::JointModelRUBZ();
  if (kind == "JointModelRevoluteUnaligned") return J::JointModelRevoluteUnaligned(axis);
  if (kind == "JointModelPrismaticUnaligned") return J::JointModelPrismaticUnaligned(axis);
  if (kind == "JointModelRevoluteUnboundedUnaligned") return J::JointModelRUBU(axis);
  throw std::runtime_error("unsupported joint kind " + kind);
}

static Model read_model(const char* path) {
  std::ifstream in(path);
  std::string magic;
  int version, njoints;
  in >> magic >> version >> njoints;
  if (magic != "lagdyn-native-model" || version != 1) throw std::runtime_error("bad model file");
  Model model;
  double gx, gy, gz;
  in >> gx >> gy >> gz;
  model.gravity.linear() << gx, gy, gz;
  for (int j = 0; j < njoints; ++j) {
    std::string kind, name;
    int parent;
    Eigen::Vector3d axis, p, c;
    Eigen::Matrix3d R, I;
    double mass;
    in >> kind >> name >> parent >> axis[0] >> axis[1] >> axis[2];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) in >> R(a, b);
    in >> p[0] >> p[1] >> p[2] >> mass >> c[0] >> c[1] >> c[2];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) in >> I(a, b);
    if (!in) throw std::runtime_error("truncated model file");
    auto id = model.addJoint(parent, joint_of(kind, axis), pin::SE3(R, p), name);
    model.appendBodyToJoint(id, pin::Inertia(mass, c, I), pin::SE3::Identity());
  }
  return model;
}

int main(int argc, char** argv) {
  if (argc != 7) {
    std::cerr << "usage: pinocchio_bench MODEL STATES BATCH REPEATS VALUES_OUT CHECK_SAMPLES\n";
    return 2;
  }
  Model model = read_model(argv[1]);
  Data data(model);
  const int B = std::stoi(argv[3]), R = std::stoi(argv[4]), K = std::stoi(argv[6]);
  const int nq = model.nq, nv = model.nv, rec = nq + 3 * nv;
  std::vector<double> raw(static_cast<size_t>(B) * rec);
  std::ifstream st(argv[2], std::ios::binary);
  st.read(reinterpret_cast<char*>(raw.data()), raw.size() * sizeof(double));
  if (!st) { std::cerr << "short states file\n"; return 2; }
  std::vector<Vec> q(B), v(B), a(B), tau(B);
  for (int b = 0; b < B; ++b) {
    const double* r = raw.data() + static_cast<size_t>(b) * rec;
    q[b] = Eigen::Map<const Vec>(r, nq);
    v[b] = Eigen::Map<const Vec>(r + nq, nv);
    a[b] = Eigen::Map<const Vec>(r + nq + nv, nv);
    tau[b] = Eigen::Map<const Vec>(r + nq + 2 * nv, nv);
  }
  double sink = 0;  // keeps the optimiser from dropping the calls
  std::vector<std::pair<std::string, std::function<void(int)>>> algos = {
      {"crba", [&](int b) { sink += pin::crba(model, data, q[b])(0, 0); }},
      {"nonLinearEffects", [&](int b) { sink += pin::nonLinearEffects(model, data, q[b], v[b])[0]; }},
      {"computeGeneralizedGravity", [&](int b) { sink += pin::computeGeneralizedGravity(model, data, q[b])[0]; }},
      {"rnea", [&](int b) { sink += pin::rnea(model, data, q[b], v[b], a[b])[0]; }},
      {"aba", [&](int b) { sink += pin::aba(model, data, q[b], v[b], tau[b])[0]; }},
      {"computeCoriolisMatrix", [&](int b) { sink += pin::computeCoriolisMatrix(model, data, q[b], v[b])(0, 0); }},
  };
  std::vector<std::vector<double>> times(algos.size());
  for (int r = 0; r < R; ++r) {
    for (size_t k = 0; k < algos.size(); ++k) {
      size_t i = (k + r) % algos.size();  // rotate the order each repeat
      auto t0 = std::chrono::steady_clock::now();
      for (int b = 0; b < B; ++b) algos[i].second(b);
      auto t1 = std::chrono::steady_clock::now();
      times[i].push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / B);
    }
  }
  for (size_t i = 0; i < algos.size(); ++i) {
    auto& t = times[i];
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    std::printf("%s %.6g\n", algos[i].first.c_str(), t[t.size() / 2]);
  }
  std::ofstream out(argv[5], std::ios::binary);
  auto put = [&](const double* p, size_t n) { out.write(reinterpret_cast<const char*>(p), n * sizeof(double)); };
  for (int b = 0; b < std::min(K, B); ++b) {
    Eigen::MatrixXd M = pin::crba(model, data, q[b]);
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    put(M.data(), nv * nv);
    Vec x = pin::nonLinearEffects(model, data, q[b], v[b]); put(x.data(), nv);
    x = pin::computeGeneralizedGravity(model, data, q[b]); put(x.data(), nv);
    x = pin::rnea(model, data, q[b], v[b], a[b]); put(x.data(), nv);
    x = pin::aba(model, data, q[b], v[b], tau[b]); put(x.data(), nv);
    Eigen::MatrixXd C = pin::computeCoriolisMatrix(model, data, q[b], v[b]); put(C.data(), nv * nv);
  }
  std::fprintf(stderr, "checksum %g\n", sink);
  return 0;
}
