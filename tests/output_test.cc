// The CLI's renderings of results.
#include "cli/output.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/timestamp.pb.h>
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "cli/json.h"
#include "cli/library_output.h"
#include "engine/convert.h"
#include "io/approach_log.h"
#include "tcpcal/v1/service.pb.h"
#include "tcpcal/v1/tool_library.pb.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);

// Every problem of the shared datasets (and the bad ones that parse), so
// that every status and field shape is in the batch: the tool frames of
// frame/ too.
v1::BatchResponse EveryResult() {
  v1::BatchResponse response;
  for (const fs::path& folder :
       {kDatasets, kDatasets / "bad", kDatasets / "real", kDatasets / "frame",
        kDatasets / "frame" / "bad"}) {
    for (const auto& entry : fs::directory_iterator(folder)) {
      if (entry.path().extension() != ".csv") continue;
      absl::StatusOr<ApproachLog> log = ReadApproachLog(entry.path().string());
      if (!log.ok()) continue;
      for (const LogProblem& p : log->problems) {
        *response.add_results() =
            p.errors.empty() ? SolveProblem(p.problem)
                             : InvalidInputResult(p.problem, p.errors.front());
      }
    }
  }
  return response;
}

TEST(BatchToJson, PrintsTheSameBytesAsProtobufsPrinter) {
  const v1::BatchResponse response = EveryResult();
  ASSERT_GT(response.results_size(), 300);
  bool statuses[v1::Status_ARRAYSIZE] = {};
  for (const v1::Result& r : response.results()) statuses[r.status()] = true;
  EXPECT_TRUE(statuses[v1::STATUS_OK]);
  EXPECT_TRUE(statuses[v1::STATUS_UNDERDETERMINED]);
  EXPECT_TRUE(statuses[v1::STATUS_INVALID_INPUT]);
  bool frame_statuses[v1::Status_ARRAYSIZE] = {};
  for (const v1::Result& r : response.results()) {
    if (r.has_tool_frame()) frame_statuses[r.tool_frame().status()] = true;
  }
  EXPECT_TRUE(frame_statuses[v1::STATUS_OK]);
  EXPECT_TRUE(frame_statuses[v1::STATUS_UNDERDETERMINED]);
  std::string error;
  const std::string expected = ProtobufJson(response, &error);
  ASSERT_EQ(error, "");
  EXPECT_EQ(ToJson(response), expected);
  EXPECT_EQ(BatchToJson(response, 2), expected);
  EXPECT_EQ(BatchToJson(response, 1), expected);
  // Above the size where BatchToJson prints on several threads.
  v1::BatchResponse many;
  while (many.results_size() < 1500) {
    for (const v1::Result& r : response.results()) *many.add_results() = r;
  }
  const std::string expected_many = ProtobufJson(many, &error);
  EXPECT_EQ(BatchToJson(many, 2), expected_many);
  EXPECT_EQ(BatchToJson(many, 1), expected_many);
}

TEST(BatchToJson, SmallAndEmptyBatchesToo) {
  v1::BatchResponse response = EveryResult();
  response.mutable_results()->DeleteSubrange(3, response.results_size() - 3);
  std::string error;
  EXPECT_EQ(BatchToJson(response, 2), ProtobufJson(response, &error));
  response.clear_results();
  EXPECT_EQ(BatchToJson(response, 2), ProtobufJson(response, &error));
  EXPECT_EQ(ToJson(response), "{\n \"results\": []\n}\n");
}

// Every line of text (the table's lines must stay readable).
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

v1::Result OkResult(double x, double y, double z) {
  v1::Result r;
  r.set_robot("r1");
  r.set_tool("gripper");
  r.set_status(v1::STATUS_OK);
  r.mutable_tcp()->set_x(x);
  r.mutable_tcp()->set_y(y);
  r.mutable_tcp()->set_z(z);
  for (int i = 0; i < 9; ++i) r.add_tcp_covariance(i % 4 == 0 ? 1e-3 : 0.0);
  r.mutable_tcp_stddev_mm()->set_x(0.0316);
  r.mutable_tcp_stddev_mm()->set_y(0.0316);
  r.mutable_tcp_stddev_mm()->set_z(0.0316);
  r.set_rms_residual_mm(0.07);
  r.set_max_residual_mm(0.12);
  r.set_pose_count(20000);
  return r;
}

TEST(ToTable, UnitsInEveryHeaderAndOneFixedFormatPerColumn) {
  v1::BatchResponse response;
  *response.add_results() = OkResult(3937, -10620.123, 0.5);
  *response.add_results() = OkResult(-0.00001, 1e-7, 123456.78);
  const std::vector<std::string> lines = Lines(ToTable(response));
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines[0],
            "robot  tool     status     x [mm]       y [mm]       z [mm]  sd x "
            "[mm]  sd y [mm]  sd z [mm]  rms [mm]  max [mm]  poses  outliers");
  EXPECT_EQ(
      lines[1],
      "r1     gripper  OK      3937.0000  -10620.1230       0.5000     "
      "0.0316     0.0316     0.0316    0.0700    0.1200  20000         0");
  EXPECT_EQ(
      lines[2],
      "r1     gripper  OK         0.0000       0.0000  123456.7800     "
      "0.0316     0.0316     0.0316    0.0700    0.1200  20000         0");
  const std::string table = ToTable(response);
  EXPECT_EQ(table.find("e+"), std::string::npos) << table;
  EXPECT_NE(table.find("(sd: standard deviation"), std::string::npos);
}

TEST(ToTable, ManyOutliersGiveTheCountAndTheFirstOnes) {
  v1::BatchResponse response;
  v1::Result& r = *response.add_results() = OkResult(1, 2, 3);
  // Runs and single poses: 5-9, 11, 20-21, then 413 scattered ones.
  for (int i : {5, 6, 7, 8, 9, 11, 20, 21}) r.add_outliers(i);
  for (int i = 0; i < 408; ++i) r.add_outliers(100 + 3 * i);
  const std::string table = ToTable(response);
  std::string line;
  for (const std::string& l : Lines(table)) {
    if (l.find("outlier poses") != std::string::npos) line = l;
  }
  EXPECT_EQ(line,
            "  outlier poses (416): 5-9, 11, 20, 21, 100, 103, 106, 109, 112, "
            "115, 118, 121, 124, ... (399 more; --format json lists every "
            "one)");
  for (const std::string& l : Lines(table)) EXPECT_LE(l.size(), 130u) << l;
}

// A result with a tool frame: A, B, C and the standard deviations about
// the tool's axes, "free" about an unobservable one.
v1::ToolFrame Frame(bool five_d) {
  v1::ToolFrame f;
  f.set_status(five_d ? v1::STATUS_UNDERDETERMINED : v1::STATUS_OK);
  f.set_message(five_d ? "only the tool's z axis is taught" : "determined");
  f.mutable_rotation()->set_w(1.0);
  f.mutable_kuka_abc()->set_a(-86.05127);
  f.mutable_kuka_abc()->set_b(-35.02431);
  f.mutable_kuka_abc()->set_c(153.88687);
  for (double sd : {0.05477, 0.02441, 0.02502}) f.add_rotation_stddev_deg(sd);
  if (five_d) f.add_unobservable_rotation_axes()->set_z(1.0);
  return f;
}

TEST(ToTable, ToolFramesInASecondTableOnlyWhenThereAreAny) {
  v1::BatchResponse response;
  *response.add_results() = OkResult(1, 2, 3);
  v1::Result& five_d = *response.add_results() = OkResult(4, 5, 6);
  five_d.set_tool("nozzle");
  const std::string tcp_only = ToTable(response);
  EXPECT_EQ(tcp_only.find("frame"), std::string::npos) << tcp_only;
  *response.mutable_results(0)->mutable_tool_frame() = Frame(false);
  *response.mutable_results(1)->mutable_tool_frame() = Frame(true);
  const std::string table = ToTable(response);
  ASSERT_EQ(table.substr(0, tcp_only.size()), tcp_only);
  const std::vector<std::string> lines = Lines(table.substr(tcp_only.size()));
  ASSERT_GE(lines.size(), 4u) << table;
  EXPECT_EQ(lines[0], "");
  EXPECT_EQ(lines[1],
            "robot  tool     frame             A [deg]   B [deg]   C [deg]  sd "
            "rx [deg]  sd ry [deg]  sd rz [deg]");
  EXPECT_EQ(lines[2],
            "r1     gripper  OK               -86.0513  -35.0243  153.8869     "
            "  0.0548       0.0244       0.0250");
  EXPECT_EQ(lines[3],
            "r1     nozzle   UNDERDETERMINED  -86.0513  -35.0243  153.8869     "
            "  0.0548       0.0244         free");
  EXPECT_NE(table.find("r1/nozzle: OK: \n  tool frame: UNDERDETERMINED: only "
                       "the tool's z axis is taught\n  rotation not "
                       "determined about (0.0000, 0.0000, 1.0000) (tool "
                       "frame)\n"),
            std::string::npos)
      << table;
  EXPECT_EQ(table.find("r1/gripper:"), std::string::npos) << table;
}

v1::ToolRecord Record(int revision, double drift_sigmas, bool over) {
  v1::ToolRecord r;
  r.set_robot("cell7");
  r.set_tool("torch");
  r.set_revision(revision);
  r.set_kind(v1::RECORD_KIND_CALIBRATION);
  r.set_saved_at_us(1700000000000000 + revision);
  r.mutable_tcp()->set_x(22.1449);
  r.mutable_tcp()->set_y(9.0857);
  r.mutable_tcp()->set_z(10620.1);
  for (int i = 0; i < 9; ++i) r.add_tcp_covariance(i == 8 ? 0.0081 : 0.0025);
  r.set_rms_residual_mm(0.2638);
  r.set_pose_count(12);
  if (revision > 1) {
    v1::Drift* d = r.mutable_drift();
    d->set_has_previous(true);
    d->set_previous_revision(revision - 1);
    d->set_distance_mm(0.412);
    d->set_sigmas(drift_sigmas);
    d->set_exceeds_limit(over);
  }
  return r;
}

TEST(ToolTable, SpellsOutItsColumnsAndDriftInSigma) {
  const std::string list = cli::ToolTable({Record(1, 0, false)}, false);
  const std::vector<std::string> lines = Lines(list);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(
      lines[0],
      "robot  tool   rev  kind          x [mm]  y [mm]      z [mm]  max sd "
      "[mm]  rms [mm]  poses  saved (UTC)          note");
  EXPECT_EQ(lines[1],
            "cell7  torch    1  calibration  22.1449  9.0857  10620.1000       "
            "0.0900    0.2638     12  2023-11-14 22:13:20");
  EXPECT_NE(list.find("(max sd: the largest of the TCP's standard deviations"),
            std::string::npos)
      << list;
  const std::string history =
      cli::ToolTable({Record(1, 0, false), Record(2, 17.04, true)}, true);
  EXPECT_NE(history.find("0.412 mm, 17.0 sigma (over the limit)"),
            std::string::npos)
      << history;
  EXPECT_EQ(history.find("17.0s"), std::string::npos) << history;
  EXPECT_NE(history.find("drift: the TCP's move from the previous revision"),
            std::string::npos)
      << history;
  const std::string details = cli::ToolDetails(Record(2, 3.25, false));
  EXPECT_NE(details.find("drift      0.412 mm, 3.2 sigma from revision 1\n"),
            std::string::npos)
      << details;
  EXPECT_NE(details.find("tcp        22.1449 9.0857 10620.1000 mm"),
            std::string::npos)
      << details;
  EXPECT_EQ(details.find("\nframe"), std::string::npos) << details;
}

TEST(ToolTable, TheFramesTurnBesideTheTcpsDrift) {
  v1::ToolRecord r = Record(2, 3.25, false);
  *r.mutable_tool_frame() = Frame(false);
  r.mutable_drift()->mutable_rotation()->set_angle_deg(0.0412);
  r.mutable_drift()->mutable_rotation()->set_sigmas(1.26);
  const std::string history = cli::ToolTable({Record(1, 0, false), r}, true);
  EXPECT_NE(history.find("0.412 mm, 3.2 sigma; 0.041 deg, 1.3 sigma"),
            std::string::npos)
      << history;
  const std::string details = cli::ToolDetails(r);
  EXPECT_NE(details.find("drift      0.412 mm, 3.2 sigma from revision 1, "
                         "turned 0.041 deg (1.3 sigma)\n"),
            std::string::npos)
      << details;
  EXPECT_NE(details.find("frame      -86.0513 -35.0243 153.8869 deg (KUKA A, "
                         "B, C, flange -> tool), OK\n"),
            std::string::npos)
      << details;
  EXPECT_NE(details.find("frame sd   0.0548 0.0244 0.0250 deg"),
            std::string::npos)
      << details;
}

TEST(ModelDetails, JointAxesAndLimitsInFixedPoint) {
  v1::RobotModelRecord record;
  record.set_name("ur5e");
  record.set_revision(1);
  v1::RobotJoint* j = record.mutable_model()->add_joints();
  j->set_name("shoulder_pan");
  j->set_axis_z(1);
  j->mutable_limits()->set_lower_rad(-6.283185307179586);
  j->mutable_limits()->set_upper_rad(6.283185307179586);
  const std::string details = cli::ModelDetails(record);
  EXPECT_NE(details.find("  1  shoulder_pan  0.0000  0.0000  1.0000       "
                         "-360.0        360.0"),
            std::string::npos)
      << details;
}

// The JSON emitter (cli/json.h) against protobuf's printer.

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

// protobuf's bytes for message; fails the test when the printer fails.
std::string Reference(const Message& message) {
  std::string error;
  const std::string json = ProtobufJson(message, &error);
  EXPECT_EQ(error, "") << message.GetTypeName();
  return json;
}

// The emitter's bytes, as ToJson prints them (with the final newline);
// fails the test when it leaves the message to protobuf.
std::string Fast(const Message& message) {
  std::string json;
  EXPECT_TRUE(AppendJson(message, 0, &json)) << message.GetTypeName();
  return json + "\n";
}

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

// Doubles that stress the "%.15g, else %.17g" rule: zeros, exact and
// inexact decimals, the edges of fixed vs exponent notation, 15, 16 and 17
// significant digits, the extremes and subnormal numbers, the specials.
const std::vector<double> kDoubles = {0.0,
                                      -0.0,
                                      1.0,
                                      -1.0,
                                      0.1,
                                      0.2,
                                      0.3,
                                      1.0 / 3,
                                      2.0 / 3,
                                      4.35,
                                      100.0,
                                      3937.0,
                                      1.062e4,
                                      10620.123,
                                      123456.78,
                                      1e14,
                                      1e15,
                                      1e15 + 0.3,
                                      1e16,
                                      1e17,
                                      123456789012345678.0,
                                      9007199254740993.0,
                                      1e21,
                                      1e22,
                                      1e100,
                                      1e300,
                                      1e-3,
                                      1e-4,
                                      1e-5,
                                      9.999999999999999e-5,
                                      0.00012345,
                                      1.5e-7,
                                      DBL_MAX,
                                      -DBL_MAX,
                                      DBL_MIN,
                                      -DBL_MIN,
                                      DBL_MIN / 2,
                                      DBL_MIN / 3,
                                      std::numeric_limits<double>::denorm_min(),
                                      5e-324,
                                      2.2250738585072e-308,
                                      DBL_EPSILON,
                                      1.0 + DBL_EPSILON,
                                      0.1 + 0.2,
                                      -17.779900000000001,
                                      221.25381480205056,
                                      kNan,
                                      kInf,
                                      -kInf};

const std::vector<std::string> kStrings = {
    "",
    "r1",
    "cell 7/gripper",
    "a\"b\\c/d",
    "<tag>&amp;'",
    "tab\tnl\nret\r",
    "\b\f\x01\x1f\x7f",
    std::string("nul\0in", 6),
    "é ü ß",
    "日本語",
    "😀🤖",
    "\u00a0nbsp",
    "\u0080\u009f",
    "\u00ad\u0600\u0603\u06dd\u070f\u17b4\u17b5",
    "\u200b\u200f\u2028\u2029\u202e\u2060\u2064\u206a\u206f",
    "\ufeff\ufff9\ufffb\ufffc",
    "\U0001d173\U0001d17a\U0001d17b",
    "\U000e0001\U000e0020\U000e007f\U000e0080",
    "\U0010ffff",
    "C:\\logs\\touch-up.csv:12: column x"};

// Sets every field of message to values drawn from the lists above, to
// defaults, or not at all, recursively; each call with rng a new draw.
void Fill(Message* message, std::mt19937_64& rng, int depth) {
  const Descriptor* type = message->GetDescriptor();
  const Reflection* r = message->GetReflection();
  auto pick = [&rng](size_t n) {
    return std::uniform_int_distribution<size_t>(0, n - 1)(rng);
  };
  auto a_double = [&]() {
    if (pick(4) == 0) {
      uint64_t bits = rng();
      double d;
      std::memcpy(&d, &bits, sizeof(d));
      return d;
    }
    if (pick(4) == 0) {
      return std::uniform_real_distribution<double>(-2000, 2000)(rng);
    }
    return kDoubles[pick(kDoubles.size())];
  };
  auto an_int = [&]() -> int64_t {
    const int64_t values[] = {0,
                              1,
                              -1,
                              42,
                              2147483647,
                              -2147483648LL,
                              std::numeric_limits<int64_t>::max(),
                              std::numeric_limits<int64_t>::min(),
                              static_cast<int64_t>(rng())};
    return values[pick(9)];
  };
  for (int i = 0; i < type->field_count(); ++i) {
    const FieldDescriptor* f = type->field(i);
    if (f->containing_oneof() != nullptr && pick(3) == 0) continue;
    const bool repeated = f->is_repeated();
    const size_t count = repeated ? std::vector<size_t>{0, 1, 3}[pick(3)] : 1;
    if (!repeated && pick(6) == 0) continue;  // left at its default
    for (size_t k = 0; k < count; ++k) {
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_DOUBLE:
          repeated ? r->AddDouble(message, f, a_double())
                   : r->SetDouble(message, f, a_double());
          break;
        case FieldDescriptor::CPPTYPE_FLOAT: {
          const float v = static_cast<float>(a_double());
          repeated ? r->AddFloat(message, f, v) : r->SetFloat(message, f, v);
          break;
        }
        case FieldDescriptor::CPPTYPE_INT32: {
          const auto v = static_cast<int32_t>(an_int());
          repeated ? r->AddInt32(message, f, v) : r->SetInt32(message, f, v);
          break;
        }
        case FieldDescriptor::CPPTYPE_INT64:
          repeated ? r->AddInt64(message, f, an_int())
                   : r->SetInt64(message, f, an_int());
          break;
        case FieldDescriptor::CPPTYPE_UINT32: {
          const auto v = static_cast<uint32_t>(an_int());
          repeated ? r->AddUInt32(message, f, v) : r->SetUInt32(message, f, v);
          break;
        }
        case FieldDescriptor::CPPTYPE_UINT64: {
          const auto v = static_cast<uint64_t>(an_int());
          repeated ? r->AddUInt64(message, f, v) : r->SetUInt64(message, f, v);
          break;
        }
        case FieldDescriptor::CPPTYPE_BOOL:
          repeated ? r->AddBool(message, f, pick(2))
                   : r->SetBool(message, f, pick(2));
          break;
        case FieldDescriptor::CPPTYPE_ENUM: {
          // A known value, or one this build does not know.
          const auto* e = f->enum_type();
          const int unknown[] = {42, -3, 1000};
          const int v = pick(4) == 0
                            ? unknown[pick(3)]
                            : e->value(pick(e->value_count()))->number();
          repeated ? r->AddEnumValue(message, f, v)
                   : r->SetEnumValue(message, f, v);
          break;
        }
        case FieldDescriptor::CPPTYPE_STRING: {
          const std::string& v = kStrings[pick(kStrings.size())];
          repeated ? r->AddString(message, f, v) : r->SetString(message, f, v);
          break;
        }
        case FieldDescriptor::CPPTYPE_MESSAGE:
          if (depth > 3) break;
          if (repeated) {
            Fill(r->AddMessage(message, f), rng, depth + 1);
          } else if (pick(3) > 0) {
            Message* sub = r->MutableMessage(message, f);
            if (pick(3) > 0) Fill(sub, rng, depth + 1);  // else set, empty
          }
          break;
      }
    }
  }
}

// Every message type of the API: the messages of the .proto files.
std::vector<const Descriptor*> ApiTypes() {
  std::vector<const Descriptor*> types;
  std::vector<const google::protobuf::FileDescriptor*> files = {
      v1::CalibrateRequest::descriptor()->file(),
      v1::ToolRecord::descriptor()->file(), v1::Result::descriptor()->file(),
      v1::RobotModel::descriptor()->file()};
  std::function<void(const Descriptor*)> add = [&](const Descriptor* d) {
    types.push_back(d);
    for (int i = 0; i < d->nested_type_count(); ++i) add(d->nested_type(i));
  };
  for (const auto* file : files) {
    for (int i = 0; i < file->message_type_count(); ++i) {
      add(file->message_type(i));
    }
  }
  return types;
}

TEST(FastJson, PrintsEveryMessageTypeOfTheApi) {
  // A field of a kind the emitter leaves to protobuf (a map, bytes) would
  // make a type unsupported: the CLI would still print it, slowly; this
  // says so, so that cli/json.cc learns it.
  const std::vector<const Descriptor*> types = ApiTypes();
  ASSERT_GT(types.size(), 40u);
  for (const Descriptor* type : types) {
    EXPECT_TRUE(FastJsonSupports(type))
        << type->full_name()
        << " has a field cli/json.cc does not print; teach it that kind";
  }
}

TEST(FastJson, SameBytesAsProtobufForRandomMessagesOfEveryApiType) {
  std::mt19937_64 rng(20240501);
  google::protobuf::MessageFactory* factory =
      google::protobuf::MessageFactory::generated_factory();
  for (const Descriptor* type : ApiTypes()) {
    for (int draw = 0; draw < 60; ++draw) {
      std::unique_ptr<Message> message(factory->GetPrototype(type)->New());
      if (draw > 0) Fill(message.get(), rng, 0);
      ASSERT_EQ(Fast(*message), Reference(*message))
          << type->full_name() << " draw " << draw;
    }
  }
}

// A message type with every field shape the emitter prints: each scalar
// kind singular and repeated, an enum, messages singular, repeated and
// nested, a oneof of a scalar, a string and a message, proto3 optional
// fields, and fields declared out of number order.
const Descriptor* EveryShapeType() {
  static const Descriptor* type = [] {
    google::protobuf::FileDescriptorProto file;
    file.set_name("every_shape.proto");
    file.set_package("shapes");
    file.set_syntax("proto3");
    auto* e = file.add_enum_type();
    e->set_name("Color");
    const char* colors[] = {"COLOR_NONE", "COLOR_RED", "COLOR_BLUE"};
    for (int i = 0; i < 3; ++i) {
      auto* v = e->add_value();
      v->set_name(colors[i]);
      v->set_number(i == 2 ? 7 : i);
    }
    auto* inner = file.add_message_type();
    inner->set_name("Inner");
    auto* x = inner->add_field();
    x->set_name("x");
    x->set_number(1);
    x->set_type(google::protobuf::FieldDescriptorProto::TYPE_DOUBLE);
    x->set_label(google::protobuf::FieldDescriptorProto::LABEL_OPTIONAL);
    auto* empty = file.add_message_type();
    empty->set_name("Empty");
    auto* m = file.add_message_type();
    m->set_name("EveryShape");
    m->add_oneof_decl()->set_name("choice");
    using T = google::protobuf::FieldDescriptorProto;
    const std::pair<const char*, T::Type> scalars[] = {
        {"d", T::TYPE_DOUBLE},      {"f", T::TYPE_FLOAT},
        {"i32", T::TYPE_INT32},     {"i64", T::TYPE_INT64},
        {"u32", T::TYPE_UINT32},    {"u64", T::TYPE_UINT64},
        {"s32", T::TYPE_SINT32},    {"s64", T::TYPE_SINT64},
        {"f32", T::TYPE_FIXED32},   {"f64", T::TYPE_FIXED64},
        {"sf32", T::TYPE_SFIXED32}, {"sf64", T::TYPE_SFIXED64},
        {"b", T::TYPE_BOOL},        {"s", T::TYPE_STRING}};
    // Numbers declared in reverse so that declaration and number order
    // differ.
    int number = 100;
    auto add = [&](const std::string& name, T::Type t, T::Label label,
                   const std::string& type_name = "") {
      auto* field = m->add_field();
      field->set_name(name);
      field->set_number(number--);
      field->set_type(t);
      field->set_label(label);
      if (!type_name.empty()) field->set_type_name(type_name);
      return field;
    };
    for (const auto& [name, t] : scalars) {
      add(name, t, T::LABEL_OPTIONAL);
      add(std::string("r_") + name, t, T::LABEL_REPEATED);
    }
    add("color", T::TYPE_ENUM, T::LABEL_OPTIONAL, ".shapes.Color");
    add("colors", T::TYPE_ENUM, T::LABEL_REPEATED, ".shapes.Color");
    add("inner", T::TYPE_MESSAGE, T::LABEL_OPTIONAL, ".shapes.Inner");
    add("inners", T::TYPE_MESSAGE, T::LABEL_REPEATED, ".shapes.Inner");
    add("empty", T::TYPE_MESSAGE, T::LABEL_OPTIONAL, ".shapes.Empty");
    add("empties", T::TYPE_MESSAGE, T::LABEL_REPEATED, ".shapes.Empty");
    add("self", T::TYPE_MESSAGE, T::LABEL_OPTIONAL, ".shapes.EveryShape");
    add("one_d", T::TYPE_DOUBLE, T::LABEL_OPTIONAL)->set_oneof_index(0);
    add("one_s", T::TYPE_STRING, T::LABEL_OPTIONAL)->set_oneof_index(0);
    add("one_inner", T::TYPE_MESSAGE, T::LABEL_OPTIONAL, ".shapes.Inner")
        ->set_oneof_index(0);
    add("one_color", T::TYPE_ENUM, T::LABEL_OPTIONAL, ".shapes.Color")
        ->set_oneof_index(0);
    // proto3 optional: a synthetic oneof each.
    for (const char* name : {"opt_d", "opt_i32", "opt_s"}) {
      m->add_oneof_decl()->set_name(std::string("_") + name);
      auto* field = add(name,
                        std::string(name) == "opt_s"   ? T::TYPE_STRING
                        : std::string(name) == "opt_d" ? T::TYPE_DOUBLE
                                                       : T::TYPE_INT32,
                        T::LABEL_OPTIONAL);
      field->set_oneof_index(m->oneof_decl_size() - 1);
      field->set_proto3_optional(true);
    }
    static google::protobuf::DescriptorPool pool;
    const auto* built = pool.BuildFile(file);
    EXPECT_NE(built, nullptr);
    return built == nullptr ? nullptr
                            : built->FindMessageTypeByName("EveryShape");
  }();
  return type;
}

TEST(FastJson, SameBytesAsProtobufForEveryFieldShape) {
  const Descriptor* type = EveryShapeType();
  ASSERT_NE(type, nullptr);
  ASSERT_TRUE(FastJsonSupports(type));
  google::protobuf::DynamicMessageFactory factory;
  std::mt19937_64 rng(7);
  for (int draw = 0; draw < 400; ++draw) {
    std::unique_ptr<Message> message(factory.GetPrototype(type)->New());
    if (draw > 0) Fill(message.get(), rng, 0);
    ASSERT_EQ(Fast(*message), Reference(*message)) << "draw " << draw;
  }
  // Floats from random bit patterns, subnormal ones among them.
  std::unique_ptr<Message> floats(factory.GetPrototype(type)->New());
  const FieldDescriptor* r_f = type->FindFieldByName("r_f");
  for (int i = 0; i < 50000; ++i) {
    uint32_t bits = static_cast<uint32_t>(rng());
    if (i % 3 == 1) bits &= 0x807fffffu;
    float f;
    std::memcpy(&f, &bits, sizeof(f));
    floats->GetReflection()->AddFloat(floats.get(), r_f, f);
  }
  EXPECT_EQ(Fast(*floats), Reference(*floats));
}

TEST(FastJson, EveryDoubleFormatAndRandomBitPatterns) {
  v1::Result result;
  for (double d : kDoubles) result.add_tcp_covariance(d);
  std::mt19937_64 rng(11);
  for (int i = 0; i < 100000; ++i) {
    uint64_t bits = rng();
    if (i % 4 == 1) bits &= 0x800fffffffffffffULL;  // subnormal or zero
    if (i % 4 == 2) bits = (bits & 0x803fffffffffffffULL) | (0x3f0ULL << 52);
    double d;
    std::memcpy(&d, &bits, sizeof(d));
    result.add_tcp_covariance(d);
    // Few digits: 0.25, 12.5, 1e-7, 3.1e22...
    result.add_singular_values(
        static_cast<double>(static_cast<int>(rng() % 2000001) - 1000000) *
        std::pow(10.0, static_cast<int>(rng() % 60) - 30));
  }
  EXPECT_EQ(Fast(result), Reference(result));
}

TEST(FastJson, EveryCodePointEscapedAsProtobufDoes) {
  // All of Unicode but the surrogates, 4096 code points a string.
  v1::Result result;
  std::string text;
  auto utf8 = [&text](uint32_t cp) {
    if (cp < 0x80) {
      text += static_cast<char>(cp);
    } else if (cp < 0x800) {
      text += static_cast<char>(0xc0 | (cp >> 6));
      text += static_cast<char>(0x80 | (cp & 0x3f));
    } else if (cp < 0x10000) {
      text += static_cast<char>(0xe0 | (cp >> 12));
      text += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
      text += static_cast<char>(0x80 | (cp & 0x3f));
    } else {
      text += static_cast<char>(0xf0 | (cp >> 18));
      text += static_cast<char>(0x80 | ((cp >> 12) & 0x3f));
      text += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
      text += static_cast<char>(0x80 | (cp & 0x3f));
    }
  };
  for (uint32_t cp = 0; cp <= 0x10ffff; ++cp) {
    if (cp >= 0xd800 && cp <= 0xdfff) continue;
    utf8(cp);
    if (cp % 4096 == 4095) {
      result.add_warnings(text);
      text.clear();
    }
  }
  result.add_warnings(text);
  EXPECT_EQ(Fast(result), Reference(result));
}

TEST(FastJson, TextThatIsNotUtf8GoesToProtobufsPrinter) {
  for (const std::string bad : {"\xff\xfe", "tool\xc0\x80", "\xed\xa0\x80",
                                "\xf4\x90\x80\x80", "cut \xe2\x82", "\x80"}) {
    v1::BatchResponse response;
    response.add_results()->set_tool(bad);
    std::string json;
    EXPECT_FALSE(AppendJson(response, 0, &json)) << bad;
    EXPECT_EQ(json, "");
    EXPECT_EQ(ToJson(response), Reference(response)) << bad;
    EXPECT_EQ(BatchToJson(response, 2), Reference(response)) << bad;
  }
}

TEST(FastJson, TypesItDoesNotKnowGoToProtobufsPrinter) {
  google::protobuf::Timestamp stamp;
  stamp.set_seconds(1700000000);
  EXPECT_FALSE(FastJsonSupports(stamp.GetDescriptor()));
  EXPECT_EQ(ToJson(stamp), "\"2023-11-14T22:13:20Z\"\n");
  // A map and bytes, in a type of their own.
  google::protobuf::FileDescriptorProto file;
  file.set_name("unknown_kinds.proto");
  file.set_syntax("proto3");
  auto* m = file.add_message_type();
  m->set_name("WithBytes");
  auto* b = m->add_field();
  b->set_name("blob");
  b->set_number(1);
  b->set_type(google::protobuf::FieldDescriptorProto::TYPE_BYTES);
  b->set_label(google::protobuf::FieldDescriptorProto::LABEL_OPTIONAL);
  google::protobuf::DescriptorPool pool;
  const auto* built = pool.BuildFile(file);
  ASSERT_NE(built, nullptr);
  const Descriptor* type = built->FindMessageTypeByName("WithBytes");
  EXPECT_FALSE(FastJsonSupports(type));
  google::protobuf::DynamicMessageFactory factory;
  std::unique_ptr<Message> message(factory.GetPrototype(type)->New());
  message->GetReflection()->SetString(message.get(), type->field(0),
                                      "\x01\xff");
  EXPECT_EQ(ToJson(*message), Reference(*message));
  EXPECT_NE(ToJson(*message).find("\"blob\": \"Af8=\""), std::string::npos);
}

}  // namespace
}  // namespace tcpcal
