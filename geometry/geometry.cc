#include "geometry/geometry.h"

#include <Eigen/SVD>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace ngdf {

Eigen::Isometry3d MakeIsometry(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = translation;
  return pose;
}

Eigen::Isometry3d Translation(const Eigen::Vector3d& translation) {
  return MakeIsometry(Eigen::Matrix3d::Identity(), translation);
}

Eigen::Matrix3d RotationX(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d RotationY(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
}
Eigen::Matrix3d RotationZ(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

std::string RigidTransformProblem(const Eigen::Matrix4d& m, double tolerance) {
  if (!m.allFinite()) return "not finite";
  const Eigen::RowVector4d last = m.row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tolerance) {
    std::ostringstream out;
    out << "last row is (" << last << "), expected (0 0 0 1)";
    return out.str();
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (error > tolerance) {
    std::ostringstream out;
    out << "rotation is not orthonormal (max |R^T R - I| = " << error << ")";
    return out.str();
  }
  if (r.determinant() < 0) return "rotation is a reflection (det < 0)";
  return "";
}

bool IsRigidTransform(const Eigen::Matrix4d& m, double tolerance) {
  return RigidTransformProblem(m, tolerance).empty();
}

Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& r) {
  const double trace = r.trace();
  double w, x, y, z;
  // Pick the largest of 4w^2-1 = tr, 4x^2-1 = 2 r00 - tr, ... so the divisor is >= 1/2.
  const double cw = trace, cx = 2 * r(0, 0) - trace, cy = 2 * r(1, 1) - trace, cz = 2 * r(2, 2) - trace;
  if (cw >= cx && cw >= cy && cw >= cz) {
    const double s = 2.0 * std::sqrt(1.0 + trace);
    w = 0.25 * s;
    x = (r(2, 1) - r(1, 2)) / s;
    y = (r(0, 2) - r(2, 0)) / s;
    z = (r(1, 0) - r(0, 1)) / s;
  } else if (cx >= cy && cx >= cz) {
    const double s = 2.0 * std::sqrt(1.0 + r(0, 0) - r(1, 1) - r(2, 2));
    w = (r(2, 1) - r(1, 2)) / s;
    x = 0.25 * s;
    y = (r(0, 1) + r(1, 0)) / s;
    z = (r(0, 2) + r(2, 0)) / s;
  } else if (cy >= cz) {
    const double s = 2.0 * std::sqrt(1.0 - r(0, 0) + r(1, 1) - r(2, 2));
    w = (r(0, 2) - r(2, 0)) / s;
    x = (r(0, 1) + r(1, 0)) / s;
    y = 0.25 * s;
    z = (r(1, 2) + r(2, 1)) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 - r(0, 0) - r(1, 1) + r(2, 2));
    w = (r(1, 0) - r(0, 1)) / s;
    x = (r(0, 2) + r(2, 0)) / s;
    y = (r(1, 2) + r(2, 1)) / s;
    z = 0.25 * s;
  }
  Eigen::Quaterniond q(w, x, y, z);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

Eigen::Matrix3d MatrixFromQuaternion(const Eigen::Quaterniond& q) {
  const double norm = q.norm();
  NGDF_CHECK(norm > 0 && std::isfinite(norm), "quaternion has zero or non-finite norm");
  return Eigen::Quaterniond(q.coeffs() / norm).toRotationMatrix();
}

int EncodingSize(RotationEncoding encoding) { return encoding == RotationEncoding::kQuaternion ? 4 : 6; }

RotationEncoding ParseRotationEncoding(const std::string& name) {
  return ParseEnum<RotationEncoding>(name, "rotation encoding");
}

std::string ToString(RotationEncoding encoding) { return EnumName(encoding); }

void EncodeRotation(const Eigen::Matrix3d& rotation, RotationEncoding encoding, double* out) {
  if (encoding == RotationEncoding::kQuaternion) {
    const Eigen::Quaterniond q = QuaternionFromMatrix(rotation);
    out[0] = q.w();
    out[1] = q.x();
    out[2] = q.y();
    out[3] = q.z();
  } else {
    for (int row = 0; row < 3; ++row) {
      out[row] = rotation(row, 0);
      out[3 + row] = rotation(row, 1);
    }
  }
}

Eigen::Matrix3d DecodeRotation(const double* encoded, RotationEncoding encoding) {
  if (encoding == RotationEncoding::kQuaternion) {
    return MatrixFromQuaternion(Eigen::Quaterniond(encoded[0], encoded[1], encoded[2], encoded[3]));
  }
  const Eigen::Vector3d a(encoded[0], encoded[1], encoded[2]);
  const Eigen::Vector3d b(encoded[3], encoded[4], encoded[5]);
  NGDF_CHECK(a.norm() > 0, "two-column encoding has a zero first column");
  const Eigen::Vector3d c0 = a.normalized();
  const Eigen::Vector3d b_orth = b - c0.dot(b) * c0;
  NGDF_CHECK(b_orth.norm() > 0, "two-column encoding has parallel columns");
  const Eigen::Vector3d c1 = b_orth.normalized();
  Eigen::Matrix3d r;
  r.col(0) = c0;
  r.col(1) = c1;
  r.col(2) = c0.cross(c1);
  return r;
}

Eigen::Matrix3d UniformRotation(Random& random) {
  const double u1 = random.Uniform(), u2 = random.Uniform(), u3 = random.Uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const Eigen::Quaterniond q(b * std::cos(2 * M_PI * u3), a * std::sin(2 * M_PI * u2), a * std::cos(2 * M_PI * u2),
                             b * std::sin(2 * M_PI * u3));
  return q.normalized().toRotationMatrix();
}

Eigen::Vector3d UniformInBall(Random& random, double radius) {
  for (;;) {
    const Eigen::Vector3d p(random.Uniform(-1, 1), random.Uniform(-1, 1), random.Uniform(-1, 1));
    if (p.squaredNorm() <= 1.0) return radius * p;
  }
}

double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

Eigen::Isometry3d IsometryFromRowMajor(const double* sixteen) {
  Eigen::Isometry3d pose;
  pose.matrix() = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(sixteen);
  return pose;
}

void IsometryToRowMajor(const Eigen::Isometry3d& pose, double* sixteen) {
  Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> out(sixteen);
  out = pose.matrix();
}

}  // namespace ngdf
