#include "robot/robot_model.h"

#include <tinyxml2.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "core/error.h"

namespace ngdf {

extern const char* const kPandaUrdf;  // robot/panda.urdf, compiled in (panda_urdf.cc)

namespace {

// "a b c" -> three doubles; `what` names the attribute for the message.
Eigen::Vector3d ParseTriple(const char* text, const std::string& what, const std::string& source) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  if (text == nullptr) return v;
  std::istringstream in(text);
  if (!(in >> v.x() >> v.y() >> v.z()) || !v.allFinite())
    throw InputError(source + ": " + what + " must hold three finite numbers, got '" + text + "'");
  return v;
}

Eigen::Isometry3d ParseOrigin(const tinyxml2::XMLElement* parent, const std::string& what, const std::string& source) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const tinyxml2::XMLElement* origin = parent->FirstChildElement("origin");
  if (origin == nullptr) return pose;
  const Eigen::Vector3d xyz = ParseTriple(origin->Attribute("xyz"), what + " origin xyz", source);
  const Eigen::Vector3d rpy = ParseTriple(origin->Attribute("rpy"), what + " origin rpy", source);
  pose.linear() =
      (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  pose.translation() = xyz;
  return pose;
}

double Attribute(const tinyxml2::XMLElement* e, const char* name, double fallback) {
  double value = fallback;
  e->QueryDoubleAttribute(name, &value);
  return value;
}

}  // namespace

struct UrdfReader {
  RobotModel& model;
  const std::string& source;
  std::map<std::string, int> link_index;

  int LinkIndex(const char* name, const std::string& where) {
    const auto it = name ? link_index.find(name) : link_index.end();
    if (it == link_index.end())
      throw InputError(source + ": " + where + " names link '" + (name ? name : "") + "', which is not defined");
    return it->second;
  }

  void ReadCollisions(const tinyxml2::XMLElement* link, int index) {
    for (auto* c = link->FirstChildElement("collision"); c; c = c->NextSiblingElement("collision")) {
      const std::string what = "link '" + model.link_names_[size_t(index)] + "' collision";
      const Eigen::Isometry3d link_from_shape = ParseOrigin(c, what, source);
      const tinyxml2::XMLElement* geometry = c->FirstChildElement("geometry");
      if (geometry == nullptr) throw InputError(source + ": " + what + " has no <geometry>");
      if (auto* sphere = geometry->FirstChildElement("sphere")) {
        const double r = Attribute(sphere, "radius", -1);
        if (!(r > 0)) throw InputError(source + ": " + what + " sphere needs a positive radius");
        model.spheres_.push_back({index, link_from_shape.translation(), r});
      } else if (auto* box = geometry->FirstChildElement("box")) {
        const Eigen::Vector3d size = ParseTriple(box->Attribute("size"), what + " box size", source);
        if (!(size.minCoeff() > 0)) throw InputError(source + ": " + what + " box needs three positive sizes");
        model.boxes_.push_back({index, link_from_shape, 0.5 * size});
      } else {
        throw InputError(source + ": " + what + ": only <sphere> and <box> collision geometry is read");
      }
    }
  }

  void ReadInertial(const tinyxml2::XMLElement* link, int index) {
    LinkInertial& inertial = model.inertials_[size_t(index)];
    const tinyxml2::XMLElement* e = link->FirstChildElement("inertial");
    if (e == nullptr) return;
    const std::string what = "link '" + model.link_names_[size_t(index)] + "' inertial";
    const Eigen::Isometry3d link_from_com = ParseOrigin(e, what, source);
    if (!link_from_com.linear().isIdentity(1e-12))
      throw InputError(source + ": " + what + ": a rotated <origin> is not supported (give the inertia in link axes)");
    inertial.center_of_mass = link_from_com.translation();
    const tinyxml2::XMLElement* mass = e->FirstChildElement("mass");
    inertial.mass = mass ? Attribute(mass, "value", -1) : -1;
    if (!(inertial.mass >= 0) || !std::isfinite(inertial.mass))
      throw InputError(source + ": " + what + " needs <mass value> >= 0");
    if (const tinyxml2::XMLElement* i = e->FirstChildElement("inertia")) {
      const double ixy = Attribute(i, "ixy", 0), ixz = Attribute(i, "ixz", 0), iyz = Attribute(i, "iyz", 0);
      inertial.inertia << Attribute(i, "ixx", 0), ixy, ixz, ixy, Attribute(i, "iyy", 0), iyz, ixz, iyz,
          Attribute(i, "izz", 0);
    }
    if (!inertial.inertia.allFinite() || inertial.inertia.diagonal().minCoeff() < 0)
      throw InputError(source + ": " + what + " <inertia> must be finite with a non-negative diagonal");
  }

  RobotJoint ReadJoint(const tinyxml2::XMLElement* j) {
    RobotJoint joint;
    joint.name = j->Attribute("name") ? j->Attribute("name") : "";
    const std::string what = "joint '" + joint.name + "'";
    const std::string type = j->Attribute("type") ? j->Attribute("type") : "";
    if (type == "revolute" || type == "continuous") {
      joint.type = JointType::kRevolute;
    } else if (type == "prismatic") {
      joint.type = JointType::kPrismatic;
    } else if (type == "fixed") {
      joint.type = JointType::kFixed;
    } else {
      throw InputError(source + ": " + what + " has type '" + type +
                       "'; expected revolute, continuous, prismatic or fixed");
    }
    auto* parent = j->FirstChildElement("parent");
    auto* child = j->FirstChildElement("child");
    joint.parent_link = LinkIndex(parent ? parent->Attribute("link") : nullptr, what + " <parent>");
    joint.child_link = LinkIndex(child ? child->Attribute("link") : nullptr, what + " <child>");
    joint.parent_from_joint = ParseOrigin(j, what, source);
    if (auto* axis = j->FirstChildElement("axis")) {
      joint.axis = ParseTriple(axis->Attribute("xyz"), what + " axis", source);
      if (joint.axis.norm() < 1e-9) throw InputError(source + ": " + what + " has a zero axis");
      joint.axis.normalize();
    }
    const double inf = std::numeric_limits<double>::infinity();
    joint.lower = type == "continuous" ? -inf : 0;
    joint.upper = type == "continuous" ? inf : 0;
    if (auto* limit = j->FirstChildElement("limit"); limit && type != "continuous") {
      joint.lower = Attribute(limit, "lower", 0);
      joint.upper = Attribute(limit, "upper", 0);
      joint.velocity = Attribute(limit, "velocity", 0);
      joint.effort = Attribute(limit, "effort", 0);
    } else if (joint.type != JointType::kFixed && type != "continuous") {
      throw InputError(source + ": " + what + " needs a <limit>");
    }
    if (auto* dynamics = j->FirstChildElement("dynamics")) {
      joint.damping = Attribute(dynamics, "damping", 0);
      if (!(joint.damping >= 0) || !std::isfinite(joint.damping))
        throw InputError(source + ": " + what + " <dynamics damping> must be finite and >= 0");
    }
    if (joint.type != JointType::kFixed && !(joint.lower <= joint.upper))
      throw InputError(source + ": " + what + " has lower limit above upper limit");
    return joint;
  }

  void Read(const std::string& xml) {
    tinyxml2::XMLDocument doc;
    if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
      throw InputError(source + ": not valid XML (" + std::string(doc.ErrorStr()) + ")");
    const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
    if (robot == nullptr) throw InputError(source + ": expected a <robot> element");
    for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
      const char* name = l->Attribute("name");
      if (name == nullptr || link_index.count(name))
        throw InputError(source + ": every <link> needs a unique name (got '" + (name ? name : "") + "')");
      link_index[name] = int(model.link_names_.size());
      model.link_names_.push_back(name);
    }
    if (model.link_names_.empty()) throw InputError(source + ": the robot has no <link>");
    model.inertials_.assign(model.link_names_.size(), LinkInertial{});
    int index = 0;
    for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
      ReadCollisions(l, index);
      ReadInertial(l, index++);
    }
    for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint"))
      model.joints_.push_back(ReadJoint(j));
  }
};

RobotModel RobotModel::FromUrdf(const std::string& xml, const std::string& source) {
  RobotModel model;
  model.source_ = source;
  UrdfReader{model, source, {}}.Read(xml);
  model.Finish();
  return model;
}

RobotModel RobotModel::FromUrdfFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the URDF file");
  std::stringstream text;
  text << in.rdbuf();
  return FromUrdf(text.str(), path);
}

const RobotModel& RobotModel::Panda() {
  static const RobotModel panda = FromUrdf(kPandaUrdf, "built-in panda (robot/panda.urdf)");
  return panda;
}

// Orders the joints from the root outward, numbers the movable ones and records each link's chain.
void RobotModel::Finish() {
  const int links = num_links();
  std::vector<int> parent(size_t(links), -1);
  for (size_t j = 0; j < joints_.size(); ++j) {
    int& p = parent[size_t(joints_[j].child_link)];
    if (p >= 0) throw InputError(source_ + ": link '" + link_name(joints_[j].child_link) + "' has two parent joints");
    p = int(j);
  }
  int root = -1;
  for (int l = 0; l < links; ++l) {
    if (parent[size_t(l)] >= 0) continue;
    if (root >= 0)
      throw InputError(source_ + ": links '" + link_name(root) + "' and '" + link_name(l) +
                       "' both have no parent joint; expected one tree");
    root = l;
  }
  if (root < 0) throw InputError(source_ + ": the joints form a cycle");
  std::vector<RobotJoint> ordered;
  std::vector<int> frontier{root};
  for (size_t f = 0; f < frontier.size(); ++f)
    for (const RobotJoint& j : joints_)
      if (j.parent_link == frontier[f]) {
        ordered.push_back(j);
        frontier.push_back(j.child_link);
      }
  if (int(frontier.size()) != links) throw InputError(source_ + ": some links are not connected to the root");
  // Movable joints take q indices in URDF order.
  dof_ = 0;
  for (const RobotJoint& j : joints_)
    if (j.type != JointType::kFixed)
      for (RobotJoint& o : ordered)
        if (o.name == j.name) o.q_index = dof_++;
  joints_ = std::move(ordered);
  parent_joint_.assign(size_t(links), -1);
  q_joint_.assign(size_t(dof_), -1);
  for (size_t j = 0; j < joints_.size(); ++j) {
    parent_joint_[size_t(joints_[j].child_link)] = int(j);
    if (joints_[j].q_index >= 0) q_joint_[size_t(joints_[j].q_index)] = int(j);
  }
  chains_.assign(size_t(links), {});
  for (const RobotJoint& j : joints_) {
    std::vector<int> chain = chains_[size_t(j.parent_link)];
    if (j.q_index >= 0) chain.push_back(j.q_index);
    chains_[size_t(j.child_link)] = std::move(chain);
  }
}

int RobotModel::Link(const std::string& name) const {
  for (int l = 0; l < num_links(); ++l)
    if (link_names_[size_t(l)] == name) return l;
  throw InputError(source_ + ": no link named '" + name + "'");
}

Eigen::VectorXd RobotModel::lower_limits() const {
  Eigen::VectorXd v(dof_);
  for (int i = 0; i < dof_; ++i) v[i] = joint_of_q(i).lower;
  return v;
}

Eigen::VectorXd RobotModel::upper_limits() const {
  Eigen::VectorXd v(dof_);
  for (int i = 0; i < dof_; ++i) v[i] = joint_of_q(i).upper;
  return v;
}

RobotData::RobotData(const RobotModel& model)
    : base_from_link(size_t(model.num_links()), Eigen::Isometry3d::Identity()),
      joint_axis(size_t(model.dof()), Eigen::Vector3d::UnitZ()),
      joint_origin(size_t(model.dof()), Eigen::Vector3d::Zero()) {}

void ForwardKinematics(const RobotModel& model, const Eigen::VectorXd& q, RobotData* data) {
  NGDF_CHECK(q.size() == model.dof(), "ForwardKinematics: q has the wrong size");
  for (const RobotJoint& j : model.joints()) {
    const Eigen::Isometry3d base_from_joint = data->base_from_link[size_t(j.parent_link)] * j.parent_from_joint;
    Eigen::Isometry3d& child = data->base_from_link[size_t(j.child_link)];
    child = base_from_joint;
    if (j.q_index < 0) continue;
    const double value = q[j.q_index];
    if (j.type == JointType::kRevolute) {
      child.linear() = base_from_joint.linear() * Eigen::AngleAxisd(value, j.axis).toRotationMatrix();
    } else {
      child.translation() += base_from_joint.linear() * (value * j.axis);
    }
    data->joint_axis[size_t(j.q_index)] = base_from_joint.linear() * j.axis;
    data->joint_origin[size_t(j.q_index)] = base_from_joint.translation();
  }
}

void PointJacobian(const RobotModel& model, const RobotData& data, int link, const Eigen::Vector3d& point,
                   Eigen::Matrix<double, 6, Eigen::Dynamic>* jacobian) {
  jacobian->setZero(6, model.dof());
  for (int i : model.chain(link)) {
    const Eigen::Vector3d& z = data.joint_axis[size_t(i)];
    if (model.joint_of_q(i).type == JointType::kRevolute) {
      jacobian->col(i).head<3>() = z.cross(point - data.joint_origin[size_t(i)]);
      jacobian->col(i).tail<3>() = z;
    } else {
      jacobian->col(i).head<3>() = z;
    }
  }
}

void AddPointForce(const RobotModel& model, const RobotData& data, int link, const Eigen::Vector3d& point,
                   const Eigen::Vector3d& force, Eigen::Ref<Eigen::VectorXd> gradient) {
  for (int i : model.chain(link)) {
    const Eigen::Vector3d& z = data.joint_axis[size_t(i)];
    gradient[i] += model.joint_of_q(i).type == JointType::kRevolute
                       ? z.dot((point - data.joint_origin[size_t(i)]).cross(force))
                       : z.dot(force);
  }
}

void AddLinkTorque(const RobotModel& model, const RobotData& data, int link, const Eigen::Vector3d& torque,
                   Eigen::Ref<Eigen::VectorXd> gradient) {
  for (int i : model.chain(link))
    if (model.joint_of_q(i).type == JointType::kRevolute) gradient[i] += data.joint_axis[size_t(i)].dot(torque);
}

}  // namespace ngdf
