// The files the server hands out: /api/openapi.json and /api/docs (the API's reference, from the
// web root), the dashboard at `/`, the user guide at /docs and the example routes at /examples.
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

namespace cdnc::server {

namespace {

constexpr const char* kPlaceholderPage = R"(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>cdnc-server</title></head>
<body><h1>cdnc-server</h1>
<p>The dashboard is not installed in this web root. The API is at
<a href="/api/health">/api/health</a>, <a href="/api/config">/api/config</a> and
<a href="/api/runs">/api/runs</a>.</p></body></html>
)";


//! A file of the web root, or nothing.
std::optional<std::string> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

void install_docs_routes(ApiRoutes& routes, httplib::Server& http, const std::string& web_root) {
  const auto file_route = [&](const char* path, const char* file, const char* type) {
    const auto full = std::filesystem::path(web_root) / file;
    auto text = std::make_shared<const std::optional<std::string>>(read_file(full));
    if (!*text) spdlog::warn("{} is missing: {} answers 404", full.string(), path);
    routes.add(http, "GET", path, [text, type, full](const httplib::Request&, httplib::Response& res) {
      if (*text) {
        res.set_content(**text, type);
      } else {
        send_error(res, 404, full.string() + " is not installed");
      }
    });
  };
  file_route("/api/openapi.json", "openapi.json", "application/json");
  file_route("/api/docs", "api-docs.html", "text/html");
}

void install_static_files(httplib::Server& http, const std::string& web_root) {
  // Static files: httplib's mount point refuses paths with `..` segments, so nothing outside
  // the web root can be read.
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool has_root = fs::is_directory(web_root, ec);
  if (has_root) {
    http.set_mount_point("/", web_root, {{"Cache-Control", "no-cache"}});
    http.set_file_extension_and_mimetype_mapping("mjs", "text/javascript");
    http.set_file_extension_and_mimetype_mapping("js", "text/javascript");
    http.set_file_extension_and_mimetype_mapping("map", "application/json");
    http.set_file_extension_and_mimetype_mapping("svg", "image/svg+xml");
    // Clients that ask for /favicon.ico whatever the page links get the SVG icon, not a 404.
    if (auto icon = read_file(fs::path(web_root) / "favicon.svg")) {
      http.Get("/favicon.ico", [icon = std::move(*icon)](const httplib::Request&, httplib::Response& res) {
        res.set_content(icon, "image/svg+xml");
      });
    }
    // The user guide, which the dashboard's explanations link to, shown as text: docs/ beside
    // the web root, as in the repository and in the installed layout (share/cdnc/docs).
    const fs::path docs = fs::canonical(web_root, ec).parent_path() / "docs";
    if (fs::is_directory(docs, ec)) {
      http.set_mount_point("/docs", docs.string(), {{"Cache-Control", "no-cache"}});
      http.set_file_extension_and_mimetype_mapping("md", "text/plain; charset=utf-8");
    }
    // The example routes (examples/paths/*.csv), which the dashboard's path editor offers:
    // examples/ beside the web root too (share/cdnc/examples installed). index.json lists the
    // CSV files of examples/paths with the first comment line of each, so the list is the directory's.
    const fs::path examples = fs::canonical(web_root, ec).parent_path() / "examples";
    if (fs::is_directory(examples / "paths", ec)) {
      http.Get("/examples/paths/index.json", [dir = examples / "paths"](const httplib::Request&, httplib::Response& res) {
        std::vector<std::pair<std::string, std::string>> found;
        std::error_code list_ec;
        for (const auto& entry : fs::directory_iterator(dir, list_ec)) {
          if (entry.path().extension() != ".csv" || !entry.is_regular_file(list_ec)) continue;
          std::string title;
          std::ifstream in(entry.path());
          if (!std::getline(in, title) || title.rfind('#', 0) != 0) title.clear();
          title.erase(0, std::min(title.size(), title.find_first_not_of("# ")));
          found.emplace_back(entry.path().filename().string(), title);
        }
        std::sort(found.begin(), found.end());
        nlohmann::json list = nlohmann::json::array();
        for (const auto& [name, title] : found) list.push_back({{"name", name}, {"url", "/examples/paths/" + name}, {"title", title}});
        res.set_header("Cache-Control", "no-cache");
        res.set_content(nlohmann::json{{"paths", std::move(list)}}.dump(), "application/json");
      });
      http.set_mount_point("/examples", examples.string(), {{"Cache-Control", "no-cache"}});
      http.set_file_extension_and_mimetype_mapping("csv", "text/csv; charset=utf-8");
    }
  } else {
    spdlog::warn("web root {} is not a directory; serving a placeholder page at /",
                 web_root);
  }
  if (!has_root || !fs::is_regular_file(fs::path(web_root) / "index.html", ec)) {
    // The mount point answers `/` first when index.html exists; otherwise this does.
    http.Get("/", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(kPlaceholderPage, "text/html");
    });
  }
}

}  // namespace cdnc::server
