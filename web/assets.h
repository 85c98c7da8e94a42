// The web page's files (web/*.html, *.js, *.css), embedded in the binary at
// build time by embed.cmake.
#ifndef TCPCAL_WEB_ASSETS_H_
#define TCPCAL_WEB_ASSETS_H_

#include <string_view>

namespace tcpcal {
namespace web {

struct Asset {
  // "/index.html", "/app.js", ...
  std::string_view path;
  std::string_view content_type;
  std::string_view body;
  // A strong HTTP entity tag of body (its SHA-256, shortened), quoted.
  std::string_view etag;
};

// The file served at path: "/" is "/index.html"; nullptr for any other path
// that is not one of the files.
const Asset* FindAsset(std::string_view path);

}  // namespace web
}  // namespace tcpcal

#endif  // TCPCAL_WEB_ASSETS_H_
