// Rigid-transform helpers on Eigen::Isometry3d, quaternions, rotation encodings for the network
// and uniform random rotations. Poses are named a_from_b: the pose of frame b in frame a.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "core/enum_names.h"
#include "core/random.h"

namespace ngdf {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

Eigen::Isometry3d MakeIsometry(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);
Eigen::Isometry3d Translation(const Eigen::Vector3d& translation);
Eigen::Matrix3d RotationX(double angle);
Eigen::Matrix3d RotationY(double angle);
Eigen::Matrix3d RotationZ(double angle);

// True when m is finite, its last row is (0,0,0,1), R^T R = I within tolerance and det R > 0.
bool IsRigidTransform(const Eigen::Matrix4d& m, double tolerance = 1e-4);
// Why m is not rigid ("not finite", "last row ...", "rotation not orthonormal (error 0.3)"), or "".
std::string RigidTransformProblem(const Eigen::Matrix4d& m, double tolerance = 1e-4);
// The nearest rotation (polar decomposition by SVD) with det +1.
Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& m);

// Unit quaternion of a rotation matrix by Shepperd's method: the largest of w, x, y, z is
// computed from the diagonal, so the result stays accurate near w = 0 (half turns), where the
// trace formula divides by ~0. Returned with w >= 0.
Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& rotation);
// Rotation of a quaternion (normalised first; need not be unit).
Eigen::Matrix3d MatrixFromQuaternion(const Eigen::Quaterniond& q);

// How the network sees a rotation.
enum class RotationEncoding {
  kQuaternion,  // (w, x, y, z) with w >= 0: the paper's input, discontinuous at w = 0
  kTwoColumn,   // first two columns of R (Zhou et al. 2019): continuous
};
template <>
struct EnumTable<RotationEncoding> {
  static constexpr std::pair<RotationEncoding, const char*> kNames[] = {{RotationEncoding::kQuaternion, "quaternion"},
                                                                        {RotationEncoding::kTwoColumn, "two_column"}};
};
int EncodingSize(RotationEncoding encoding);
RotationEncoding ParseRotationEncoding(const std::string& name);  // ParseEnum, named "rotation encoding"
std::string ToString(RotationEncoding encoding);
// Writes EncodingSize(encoding) values to `out`.
void EncodeRotation(const Eigen::Matrix3d& rotation, RotationEncoding encoding, double* out);
// Inverse of EncodeRotation for any input: the quaternion is normalised, the two columns are
// Gram-Schmidt orthonormalised and completed by their cross product.
Eigen::Matrix3d DecodeRotation(const double* encoded, RotationEncoding encoding);

// Uniform on SO(3) (Shoemake's subgroup algorithm).
Eigen::Matrix3d UniformRotation(Random& random);
// Uniform in a ball of the given radius around the origin.
Eigen::Vector3d UniformInBall(Random& random, double radius);

// Geodesic angle between two rotations, in [0, pi].
double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

// Row-major 4x4 <-> Isometry (for HDF5 buffers shaped (N,4,4)).
Eigen::Isometry3d IsometryFromRowMajor(const double* sixteen);
void IsometryToRowMajor(const Eigen::Isometry3d& pose, double* sixteen);

}  // namespace ngdf
