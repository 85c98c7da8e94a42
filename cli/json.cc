#include "cli/json.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <ostream>
#include <string_view>
#include <vector>

namespace tcpcal {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::EnumDescriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::FileDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

// ---------------------------------------------------------------------------
// The output: a malloc'd buffer written through a pointer, grown by
// realloc, handed over in one copy. std::string::append's bookkeeping for
// every few bytes, and resize's zero-filling and copies on growth, were
// half the time.
class Out {
 public:
  // estimate: the expected size; more is no cost (pages never written are
  // never touched).
  explicit Out(size_t estimate)
      : capacity_(std::max<size_t>(estimate, 4096)),
        data_(static_cast<char*>(std::malloc(capacity_))) {
    if (data_ == nullptr) throw std::bad_alloc();
  }
  ~Out() { std::free(data_); }
  Out(const Out&) = delete;
  Out& operator=(const Out&) = delete;

  // Room for a few more bytes too: ToJson's newline, a batch's closing
  // brackets.
  void WriteTo(std::ostream& out) const {
    out.write(data_, static_cast<std::streamsize>(used_));
  }
  void AppendTo(std::string* s) const {
    s->reserve(s->size() + used_ + 16);
    s->append(data_, used_);
  }
  size_t size() const { return used_; }

  void Put(char c) {
    if (used_ == capacity_) Grow(1);
    data_[used_++] = c;
  }
  void Put(const char* p, size_t n) {
    std::memcpy(Room(n), p, n);
    used_ += n;
  }
  void Put(std::string_view text) { Put(text.data(), text.size()); }
  // Room for n bytes at the end; Advance(k) keeps k of them.
  char* Room(size_t n) {
    if (capacity_ - used_ < n) Grow(n);
    return data_ + used_;
  }
  void Advance(size_t n) { used_ += n; }

 private:
  void Grow(size_t n) {
    const size_t capacity = std::max(2 * capacity_, used_ + n);
    char* data = static_cast<char*>(std::realloc(data_, capacity));
    if (data == nullptr) throw std::bad_alloc();
    data_ = data;
    capacity_ = capacity;
  }

  size_t capacity_;
  char* data_;
  size_t used_ = 0;
};

// ---------------------------------------------------------------------------
// Numbers, as protobuf's SimpleDtoa / SimpleFtoa print them: "%.15g" when
// that reads back as the same double, else "%.17g" ("%.6g" / "%.9g" for
// float); NaN and the infinities as the strings "NaN", "Infinity" and
// "-Infinity".
//
// %.15g reads back exactly when the shortest representation that does
// (std::to_chars, Ryu) has at most 15 digits, and then it is that
// representation: for a normal double the shortest one lies within half a
// binary ulp of the value (relative 2^-53), closer than half a unit of the
// 15th digit (relative >= 5e-16), so it is the nearest 15-digit decimal
// with its zeros stripped. Subnormal numbers lack that precision and take
// the printf path.

// The longest number text written (a "%.17g" with sign and exponent).
constexpr size_t kNumberRoom = 48;

// "%.<precision>g" laid out from the significant digits (no trailing zeros)
// and the decimal exponent of the first: d.ddde+XX or fixed point. Returns
// the length written to out.
size_t FormatG(bool negative, const char* digits, int n, int exponent,
               int precision, char* out) {
  char* p = out;
  if (negative) *p++ = '-';
  if (exponent < -4 || exponent >= precision) {
    *p++ = digits[0];
    if (n > 1) {
      *p++ = '.';
      std::memcpy(p, digits + 1, n - 1);
      p += n - 1;
    }
    *p++ = 'e';
    *p++ = exponent < 0 ? '-' : '+';
    const int e = std::abs(exponent);
    if (e < 10) *p++ = '0';
    p = std::to_chars(p, p + 8, e).ptr;
  } else if (exponent >= 0) {
    if (n <= exponent + 1) {
      std::memcpy(p, digits, n);
      p += n;
      std::memset(p, '0', exponent + 1 - n);
      p += exponent + 1 - n;
    } else {
      std::memcpy(p, digits, exponent + 1);
      p += exponent + 1;
      *p++ = '.';
      std::memcpy(p, digits + exponent + 1, n - exponent - 1);
      p += n - exponent - 1;
    }
  } else {
    *p++ = '0';
    *p++ = '.';
    std::memset(p, '0', -exponent - 1);
    p += -exponent - 1;
    std::memcpy(p, digits, n);
    p += n;
  }
  return p - out;
}

// Splits to_chars' scientific text "-d.ddde-XX" into its digits (trailing
// zeros stripped) and the exponent; returns the digit count.
int Split(const char* begin, const char* end, bool* negative, char* digits,
          int* exponent) {
  const char* p = begin;
  *negative = *p == '-';
  if (*negative) ++p;
  int n = 0;
  for (; p < end && *p != 'e'; ++p) {
    if (*p != '.') digits[n++] = *p;
  }
  while (n > 1 && digits[n - 1] == '0') --n;
  // to_chars writes no terminating zero: read the exponent up to end.
  ++p;
  const bool minus = p < end && *p == '-';
  if (p < end && (*p == '-' || *p == '+')) ++p;
  int e = 0;
  for (; p < end; ++p) e = 10 * e + (*p - '0');
  *exponent = minus ? -e : e;
  return n;
}

size_t Copy(const char* text, char* out) {
  const size_t n = std::strlen(text);
  std::memcpy(out, text, n);
  return n;
}

template <typename T>
bool Special(T value, char* out, size_t* n) {
  if (std::isnan(value)) {
    *n = Copy("\"NaN\"", out);
  } else if (std::isinf(value)) {
    *n = Copy(value > 0 ? "\"Infinity\"" : "\"-Infinity\"", out);
  } else if (value == 0) {
    *n = Copy(std::signbit(value) ? "-0" : "0", out);
  } else {
    return false;
  }
  return true;
}

// Formats a finite non-zero value of a normal magnitude with `shortest`
// significant digits at most as its shortest representation, else with
// `exact` significant digits, as %g would.
template <typename T>
size_t FormatNormal(T value, double as_double, int shortest, int exact,
                    char* out) {
  char text[kNumberRoom];
  char digits[kNumberRoom];
  bool negative;
  int exponent;
  const char* end = std::to_chars(text, text + sizeof(text), value,
                                  std::chars_format::scientific)
                        .ptr;
  int n = Split(text, end, &negative, digits, &exponent);
  if (n <= shortest) {
    return FormatG(negative, digits, n, exponent, shortest, out);
  }
  end = std::to_chars(text, text + sizeof(text), as_double,
                      std::chars_format::scientific, exact - 1)
            .ptr;
  n = Split(text, end, &negative, digits, &exponent);
  return FormatG(negative, digits, n, exponent, exact, out);
}

size_t FormatDouble(double value, char* out) {
  size_t n;
  if (Special(value, out, &n)) return n;
  if (std::fabs(value) < DBL_MIN) {  // subnormal: as SimpleDtoa does it
    int length = std::snprintf(out, kNumberRoom, "%.*g", DBL_DIG, value);
    if (std::strtod(out, nullptr) != value) {
      length = std::snprintf(out, kNumberRoom, "%.*g", DBL_DIG + 2, value);
    }
    return length;
  }
  return FormatNormal(value, value, DBL_DIG, DBL_DIG + 2, out);
}

size_t FormatFloat(float value, char* out) {
  size_t n;
  if (Special(value, out, &n)) return n;
  if (std::fabs(value) < FLT_MIN) {  // subnormal: as SimpleFtoa does it
    int length = std::snprintf(out, kNumberRoom, "%.*g", FLT_DIG, value);
    // Its safe_strtof also refuses what strtof flags as out of range, as it
    // does subnormal results.
    errno = 0;
    const float parsed = std::strtof(out, nullptr);
    if (errno != 0 || parsed != value) {
      length = std::snprintf(out, kNumberRoom, "%.*g", FLT_DIG + 3, value);
    }
    return length;
  }
  return FormatNormal(value, static_cast<double>(value), FLT_DIG, FLT_DIG + 3,
                      out);
}

void PutDouble(double value, Out* out) {
  out->Advance(FormatDouble(value, out->Room(kNumberRoom)));
}

void PutFloat(float value, Out* out) {
  out->Advance(FormatFloat(value, out->Room(kNumberRoom)));
}

template <typename T>
void PutInteger(T value, Out* out) {
  char* p = out->Room(24);
  out->Advance(std::to_chars(p, p + 24, value).ptr - p);
}

// ---------------------------------------------------------------------------
// Strings, escaped as protobuf's JsonEscaping does: the C0 and C1 controls,
// '"', '\\', '<', '>' and DEL as \uXXXX (\b \t \n \f \r for those), a few
// invisible or direction-changing code points as \uXXXX (surrogate pairs
// above the BMP); everything else as its UTF-8 bytes. False for text that
// is not valid UTF-8 (protobuf drops such bytes and logs it; that is left
// to it).

constexpr char kHex[] = "0123456789abcdef";

void PutU(uint32_t unit, Out* out) {
  const char text[6] = {'\\',
                        'u',
                        kHex[(unit >> 12) & 15],
                        kHex[(unit >> 8) & 15],
                        kHex[(unit >> 4) & 15],
                        kHex[unit & 15]};
  out->Put(text, 6);
}

// The short escape of a code point, or nullptr.
const char* ShortEscape(uint32_t cp) {
  switch (cp) {
    case '\b':
      return "\\b";
    case '\t':
      return "\\t";
    case '\n':
      return "\\n";
    case '\f':
      return "\\f";
    case '\r':
      return "\\r";
    case '"':
      return "\\\"";
    case '\\':
      return "\\\\";
    default:
      return nullptr;
  }
}

bool NeedsEscape(uint32_t cp) {
  if (cp < 0x20 || cp == '"' || cp == '\\' || cp == '<' || cp == '>' ||
      (cp >= 0x7f && cp < 0xa0)) {
    return true;
  }
  switch (cp) {
    case 0xfeff:
    case 0xfff9:
    case 0xfffa:
    case 0xfffb:
    case 0x00ad:
    case 0x06dd:
    case 0x070f:
    case 0x17b4:
    case 0x17b5:
      return true;
    default:
      break;
  }
  return (cp >= 0x0600 && cp <= 0x0603) || (cp >= 0x200b && cp <= 0x200f) ||
         (cp >= 0x2028 && cp <= 0x202e) || (cp >= 0x2060 && cp <= 0x2064) ||
         (cp >= 0x206a && cp <= 0x206f) || cp == 0xe0001 ||
         (cp >= 0x1d173 && cp <= 0x1d17a) || (cp >= 0xe0020 && cp <= 0xe007f);
}

void PutEscape(uint32_t cp, Out* out) {
  if (const char* escape = ShortEscape(cp)) {
    out->Put(escape, std::strlen(escape));
  } else if (cp < 0x10000) {
    PutU(cp, out);
  } else {
    const uint32_t v = cp - 0x10000;
    PutU(0xd800 + (v >> 10), out);
    PutU(0xdc00 + (v & 0x3ff), out);
  }
}

// Decodes one code point of strict UTF-8 at s[*i] (no overlong forms, no
// surrogates, at most U+10FFFF) and moves *i past it; false otherwise.
bool NextCodePoint(std::string_view s, size_t* i, uint32_t* cp) {
  const auto byte = [&](size_t k) { return static_cast<uint8_t>(s[k]); };
  const uint8_t lead = byte(*i);
  int length;
  uint32_t min;
  if (lead < 0x80) {
    *cp = lead;
    ++*i;
    return true;
  } else if (lead >= 0xc2 && lead <= 0xdf) {
    length = 2, min = 0x80, *cp = lead & 0x1f;
  } else if (lead >= 0xe0 && lead <= 0xef) {
    length = 3, min = 0x800, *cp = lead & 0x0f;
  } else if (lead >= 0xf0 && lead <= 0xf4) {
    length = 4, min = 0x10000, *cp = lead & 0x07;
  } else {
    return false;
  }
  if (*i + length > s.size()) return false;
  for (int k = 1; k < length; ++k) {
    const uint8_t next = byte(*i + k);
    if ((next & 0xc0) != 0x80) return false;
    *cp = (*cp << 6) | (next & 0x3f);
  }
  if (*cp < min || *cp > 0x10ffff || (*cp >= 0xd800 && *cp <= 0xdfff)) {
    return false;
  }
  *i += length;
  return true;
}

bool PutString(std::string_view s, Out* out) {
  out->Put('"');
  size_t start = 0, i = 0;
  while (i < s.size()) {
    const uint8_t c = static_cast<uint8_t>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\' && c != '<' &&
        c != '>') {
      ++i;
      continue;
    }
    out->Put(s.data() + start, i - start);
    const size_t at = i;
    uint32_t cp;
    if (!NextCodePoint(s, &i, &cp)) return false;
    if (NeedsEscape(cp)) {
      PutEscape(cp, out);
    } else {
      out->Put(s.data() + at, i - at);
    }
    start = i;
  }
  out->Put(s.data() + start, s.size() - start);
  out->Put('"');
  return true;
}

// ---------------------------------------------------------------------------
// Messages. A TypePlan is made once per message type: the fields in the
// order protobuf's printer writes them, each with its key text ("name": )
// and, for messages, the plan of its type.

struct TypePlan;

// Nesting depths with their field prefixes made in advance.
constexpr int kPrefixDepths = 16;

struct FieldPlan {
  const FieldDescriptor* field = nullptr;
  std::string key;  // "\"name\": "
  // For a message at depth d < kPrefixDepths: ",\n", d + 1 spaces and key
  // (without the comma for the first field).
  std::vector<std::string> prefixes;
  const TypePlan* message = nullptr;
  // Enums: the quoted name of each value number in [0, names.size()).
  std::vector<std::string> names;
};

struct TypePlan {
  bool supported = true;
  // Written always (scalars and lists) or when set (messages), in the
  // order of declaration...
  std::vector<FieldPlan> fields;
  // ...then the scalar members of oneofs (and proto3 optional scalars) that
  // are set, in field-number order: protobuf's printer adds them after the
  // fields it fills with defaults.
  std::vector<FieldPlan> oneof_scalars;
};

class Plans {
 public:
  const TypePlan* Get(const Descriptor* type) {
    std::lock_guard<std::mutex> lock(mutex_);
    return Make(type);
  }

 private:
  // Under mutex_. A type inside itself gets its own plan, supported until
  // found otherwise.
  TypePlan* Make(const Descriptor* type) {
    auto found = plans_.find(type);
    if (found != plans_.end()) return found->second.get();
    TypePlan* plan =
        plans_.emplace(type, std::make_unique<TypePlan>()).first->second.get();
    const FileDescriptor* file = type->file();
    if (file->syntax() != FileDescriptor::SYNTAX_PROTO3 ||
        file->package() == "google.protobuf") {
      plan->supported = false;
      return plan;
    }
    std::vector<FieldPlan> oneof_scalars;
    for (int i = 0; i < type->field_count(); ++i) {
      const FieldDescriptor* field = type->field(i);
      FieldPlan f;
      f.field = field;
      f.key = "\"" + field->name() + "\": ";
      for (int d = 0; d < kPrefixDepths; ++d) {
        f.prefixes.push_back(",\n" + std::string(d + 1, ' ') + f.key);
      }
      if (field->is_map() || field->type() == FieldDescriptor::TYPE_BYTES ||
          field->type() == FieldDescriptor::TYPE_GROUP ||
          field->is_extension()) {
        plan->supported = false;
        return plan;
      }
      if (field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
        TypePlan* sub = Make(field->message_type());
        if (!sub->supported) {
          plan->supported = false;
          return plan;
        }
        f.message = sub;
      }
      if (field->cpp_type() == FieldDescriptor::CPPTYPE_ENUM) {
        const EnumDescriptor* e = field->enum_type();
        int max = -1;
        for (int v = 0; v < e->value_count(); ++v) {
          max = std::max(max, e->value(v)->number());
        }
        if (max < 256) {
          f.names.resize(max + 1);
          for (int n = 0; n <= max; ++n) {
            if (const auto* value = e->FindValueByNumber(n)) {
              f.names[n] = "\"" + value->name() + "\"";
            }
          }
        }
      }
      const bool scalar_in_oneof =
          field->containing_oneof() != nullptr &&
          field->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE;
      (scalar_in_oneof ? oneof_scalars : plan->fields).push_back(std::move(f));
    }
    std::sort(oneof_scalars.begin(), oneof_scalars.end(),
              [](const FieldPlan& a, const FieldPlan& b) {
                return a.field->number() < b.field->number();
              });
    plan->oneof_scalars = std::move(oneof_scalars);
    return plan;
  }

  std::mutex mutex_;
  std::map<const Descriptor*, std::unique_ptr<TypePlan>> plans_;
};

Plans& AllPlans() {
  static Plans* plans = new Plans;
  return *plans;
}

class Writer {
 public:
  explicit Writer(Out* out) : out_(out) {}

  // The message's object at `depth` (see AppendJson). False on text that
  // is not valid UTF-8.
  bool Object(const Message& message, const TypePlan& plan, int depth) {
    const Reflection* r = message.GetReflection();
    out_->Put('{');
    bool first = true;
    for (const FieldPlan& f : plan.fields) {
      const FieldDescriptor* field = f.field;
      if (!field->is_repeated() && f.message != nullptr &&
          !r->HasField(message, field)) {
        continue;
      }
      if (!Field(message, r, f, depth, &first)) return false;
    }
    for (const FieldPlan& f : plan.oneof_scalars) {
      if (!r->HasField(message, f.field)) continue;
      if (!Field(message, r, f, depth, &first)) return false;
    }
    if (!first) NewLine(depth);
    out_->Put('}');
    return true;
  }

 private:
  void NewLine(int depth) {
    static const std::string kSpaces = "\n" + std::string(64, ' ');
    if (depth <= 64) {
      out_->Put(kSpaces.data(), depth + 1);
      return;
    }
    out_->Put('\n');
    for (; depth > 0; --depth) out_->Put(' ');
  }

  // The field's key and value, after a comma unless it is the first.
  bool Field(const Message& message, const Reflection* r, const FieldPlan& f,
             int depth, bool* first) {
    if (depth < kPrefixDepths) {
      const std::string& prefix = f.prefixes[depth];
      out_->Put(prefix.data() + (*first ? 1 : 0),
                prefix.size() - (*first ? 1 : 0));
    } else {
      if (!*first) out_->Put(',');
      NewLine(depth + 1);
      out_->Put(f.key);
    }
    *first = false;
    if (!f.field->is_repeated()) return Value(message, r, f, -1, depth + 1);
    const int n = r->FieldSize(message, f.field);
    out_->Put('[');
    for (int i = 0; i < n; ++i) {
      if (i > 0) out_->Put(',');
      NewLine(depth + 2);
      if (!Value(message, r, f, i, depth + 2)) return false;
    }
    if (n > 0) NewLine(depth + 1);
    out_->Put(']');
    return true;
  }

  // The value of a singular field (index -1) or of element index of a
  // repeated one, a message at `depth`.
  bool Value(const Message& m, const Reflection* r, const FieldPlan& f,
             int index, int depth) {
    const FieldDescriptor* field = f.field;
    const bool one = index < 0;
    switch (field->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
        PutDouble(one ? r->GetDouble(m, field)
                      : r->GetRepeatedDouble(m, field, index),
                  out_);
        return true;
      case FieldDescriptor::CPPTYPE_FLOAT:
        PutFloat(
            one ? r->GetFloat(m, field) : r->GetRepeatedFloat(m, field, index),
            out_);
        return true;
      case FieldDescriptor::CPPTYPE_INT32:
        PutInteger(
            one ? r->GetInt32(m, field) : r->GetRepeatedInt32(m, field, index),
            out_);
        return true;
      case FieldDescriptor::CPPTYPE_UINT32:
        PutInteger(one ? r->GetUInt32(m, field)
                       : r->GetRepeatedUInt32(m, field, index),
                   out_);
        return true;
      case FieldDescriptor::CPPTYPE_INT64:
        out_->Put('"');
        PutInteger(
            one ? r->GetInt64(m, field) : r->GetRepeatedInt64(m, field, index),
            out_);
        out_->Put('"');
        return true;
      case FieldDescriptor::CPPTYPE_UINT64:
        out_->Put('"');
        PutInteger(one ? r->GetUInt64(m, field)
                       : r->GetRepeatedUInt64(m, field, index),
                   out_);
        out_->Put('"');
        return true;
      case FieldDescriptor::CPPTYPE_BOOL:
        if (one ? r->GetBool(m, field) : r->GetRepeatedBool(m, field, index)) {
          out_->Put("true", 4);
        } else {
          out_->Put("false", 5);
        }
        return true;
      case FieldDescriptor::CPPTYPE_ENUM: {
        const int value = one ? r->GetEnumValue(m, field)
                              : r->GetRepeatedEnumValue(m, field, index);
        if (value >= 0 && value < static_cast<int>(f.names.size()) &&
            !f.names[value].empty()) {
          out_->Put(f.names[value]);
        } else if (const auto* known =
                       field->enum_type()->FindValueByNumber(value)) {
          out_->Put('"');
          out_->Put(known->name());
          out_->Put('"');
        } else {
          PutInteger(value, out_);  // unknown values print as numbers
        }
        return true;
      }
      case FieldDescriptor::CPPTYPE_STRING: {
        std::string scratch;
        const std::string& text =
            one ? r->GetStringReference(m, field, &scratch)
                : r->GetRepeatedStringReference(m, field, index, &scratch);
        return PutString(text, out_);
      }
      case FieldDescriptor::CPPTYPE_MESSAGE:
        return Object(one ? r->GetMessage(m, field)
                          : r->GetRepeatedMessage(m, field, index),
                      *f.message, depth);
    }
    return false;
  }

  Out* out_;
};

}  // namespace

bool FastJsonSupports(const Descriptor* type) {
  return AllPlans().Get(type)->supported;
}

bool AppendJson(const Message& message, int depth, std::string* out) {
  const TypePlan* plan = AllPlans().Get(message.GetDescriptor());
  if (!plan->supported) return false;
  // The JSON of a result is about 6 times its wire size.
  Out buffer(8 * message.ByteSizeLong() + 4096);
  if (!Writer(&buffer).Object(message, *plan, depth)) return false;
  buffer.AppendTo(out);
  return true;
}

bool WriteJson(const Message& message, std::ostream& out) {
  const TypePlan* plan = AllPlans().Get(message.GetDescriptor());
  if (!plan->supported) return false;
  Out buffer(8 * message.ByteSizeLong() + 4096);
  if (!Writer(&buffer).Object(message, *plan, 0)) return false;
  buffer.Put('\n');
  buffer.WriteTo(out);
  return true;
}

std::string ProtobufJson(const Message& message, std::string* error) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  const auto status =
      google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) {
    *error = std::string(status.message());
    return "";
  }
  return json;
}

}  // namespace tcpcal
