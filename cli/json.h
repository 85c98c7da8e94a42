// The protobuf JSON mapping of a message, byte for byte what
// google::protobuf::util::MessageToJsonString prints with the CLI's options
// (add_whitespace, always_print_primitive_fields, preserve_proto_field_names;
// protobuf 3.21), at several hundred MB/s instead of its ~10 MB/s.
//
// Written here because protobuf's printer is the bottleneck of a fleet's
// output (it serializes the message, parses the bytes back against a type
// resolver and builds a tree of default values before writing a byte), and
// no Debian library prints the protobuf mapping: a general JSON library
// (nlohmann-json) would need the mapping re-implemented on top and formats
// numbers differently.
//
// It walks the message by reflection, so a field added to the protos is
// printed like every other of its kind. What it does not know it does not
// guess: maps, bytes, groups, proto2, the well-known types (Any, Timestamp,
// Duration, wrappers, Struct, FieldMask, Empty) and strings that are not
// valid UTF-8 make AppendJson return false, and ToJson then asks protobuf's
// printer. tests/output_test.cc holds it to protobuf's bytes on every
// dataset and on messages made from the descriptors with every field shape,
// special and extreme numbers, escapes and non-ASCII text.
#ifndef TCPCAL_CLI_JSON_H_
#define TCPCAL_CLI_JSON_H_

#include <google/protobuf/message.h>

#include <ostream>
#include <string>

namespace tcpcal {

// Whether AppendJson can print messages of this type (it and every message
// type inside it). Cached per type.
bool FastJsonSupports(const google::protobuf::Descriptor* type);

// Appends message as protobuf's printer would at nesting depth `depth` (its
// fields indented depth + 1 spaces, its closing brace depth spaces; 0 for a
// top-level message, without the printer's final newline). False, with
// *out as it was, when the message holds something only protobuf's printer
// knows how to print (see above).
bool AppendJson(const google::protobuf::Message& message, int depth,
                std::string* out);

// ToJson(message) straight onto out, without the copy into a string: false,
// with nothing written, where AppendJson is false.
bool WriteJson(const google::protobuf::Message& message, std::ostream& out);

// protobuf's own printer with the CLI's options: the reference, and the
// fallback. Its output ends in a newline; "" with *error set when it fails.
std::string ProtobufJson(const google::protobuf::Message& message,
                         std::string* error);

}  // namespace tcpcal

#endif  // TCPCAL_CLI_JSON_H_
