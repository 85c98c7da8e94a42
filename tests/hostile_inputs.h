// The hostile problems the tests send locally and through a real server: the
// issue's crash inputs (pin.x = 1e308 with Tukey, positions near 1e300,
// sigma 1e155, one row at x = 1e20) and their like for every field that
// carries a magnitude. Each is four_point.csv's problem with one thing
// changed, and each must be refused at the engine edge with a message that
// starts with the field it names (engine/convert.cc, solver/limits.h),
// whatever the loss and formulation.
#ifndef TCPCAL_TESTS_HOSTILE_INPUTS_H_
#define TCPCAL_TESTS_HOSTILE_INPUTS_H_

#include <functional>
#include <string>
#include <vector>

#include "tcpcal/v1/calibration.pb.h"

namespace tcpcal::testing {

// four_point.csv (r1/gripper): four approaches, quaternions.
inline v1::Problem FourPointProblem() {
  static const double kPoses[4][7] = {
      {739.398947, -51.832408, 284.668363, 0.136292113, -0.983374494,
       0.118405795, 0.019471305},
      {745.586210, 14.790051, 261.938337, 0.126552297, 0.924462922, 0.290412070,
       -0.212164211},
      {690.193923, -85.937798, 273.442026, 0.200504499, -0.059221047,
       0.977408651, -0.031034552},
      {764.028129, -49.434285, 280.243547, 0.123183883, 0.092396979,
       -0.975019351, 0.160080589},
  };
  v1::Problem problem;
  problem.set_robot("r1");
  problem.set_tool("gripper");
  for (const auto& p : kPoses) {
    v1::Pose* pose = problem.add_poses();
    pose->mutable_position()->set_x(p[0]);
    pose->mutable_position()->set_y(p[1]);
    pose->mutable_position()->set_z(p[2]);
    v1::Quaternion* q = pose->mutable_quaternion();
    q->set_w(p[3]);
    q->set_x(p[4]);
    q->set_y(p[5]);
    q->set_z(p[6]);
  }
  return problem;
}

// Four poses of a 6-joint arm given as joints, with the arm's model inline:
// joints about z, y, y, x, y, x, links of 300 mm along x (continuous
// joints: no limits).
inline v1::Problem JointProblem() {
  v1::Problem problem;
  problem.set_robot("arm");
  problem.set_tool("gun");
  v1::RobotModel* model = problem.mutable_robot_model();
  const int axes[6] = {2, 1, 1, 0, 1, 0};
  for (int j = 0; j < 6; ++j) {
    v1::RobotJoint* joint = model->add_joints();
    joint->set_name("j" + std::to_string(j + 1));
    joint->mutable_parent_from_joint()->set_x_mm(j == 0 ? 0.0 : 300.0);
    joint->set_axis_x(axes[j] == 0);
    joint->set_axis_y(axes[j] == 1);
    joint->set_axis_z(axes[j] == 2);
  }
  const double q[4][6] = {{0.1, -0.4, 0.6, 0.2, 0.5, 0.0},
                          {0.0, -0.5, 0.7, -0.3, 0.4, 1.0},
                          {0.2, -0.3, 0.5, 0.4, 0.7, -1.2},
                          {-0.1, -0.4, 0.8, 0.0, 0.2, 2.0}};
  for (const auto& row : q) {
    v1::Pose* pose = problem.add_poses();
    for (double v : row) pose->add_joints(v);
  }
  return problem;
}

struct HostileCase {
  std::string name;
  v1::Problem problem;
  // The refusal's message starts with this (the field).
  std::string field;
  // Whether the solver, given the same numbers past the edge, has a
  // magnitude of its own to refuse: false where the edge's conversion is
  // the only check (an orientation, joints, a CAD sigma whose square
  // underflows to 0, "no prior").
  bool solver_refuses = true;
};

// Every loss of the API, the unspecified default (Cauchy) included.
inline std::vector<v1::Loss> AllLosses() {
  return {v1::LOSS_UNSPECIFIED, v1::LOSS_NONE,    v1::LOSS_HUBER,
          v1::LOSS_CAUCHY,      v1::LOSS_SOFT_L1, v1::LOSS_TUKEY};
}

inline std::vector<v1::Formulation> AllFormulations() {
  return {v1::FORMULATION_PIVOT, v1::FORMULATION_PAIRWISE};
}

inline std::vector<HostileCase> HostileCases() {
  std::vector<HostileCase> cases;
  auto add = [&cases](std::string name, std::string field,
                      const std::function<void(v1::Problem*)>& change,
                      bool solver_refuses = true) {
    HostileCase c{std::move(name), FourPointProblem(), std::move(field),
                  solver_refuses};
    change(&c.problem);
    cases.push_back(std::move(c));
  };
  // The four.
  add("pin.x = 1e308", "pin.x: 1e+308 mm is beyond",
      [](v1::Problem* p) { p->mutable_pin()->set_x(1e308); });
  add("positions near 1e300", "poses[0].position.x: 1e+300 mm is beyond",
      [](v1::Problem* p) {
        for (int i = 0; i < p->poses_size(); ++i) {
          p->mutable_poses(i)->mutable_position()->set_x(1e300 * (1 + i));
        }
      });
  add("sigma 1e155", "options.sigma_mm: 1e+155 mm is outside",
      [](v1::Problem* p) { p->mutable_options()->set_sigma_mm(1e155); });
  add("one row at x = 1e20", "poses[2].position.x: 1e+20 mm is beyond",
      [](v1::Problem* p) {
        p->mutable_poses(2)->mutable_position()->set_x(1e20);
      });
  // Their like, field by field.
  add("pin.z = -1e6", "pin.z: -1e+06 mm is beyond",
      [](v1::Problem* p) { p->mutable_pin()->set_z(-1e6); });
  add("pin.y = 1e-320 beside x = 1e300", "pin.x: 1e+300 mm is beyond",
      [](v1::Problem* p) {
        p->mutable_pin()->set_x(1e300);
        p->mutable_pin()->set_y(1e-320);
      });
  add("position.z = -DBL_MAX", "poses[1].position.z: -1.79769e+308 mm",
      [](v1::Problem* p) {
        p->mutable_poses(1)->mutable_position()->set_z(-1.7976931348623157e308);
      });
  add("sigma 1e-300", "options.sigma_mm: 1e-300 mm is outside",
      [](v1::Problem* p) { p->mutable_options()->set_sigma_mm(1e-300); });
  add("sigma denormal", "options.sigma_mm: 4.94066e-324 mm is outside",
      [](v1::Problem* p) { p->mutable_options()->set_sigma_mm(5e-324); });
  add("loss scale 1e300", "options.loss_scale_mm: 1e+300 mm is outside",
      [](v1::Problem* p) { p->mutable_options()->set_loss_scale_mm(1e300); });
  add("loss scale 1e-200", "options.loss_scale_mm: 1e-200 mm is outside",
      [](v1::Problem* p) { p->mutable_options()->set_loss_scale_mm(1e-200); });
  add("negative loss scale", "options.loss_scale_mm: -3 mm is outside",
      [](v1::Problem* p) { p->mutable_options()->set_loss_scale_mm(-3); });
  add("outlier threshold 1e-300",
      "options.outlier_threshold_sigma: 1e-300 is outside", [](v1::Problem* p) {
        p->mutable_options()->set_outlier_threshold_sigma(1e-300);
      });
  add("outlier threshold 1e300",
      "options.outlier_threshold_sigma: 1e+300 is outside", [](v1::Problem* p) {
        p->mutable_options()->set_outlier_threshold_sigma(1e300);
      });
  add("CAD prior at 1e300", "cad_tcp.tcp.y: 1e+300 mm is beyond",
      [](v1::Problem* p) {
        p->mutable_cad_tcp()->mutable_tcp()->set_y(1e300);
        p->mutable_cad_tcp()->set_sigma_mm(1.0);
      });
  add(
      "CAD prior sigma 1e-200", "cad_tcp.sigma_mm: 1e-200 mm is outside",
      [](v1::Problem* p) {
        p->mutable_cad_tcp()->mutable_tcp()->set_z(114.0);
        p->mutable_cad_tcp()->set_sigma_mm(1e-200);
      },
      false);
  add("CAD prior sigma 1e200", "cad_tcp.sigma_mm: 1e+200 mm is outside",
      [](v1::Problem* p) {
        p->mutable_cad_tcp()->mutable_tcp()->set_z(114.0);
        p->mutable_cad_tcp()->set_sigma_mm(1e200);
      });
  add("reference TCP at 1e300", "reference_tcp.x: 1e+300 mm is beyond",
      [](v1::Problem* p) {
        p->mutable_poses(0)->set_role(v1::POSE_ROLE_REFERENCE);
        p->mutable_reference_tcp()->set_x(1e300);
      });
  add("reference covariance 1e300", "reference_tcp_covariance[0]: 1e+300",
      [](v1::Problem* p) {
        p->mutable_poses(0)->set_role(v1::POSE_ROLE_REFERENCE);
        p->mutable_reference_tcp()->set_z(250.0);
        for (int i = 0; i < 9; ++i) {
          p->add_reference_tcp_covariance(i % 4 == 0 ? 1e300 : 0.0);
        }
      });
  add("reference covariance not symmetric",
      "reference_tcp_covariance: not symmetric", [](v1::Problem* p) {
        p->mutable_poses(0)->set_role(v1::POSE_ROLE_REFERENCE);
        p->mutable_reference_tcp()->set_z(250.0);
        for (double c : {1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) {
          p->add_reference_tcp_covariance(c);
        }
      });
  add("reference covariance negative",
      "reference_tcp_covariance: not positive semi-definite",
      [](v1::Problem* p) {
        p->mutable_poses(0)->set_role(v1::POSE_ROLE_REFERENCE);
        p->mutable_reference_tcp()->set_z(250.0);
        for (double c : {1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0}) {
          p->add_reference_tcp_covariance(c);
        }
      });
  // Orientations: sin and cos of a 1e241 rad angle are noise, and the
  // rotation vector's norm overflows (rotation.cc gave a NaN rotation).
  add(
      "rotation vector 1e241 rad", "poses[1].rotation_vector: rotation vector",
      [](v1::Problem* p) {
        v1::Vector3* v = p->mutable_poses(1)->mutable_rotation_vector();
        v->set_x(1e241);
        v->set_y(1e241);
        v->set_z(-1e241);
      },
      false);
  add(
      "KUKA A 1e300 deg", "poses[0].kuka_abc: a = 1e+300 deg is beyond",
      [](v1::Problem* p) {
        v1::KukaAbc* abc = p->mutable_poses(0)->mutable_kuka_abc();
        abc->set_a(1e300);
      },
      false);
  add(
      "FANUC R -1e20 deg", "poses[3].fanuc_wpr: r = -1e+20 deg is beyond",
      [](v1::Problem* p) {
        v1::FanucWpr* wpr = p->mutable_poses(3)->mutable_fanuc_wpr();
        wpr->set_r(-1e20);
      },
      false);
  add(
      "matrix of 1e200", "poses[2].matrix: not a rotation matrix",
      [](v1::Problem* p) {
        v1::RotationMatrix* m = p->mutable_poses(2)->mutable_matrix();
        for (int i = 0; i < 9; ++i) m->add_m(i % 2 == 0 ? 1e200 : -1e200);
      },
      false);
  add("quaternion of 1e300", "poses[0].quaternion: quaternion norm inf",
      [](v1::Problem* p) {
        p->mutable_poses(0)->mutable_quaternion()->set_w(1e300);
      });
  // Joints and robot models.
  auto add_joint = [&cases](std::string name, std::string field,
                            const std::function<void(v1::Problem*)>& change) {
    HostileCase c{std::move(name), JointProblem(), std::move(field), false};
    change(&c.problem);
    cases.push_back(std::move(c));
  };
  add_joint("joint value 1e300 rad", "poses[1].joints[5]: 1e+300 rad is beyond",
            [](v1::Problem* p) { p->mutable_poses(1)->set_joints(5, 1e300); });
  add_joint("coupled joint value 1e300 rad",
            "poses[0].joints[2]: 1e+300 rad after couplings is beyond",
            [](v1::Problem* p) {
              v1::JointCoupling* c = p->mutable_robot_model()->add_couplings();
              c->set_joint_number(3);
              c->set_source_joint_number(2);
              c->set_factor(-1e300 / 0.4);
            });
  add_joint("link at 1e300 mm",
            "robot_model.joints[3].parent_from_joint.x_mm: 1e+300 mm is beyond",
            [](v1::Problem* p) {
              p->mutable_robot_model()
                  ->mutable_joints(3)
                  ->mutable_parent_from_joint()
                  ->set_x_mm(1e300);
            });
  add_joint(
      "joint offset 1e300 rad",
      "robot_model.joints[0].offset_rad: 1e+300 rad is beyond",
      [](v1::Problem* p) {
        p->mutable_robot_model()->mutable_joints(0)->set_offset_rad(1e300);
      });
  add_joint(
      "a chain longer than the world",
      "poses[0]: the robot model puts the flange at", [](v1::Problem* p) {
        v1::RobotModel* model = p->mutable_robot_model();
        for (int j = 1; j < 6; ++j) {
          model->mutable_joints(j)->mutable_parent_from_joint()->set_x_mm(9e4);
        }
      });
  return cases;
}

// The same problem with the options' loss and formulation set.
inline v1::Problem WithLossAndFormulation(v1::Problem problem, v1::Loss loss,
                                          v1::Formulation formulation) {
  problem.mutable_options()->set_loss(loss);
  problem.mutable_options()->set_formulation(formulation);
  return problem;
}

}  // namespace tcpcal::testing

#endif  // TCPCAL_TESTS_HOSTILE_INPUTS_H_
