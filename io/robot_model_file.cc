#include "io/robot_model_file.h"

#include <console_bridge/console.h>
#include <fcntl.h>
#include <google/protobuf/util/json_util.h>
#include <tinyxml.h>
#include <unistd.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "io/text_scan.h"

namespace tcpcal {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

absl::Status Invalid(const std::string& where, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(where, ": ", what));
}

void SetTransform(const Eigen::Matrix3d& rotation,
                  const Eigen::Vector3d& translation_mm,
                  v1::RigidTransform* out) {
  out->set_x_mm(translation_mm.x());
  out->set_y_mm(translation_mm.y());
  out->set_z_mm(translation_mm.z());
  const Eigen::Quaterniond q(rotation);
  out->set_qw(q.w());
  out->set_qx(q.x());
  out->set_qy(q.y());
  out->set_qz(q.z());
}

// ---------------------------------------------------------------- URDF ----

// Collects what urdfdom reports through console_bridge while it parses, so
// that it goes into the returned message instead of stderr. console_bridge's
// handler is process-wide: parses are serialised.
class UrdfMessages : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level,
           const char* /*filename*/, int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      messages_.push_back(text);
    }
  }
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  std::vector<std::string> messages_;
};

std::mutex& UrdfMutex() {
  static auto* mutex = new std::mutex();
  return *mutex;
}

// Line numbers of the <joint> elements by name, for messages. urdfdom keeps
// none, so the text is parsed again with tinyxml, only when a message needs
// a line (a model that loads is parsed by urdfdom, and by tinyxml for
// RefuseJointCycles only).
class UrdfLines {
 public:
  UrdfLines(const std::string& file, const std::string& text)
      : file_(file), text_(text) {}

  // "FILE:LINE" of the joint, or "FILE" when unknown.
  std::string OfJoint(const std::string& name) {
    if (!parsed_) {
      parsed_ = true;
      TiXmlDocument doc;
      doc.Parse(text_.c_str());
      const TiXmlElement* robot = doc.FirstChildElement("robot");
      for (const TiXmlElement* e =
               robot != nullptr ? robot->FirstChildElement("joint") : nullptr;
           e != nullptr; e = e->NextSiblingElement("joint")) {
        if (const char* joint = e->Attribute("name")) joint_[joint] = e->Row();
      }
    }
    auto it = joint_.find(name);
    return it == joint_.end() ? file_ : absl::StrCat(file_, ":", it->second);
  }

 private:
  const std::string& file_;
  const std::string& text_;
  bool parsed_ = false;
  std::map<std::string, int> joint_;
};

const char* JointTypeName(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
  }
  return "unknown";
}

struct Motion {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  Motion Then(const Motion& next) const {
    Motion out;
    out.rotation = rotation * next.rotation;
    out.translation_mm = translation_mm + rotation * next.translation_mm;
    return out;
  }
};

Motion FromUrdfPose(const urdf::Pose& pose) {
  Motion m;
  const urdf::Rotation& r = pose.rotation;
  m.rotation = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().matrix();
  m.translation_mm = 1000.0 * Eigen::Vector3d(pose.position.x, pose.position.y,
                                              pose.position.z);
  return m;
}

void LeavesBelow(const urdf::Link& link, std::vector<std::string>* leaves) {
  if (link.child_links.empty()) leaves->push_back(link.name);
  for (const urdf::LinkSharedPtr& child : link.child_links) {
    LeavesBelow(*child, leaves);
  }
}

absl::StatusOr<v1::RobotModel> ChainOfUrdf(const urdf::ModelInterface& urdf,
                                           const std::string& file,
                                           UrdfLines* lines,
                                           const RobotModelFileOptions& opt) {
  const urdf::LinkConstSharedPtr root = urdf.getRoot();
  if (root == nullptr) return Invalid(file, "URDF without a root link");
  urdf::LinkConstSharedPtr base = root;
  if (!opt.base_link.empty()) {
    base = urdf.getLink(opt.base_link);
    if (base == nullptr) {
      return Invalid(file, absl::StrCat("no link named '", opt.base_link,
                                        "' (the base link)"));
    }
  }
  urdf::LinkConstSharedPtr flange;
  if (!opt.flange_link.empty()) {
    flange = urdf.getLink(opt.flange_link);
    if (flange == nullptr) {
      return Invalid(file, absl::StrCat("no link named '", opt.flange_link,
                                        "' (the flange link)"));
    }
  } else {
    std::vector<std::string> leaves;
    LeavesBelow(*base, &leaves);
    if (leaves.size() != 1) {
      return Invalid(
          file, absl::StrCat("the tree below link '", base->name,
                             "' branches into ", leaves.size(), " leaf links (",
                             absl::StrJoin(leaves, ", "),
                             "); name the flange link (--flange-link)"));
    }
    flange = urdf.getLink(leaves.front());
  }
  // The joints from the flange up to the base.
  std::vector<urdf::JointConstSharedPtr> path;
  urdf::LinkConstSharedPtr link = flange;
  while (link != base) {
    if (link->parent_joint == nullptr) {
      return Invalid(file, absl::StrCat("link '", flange->name,
                                        "' (the flange) is not below link '",
                                        base->name, "' (the base)"));
    }
    path.push_back(link->parent_joint);
    link = urdf.getLink(link->parent_joint->parent_link_name);
    if (link == nullptr) return Invalid(file, "broken link tree");
  }
  if (path.empty()) {
    return Invalid(file, absl::StrCat("the base and the flange are the same "
                                      "link '",
                                      base->name, "'"));
  }

  v1::RobotModel model;
  model.set_name(urdf.getName());
  model.set_base_link(base->name);
  model.set_flange_link(flange->name);
  model.set_source(file);
  Motion pending;  // Fixed transforms since the last revolute joint.
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    const urdf::Joint& joint = **it;
    auto joint_where = [&] { return lines->OfJoint(joint.name); };
    const std::string label = absl::StrCat("joint '", joint.name, "'");
    if (joint.mimic != nullptr) {
      return Invalid(
          joint_where(),
          absl::StrCat(label, " mimics joint '", joint.mimic->joint_name,
                       "'; mimic joints are not supported "
                       "(give couplings instead)"));
    }
    const Motion origin = FromUrdfPose(joint.parent_to_joint_origin_transform);
    if (joint.type == urdf::Joint::FIXED) {
      pending = pending.Then(origin);
      continue;
    }
    if (joint.type != urdf::Joint::REVOLUTE &&
        joint.type != urdf::Joint::CONTINUOUS) {
      return Invalid(joint_where(),
                     absl::StrCat(label, " is ", JointTypeName(joint.type),
                                  "; only revolute, continuous and fixed "
                                  "joints are supported"));
    }
    const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
    if (!axis.allFinite() || axis.norm() < 1e-9) {
      return Invalid(joint_where(),
                     absl::StrCat(label, ": axis is not a direction"));
    }
    v1::RobotJoint* out = model.add_joints();
    out->set_name(joint.name);
    const Motion parent_from_joint = pending.Then(origin);
    SetTransform(parent_from_joint.rotation, parent_from_joint.translation_mm,
                 out->mutable_parent_from_joint());
    const Eigen::Vector3d unit = axis.normalized();
    out->set_axis_x(unit.x());
    out->set_axis_y(unit.y());
    out->set_axis_z(unit.z());
    if (joint.type == urdf::Joint::REVOLUTE) {
      if (joint.limits == nullptr) {
        return Invalid(joint_where(), absl::StrCat(label,
                                                   " is revolute without limits"
                                                   " (make it continuous)"));
      }
      const double lower = joint.limits->lower;
      const double upper = joint.limits->upper;
      if (!std::isfinite(lower) || !std::isfinite(upper) || !(lower < upper)) {
        return Invalid(
            joint_where(),
            absl::StrCat(label, " is revolute with limits [", lower, ", ",
                         upper,
                         "] rad, not an interval (give lower < upper, "
                         "or make the joint continuous)"));
      }
      out->mutable_limits()->set_lower_rad(lower);
      out->mutable_limits()->set_upper_rad(upper);
    }
    pending = Motion();
  }
  if (model.joints().empty()) {
    return Invalid(file,
                   absl::StrCat("no revolute joints between link '", base->name,
                                "' and link '", flange->name, "'"));
  }
  SetTransform(pending.rotation, pending.translation_mm,
               model.mutable_joint_from_flange());
  return model;
}

// ------------------------------------------------------------ DH table ----

absl::StatusOr<double> Required(const std::string& where, bool has,
                                double value, const char* key) {
  if (!has) return Invalid(where, absl::StrCat("missing '", key, "'"));
  if (!std::isfinite(value)) {
    return Invalid(where, absl::StrCat("'", key, "' is not a finite number"));
  }
  return value;
}

size_t FirstNonBlank(std::string_view text) {
  size_t i = 0;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") i = 3;
  while (i < text.size() && (text[i] == ' ' || text[i] == '\t' ||
                             text[i] == '\n' || text[i] == '\r')) {
    ++i;
  }
  return i;
}

// The joints' parent -> child links must form a tree, as urdfdom assumes. A
// cycle (a link that is its own parent or ancestor, or the child of two
// joints) is refused here, before
// urdfdom sees it: urdfdom links a model's links by shared_ptr, parent to
// child, and when it then refuses such a file (no root link) the cycle
// keeps them all alive, a leak per file (LeakSanitizer, found by
// fuzz/robot_model_fuzzer). OK for anything else, text that is not XML
// included: urdfdom's and tinyxml's messages say what is wrong with it.
absl::Status RefuseJointCycles(const std::string& file,
                               const std::string& text) {
  TiXmlDocument doc;
  doc.Parse(text.c_str());
  const TiXmlElement* robot =
      doc.Error() ? nullptr : doc.FirstChildElement("robot");
  if (robot == nullptr) return absl::OkStatus();
  struct ParentJoint {
    std::string parent;
    std::string joint;
    int row = 0;
  };
  std::map<std::string, ParentJoint> parent_of;  // by child link
  auto link_of = [](const TiXmlElement* joint, const char* which) {
    const TiXmlElement* e = joint->FirstChildElement(which);
    const char* link = e != nullptr ? e->Attribute("link") : nullptr;
    return link != nullptr ? std::string(link) : std::string();
  };
  for (const TiXmlElement* e = robot->FirstChildElement("joint"); e != nullptr;
       e = e->NextSiblingElement("joint")) {
    const std::string parent = link_of(e, "parent");
    const std::string child = link_of(e, "child");
    if (parent.empty() || child.empty()) continue;  // urdfdom says so.
    const char* name = e->Attribute("name");
    ParentJoint edge{parent, name != nullptr ? name : "", e->Row()};
    if (parent == child) {
      return Invalid(absl::StrCat(file, ":", edge.row),
                     absl::StrCat("joint '", edge.joint, "': link '", child,
                                  "' is its own parent"));
    }
    if (auto first = parent_of.find(child); first != parent_of.end()) {
      // urdfdom keeps the last parent and can be left with a cycle (link_2
      // below link_3 below link_2): refused here, the leak above too.
      return Invalid(
          absl::StrCat(file, ":", edge.row),
          absl::StrCat("joint '", edge.joint, "': link '", child,
                       "' is already the child of joint '", first->second.joint,
                       "' (line ", first->second.row,
                       "); a link has one parent (the links form a tree)"));
    }
    parent_of.emplace(child, std::move(edge));
  }
  for (const auto& [child, edge] : parent_of) {
    std::string link = edge.parent;
    for (size_t steps = 0; steps <= parent_of.size(); ++steps) {
      if (link == child) {
        return Invalid(absl::StrCat(file, ":", edge.row),
                       absl::StrCat("joint '", edge.joint, "': link '", child,
                                    "' is its own ancestor (the joints form "
                                    "a cycle)"));
      }
      auto up = parent_of.find(link);
      if (up == parent_of.end()) break;
      link = up->second.parent;
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<v1::RobotModel> ParseUrdfModel(
    std::string_view xml, std::string_view file_name,
    const RobotModelFileOptions& options) {
  const std::string file(file_name);
  // Text first: tinyxml 2.6.2 (under urdfdom, UrdfLines and
  // RefuseJointCycles) trusts a UTF-8 lead byte's length, so a cut-short
  // sequence at the end makes it read past the text (AddressSanitizer,
  // found by fuzz/robot_model_fuzzer); a NUL byte would silently end it.
  bool is_nul = false;
  if (const size_t bad = text::FirstNonTextByte(xml, &is_nul);
      bad != std::string_view::npos) {
    return Invalid(absl::StrCat(file, ":", text::LineOfOffset(xml, bad)),
                   absl::StrCat("not a text URDF file (",
                                is_nul ? "NUL byte" : "invalid UTF-8",
                                " at byte ", bad, "); save it as UTF-8 text"));
  }
  const std::string text(xml);
  if (absl::Status cycles = RefuseJointCycles(file, text); !cycles.ok()) {
    return cycles;
  }
  urdf::ModelInterfaceSharedPtr urdf;
  UrdfMessages messages;
  std::string exception;
  {
    std::lock_guard<std::mutex> lock(UrdfMutex());
    console_bridge::useOutputHandler(&messages);
    try {
      urdf = urdf::parseURDF(text);
    } catch (const std::exception& e) {
      exception = e.what();
    }
    console_bridge::restorePreviousOutputHandler();
  }
  if (urdf == nullptr) {
    // XML errors with their line and column, from tinyxml (urdfdom's own
    // message has neither).
    TiXmlDocument doc;
    doc.Parse(text.c_str());
    if (doc.Error()) {
      return Invalid(
          absl::StrCat(file, ":", doc.ErrorRow(), ":", doc.ErrorCol()),
          absl::StrCat("not valid XML: ", doc.ErrorDesc()));
    }
    if (doc.FirstChildElement("robot") == nullptr) {
      return Invalid(file, "not a URDF file (no <robot> element)");
    }
    std::vector<std::string> why = messages.messages();
    if (!exception.empty()) why.push_back(exception);
    return Invalid(file, absl::StrCat("not a valid URDF: ",
                                      why.empty() ? std::string("urdfdom "
                                                                "refused it")
                                                  : absl::StrJoin(why, "; ")));
  }
  UrdfLines lines(file, text);
  return ChainOfUrdf(*urdf, file, &lines, options);
}

absl::StatusOr<v1::RobotModel> DhTableToRobotModel(const v1::DhTable& table,
                                                   std::string_view file_name) {
  const std::string file(file_name);
  const bool mdh = table.convention() == "mdh";
  if (!mdh && table.convention() != "dh") {
    return Invalid(file, absl::StrCat("convention: '", table.convention(),
                                      "', expected dh or mdh"));
  }
  double mm_per_unit;
  if (table.length_unit() == "m") {
    mm_per_unit = 1000.0;
  } else if (table.length_unit() == "mm") {
    mm_per_unit = 1.0;
  } else {
    return Invalid(file, absl::StrCat("length_unit: '", table.length_unit(),
                                      "', expected m or mm"));
  }
  double rad_per_unit;
  if (table.angle_unit() == "deg") {
    rad_per_unit = kDegToRad;
  } else if (table.angle_unit() == "rad") {
    rad_per_unit = 1.0;
  } else {
    return Invalid(file, absl::StrCat("angle_unit: '", table.angle_unit(),
                                      "', expected deg or rad"));
  }
  if (table.joints().empty()) return Invalid(file, "joints: none given");

  v1::RobotModel model;
  model.set_name(table.name());
  model.set_source(file);
  // The fixed part of the previous DH link (dh), applied before this joint.
  Eigen::Matrix3d pending_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d pending_translation = Eigen::Vector3d::Zero();
  for (int i = 0; i < table.joints_size(); ++i) {
    const v1::DhJoint& j = table.joints(i);
    const std::string where = absl::StrCat(file, ": joints[", i, "]");
    absl::StatusOr<double> a = Required(where, j.has_a(), j.a(), "a");
    if (!a.ok()) return a.status();
    absl::StatusOr<double> d = Required(where, j.has_d(), j.d(), "d");
    if (!d.ok()) return d.status();
    absl::StatusOr<double> alpha =
        Required(where, j.has_alpha(), j.alpha(), "alpha");
    if (!alpha.ok()) return alpha.status();
    if (!std::isfinite(j.theta_offset())) {
      return Invalid(where, "'theta_offset' is not a finite number");
    }
    const double sign = j.has_sign() ? j.sign() : 1.0;
    if (sign != 1.0 && sign != -1.0) {
      return Invalid(where, absl::StrCat("'sign' is ", sign,
                                         ", expected 1 "
                                         "or -1"));
    }
    if (j.has_lower() != j.has_upper()) {
      return Invalid(where, "give both 'lower' and 'upper' or neither");
    }
    const double a_mm = *a * mm_per_unit;
    const double d_mm = *d * mm_per_unit;
    const Eigen::Matrix3d rx =
        Eigen::AngleAxisd(*alpha * rad_per_unit, Eigen::Vector3d::UnitX())
            .toRotationMatrix();
    v1::RobotJoint* out = model.add_joints();
    out->set_name(absl::StrCat("joint_", i + 1));
    if (mdh) {
      // A_i = Rx(alpha) Tx(a) Rz(theta) Tz(d) = [Rx(alpha) Tx(a) Tz(d)]
      // Rz(theta): Tz and Rz commute.
      SetTransform(rx, rx * Eigen::Vector3d(a_mm, 0.0, d_mm),
                   out->mutable_parent_from_joint());
    } else {
      // A_i = Rz(theta) [Tz(d) Tx(a) Rx(alpha)]: the bracket is the next
      // joint's parent_from_joint.
      SetTransform(pending_rotation, pending_translation,
                   out->mutable_parent_from_joint());
      pending_rotation = rx;
      pending_translation = Eigen::Vector3d(a_mm, 0.0, d_mm);
    }
    // theta = sign q + offset about z == q + sign offset about sign z.
    out->set_axis_z(sign);
    out->set_offset_rad(sign * j.theta_offset() * rad_per_unit);
    if (j.has_lower()) {
      if (!std::isfinite(j.lower()) || !std::isfinite(j.upper()) ||
          !(j.lower() <= j.upper())) {
        return Invalid(where, "'lower' and 'upper' are not an interval");
      }
      out->mutable_limits()->set_lower_rad(j.lower() * rad_per_unit);
      out->mutable_limits()->set_upper_rad(j.upper() * rad_per_unit);
    }
  }
  SetTransform(pending_rotation, pending_translation,
               model.mutable_joint_from_flange());
  for (int c = 0; c < table.couplings_size(); ++c) {
    const v1::JointCoupling& coupling = table.couplings(c);
    const int n = table.joints_size();
    if (coupling.joint_number() < 1 || coupling.joint_number() > n ||
        coupling.source_joint_number() < 1 ||
        coupling.source_joint_number() > n ||
        coupling.joint_number() == coupling.source_joint_number() ||
        !std::isfinite(coupling.factor())) {
      return Invalid(
          absl::StrCat(file, ": couplings[", c, "]"),
          absl::StrCat("joint_number ", coupling.joint_number(),
                       ", source_joint_number ", coupling.source_joint_number(),
                       ", factor ", coupling.factor(),
                       ": expected two different joints of 1..", n,
                       " and a finite factor"));
    }
    *model.add_couplings() = coupling;
  }
  return model;
}

absl::StatusOr<v1::RobotModel> ParseDhTableJson(std::string_view json,
                                                std::string_view file_name) {
  v1::DhTable table;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      std::string(json), &table, options);
  if (!status.ok()) {
    // The parser's message may go on with an excerpt of the text on more
    // lines; the first line says what is wrong.
    std::string message(status.message());
    message = message.substr(0, message.find('\n'));
    return Invalid(
        std::string(file_name),
        absl::StrCat("not a DH table (JSON of FORMAT.md): ", message));
  }
  return DhTableToRobotModel(table, file_name);
}

absl::StatusOr<v1::RobotModel> ParseRobotModel(
    std::string_view text, std::string_view file_name,
    const RobotModelFileOptions& options) {
  const size_t first = FirstNonBlank(text);
  if (first < text.size() && text[first] == '<') {
    return ParseUrdfModel(text, file_name, options);
  }
  if (first < text.size() && text[first] == '{') {
    if (!options.base_link.empty() || !options.flange_link.empty()) {
      return Invalid(std::string(file_name),
                     "a DH table runs from its base to its flange; base and "
                     "flange link names apply to URDF models only");
    }
    return ParseDhTableJson(text, file_name);
  }
  return Invalid(std::string(file_name),
                 "not a robot model (expected a URDF document '<robot ...>' "
                 "or a DH table in JSON '{...}')");
}

absl::StatusOr<v1::RobotModel> ReadRobotModelFile(
    const std::string& path, const RobotModelFileOptions& options) {
  auto read_error = [&path](int error_number) {
    return absl::Status(absl::ErrnoToStatusCode(error_number),
                        absl::StrCat("cannot read robot model ", path, ": ",
                                     std::strerror(error_number)));
  };
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return read_error(errno);
  std::string text;
  char buffer[16384];
  int error_number = 0;
  while (true) {
    const ssize_t n = read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) error_number = errno;
    if (n <= 0) break;
    text.append(buffer, static_cast<size_t>(n));
  }
  close(fd);
  if (error_number != 0) return read_error(error_number);
  if (text.find('\0') != std::string::npos) {
    return Invalid(path, "not a text file (NUL byte)");
  }
  return ParseRobotModel(text, path, options);
}

}  // namespace tcpcal
