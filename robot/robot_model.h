// A robot's kinematic tree and collision geometry, read from URDF (a small tinyxml2 reader kept
// inside robot_model.cc), with a constant RobotModel beside a mutable per-thread RobotData:
// forward kinematics of every link and geometric Jacobians of points fixed to a link.
//
// Frames are named a_from_b. The tree's root link is the robot base; every other link has one
// parent joint (revolute, prismatic or fixed). Joint values q follow the URDF order of the
// movable joints (the Panda: joint1..joint7, then the two fingers).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace ngdf {

enum class JointType { kFixed, kRevolute, kPrismatic };

struct RobotJoint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;
  int child_link = -1;
  Eigen::Isometry3d parent_from_joint = Eigen::Isometry3d::Identity();  // the URDF <origin>
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();                      // unit, in the joint frame
  double lower = 0, upper = 0, velocity = 0, effort = 0;
  double damping = 0;  // <dynamics damping>: N m s / rad (or N s / m)
  int q_index = -1;    // -1 for fixed joints
};

// A link's <inertial>: mass, centre of mass and inertia about it, in the link frame. Links
// without one have zero mass (the kinematic planner reads none of this; physics does).
struct LinkInertial {
  double mass = 0;
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the centre of mass, link axes
};

struct CollisionSphere {
  int link = -1;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // in the link frame
  double radius = 0;
};

struct CollisionBox {
  int link = -1;
  Eigen::Isometry3d link_from_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
};

class RobotModel {
 public:
  // Parses URDF text; `source` names it in error messages (a file path, or "built-in panda").
  static RobotModel FromUrdf(const std::string& xml, const std::string& source);
  static RobotModel FromUrdfFile(const std::string& path);
  // The Panda description of robot/panda.urdf, compiled into the library.
  static const RobotModel& Panda();

  int dof() const { return dof_; }
  int num_links() const { return static_cast<int>(link_names_.size()); }
  const std::string& link_name(int link) const { return link_names_[size_t(link)]; }
  // The link's index; throws InputError naming the model and the link when there is none.
  int Link(const std::string& name) const;
  // Joints in tree order (a parent link's joint before its children's).
  const std::vector<RobotJoint>& joints() const { return joints_; }
  const RobotJoint& joint_of_q(int q_index) const { return joints_[size_t(q_joint_[size_t(q_index)])]; }
  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  // The q indices of the movable joints between the root and `link`, root first.
  const std::vector<int>& chain(int link) const { return chains_[size_t(link)]; }
  const std::vector<CollisionSphere>& spheres() const { return spheres_; }
  const std::vector<CollisionBox>& boxes() const { return boxes_; }
  const LinkInertial& inertial(int link) const { return inertials_[size_t(link)]; }
  // The joint whose child is `link` (-1 for the root).
  int parent_joint(int link) const { return parent_joint_[size_t(link)]; }
  const std::string& source() const { return source_; }

 private:
  friend struct UrdfReader;
  void Finish();
  std::string source_;
  std::vector<std::string> link_names_;
  std::vector<RobotJoint> joints_;
  std::vector<int> parent_joint_;  // per link, index into joints_ (-1 for the root)
  std::vector<int> q_joint_;       // per q index, index into joints_
  std::vector<std::vector<int>> chains_;
  std::vector<CollisionSphere> spheres_;
  std::vector<CollisionBox> boxes_;
  std::vector<LinkInertial> inertials_;  // per link
  int dof_ = 0;
};

// Per-thread results of ForwardKinematics.
struct RobotData {
  std::vector<Eigen::Isometry3d> base_from_link;  // per link
  std::vector<Eigen::Vector3d> joint_axis;        // per q index, in the base frame
  std::vector<Eigen::Vector3d> joint_origin;      // per q index, in the base frame
  explicit RobotData(const RobotModel& model);
};

// q: model.dof() values.
void ForwardKinematics(const RobotModel& model, const Eigen::VectorXd& q, RobotData* data);

// The 6 x dof geometric Jacobian of a point fixed to `link` at `point` (base frame): rows 0-2
// map q' to the point's velocity, rows 3-5 to the link's angular velocity, both in the base
// frame. Columns of joints outside the link's chain are zero. Call after ForwardKinematics.
void PointJacobian(const RobotModel& model, const RobotData& data, int link, const Eigen::Vector3d& point,
                   Eigen::Matrix<double, 6, Eigen::Dynamic>* jacobian);

// J^T f for a force f (base frame) at `point` on `link`, added to `gradient` (dof values),
// without forming J: what the planner's collision and goal terms need.
void AddPointForce(const RobotModel& model, const RobotData& data, int link, const Eigen::Vector3d& point,
                   const Eigen::Vector3d& force, Eigen::Ref<Eigen::VectorXd> gradient);
// J_w^T m for a torque m (base frame) on `link`, added to `gradient`.
void AddLinkTorque(const RobotModel& model, const RobotData& data, int link, const Eigen::Vector3d& torque,
                   Eigen::Ref<Eigen::VectorXd> gradient);

}  // namespace ngdf
