#include "fuzz/fuzz_checks.h"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "absl/strings/str_cat.h"
#include "glog/logging.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/reflection.h"
#include "google/protobuf/stubs/logging.h"

namespace tcpcal::fuzz {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

void QuietLibraries() {
  google::protobuf::SetLogHandler(nullptr);
  FLAGS_minloglevel = google::GLOG_FATAL;
}

void Fail(const std::string& what) {
  std::fprintf(stderr, "tcpcal fuzz check failed: %s\n", what.c_str());
  std::abort();
}

std::string FirstNonFiniteField(const Message& message) {
  const Reflection* reflection = message.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  reflection->ListFields(message, &fields);
  for (const FieldDescriptor* field : fields) {
    if (field->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) {
      if (field->is_repeated()) {
        for (int i = 0; i < reflection->FieldSize(message, field); ++i) {
          const double v = reflection->GetRepeatedDouble(message, field, i);
          if (!std::isfinite(v)) {
            return absl::StrCat(field->name(), "[", i, "] = ", v);
          }
        }
      } else {
        const double v = reflection->GetDouble(message, field);
        if (!std::isfinite(v)) return absl::StrCat(field->name(), " = ", v);
      }
    } else if (field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (field->is_repeated()) {
        for (int i = 0; i < reflection->FieldSize(message, field); ++i) {
          const std::string inner = FirstNonFiniteField(
              reflection->GetRepeatedMessage(message, field, i));
          if (!inner.empty()) {
            return absl::StrCat(field->name(), "[", i, "].", inner);
          }
        }
      } else {
        const std::string inner =
            FirstNonFiniteField(reflection->GetMessage(message, field));
        if (!inner.empty()) return absl::StrCat(field->name(), ".", inner);
      }
    }
  }
  return "";
}

void CheckResult(const v1::Result& result) {
  const std::string non_finite = FirstNonFiniteField(result);
  if (!non_finite.empty()) {
    Fail(absl::StrCat("result (", v1::Status_Name(result.status()), ": ",
                      result.message(), ") has ", non_finite));
  }
  switch (result.status()) {
    case v1::STATUS_OK:
      if (!result.has_tcp()) Fail("an OK result without a TCP");
      break;
    case v1::STATUS_UNDERDETERMINED:
    case v1::STATUS_INVALID_INPUT:
    case v1::STATUS_FAILED:
      if (result.message().empty()) {
        Fail(absl::StrCat(v1::Status_Name(result.status()),
                          " without a message"));
      }
      if (result.has_tcp()) {
        Fail(absl::StrCat(v1::Status_Name(result.status()), " with a TCP"));
      }
      break;
    default:
      Fail(absl::StrCat("result status ", result.status()));
  }
}

void CheckPose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position,
               const std::string& what) {
  if (!rotation.allFinite() || !position.allFinite()) {
    Fail(what + ": a pose that is not finite");
  }
  const double orthonormality =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity())
          .cwiseAbs()
          .maxCoeff();
  if (!(orthonormality <= 1e-6) ||
      !(std::abs(rotation.determinant() - 1.0) <= 1e-6)) {
    Fail(what + ": a rotation that is not one");
  }
}

}  // namespace tcpcal::fuzz
