#include "benchmarks/bench/json.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace tcpcal::bench {

Json Json::Object() {
  Json j;
  j.type_ = Type::kObject;
  return j;
}

Json Json::Array() {
  Json j;
  j.type_ = Type::kArray;
  return j;
}

Json Json::Numbers(const std::vector<double>& values) {
  Json j = Array();
  for (double v : values) j.Push(v);
  return j;
}

Json& Json::operator[](const std::string& key) {
  if (type_ == Type::kNull) type_ = Type::kObject;
  for (size_t i = 0; i < keys_.size(); ++i) {
    if (keys_[i] == key) return values_[i];
  }
  keys_.push_back(key);
  values_.emplace_back();
  return values_.back();
}

Json& Json::Push(Json value) {
  if (type_ == Type::kNull) type_ = Type::kArray;
  values_.push_back(std::move(value));
  return values_.back();
}

void AppendJsonString(const std::string& value, std::string* out) {
  out->push_back('"');
  for (unsigned char c : value) {
    switch (c) {
      case '"':
        *out += "\\\"";
        break;
      case '\\':
        *out += "\\\\";
        break;
      case '\n':
        *out += "\\n";
        break;
      case '\r':
        *out += "\\r";
        break;
      case '\t':
        *out += "\\t";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
          *out += buffer;
        } else {
          out->push_back(static_cast<char>(c));
        }
    }
  }
  out->push_back('"');
}

std::string JsonNumber(double value) {
  if (!std::isfinite(value)) return "null";
  if (value == 0.0) return "0";  // also -0
  char buffer[64];
  const std::to_chars_result r =
      std::to_chars(buffer, buffer + sizeof(buffer), value);
  std::string text(buffer, r.ptr);
  // to_chars may give "1e+20"; JSON allows that. It never gives "inf"/"nan"
  // here, nor a leading '+' or '.'.
  return text;
}

void Json::DumpTo(std::string* out, int indent, int depth) const {
  const auto newline = [&](int level) {
    if (indent <= 0) return;
    out->push_back('\n');
    out->append(static_cast<size_t>(indent * level), ' ');
  };
  switch (type_) {
    case Type::kNull:
      *out += "null";
      return;
    case Type::kBool:
      *out += bool_ ? "true" : "false";
      return;
    case Type::kNumber:
      *out += JsonNumber(number_);
      return;
    case Type::kString:
      AppendJsonString(string_, out);
      return;
    case Type::kArray: {
      if (values_.empty()) {
        *out += "[]";
        return;
      }
      // Arrays of scalars stay on one line.
      bool flat = true;
      for (const Json& v : values_) {
        flat = flat && v.type_ != Type::kArray && v.type_ != Type::kObject;
      }
      out->push_back('[');
      for (size_t i = 0; i < values_.size(); ++i) {
        if (i > 0) *out += flat && indent > 0 ? ", " : ",";
        if (!flat) newline(depth + 1);
        values_[i].DumpTo(out, indent, depth + 1);
      }
      if (!flat) newline(depth);
      out->push_back(']');
      return;
    }
    case Type::kObject: {
      if (values_.empty()) {
        *out += "{}";
        return;
      }
      // Objects of scalars and flat arrays (a table row) stay on one line.
      bool flat = true;
      for (const Json& v : values_) {
        if (v.type_ == Type::kObject) flat = false;
        if (v.type_ == Type::kArray) {
          for (const Json& w : v.values_) {
            flat = flat && w.type_ != Type::kArray && w.type_ != Type::kObject;
          }
        }
      }
      out->push_back('{');
      for (size_t i = 0; i < values_.size(); ++i) {
        if (i > 0) *out += flat && indent > 0 ? ", " : ",";
        if (!flat) newline(depth + 1);
        AppendJsonString(keys_[i], out);
        *out += indent > 0 ? ": " : ":";
        values_[i].DumpTo(out, indent, depth + 1);
      }
      if (!flat) newline(depth);
      out->push_back('}');
      return;
    }
  }
}

std::string Json::Dump(int indent) const {
  std::string out;
  DumpTo(&out, indent, 0);
  out.push_back('\n');
  return out;
}

}  // namespace tcpcal::bench
