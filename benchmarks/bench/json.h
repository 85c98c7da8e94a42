// A small JSON document type and writer for tcpcal-bench's reports.
//
// Output is always valid JSON (RFC 8259): strings are escaped (quotes,
// backslashes, control characters; other bytes pass through, the inputs
// being UTF-8), numbers are written in the shortest form that reads back to
// the same double, and non-finite numbers (NaN, +-infinity), which JSON
// cannot represent, are written as null. Object keys keep insertion order.
#ifndef TCPCAL_BENCHMARKS_BENCH_JSON_H_
#define TCPCAL_BENCHMARKS_BENCH_JSON_H_

#include <string>
#include <type_traits>
#include <vector>

namespace tcpcal::bench {

class Json {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  Json() = default;  // null
  Json(bool value) : type_(Type::kBool), bool_(value) {}
  Json(double value) : type_(Type::kNumber), number_(value) {}
  template <typename T,
            typename std::enable_if<std::is_integral<T>::value &&
                                        !std::is_same<T, bool>::value,
                                    int>::type = 0>
  Json(T value) : type_(Type::kNumber), number_(static_cast<double>(value)) {}
  Json(const char* value) : type_(Type::kString), string_(value) {}
  Json(std::string value) : type_(Type::kString), string_(std::move(value)) {}

  static Json Object();
  static Json Array();
  // An array of numbers.
  static Json Numbers(const std::vector<double>& values);

  Type type() const { return type_; }

  // Object access: the member named key, appended (as null) when missing.
  // Turns a null into an empty object first.
  Json& operator[](const std::string& key);
  // Appends to an array (a null becomes an empty array first).
  Json& Push(Json value);

  // Serialises; indent > 0 pretty-prints with that many spaces per level.
  std::string Dump(int indent = 1) const;

 private:
  void DumpTo(std::string* out, int indent, int depth) const;

  Type type_ = Type::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<std::string> keys_;  // kObject
  std::vector<Json> values_;       // kObject (parallel to keys_), kArray
};

// Appends value as a JSON string literal (quoted, escaped) to *out.
void AppendJsonString(const std::string& value, std::string* out);
// The JSON text of a number: shortest round-trip form, "null" if not finite.
std::string JsonNumber(double value);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_JSON_H_
