# cdnc-server: the REST API, live event streams and static files around cdnc::io / cdnc::core.
find_package(PkgConfig REQUIRED)
# Debian's cpp-httplib ships no CMake config; its .pc carries the -D flags that must match the
# compiled library's class layout.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(spdlog REQUIRED)

add_library(cdnc_server
  src/events.cpp
  src/http_server.cpp
  src/routes.cpp
  src/routes_controllers.cpp
  src/routes_studies.cpp
  src/study_manager.cpp
  src/run_manager.cpp
  src/server_config.cpp
)
add_library(cdnc::server ALIAS cdnc_server)
target_include_directories(cdnc_server PUBLIC include PRIVATE src)
target_compile_features(cdnc_server PUBLIC cxx_std_20)
target_compile_definitions(cdnc_server PRIVATE
  CDNC_VERSION="${PROJECT_VERSION}"
  CDNC_DEFAULT_WEB_ROOT="${PROJECT_SOURCE_DIR}/web")
target_link_libraries(cdnc_server
  PUBLIC cdnc::io spdlog::spdlog Threads::Threads
  PRIVATE PkgConfig::HTTPLIB cdnc_warnings)

add_executable(cdnc-server main.cpp)
target_link_libraries(cdnc-server PRIVATE cdnc_server cdnc_warnings)
install(TARGETS cdnc-server RUNTIME DESTINATION bin)
